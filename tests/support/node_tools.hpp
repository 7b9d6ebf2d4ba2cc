// The independent JavaScript clients of the tests (tests/tools/*), run by node once
// `npm ci --prefix tests/tools/<tool>` has installed their packages (scripts/test.sh does).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace swarm::test {

// node: $SWARM_NODE, else the one on PATH.
inline std::string node_program() {
  const char* n = std::getenv("SWARM_NODE");
  return n != nullptr && *n != '\0' ? n : "node";
}

// tests/tools/<tool>/<script> of this tree, or "" if its packages are not installed (`package`:
// one of them, e.g. "@foxglove/ws-protocol").
inline std::string node_tool(const std::string& tool, const std::string& script,
                             const std::string& package) {
  const std::filesystem::path dir = std::filesystem::path(SWARM_SOURCE_DIR) / "tests/tools" / tool;
  if (!std::filesystem::exists(dir / "node_modules" / package / "package.json")) return "";
  return (dir / script).string();
}

inline std::string missing_tool(const std::string& tool) {
  return "the packages of tests/tools/" + tool +
         " are not installed: run npm ci --prefix tests/tools/" + tool;
}

}  // namespace swarm::test
