#include "swarm/firmware/xbee_frame.hpp"

#include <type_traits>

namespace swarm::fw {
namespace {

// Offsets into the unescaped frame (delimiter at 0) the decoder keeps.
constexpr std::size_t kLengthMsb = 1;
constexpr std::size_t kLengthLsb = 2;
constexpr std::size_t kFrameDataOffset = 3;

std::uint8_t byte_of(std::uint64_t value, int shift_bits) {
  return static_cast<std::uint8_t>((value >> shift_bits) & 0xFFu);
}

// Big-endian field writer over a buffer already checked to be large enough. Its call operator has
// the reader's shape, so one field list per frame type serves both directions.
struct FieldWriter {
  static constexpr bool kReads = false;
  std::uint8_t* out;
  std::size_t pos = 0;

  void operator()(std::uint8_t v) { out[pos++] = v; }
  void operator()(std::uint16_t v) {
    (*this)(byte_of(v, 8));
    (*this)(byte_of(v, 0));
  }
  void operator()(std::uint64_t v) {
    for (int shift_bits = 56; shift_bits >= 0; shift_bits -= 8) (*this)(byte_of(v, shift_bits));
  }
  template <std::size_t N>
  void operator()(const std::uint8_t (&data)[N]) {
    variable(data, N);
  }
  template <std::size_t N>
  void variable(const std::uint8_t (&data)[N], std::size_t length) {
    for (std::size_t i = 0; i < length; ++i) (*this)(data[i]);
  }
};

// Reads frame data whose type and length parse() has checked; the variable part is the rest.
struct FieldReader {
  static constexpr bool kReads = true;
  const std::uint8_t* in;
  std::size_t length;
  std::size_t pos = 1;  // past the type byte

  void operator()(std::uint8_t& v) { v = in[pos++]; }
  void operator()(std::uint16_t& v) {
    const unsigned hi = in[pos++];
    v = static_cast<std::uint16_t>((hi << 8) | in[pos++]);
  }
  void operator()(std::uint64_t& v) {
    v = 0;
    for (int i = 0; i < 8; ++i) v = (v << 8) | in[pos++];
  }
  template <std::size_t N>
  void operator()(std::uint8_t (&data)[N]) {
    for (std::size_t i = 0; i < N; ++i) data[i] = in[pos++];
  }
  template <std::size_t N>
  void variable(std::uint8_t (&data)[N], std::size_t& data_length) {
    data_length = length - pos;
    for (std::size_t i = 0; i < data_length; ++i) data[i] = in[pos++];
  }
};

// Walks the field list for what the length checks need: the variable part's length and the size of
// its array; a type without one is fixed.
struct VariablePart {
  static constexpr bool kReads = false;
  bool present = false;
  std::size_t length = 0;
  std::size_t capacity = 0;

