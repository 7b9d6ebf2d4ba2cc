#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "cli.hpp"

namespace swarm::agent::cli {

namespace fs = std::filesystem;

// Written beside, then renamed, so a half-written header never exists; left alone when it already
// holds the text, so the build does not recompile the image for nothing.
bool write_if_changed(const std::string& path, const std::string& text) {
  {
    std::ifstream in(path, std::ios::binary);
    if (in && std::string(std::istreambuf_iterator<char>(in), {}) == text) return true;
  }
  const std::string tmp = path + ".partial";
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  std::error_code ec;
  if (!out) {
    fs::remove(tmp, ec);
    spdlog::error("{}: cannot write", path);
    return false;
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    spdlog::error("{}: {}", path, ec.message());
    return false;
  }
  return true;
}

}  // namespace swarm::agent::cli
