#include "board.hpp"

namespace swarm::mcu {

namespace {

constexpr std::uint32_t kRcc = 0x40023800;
constexpr std::uint32_t kCr = kRcc + 0x00, kPllcfgr = kRcc + 0x04, kCfgr = kRcc + 0x08,
                        kApb1enr = kRcc + 0x40;
constexpr std::uint32_t kCrHseOn = 1u << 16, kCrHseRdy = 1u << 17, kCrPllOn = 1u << 24,
                        kCrPllRdy = 1u << 25;
constexpr std::uint32_t kFlashAcr = 0x40023C00;
constexpr std::uint32_t kPwrCr = 0x40007000, kApb1PwrEn = 1u << 28, kPwrVos = 1u << 14;
// Loops of a ready-flag poll before giving up: a crystal starts in ~2 ms (tens of thousands of
// polls at 16 MHz); this is over ten times that.
constexpr std::uint32_t kReadyPolls = 500000;

Clocks g_clocks;

bool wait_for(std::uint32_t address, std::uint32_t mask, std::uint32_t value) {
  for (std::uint32_t i = 0; i < kReadyPolls; ++i) {
    if ((reg(address) & mask) == value) return true;
  }
  return false;
}

// The rates the PLL gives: AHB 168, APB1 /4, APB2 /2.
Clocks nominal(bool pll, bool emulated, const char* why) {
  Clocks c;
  c.sysclk_hz = 168000000;
  c.apb1_hz = 42000000;
  c.apb2_hz = 84000000;
  c.pll = pll;
  c.emulated = emulated;
  c.why = why;
  return c;
}

}  // namespace

const Clocks& clocks() { return g_clocks; }

Clocks start_clocks() {
  Clocks c;  // the HSI defaults
  // A real part always reads its running HSI as on and ready; an RCC that reads all zeros is not
  // there (an emulator such as QEMU's netduinoplus2, whose clocks are fixed at the nominal rates).
  if ((reg(kCr) & 0b11u) == 0) {
    return g_clocks = nominal(false, true, "no RCC answers (an emulator): nominal 168 MHz assumed");
  }
  reg(kCr) |= kCrHseOn;
  if (!wait_for(kCr, kCrHseRdy, kCrHseRdy)) {
    reg(kCr) &= ~kCrHseOn;
    c.why = "no HSE (crystal did not start): on the 16 MHz HSI";
    return g_clocks = c;
  }
  // 168 MHz needs voltage scale 1.
  reg(kApb1enr) |= kApb1PwrEn;
  reg(kPwrCr) |= kPwrVos;
  // VCO in 1 MHz (M = HSE / 1 MHz), x336, /2 = 168 MHz; /7 = 48 MHz for USB.
  constexpr std::uint32_t m = kHseHz / 1000000, n = 336, p_bits = 0 /* /2 */, q = 7;
  reg(kPllcfgr) = m | (n << 6) | (p_bits << 16) | (1u << 22) /* from HSE */ | (q << 24);
  reg(kCr) |= kCrPllOn;
  if (!wait_for(kCr, kCrPllRdy, kCrPllRdy)) {
    reg(kCr) &= ~kCrPllOn;
    c.why = "PLL did not lock: on the 16 MHz HSI";
    return g_clocks = c;
  }
  // 5 wait states at 168 MHz and 3.3 V, prefetch and both caches on, before switching up.
  reg(kFlashAcr) = 5u | (1u << 8) | (1u << 9) | (1u << 10);
  // AHB /1, APB1 /4 (42 MHz), APB2 /2 (84 MHz), then the PLL as the system clock.
  reg(kCfgr) = (reg(kCfgr) & ~0xFCF0u) | (0b101u << 10) | (0b100u << 13);
  reg(kCfgr) = (reg(kCfgr) & ~0b11u) | 0b10u;
  if (!wait_for(kCfgr, 0b1100u, 0b1000u)) {
    c.why = "the switch to the PLL did not take: on the 16 MHz HSI";
    return g_clocks = c;
  }
  return g_clocks = nominal(true, false, "PLL from HSE");
}

}  // namespace swarm::mcu
