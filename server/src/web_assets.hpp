#pragma once
// The files armplan-server serves from its own binary, compiled in at build time: the browser
// viewer's (server/web) and openapi.yaml.
#include <string_view>

namespace armplan::server {

struct WebAsset {
  std::string_view url_path;      // e.g. "/viewer/viewer.js"
  std::string_view content_type;  // the Content-Type it is served with
  std::string_view body;
};

// The asset served at `url_path` ("/" is the page itself), or nullptr.
const WebAsset* find_web_asset(std::string_view url_path);

}  // namespace armplan::server
