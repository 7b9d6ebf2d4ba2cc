// Runs a shell command for the MCU tests (QEMU, the corpus packer) and gives its exit status and
// what it printed on standard output; runs a self-test image under QEMU as every MCU test does;
// reads the one JSON line an image reports.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

namespace swarm::test {

struct CommandResult {
  int status = -1;  // the exit code; -1 if it could not run or was killed
  std::string out;
};

inline CommandResult run_command(const std::string& cmd) {
  CommandResult r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) r.out.append(buf.data(), n);
  const int raw = ::pclose(p);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

// The image on QEMU's netduinoplus2 (STM32F405) with -icount shift=0 (one instruction per ns, so
// SysTick counts are deterministic) and semihosting, `options` added (serial ports, -append).
inline CommandResult run_image(const std::string& image, int timeout_s, const std::string& options) {
  return run_command("timeout " + std::to_string(timeout_s) +
                     " qemu-system-arm -M netduinoplus2 -nographic -monitor none "
                     "-semihosting-config enable=on,target=native -icount shift=0 " +
                     options + " -kernel '" + image + "' 2>&1");
}

// The JSON object an image printed (from its first '{'); discarded if there is none.
inline nlohmann::json json_report(const std::string& out) {
  const auto brace = out.find('{');
  if (brace == std::string::npos) return nlohmann::json(nlohmann::json::value_t::discarded);
  return nlohmann::json::parse(out.substr(brace), nullptr, false);
}

}  // namespace swarm::test
