// The dashboard's static files (groundstation/serve/web/), built into the program so that the
// page needs nothing from anywhere else at run time.
#pragma once

#include <string>

namespace swarm::gs::web {

struct WebAsset {
  const char* path;  // "/index.html"
  const char* content_type;
  std::string body;
};

// The file served at that path, or nullptr.
const WebAsset* find_asset(const std::string& path);

}  // namespace swarm::gs::web
