// Whole MCAP files as bytes, for the writer's and the reader's tests: the readers under test read
// files, so a damaged or crafted copy goes to a file of its own.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace swarm::mcap::test {

using Bytes = std::vector<std::uint8_t>;

// Spelled out here rather than taken from the library, so a wrong magic there fails the tests.
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

inline Bytes read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Writes the first `n` of `bytes` to `path` (replacing the file); returns the path.
inline std::string write_bytes(const std::string& path, const Bytes& bytes, std::size_t n) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(n));
  EXPECT_TRUE(out.good()) << path;
  return path;
}
inline std::string write_bytes(const std::string& path, const Bytes& bytes) {
  return write_bytes(path, bytes, bytes.size());
}

}  // namespace swarm::mcap::test
