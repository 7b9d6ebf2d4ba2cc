#include "board.hpp"

namespace swarm::mcu {

namespace {
constexpr std::uint32_t kIwdg = 0x40003000;  // KR; PR at +4, RLR at +8
}  // namespace

void Watchdog::start(std::uint32_t timeout_ms) {
  std::uint32_t prescaler = 0, reload = 0;
  settings(timeout_ms, prescaler, reload);
  reg(kIwdg + 0x00) = 0xCCCC;  // start (the LSI comes on by itself)
  reg(kIwdg + 0x00) = 0x5555;  // unlock PR and RLR
  reg(kIwdg + 0x04) = prescaler;
  reg(kIwdg + 0x08) = reload;
  reg(kIwdg + 0x00) = 0xAAAA;  // reload now
}

void Watchdog::kick() { reg(kIwdg) = 0xAAAA; }

}  // namespace swarm::mcu
