#include "swarm/firmware/mavlink.hpp"

#include <cstring>
#include <type_traits>

#include "swarm/firmware/bytes.hpp"

namespace swarm::fw {
namespace {

constexpr MavlinkMessageInfo kMessages[] = {
    {kMavlinkHeartbeat, 50, 9, 9},         {kMavlinkSysStatus, 124, 31, 43},
    {kMavlinkServoOutputRaw, 222, 21, 37}, {kMavlinkOpticalFlow, 175, 26, 34},
    {kMavlinkMeminfo, 208, 4, 8},
};

// Bytes of the frame that starts at buf[0] once its header is in; 0 while it is not.
std::size_t frame_size(const std::uint8_t* buf, std::size_t size) {
  if (buf[0] == kMavlinkV1Start) {
    return size < 2 ? 0 : kMavlinkV1Header + buf[1] + 2;
  }
  if (size < 3) return 0;
  const bool signed_frame = (buf[2] & kMavlinkIncompatSigned) != 0;
  return kMavlinkV2Header + buf[1] + 2 + (signed_frame ? kMavlinkSignature : 0);
}

}  // namespace

std::uint16_t mavlink_crc(const std::uint8_t* data, std::size_t length, std::uint16_t crc) {
  for (std::size_t i = 0; i < length; ++i) {
    std::uint8_t t = static_cast<std::uint8_t>(data[i] ^ (crc & 0xFF));
    t = static_cast<std::uint8_t>(t ^ (t << 4));
    crc = static_cast<std::uint16_t>((crc >> 8) ^ (t << 8) ^ (t << 3) ^ (t >> 4));
  }
  return crc;
}

const MavlinkMessageInfo* mavlink_message_info(std::uint32_t id) {
  for (const MavlinkMessageInfo& info : kMessages) {
    if (info.id == id) return &info;
  }
  return nullptr;
}

void MavlinkDecoder::reset() { size_ = 0; }

void MavlinkDecoder::drop_front(std::size_t count) {
  std::memmove(buf_, buf_ + count, size_ - count);
  size_ -= count;
}

MavlinkPush MavlinkDecoder::push(std::uint8_t byte) {
  if (size_ == 0 && byte != kMavlinkV1Start && byte != kMavlinkV2Start) {
    ++counters_.skipped_bytes;
    return MavlinkPush::kNeedMore;
  }
  buf_[size_++] = byte;  // evaluate() never leaves a whole frame's worth in the buffer
  for (;;) {
    switch (evaluate()) {
      case Verdict::kNeedMore:
        return MavlinkPush::kNeedMore;
      case Verdict::kMessage:
        return MavlinkPush::kMessage;
      case Verdict::kSkipFrame:
        drop_front(frame_size(buf_, size_));
        break;
      case Verdict::kDropFront: {
        // Resynchronise: the failed start byte goes, and the search resumes after it.
        std::size_t next = 1;
        while (next < size_ && buf_[next] != kMavlinkV1Start && buf_[next] != kMavlinkV2Start)
          ++next;
        counters_.skipped_bytes += static_cast<std::uint32_t>(next);
        drop_front(next);
        break;
      }
    }
    if (size_ == 0) return MavlinkPush::kNeedMore;
  }
}

MavlinkDecoder::Verdict MavlinkDecoder::evaluate() {
  const bool v2 = buf_[0] == kMavlinkV2Start;
  const std::size_t header = v2 ? kMavlinkV2Header : kMavlinkV1Header;
  const std::size_t total = frame_size(buf_, size_);
  if (total == 0 || size_ < header) return Verdict::kNeedMore;
  const std::uint8_t length = buf_[1];
  const std::uint32_t id = v2 ? static_cast<std::uint32_t>(buf_[7]) |
                                    (static_cast<std::uint32_t>(buf_[8]) << 8) |
                                    (static_cast<std::uint32_t>(buf_[9]) << 16)
                              : buf_[5];
  if (v2 && (buf_[2] & ~kMavlinkIncompatSigned) != 0) {
    ++counters_.unsupported;
    return Verdict::kDropFront;
  }
  const MavlinkMessageInfo* info = mavlink_message_info(id);
  // Length rules need only the header, so a corrupted length is caught before its bytes are
  // awaited: a v1 frame has its message's original length exactly; a v2 frame between 1 (senders
  // truncate trailing zeros but keep the first byte) and the full length.
  if (info != nullptr &&
      (v2 ? length == 0 || length > info->max_length : length != info->min_length)) {
    ++counters_.bad_length;
    return Verdict::kDropFront;
  }
  if (size_ < total) return Verdict::kNeedMore;
  if (info == nullptr) {
    // Nothing to check it by, so its framing is trusted only if the next frame starts right
    // after it; otherwise the start byte was noise (or the start of a corrupted frame), and the
    // bytes after it are searched like any others.
    if (size_ < total + 1) return Verdict::kNeedMore;
    if (buf_[total] != kMavlinkV1Start && buf_[total] != kMavlinkV2Start)
      return Verdict::kDropFront;
    ++counters_.unknown;
    return Verdict::kSkipFrame;
  }
  std::uint16_t crc = mavlink_crc(buf_ + 1, header - 1 + length);
  crc = mavlink_crc(&info->crc_extra, 1, crc);
  if (crc != le::u16(buf_ + header + length)) {
    ++counters_.bad_crc;
    return Verdict::kDropFront;
  }
  message_ = MavlinkMessage{};
  message_.version = v2 ? 2 : 1;
  message_.length = length;
  message_.sequence = buf_[v2 ? 4 : 2];
  message_.system_id = buf_[v2 ? 5 : 3];
  message_.component_id = buf_[v2 ? 6 : 4];
  message_.id = id;
  message_.signed_frame = v2 && (buf_[2] & kMavlinkIncompatSigned) != 0;
  std::memcpy(message_.payload, buf_ + header, length);
  ++counters_.messages;
  drop_front(total);
  return Verdict::kMessage;
}

std::size_t mavlink_encode(std::uint8_t version, std::uint8_t sequence, std::uint8_t system_id,
                           std::uint8_t component_id, std::uint32_t id, const std::uint8_t* payload,
                           std::uint8_t* out, std::size_t capacity) {
  const MavlinkMessageInfo* info = mavlink_message_info(id);
  if (info == nullptr || (version != 1 && version != 2) || (version == 1 && id > 0xFF)) return 0;
  std::size_t length = version == 1 ? info->min_length : info->max_length;
  if (version == 2) {
    while (length > 1 && payload[length - 1] == 0) --length;  // senders keep at least one byte
  }
  const std::size_t header = version == 1 ? kMavlinkV1Header : kMavlinkV2Header;
  const std::size_t total = header + length + 2;
  if (capacity < total) return 0;
  std::size_t p = 0;
  out[p++] = version == 1 ? kMavlinkV1Start : kMavlinkV2Start;
  out[p++] = static_cast<std::uint8_t>(length);
  if (version == 2) {
    out[p++] = 0;  // incompatibility flags: not signed
    out[p++] = 0;  // compatibility flags
  }
  out[p++] = sequence;
  out[p++] = system_id;
  out[p++] = component_id;
  out[p++] = static_cast<std::uint8_t>(id);
  if (version == 2) {
    out[p++] = static_cast<std::uint8_t>(id >> 8);
    out[p++] = static_cast<std::uint8_t>(id >> 16);
  }
  std::memcpy(out + p, payload, length);
  p += length;
  std::uint16_t crc = mavlink_crc(out + 1, p - 1);
  crc = mavlink_crc(&info->crc_extra, 1, crc);
  le::put_u16(out + p, crc);
  return total;
}

namespace {

// MAVLink payloads are little-endian fields back to back in wire order, so one list per message,
// walked by this writer or by the reader below, serves both directions.
struct PayloadWriter {
  static constexpr bool kReads = false;
  std::uint8_t* p;
  std::size_t pos = 0;

