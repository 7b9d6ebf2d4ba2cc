// Board support for the STM32F405/415 (Cortex-M4F), register level: the core peripherals the
// images use. Only what the images need is here; every address is from the ARMv7-M architecture
// reference manual (System Control Space) or RM0090.
#pragma once

#include <cstdint>

namespace swarm::mcu {

// SysTick, the 24-bit down-counter on the processor clock (168 MHz on the part; QEMU's
// netduinoplus2 clocks it at 168 MHz too, and under -icount shift=0 one instruction is 1 ns).
struct SysTick {
  static constexpr std::uint32_t kMask = 0xFFFFFF;
  static void start_free_running();
  static std::uint32_t now();  // current count (counts down)
  // Ticks from `earlier` to `later`, two readings of now() less than 2^24 ticks apart.
  static std::uint32_t elapsed(std::uint32_t earlier, std::uint32_t later) {
    return (earlier - later) & kMask;
  }
};

// Instructions executed in `ticks` SysTick ticks under QEMU -icount shift=0 (1 ns each) with the
// 168 MHz processor clock: ticks / 0.168, rounded.
inline std::uint32_t instructions(std::uint32_t ticks) {
  return static_cast<std::uint32_t>((static_cast<std::uint64_t>(ticks) * 125 + 10) / 21);
}

// Bytes of the painted stack never written since boot.
std::uint32_t stack_untouched();
std::uint32_t stack_size();

}  // namespace swarm::mcu
