// XBee API frame codec (Digi API mode, /work/shared/reference/xbee-api-frames.md): the wire format
// `7E | length | frame data | checksum`, the five frame types the swarm link uses, and a streaming
// decoder for the UART receive path. It is part of the flight core, so everything lives in objects
// the caller owns and every buffer is sized here at compile time.
//
// "Frame data" is the API identifier (type byte) followed by the type's fields, unescaped; it is
// what the length field counts and what the checksum covers. The typed builders produce it, the
// encoder wraps it for the wire, the decoder unwraps it and the typed parsers read it.
#pragma once

#include <cstddef>
#include <cstdint>

namespace swarm::fw {

// AP=1 sends bytes as they are; AP=2 escapes the four reserved bytes so that a 0x7E on the wire can
// only be a start delimiter, which is what lets a receiver resynchronise after a lost byte.
enum class XbeeApiMode : std::uint8_t { kUnescaped = 1, kEscaped = 2 };
// What a module, and every program that talks to one, uses unless told otherwise.
inline constexpr XbeeApiMode kDefaultApiMode = XbeeApiMode::kEscaped;
// The module's AP parameter for a mode, as commands, logs and files write it.
inline constexpr int ap_parameter(XbeeApiMode mode) { return static_cast<int>(mode); }

inline constexpr std::uint8_t kXbeeStartDelimiter = 0x7E;
inline constexpr std::uint8_t kXbeeEscape = 0x7D;
inline constexpr std::uint8_t kXbeeXon = 0x11;
inline constexpr std::uint8_t kXbeeXoff = 0x13;
inline constexpr std::uint8_t kXbeeEscapeXor = 0x20;

// Largest frame data the codec handles. The radio's own RF payload limit (84 bytes unicast, 92
// broadcast, less with encryption; query NP) keeps real frames under 100 bytes, so 128 leaves room
// without letting a corrupted length field hold the decoder for a long time.
inline constexpr std::size_t kXbeeMaxFrameData = 128;
// Delimiter, two length bytes, frame data, checksum, all unescaped.
inline constexpr std::size_t kXbeeFrameOverhead = 4;
inline constexpr std::size_t kXbeeMaxUnescapedFrame = kXbeeMaxFrameData + kXbeeFrameOverhead;
// Worst case on the wire in AP=2: every byte after the delimiter escaped.
inline constexpr std::size_t kXbeeMaxEncodedFrame = 1 + 2 * (kXbeeMaxUnescapedFrame - 1);

inline constexpr std::uint64_t kXbeeBroadcast64 = 0x000000000000FFFFull;
inline constexpr std::uint16_t kXbeeUnknown16 = 0xFFFE;

enum class XbeeFrameType : std::uint8_t {
  kAtCommand = 0x08,
  kTransmitRequest = 0x10,
  kAtCommandResponse = 0x88,
  kTransmitStatus = 0x8B,
  kReceivePacket = 0x90,
};

// Bytes before the variable part, type byte included.
inline constexpr std::size_t kXbeeAtCommandHeader = 4;          // type, id, command[2]
inline constexpr std::size_t kXbeeTransmitRequestHeader = 14;   // type, id, dst64/16, radius, opts
inline constexpr std::size_t kXbeeAtCommandResponseHeader = 5;  // type, id, command[2], status
inline constexpr std::size_t kXbeeTransmitStatusLength = 7;     // fixed: no variable part
inline constexpr std::size_t kXbeeReceivePacketHeader = 12;     // type, src64, src16, options

// Sized so that every Receive Packet the decoder can hold also fits the struct; a Transmit Request
// has a longer header, so it carries at most kXbeeMaxTransmitRfData of it.
inline constexpr std::size_t kXbeeMaxRfData = kXbeeMaxFrameData - kXbeeReceivePacketHeader;
inline constexpr std::size_t kXbeeMaxTransmitRfData =
    kXbeeMaxFrameData - kXbeeTransmitRequestHeader;
// AT parameters and response data share one size for the same reason.
inline constexpr std::size_t kXbeeMaxAtData = kXbeeMaxFrameData - kXbeeAtCommandHeader;

constexpr bool xbee_needs_escape(std::uint8_t byte) {
  return byte == kXbeeStartDelimiter || byte == kXbeeEscape || byte == kXbeeXon ||
         byte == kXbeeXoff;
}

// 0xFF minus the low byte of the sum of the frame data.
std::uint8_t xbee_checksum(const std::uint8_t* frame_data, std::size_t length);

// Writes the wire bytes of one frame into `out` and returns how many; 0 when the frame data is
// empty or longer than kXbeeMaxFrameData (no decoder built from this file would accept it) or when
// `out` is too small, in which case `out` holds nothing useful. kXbeeMaxEncodedFrame always
// suffices.
std::size_t xbee_encode(XbeeApiMode mode, const std::uint8_t* frame_data, std::size_t length,
                        std::uint8_t* out, std::size_t capacity);

// ---- Typed frames ------------------------------------------------------------------------------

struct XbeeTransmitRequest {  // 0x10
  std::uint8_t frame_id = 0;  // 0 asks the module not to send a Transmit Status
  std::uint64_t destination64 = kXbeeBroadcast64;
  std::uint16_t destination16 = kXbeeUnknown16;
  std::uint8_t broadcast_radius = 0;  // 0: the network's maximum hop count
  std::uint8_t options = 0;
  std::uint8_t rf_data[kXbeeMaxRfData] = {};
  std::size_t rf_length = 0;
};

struct XbeeTransmitStatus {  // 0x8B
  std::uint8_t frame_id = 0;
  std::uint16_t destination16 = kXbeeUnknown16;
  std::uint8_t retry_count = 0;
  std::uint8_t delivery_status = 0;  // 0x00: delivered
  std::uint8_t discovery_status = 0;
};

struct XbeeReceivePacket {  // 0x90
  std::uint64_t source64 = 0;
  std::uint16_t source16 = kXbeeUnknown16;
  std::uint8_t options = 0;
  std::uint8_t rf_data[kXbeeMaxRfData] = {};
  std::size_t rf_length = 0;
};

struct XbeeAtCommand {  // 0x08
  std::uint8_t frame_id = 0;
  std::uint8_t command[2] = {0, 0};  // ASCII, e.g. 'N','P'
  std::uint8_t parameter[kXbeeMaxAtData] = {};
  std::size_t parameter_length = 0;  // 0 queries the register
};

struct XbeeAtCommandResponse {  // 0x88
  std::uint8_t frame_id = 0;
  std::uint8_t command[2] = {0, 0};
  std::uint8_t status = 0;  // 0x00: OK
  std::uint8_t data[kXbeeMaxAtData] = {};
  std::size_t data_length = 0;
};

// Each builder writes the frame data into `out` and returns its length; 0 when a variable part is
// longer than its array or the result would not fit `capacity` or kXbeeMaxFrameData, so a frame
// that was built can always be encoded.
std::size_t xbee_build(const XbeeTransmitRequest& frame, std::uint8_t* out, std::size_t capacity);
// The Transmit Request as it goes on the wire in that API mode (built and encoded); 0 if it does
// not fit `capacity` (kXbeeMaxEncodedFrame always does).
std::size_t xbee_encode(XbeeApiMode mode, const XbeeTransmitRequest& frame, std::uint8_t* out,
                        std::size_t capacity);
// What a vehicle's module sends: rf to the coordinator (destination 0), no Transmit Status asked
// (the radio's acks say what arrived), on the wire; 0 if rf is longer than kXbeeMaxRfData or the
// frame does not fit `capacity`.
std::size_t xbee_encode_to_coordinator(XbeeApiMode mode, const std::uint8_t* rf, std::size_t length,
                                       std::uint8_t* out, std::size_t capacity);
std::size_t xbee_build(const XbeeTransmitStatus& frame, std::uint8_t* out, std::size_t capacity);
std::size_t xbee_build(const XbeeReceivePacket& frame, std::uint8_t* out, std::size_t capacity);
std::size_t xbee_build(const XbeeAtCommand& frame, std::uint8_t* out, std::size_t capacity);
std::size_t xbee_build(const XbeeAtCommandResponse& frame, std::uint8_t* out, std::size_t capacity);

enum class XbeeParseError : std::uint8_t {
  kOk = 0,
  kWrongType,  // the type byte is not the one of the requested struct (or there is none)
  kTooShort,   // shorter than the type's fixed part
  kTooLong,    // longer than the fixed length, or the variable part exceeds its array
};

// Reads frame data (as the decoder delivers it) into the struct. On error `out` is left untouched,
// so a caller can never act on half a frame.
XbeeParseError xbee_parse(const std::uint8_t* frame_data, std::size_t length,
                          XbeeTransmitRequest& out);
XbeeParseError xbee_parse(const std::uint8_t* frame_data, std::size_t length,
                          XbeeTransmitStatus& out);
XbeeParseError xbee_parse(const std::uint8_t* frame_data, std::size_t length,
                          XbeeReceivePacket& out);
XbeeParseError xbee_parse(const std::uint8_t* frame_data, std::size_t length, XbeeAtCommand& out);
XbeeParseError xbee_parse(const std::uint8_t* frame_data, std::size_t length,
                          XbeeAtCommandResponse& out);

// ---- Streaming decoder -------------------------------------------------------------------------

// garbage_bytes counts bytes; the others count frames (a failed frame is counted once, by its first
// failure). A byte that arrived while some frame was in progress is never garbage, even when AP=1
// later re-examines it as part of another frame.
struct XbeeDecoderCounters {
  std::uint32_t garbage_bytes = 0;  // arrived while no frame was in progress and were not 0x7E
  std::uint32_t bad_checksum = 0;
  std::uint32_t oversize = 0;    // length field above kXbeeMaxFrameData
  std::uint32_t empty = 0;       // length field 0: not even a type byte
  std::uint32_t truncated = 0;   // AP=2: abandoned because an unescaped 0x7E started a new frame
  std::uint32_t bad_escape = 0;  // AP=2: 0x7D then 0x7E, or then a byte that is never escaped
  std::uint32_t frames_good = 0;
};

enum class XbeePush : std::uint8_t { kNeedMore, kFrame };

// Fed one byte at a time from the UART. After push() returns kFrame, frame_data()/frame_length()
// hold the frame's unescaped frame data until the next push() or reset().
//
// AP=2 resynchronises exactly: an unescaped 0x7E always starts a new frame. In AP=1 a 0x7E inside a
// frame is data, so a stray 0x7E can start a false frame whose length swallows the real one. The
// decoder therefore keeps the raw bytes of the frame in progress and, when it fails (bad checksum,
// bad length), looks for the next 0x7E inside them instead of throwing them away; a real frame
// caught inside a false one is still delivered, only later (when the false one's length has
// arrived), and possibly on the push of an unrelated byte. Only a false frame whose checksum
// happens to be right (1 in 256) can still hide a real one, which is why the link should use AP=2.
class XbeeDecoder {
 public:
  explicit XbeeDecoder(XbeeApiMode mode = XbeeApiMode::kEscaped) : mode_(mode) {}