  template <class Field>
  void operator()(const Field&) {}
  template <std::size_t N>
  void variable(const std::uint8_t (&)[N], std::size_t data_length) {
    present = true;
    length = data_length;
    capacity = N;
  }
};

// The frame as a walker sees it: filled by the reader, read by the others.
template <class Frame, class Io>
using Walked = std::conditional_t<Io::kReads, Frame, const Frame>;

// Each frame type's fields after the type byte in wire order, as in Digi's field tables, the
// variable part last.
template <class Io>
void walk(Io& io, Walked<XbeeTransmitRequest, Io>& f) {
  io(f.frame_id);
  io(f.destination64);
  io(f.destination16);
  io(f.broadcast_radius);
  io(f.options);
  io.variable(f.rf_data, f.rf_length);
}

template <class Io>
void walk(Io& io, Walked<XbeeTransmitStatus, Io>& f) {
  io(f.frame_id);
  io(f.destination16);
  io(f.retry_count);
  io(f.delivery_status);
  io(f.discovery_status);
}

template <class Io>
void walk(Io& io, Walked<XbeeReceivePacket, Io>& f) {
  io(f.source64);
  io(f.source16);
  io(f.options);
  io.variable(f.rf_data, f.rf_length);
}

template <class Io>
void walk(Io& io, Walked<XbeeAtCommand, Io>& f) {
  io(f.frame_id);
  io(f.command);
  io.variable(f.parameter, f.parameter_length);
}

template <class Io>
void walk(Io& io, Walked<XbeeAtCommandResponse, Io>& f) {
  io(f.frame_id);
  io(f.command);
  io(f.status);
  io.variable(f.data, f.data_length);
}

template <class Frame>
VariablePart variable_part(const Frame& frame) {
  VariablePart v;
  walk(v, frame);
  return v;
}

// The variable part must fit its array, and the whole frame data both the caller's buffer and what
// an encoder will accept.
// `header` is the type's bytes before its variable part, type byte included.
template <class Frame>
std::size_t build(XbeeFrameType type, std::size_t header, const Frame& frame, std::uint8_t* out,
                  std::size_t capacity) {
  const VariablePart v = variable_part(frame);
  const std::size_t total = header + v.length;
  if (out == nullptr || v.length > v.capacity || total > capacity || total > kXbeeMaxFrameData) {
    return 0;
  }
  FieldWriter w{out};
  w(static_cast<std::uint8_t>(type));
  walk(w, frame);
  return w.pos;
}

// A type without a variable part has its header as its whole length. Nothing is written to `out`
// unless the frame data passed every check.
template <class Frame>
XbeeParseError parse(XbeeFrameType type, std::size_t header, const std::uint8_t* frame_data,
                     std::size_t length, Frame& out) {
  if (frame_data == nullptr || length == 0 || frame_data[0] != static_cast<std::uint8_t>(type)) {
    return XbeeParseError::kWrongType;
  }
  if (length < header) return XbeeParseError::kTooShort;
  const VariablePart v = variable_part(out);
  if (v.present ? length - header > v.capacity : length != header) {
    return XbeeParseError::kTooLong;
  }
  FieldReader r{frame_data, length};
  walk(r, out);
  return XbeeParseError::kOk;
}

}  // namespace

std::uint8_t xbee_checksum(const std::uint8_t* frame_data, std::size_t length) {
  unsigned sum = 0;
  for (std::size_t i = 0; i < length; ++i) sum += frame_data[i];
  return static_cast<std::uint8_t>(0xFFu - (sum & 0xFFu));
}

std::size_t xbee_encode(XbeeApiMode mode, const std::uint8_t* frame_data, std::size_t length,
                        std::uint8_t* out, std::size_t capacity) {
  if (frame_data == nullptr || out == nullptr || length == 0 || length > kXbeeMaxFrameData ||
      capacity == 0) {
    return 0;
  }
  const bool escaped = mode == XbeeApiMode::kEscaped;
  std::size_t pos = 0;
  bool ok = true;
  // The delimiter is the only byte never escaped; everything after it goes through here.
  auto emit = [&](std::uint8_t v) {
    const bool escape = escaped && xbee_needs_escape(v);
    if (pos + (escape ? 2u : 1u) > capacity) {
      ok = false;
      return;
    }
    if (escape) {
      out[pos++] = kXbeeEscape;
      out[pos++] = static_cast<std::uint8_t>(v ^ kXbeeEscapeXor);
    } else {
      out[pos++] = v;
    }
  };
  out[pos++] = kXbeeStartDelimiter;
  emit(byte_of(length, 8));
  emit(byte_of(length, 0));
  for (std::size_t i = 0; i < length && ok; ++i) emit(frame_data[i]);
  emit(xbee_checksum(frame_data, length));
  return ok ? pos : 0;
}

// ---- Builders and parsers ----------------------------------------------------------------------

std::size_t xbee_build(const XbeeTransmitRequest& frame, std::uint8_t* out, std::size_t capacity) {
  return build(XbeeFrameType::kTransmitRequest, kXbeeTransmitRequestHeader, frame, out, capacity);
}
std::size_t xbee_build(const XbeeTransmitStatus& frame, std::uint8_t* out, std::size_t capacity) {
  return build(XbeeFrameType::kTransmitStatus, kXbeeTransmitStatusLength, frame, out, capacity);
}
std::size_t xbee_build(const XbeeReceivePacket& frame, std::uint8_t* out, std::size_t capacity) {
  return build(XbeeFrameType::kReceivePacket, kXbeeReceivePacketHeader, frame, out, capacity);
}
std::size_t xbee_build(const XbeeAtCommand& frame, std::uint8_t* out, std::size_t capacity) {
  return build(XbeeFrameType::kAtCommand, kXbeeAtCommandHeader, frame, out, capacity);
}
std::size_t xbee_build(const XbeeAtCommandResponse& frame, std::uint8_t* out,
                       std::size_t capacity) {
  return build(XbeeFrameType::kAtCommandResponse, kXbeeAtCommandResponseHeader, frame, out,
               capacity);
}

XbeeParseError xbee_parse(const std::uint8_t* frame_data, std::size_t length,
                          XbeeTransmitRequest& out) {
  return parse(XbeeFrameType::kTransmitRequest, kXbeeTransmitRequestHeader, frame_data, length,
               out);
}
XbeeParseError xbee_parse(const std::uint8_t* frame_data, std::size_t length,
                          XbeeTransmitStatus& out) {
  return parse(XbeeFrameType::kTransmitStatus, kXbeeTransmitStatusLength, frame_data, length, out);
}
XbeeParseError xbee_parse(const std::uint8_t* frame_data, std::size_t length,
                          XbeeReceivePacket& out) {
  return parse(XbeeFrameType::kReceivePacket, kXbeeReceivePacketHeader, frame_data, length, out);
}
XbeeParseError xbee_parse(const std::uint8_t* frame_data, std::size_t length, XbeeAtCommand& out) {
  return parse(XbeeFrameType::kAtCommand, kXbeeAtCommandHeader, frame_data, length, out);
}
XbeeParseError xbee_parse(const std::uint8_t* frame_data, std::size_t length,
                          XbeeAtCommandResponse& out) {
  return parse(XbeeFrameType::kAtCommandResponse, kXbeeAtCommandResponseHeader, frame_data, length,
               out);
}

// ---- Decoder -----------------------------------------------------------------------------------

XbeePush XbeeDecoder::push(std::uint8_t byte) {
  frame_length_ = 0;
  return mode_ == XbeeApiMode::kEscaped ? push_escaped(byte) : push_unescaped(byte);
}

void XbeeDecoder::reset() {
  size_ = 0;
  frame_length_ = 0;
  delivered_ = 0;
  escape_pending_ = false;
}

std::size_t XbeeDecoder::length_field() const {
  return (static_cast<std::size_t>(buf_[kLengthMsb]) << 8) | buf_[kLengthLsb];
}

void XbeeDecoder::drop_front(std::size_t count) {
  if (count >= size_) {
    size_ = 0;
    return;
  }
  for (std::size_t i = count; i < size_; ++i) buf_[i - count] = buf_[i];
  size_ -= count;
}

// A failed frame's own delimiter is not a candidate again, hence the search from index 1.
void XbeeDecoder::skip_to_next_delimiter() {
  std::size_t i = 1;
  while (i < size_ && buf_[i] != kXbeeStartDelimiter) ++i;
  drop_front(i);
}

XbeePush XbeeDecoder::push_escaped(std::uint8_t byte) {
  if (byte == kXbeeStartDelimiter) {
    if (size_ != 0) {
      if (escape_pending_) {
        ++counters_.bad_escape;
      } else {
        ++counters_.truncated;
      }
    }
    escape_pending_ = false;
    buf_[0] = kXbeeStartDelimiter;
    size_ = 1;
    return XbeePush::kNeedMore;
  }
  if (size_ == 0) {
    ++counters_.garbage_bytes;
    return XbeePush::kNeedMore;
  }
  if (escape_pending_) {
    escape_pending_ = false;
    byte = static_cast<std::uint8_t>(byte ^ kXbeeEscapeXor);
    // A module only ever escapes the four reserved bytes; anything else means the escape or its
    // successor was corrupted, and guessing would hand the checksum a 1-in-256 chance to pass it.
    if (!xbee_needs_escape(byte)) {
      ++counters_.bad_escape;
      size_ = 0;
      return XbeePush::kNeedMore;
    }
  } else if (byte == kXbeeEscape) {
    escape_pending_ = true;
    return XbeePush::kNeedMore;
  }
  // In bounds: size_ never exceeds the length checked below plus the overhead.
  buf_[size_++] = byte;
  if (size_ < kFrameDataOffset) return XbeePush::kNeedMore;
  const std::size_t length = length_field();
  if (size_ == kFrameDataOffset) {
    if (length == 0 || length > kXbeeMaxFrameData) {
      ++(length == 0 ? counters_.empty : counters_.oversize);
      size_ = 0;
    }
    return XbeePush::kNeedMore;
  }
  if (size_ < length + kXbeeFrameOverhead) return XbeePush::kNeedMore;
  size_ = 0;
  if (xbee_checksum(buf_ + kFrameDataOffset, length) != buf_[kFrameDataOffset + length]) {
    ++counters_.bad_checksum;
    return XbeePush::kNeedMore;
  }
  ++counters_.frames_good;
  frame_length_ = length;
  return XbeePush::kFrame;
}

XbeePush XbeeDecoder::push_unescaped(std::uint8_t byte) {
  if (delivered_ != 0) {
    drop_front(delivered_);
    delivered_ = 0;
    // What is left was part of a failed frame and is re-examined, so skipping it is not garbage.
    if (size_ != 0 && buf_[0] != kXbeeStartDelimiter) {
      std::size_t i = 0;
      while (i < size_ && buf_[i] != kXbeeStartDelimiter) ++i;
      drop_front(i);
    }
  }
  if (size_ == 0 && byte != kXbeeStartDelimiter) {
    ++counters_.garbage_bytes;
    return XbeePush::kNeedMore;
  }
  // Unreachable by the invariant in evaluate_window(); kept so that a logic error loses a frame
  // instead of writing past the buffer.
  if (size_ >= kXbeeMaxUnescapedFrame) size_ = 0;
  buf_[size_++] = byte;
  return evaluate_window();
}

// Invariant on return: either a frame was delivered (its bytes are at the front of the window and
// dropped on the next push) or the frame at the front is incomplete, so size_ < its length plus
// the overhead <= kXbeeMaxUnescapedFrame. Each push therefore adds at most one byte to a window
// that has room for it.
XbeePush XbeeDecoder::evaluate_window() {
  while (size_ >= kFrameDataOffset) {
    const std::size_t length = length_field();
    if (length == 0 || length > kXbeeMaxFrameData) {
      ++(length == 0 ? counters_.empty : counters_.oversize);
      skip_to_next_delimiter();
      continue;
    }
    const std::size_t total = length + kXbeeFrameOverhead;
    if (size_ < total) return XbeePush::kNeedMore;
    if (xbee_checksum(buf_ + kFrameDataOffset, length) == buf_[kFrameDataOffset + length]) {
      ++counters_.frames_good;
      frame_length_ = length;
      delivered_ = total;
      return XbeePush::kFrame;
    }
    ++counters_.bad_checksum;
    skip_to_next_delimiter();
  }
  return XbeePush::kNeedMore;
}

std::size_t xbee_encode_to_coordinator(XbeeApiMode mode, const std::uint8_t* rf, std::size_t length,
                                       std::uint8_t* out, std::size_t capacity) {
  XbeeTransmitRequest tx;
  if (length > sizeof tx.rf_data) return 0;
  tx.frame_id = 0;
  tx.destination64 = 0;
  tx.destination16 = kXbeeUnknown16;
  for (std::size_t i = 0; i < length; ++i) tx.rf_data[i] = rf[i];
  tx.rf_length = length;
  return xbee_encode(mode, tx, out, capacity);
}

std::size_t xbee_encode(XbeeApiMode mode, const XbeeTransmitRequest& frame, std::uint8_t* out,
                        std::size_t capacity) {
  std::uint8_t data[kXbeeMaxFrameData];
  const std::size_t n = xbee_build(frame, data, sizeof data);
  return n == 0 ? 0 : xbee_encode(mode, data, n, out, capacity);
}

}  // namespace swarm::fw
