// One JSON line on a fixed buffer, for the self-test images' reports: integer fields only (no
// printf, no heap). Text past the buffer's end is dropped.
#pragma once

#include <cstddef>
#include <cstdint>

namespace swarm::mcu {

class JsonLine {
 public:
  JsonLine() { text("{"); }
  void field(const char* key, std::int64_t v) {
    if (fields_++ > 0) text(",");
    text("\"");
    text(key);
    text("\":");
    char digits[24];
    int k = 0;
    std::uint64_t u = v < 0 ? static_cast<std::uint64_t>(-v) : static_cast<std::uint64_t>(v);
    do {
      digits[k++] = static_cast<char>('0' + u % 10);
      u /= 10;
    } while (u != 0);
    if (v < 0) digits[k++] = '-';
    while (k > 0 && n_ + 1 < sizeof buf_) buf_[n_++] = digits[--k];
    buf_[n_] = '\0';
  }
  // The line, closed and ended with a newline.
  const char* finish() {
    text("}\n");
    return buf_;
  }

 private:
  void text(const char* s) {
    while (*s != '\0' && n_ + 1 < sizeof buf_) buf_[n_++] = *s++;
    buf_[n_] = '\0';
  }

  char buf_[1024] = {};
  std::size_t n_ = 0;
  int fields_ = 0;
};

}  // namespace swarm::mcu