  void operator()(std::uint8_t v) { p[pos++] = v; }
  void operator()(std::int8_t v) { (*this)(static_cast<std::uint8_t>(v)); }
  void operator()(std::uint16_t v) {
    le::put_u16(p + pos, v);
    pos += 2;
  }
  void operator()(std::int16_t v) { (*this)(static_cast<std::uint16_t>(v)); }
  void operator()(std::uint32_t v) {
    le::put_u32(p + pos, v);
    pos += 4;
  }
  void operator()(std::uint64_t v) {
    le::put_u64(p + pos, v);
    pos += 8;
  }
  void operator()(float v) {
    le::put_f32(p + pos, v);
    pos += 4;
  }
};

struct PayloadReader {
  static constexpr bool kReads = true;
  const std::uint8_t* p;
  std::size_t pos = 0;

  void operator()(std::uint8_t& v) { v = p[pos++]; }
  void operator()(std::int8_t& v) { v = static_cast<std::int8_t>(p[pos++]); }
  void operator()(std::uint16_t& v) {
    v = le::u16(p + pos);
    pos += 2;
  }
  void operator()(std::int16_t& v) {
    v = static_cast<std::int16_t>(le::u16(p + pos));
    pos += 2;
  }
  void operator()(std::uint32_t& v) {
    v = le::u32(p + pos);
    pos += 4;
  }
  void operator()(std::uint64_t& v) {
    v = le::u64(p + pos);
    pos += 8;
  }
  void operator()(float& v) {
    v = le::f32(p + pos);
    pos += 4;
  }
};

// The message as a walker sees it: filled by the reader, read by the writer.
template <class Message, class Io>
using Walked = std::conditional_t<Io::kReads, Message, const Message>;

template <class Io>
void walk(Io& io, Walked<MavlinkOpticalFlow, Io>& m) {
  io(m.time_usec);
  io(m.flow_comp_m_x);
  io(m.flow_comp_m_y);
  io(m.ground_distance);
  io(m.flow_x);
  io(m.flow_y);
  io(m.sensor_id);
  io(m.quality);
  io(m.flow_rate_x);
  io(m.flow_rate_y);
}

template <class Io>
void walk(Io& io, Walked<MavlinkHeartbeat, Io>& m) {
  io(m.custom_mode);
  io(m.type);
  io(m.autopilot);
  io(m.base_mode);
  io(m.system_status);
  io(m.mavlink_version);
}

template <class Io>
void walk(Io& io, Walked<MavlinkSysStatus, Io>& m) {
  io(m.sensors_present);
  io(m.sensors_enabled);
  io(m.sensors_health);
  io(m.load);
  io(m.voltage_battery);
  io(m.current_battery);
  io(m.drop_rate_comm);
  io(m.errors_comm);
  for (auto& count : m.errors_count) io(count);
  io(m.battery_remaining);
}

template <class Io>
void walk(Io& io, Walked<MavlinkMeminfo, Io>& m) {
  io(m.brkval);
  io(m.freemem);
  io(m.freemem32);
}

// The port byte sits between the v1 servos 1-8 and the v2 extensions 9-16.
template <class Io>
void walk(Io& io, Walked<MavlinkServoOutputRaw, Io>& m) {
  io(m.time_usec);
  for (int i = 0; i < 8; ++i) io(m.servo_raw[i]);
  io(m.port);
  for (int i = 8; i < 16; ++i) io(m.servo_raw[i]);
}

template <class Message>
bool read(const MavlinkMessage& m, std::uint32_t id, Message& out) {
  if (m.id != id) return false;
  PayloadReader r{m.payload};
  walk(r, out);
  return true;
}

template <class Message>
void write(const Message& in, std::uint8_t* p) {
  PayloadWriter w{p};
  walk(w, in);
}

}  // namespace

bool mavlink_read(const MavlinkMessage& m, MavlinkOpticalFlow& out) {
  return read(m, kMavlinkOpticalFlow, out);
}
void mavlink_payload(const MavlinkOpticalFlow& in, std::uint8_t* p) { write(in, p); }

bool mavlink_read(const MavlinkMessage& m, MavlinkHeartbeat& out) {
  return read(m, kMavlinkHeartbeat, out);
}
void mavlink_payload(const MavlinkHeartbeat& in, std::uint8_t* p) { write(in, p); }

bool mavlink_read(const MavlinkMessage& m, MavlinkSysStatus& out) {
  return read(m, kMavlinkSysStatus, out);
}
// The v2 extensions after the v1 fields are sent as zeros.
void mavlink_payload(const MavlinkSysStatus& in, std::uint8_t* p) {
  std::memset(p, 0, 43);
  write(in, p);
}

bool mavlink_read(const MavlinkMessage& m, MavlinkMeminfo& out) {
  return read(m, kMavlinkMeminfo, out);
}
void mavlink_payload(const MavlinkMeminfo& in, std::uint8_t* p) { write(in, p); }

bool mavlink_read(const MavlinkMessage& m, MavlinkServoOutputRaw& out) {
  return read(m, kMavlinkServoOutputRaw, out);
}
void mavlink_payload(const MavlinkServoOutputRaw& in, std::uint8_t* p) { write(in, p); }

}  // namespace swarm::fw
