// Serial devices on pseudo-terminals: raw bytes both ways, a device that goes away, bad devices.
#include "swarm/serial/serial_port.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <numeric>
#include <thread>
#include <vector>

namespace swarm::serial {
namespace {

std::vector<std::uint8_t> read_for(SerialPort& port, std::size_t want, int timeout_ms = 2000) {
  std::vector<std::uint8_t> got;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  std::uint8_t buf[512];
  while (got.size() < want && std::chrono::steady_clock::now() < end) {
    port.wait_readable(20);
    const std::size_t n = port.read(buf, sizeof buf);
    got.insert(got.end(), buf, buf + n);
  }
  return got;
}

std::vector<std::uint8_t> read_for(Pty& pty, std::size_t want, int timeout_ms = 2000) {
  std::vector<std::uint8_t> got;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  std::uint8_t buf[512];
  while (got.size() < want && std::chrono::steady_clock::now() < end) {
    const std::size_t n = pty.read(buf, sizeof buf);
    got.insert(got.end(), buf, buf + n);
    if (n == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return got;
}

TEST(SerialPort, EveryByteValuePassesBothWaysUntouched) {
  Pty pty;
  SerialPort port(pty.path(), 115200);
  // All 256 values, including XON/XOFF, CR, LF and 0x7E: raw mode must not eat or translate any.
  std::vector<std::uint8_t> bytes(256);
  std::iota(bytes.begin(), bytes.end(), 0);
  port.write(bytes.data(), bytes.size());
  EXPECT_EQ(read_for(pty, bytes.size()), bytes);
  pty.write(bytes.data(), bytes.size());
  EXPECT_EQ(read_for(port, bytes.size()), bytes);
}

TEST(SerialPort, ADeviceThatGoesAwayIsReported) {
  auto pty = std::make_unique<Pty>();
  SerialPort port(pty->path(), 9600);
  pty.reset();  // the emulator (or the USB cable) is gone
  std::uint8_t buf[16];
  EXPECT_THROW(
      {
        port.wait_readable(100);
        port.read(buf, sizeof buf);
      },
      SerialError);
}

TEST(SerialPort, BadDevicesAreNamed) {
  try {
    SerialPort port("/dev/no-such-xbee", 9600);
    ADD_FAILURE() << "opened a missing device";
  } catch (const SerialError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/no-such-xbee"), std::string::npos) << e.what();
  }
  Pty pty;
  try {
    SerialPort port(pty.path(), 12345);
    ADD_FAILURE() << "accepted baud 12345";
  } catch (const SerialError& e) {
    EXPECT_NE(std::string(e.what()).find("12345"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SerialPort("/dev/null", 9600), SerialError);  // not a terminal
}

}  // namespace
}  // namespace swarm::serial
