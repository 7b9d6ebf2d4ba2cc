#include "boot_nonce.hpp"

#include "board.hpp"
#include "crash_record.hpp"
#include "swarm/firmware/bytes.hpp"

namespace swarm::mcu {

namespace {

constexpr std::uint32_t kRccAhb2Enr = 0x40023834;
constexpr std::uint32_t kRngClock = 1u << 6;
constexpr std::uint32_t kRngCr = 0x50060800, kRngSr = 0x50060804, kRngDr = 0x50060808;
constexpr std::uint32_t kRngEnable = 1u << 2;
constexpr std::uint32_t kRngReady = 1u << 0;
constexpr std::uint32_t kRngErrors = (1u << 1) | (1u << 2);  // clock error, seed error (current)
// A word takes 40 periods of the 48 MHz clock on the part; the bound only ends the wait where
// there is no generator.
constexpr int kRngPolls = 200;
constexpr int kSamples = 64;

}  // namespace

BootNonce draw_boot_nonce(const fw::MacKey& key) {
  reg(kRccAhb2Enr) = reg(kRccAhb2Enr) | kRngClock;
  reg(kRngCr) = reg(kRngCr) | kRngEnable;
  BootNonce out;
  fw::SipHash24 mix(key);
  std::uint8_t sample[16];
  fw::le::put_u32(sample, boot_count());
  mix.update(sample, 4);
  for (int i = 0; i < kSamples; ++i) {
    std::uint32_t polls = 0;
    while ((reg(kRngSr) & kRngReady) == 0 && polls < kRngPolls) ++polls;
    const std::uint32_t status = reg(kRngSr);
    std::uint32_t word = 0;
    if ((status & kRngReady) != 0 && (status & kRngErrors) == 0) {
      word = reg(kRngDr);
      ++out.rng_words;
    }
    fw::le::put_u32(sample, word);
    fw::le::put_u32(sample + 4, SysTick::now());
    fw::le::put_u32(sample + 8, polls);
    fw::le::put_u32(sample + 12, status);
    mix.update(sample, sizeof sample);
  }
  const std::uint64_t h = mix.finish();
  out.nonce = static_cast<std::uint32_t>(h ^ (h >> 32));
  if (out.nonce == 0) out.nonce = 1;
  return out;
}

}  // namespace swarm::mcu
