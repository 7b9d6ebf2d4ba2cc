// Serial devices for the radio path: a USB XBee (/dev/ttyUSB0) or a pseudo-terminal of the radio
// emulator, opened raw (8N1, no flow control, no line discipline) and non-blocking, and the
// pseudo-terminal pairs the emulator offers. Shared by swarm-agent (--link xbee:DEV) and
// swarm-bridge.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace swarm::serial {

class SerialError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class SerialPort {
 public:
  // Throws SerialError naming the device: missing, not a terminal, no permission, unsupported baud.
  SerialPort(const std::string& path, int baud);
  ~SerialPort();
  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // What is there now, at most `capacity` bytes (0: nothing). Throws SerialError when the device
  // is gone (unplugged, or the emulator's end closed).
  std::size_t read(std::uint8_t* data, std::size_t capacity);
  // All of it, waiting up to timeout_ms for room. Throws SerialError when the device is gone or
  // stays full.
  void write(const std::uint8_t* data, std::size_t size, int timeout_ms = 1000);
  // True when bytes arrived within timeout_ms.
  bool wait_readable(int timeout_ms);
  const std::string& path() const { return path_; }
  int fd() const { return fd_; }

 private:
  std::string path_;
  int fd_ = -1;
};

// Baud rates an XBee module's UART supports (BD); others are refused.
bool supported_baud(int baud);

// One pseudo-terminal: the emulator works the master, its user opens `path` as a serial device.
class Pty {
 public:
  Pty();  // throws SerialError
  ~Pty();
  Pty(Pty&& other) noexcept;
  Pty& operator=(Pty&& other) noexcept;
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;

  int master() const { return master_; }
  const std::string& path() const { return path_; }
  // Non-blocking; 0: nothing. Bytes written while nobody has the device open wait in it (up to the
  // pty's buffer) and are flushed by the SerialPort that opens it next.
  std::size_t read(std::uint8_t* data, std::size_t capacity);
  void write(const std::uint8_t* data, std::size_t size);

 private:
  int master_ = -1;
  // Held open so that the master survives its user closing and reopening the device.
  int keep_ = -1;
  std::string path_;
};

}  // namespace swarm::serial
