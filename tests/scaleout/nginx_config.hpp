#pragma once
// The nginx configuration the scale-out test runs, made from the deployed one (docker/nginx.conf):
// only the lines that end in "# per-deployment: <key>" are replaced (addresses, ports, paths); every
// other line, all the proxy semantics, is kept as written there.

#include <string>
#include <vector>

namespace armplan::scaleout {

struct NginxSite {
  std::string listen;                 // "127.0.0.1:PORT"
  std::vector<std::string> upstreams;  // "127.0.0.2:PORT", ... (each keeps the deployed server parameters)
  std::string dir;                     // pid file, temp directories
  std::string access_log;              // file path
  std::string error_log;               // file path
};

// The keys every deployed config must mark (the test fails when one is missing or doubled).
const std::vector<std::string>& per_deployment_keys();

// `deployed` with its per-deployment lines replaced for `site`. Throws std::runtime_error naming the
// key when a marked line is missing, doubled or not of the expected form.
std::string render_nginx_config(const std::string& deployed, const NginxSite& site);

// The whole text of a file (throws std::runtime_error when it cannot be read).
std::string read_text_file(const std::string& path);

}  // namespace armplan::scaleout
