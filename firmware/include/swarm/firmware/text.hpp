// A short text on a fixed buffer, for the reasons the vehicle gives (an ack's text, a refused
// plan's why) without printf or the heap: printf's float formatting would pull newlib's dtoa, which
// allocates, into the MCU image. Text past the capacity is dropped; the text stays terminated.
#pragma once

#include <cstddef>
#include <cstdint>

#include "swarm/firmware/types.hpp"

namespace swarm::fw {

class Text {
 public:
  // The DDS ack's reason holds 96 characters; the radio ack's 54 are cut from these.
  static constexpr std::size_t kCapacity = 96;

  Text() = default;
  explicit Text(const char* s) { add(s); }

  Text& add(const char* s);
  Text& add(std::int32_t v);
  // Fixed point, rounded half away from zero: add(3.14159f, 2) is "3.14"; at most 6 decimals, in
  // float (what the core computes in; no double or 64-bit arithmetic on the MCU). NaN is "nan",
  // beyond +-1e9 "inf" (no reason needs more).
  Text& add(Real v, int decimals);

  const char* c_str() const { return buf_; }
  std::size_t size() const { return n_; }
  bool empty() const { return n_ == 0; }
  void clear() {
    n_ = 0;
    buf_[0] = '\0';
  }

 private:
  void put(char c) {
    if (n_ < kCapacity) {
      buf_[n_++] = c;
      buf_[n_] = '\0';
    }
  }
  void put_digits(std::uint32_t u);
  char buf_[kCapacity + 1] = {};
  std::size_t n_ = 0;
};

}  // namespace swarm::fw