  XbeePush push(std::uint8_t byte);

  // Drops any frame in progress; the counters are kept (they describe the link, not the frame).
  void reset();

  const std::uint8_t* frame_data() const { return frame_length_ != 0 ? buf_ + 3 : nullptr; }
  std::size_t frame_length() const { return frame_length_; }
  const XbeeDecoderCounters& counters() const { return counters_; }
  XbeeApiMode mode() const { return mode_; }

 private:
  XbeePush push_unescaped(std::uint8_t byte);
  XbeePush push_escaped(std::uint8_t byte);
  XbeePush evaluate_window();
  void drop_front(std::size_t count);
  void skip_to_next_delimiter();
  std::size_t length_field() const;

  XbeeApiMode mode_;
  // The frame in progress, unescaped and starting with its 0x7E: delimiter, length, frame data,
  // checksum. In AP=1 it may also hold bytes past the end of the frame in progress (the rest of a
  // failed frame that is being re-examined); the invariant in evaluate_window() keeps it in bounds.
  std::uint8_t buf_[kXbeeMaxUnescapedFrame] = {};
  std::size_t size_ = 0;
  std::size_t frame_length_ = 0;
  std::size_t delivered_ = 0;  // AP=1: bytes of the delivered frame to drop on the next push
  bool escape_pending_ = false;
  XbeeDecoderCounters counters_;
};

}  // namespace swarm::fw
