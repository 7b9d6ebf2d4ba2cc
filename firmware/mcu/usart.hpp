// USART driver for the STM32F405/415, register level: receive by interrupt into a ring buffer the
// main loop drains, so no byte is lost while a control step runs (at 115200 baud a byte arrives
// every 87 us; the buffer holds 256, 22 ms, two control periods). A full ring is never overwritten:
// the interrupt masks itself and leaves the byte in the data register until the main loop makes
// room (on the part, bytes that arrive meanwhile are lost in hardware and counted as overruns;
// under QEMU, which holds them, nothing is lost). Transmit is polled.
#pragma once

#include <cstddef>
#include <cstdint>

namespace swarm::mcu {

// Single producer (the interrupt) and single consumer (the main loop): head and tail are each
// written by one side only, so no lock is needed on a single core.
template <std::size_t kSize>
class ByteRing {
  static_assert((kSize & (kSize - 1)) == 0, "a power of two");

 public:
  bool full() const { return head_ - tail_ == kSize; }
  bool push(std::uint8_t b) {  // false when full
    const std::uint32_t head = head_;
    if (head - tail_ == kSize) return false;
    buf_[head & (kSize - 1)] = b;
    head_ = head + 1;
    return true;
  }
  bool pop(std::uint8_t& b) {
    const std::uint32_t tail = tail_;
    if (tail == head_) return false;
    b = buf_[tail & (kSize - 1)];
    tail_ = tail + 1;
    return true;
  }

 private:
  std::uint8_t buf_[kSize] = {};
  volatile std::uint32_t head_ = 0;
  volatile std::uint32_t tail_ = 0;
};

class Usart {
 public:
  // USART1 on APB2 (84 MHz on the part). Enables its clock, 8N1 at `baud`, receive interrupt on.
  static void start_usart1(std::uint32_t baud);
  static void write(const std::uint8_t* data, std::size_t n);
  static bool read(std::uint8_t& b);
  static bool full() { return rx_.full(); }
  // Times the ring was full and the receive interrupt paused.
  static std::uint32_t pauses() { return pauses_; }
  static std::uint32_t hardware_overruns() { return hardware_overruns_; }
  static void on_interrupt();  // the USART1 vector

 private:
  static ByteRing<256> rx_;
  static volatile std::uint32_t hardware_overruns_;
  static volatile std::uint32_t pauses_;
  static volatile bool paused_;
};

}  // namespace swarm::mcu
