#include "scaleout/nginx_config.hpp"

#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace armplan::scaleout {

const std::vector<std::string>& per_deployment_keys() {
  static const std::vector<std::string> keys = {
      "pid",         "error_log",      "access_log",       "client_body_temp_path", "proxy_temp_path",
      "fastcgi_temp_path", "uwsgi_temp_path", "scgi_temp_path", "upstream_servers",   "listen"};
  return keys;
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string render_nginx_config(const std::string& deployed, const NginxSite& site) {
  // "<indent><directive ...>;<spaces># per-deployment: <key>"
  static const std::regex marked(R"(^(\s*)(\S+)(.*);\s*# per-deployment: ([a-z_]+)\s*$)");
  std::map<std::string, int> seen;
  std::istringstream in(deployed);
  std::ostringstream out;
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (!std::regex_match(line, m, marked)) {
      const std::size_t first = line.find_first_not_of(" \t");
      const bool comment = first == std::string::npos || line[first] == '#';
      if (!comment && line.find("# per-deployment:") != std::string::npos)
        throw std::runtime_error("a per-deployment line that is not \"directive ...; # per-deployment: key\": " + line);
      out << line << '\n';
      continue;
    }
    const std::string indent = m[1].str(), directive = m[2].str(), rest = m[3].str(), key = m[4].str();
    ++seen[key];
    auto expect_directive = [&](const std::string& d) {
      if (directive != d) throw std::runtime_error("per-deployment key " + key + " marks a \"" + directive + "\" line");
    };
    const std::string tag = "  # per-deployment: " + key + " (scale-out test)";
    if (key == "pid") {
      expect_directive("pid");
      out << indent << "pid " << site.dir << "/nginx.pid;" << tag << '\n';
    } else if (key == "error_log") {
      expect_directive("error_log");
      // The deployed level is kept ("stderr warn" -> "<file> warn").
      std::istringstream words(rest);
      std::string target, level;
      words >> target >> level;
      out << indent << "error_log " << site.error_log << (level.empty() ? "" : " " + level) << ";" << tag << '\n';
    } else if (key == "access_log") {
      expect_directive("access_log");
      std::istringstream words(rest);
      std::string target, format;
      words >> target >> format;
      out << indent << "access_log " << site.access_log << (format.empty() ? "" : " " + format) << ";" << tag << '\n';
    } else if (key.size() > 10 && key.compare(key.size() - 10, 10, "_temp_path") == 0) {
      expect_directive(key);
      out << indent << key << " " << site.dir << "/" << key << ";" << tag << '\n';
    } else if (key == "upstream_servers") {
      expect_directive("server");
      // "server armplan:8080 max_fails=1 fail_timeout=2s": the address is replaced, the parameters kept.
      std::istringstream words(rest);
      std::string address, parameters, word;
      words >> address;
      while (words >> word) parameters += " " + word;
      if (address.empty()) throw std::runtime_error("the upstream server line has no address");
      if (site.upstreams.empty()) throw std::runtime_error("no upstream servers to substitute");
      for (const std::string& upstream : site.upstreams) out << indent << "server " << upstream << parameters << ";" << tag << '\n';
    } else if (key == "listen") {
      expect_directive("listen");
      out << indent << "listen " << site.listen << ";" << tag << '\n';
    } else {
      throw std::runtime_error("unknown per-deployment key " + key);
    }
  }
  for (const std::string& key : per_deployment_keys()) {
    const auto it = seen.find(key);
    if (it == seen.end()) throw std::runtime_error("the deployed nginx config marks no \"" + key + "\" line");
    if (it->second != 1) throw std::runtime_error("the deployed nginx config marks " + std::to_string(it->second) + " \"" + key + "\" lines");
  }
  return out.str();
}

}  // namespace armplan::scaleout
