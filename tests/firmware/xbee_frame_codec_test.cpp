// XBee API frame codec: Digi's published frames decode and re-encode byte for byte, the parser
// bugs known from public XBee libraries stay fixed, the encoder and the typed builders refuse what
// does not fit, the parsers refuse wrong types and lengths, and random typed frames round-trip in
// AP=1 and AP=2.
#include "xbee_frame_test_support.hpp"

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <random>
#include <type_traits>
#include <vector>

namespace swarm::fw {
namespace {

using namespace xbee_test;

// ---- Published frames --------------------------------------------------------------------------

TEST(XbeePublishedFrames, TransmitRequestDecodesParsesAndReencodes) {
  XbeeDecoderCounters c;
  const std::vector<Bytes> frames = decode(kAp1, kTxRequest, &c);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0], data_of(kTxRequest));
  EXPECT_COUNTERS(c, .frames_good = 1);

  XbeeTransmitRequest tx;
  ASSERT_EQ(xbee_parse(frames[0].data(), frames[0].size(), tx), XbeeParseError::kOk);
  EXPECT_EQ(tx.frame_id, 1);
  EXPECT_EQ(tx.destination64, 0x0013A200400A0127ull);
  EXPECT_EQ(tx.destination16, 0xFFFE);
  EXPECT_EQ(tx.broadcast_radius, 0);
  EXPECT_EQ(tx.options, 0);
  EXPECT_EQ(std::string(tx.rf_data, tx.rf_data + tx.rf_length), "TxData0A");

  EXPECT_EQ(build(tx), frames[0]);
  EXPECT_EQ(encode(kAp1, frames[0]), kTxRequest);
}

TEST(XbeePublishedFrames, ReceivePacketDecodesParsesAndReencodes) {
  XbeeDecoderCounters c;
  const std::vector<Bytes> frames = decode(kAp1, kRxPacket, &c);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0], data_of(kRxPacket));
  EXPECT_COUNTERS(c, .frames_good = 1);

  XbeeReceivePacket rx;
  ASSERT_EQ(xbee_parse(frames[0].data(), frames[0].size(), rx), XbeeParseError::kOk);
  EXPECT_EQ(rx.source64, 0x0013A20040522BAAull);
  EXPECT_EQ(rx.source16, 0x7D84);
  EXPECT_EQ(rx.options, 0x01);
  EXPECT_EQ(std::string(rx.rf_data, rx.rf_data + rx.rf_length), "RxData");

  EXPECT_EQ(build(rx), frames[0]);
  EXPECT_EQ(encode(kAp1, frames[0]), kRxPacket);
  // In AP=2 the same frame needs its 0x7D and 0x13 escaped and still decodes to the same data.
  const Bytes ap2 = encode(kAp2, frames[0]);
  EXPECT_EQ(ap2, reference_wire(kAp2, frames[0]));
  EXPECT_EQ(decode(kAp2, ap2, nullptr), frames);
}

TEST(XbeePublishedFrames, AtCommandResponseIsTheSameInBothModes) {
  for (XbeeApiMode mode : {kAp1, kAp2}) {
    XbeeDecoderCounters c;
    const std::vector<Bytes> frames = decode(mode, kAtResponse, &c);
    ASSERT_EQ(frames.size(), 1u);
    EXPECT_EQ(frames[0], data_of(kAtResponse));
    EXPECT_COUNTERS(c, .frames_good = 1);

    XbeeAtCommandResponse at;
    ASSERT_EQ(xbee_parse(frames[0].data(), frames[0].size(), at), XbeeParseError::kOk);
    EXPECT_EQ(at.frame_id, 1);
    EXPECT_EQ(at.command[0], 'B');
    EXPECT_EQ(at.command[1], 'D');
    EXPECT_EQ(at.status, 0);
    EXPECT_EQ(at.data_length, 0u);

    EXPECT_EQ(build(at), frames[0]);
    EXPECT_EQ(encode(mode, frames[0]), kAtResponse);
  }
}

TEST(XbeePublishedFrames, TransmitStatusInBothModes) {
  XbeeDecoderCounters c1;
  XbeeDecoderCounters c2;
  const std::vector<Bytes> ap1 = decode(kAp1, kTxStatus, &c1);
  const std::vector<Bytes> ap2 = decode(kAp2, kTxStatusAp2, &c2);
  ASSERT_EQ(ap1.size(), 1u);
  ASSERT_EQ(ap2.size(), 1u);
  EXPECT_EQ(ap1[0], data_of(kTxStatus));
  EXPECT_EQ(ap2[0], ap1[0]);
  EXPECT_COUNTERS(c1, .frames_good = 1);
  EXPECT_COUNTERS(c2, .frames_good = 1);

  XbeeTransmitStatus st;
  ASSERT_EQ(xbee_parse(ap2[0].data(), ap2[0].size(), st), XbeeParseError::kOk);
  EXPECT_EQ(st.frame_id, 1);
  EXPECT_EQ(st.destination16, 0x7D84);
  EXPECT_EQ(st.retry_count, 0);
  EXPECT_EQ(st.delivery_status, 0);
  EXPECT_EQ(st.discovery_status, 1);

  EXPECT_EQ(build(st), ap1[0]);
  EXPECT_EQ(encode(kAp1, ap1[0]), kTxStatus);
  EXPECT_EQ(encode(kAp2, ap1[0]), kTxStatusAp2);
}

// An unescaped 0x7D is legal data in AP=1 but an invalid escape in AP=2 (0x84 ^ 0x20 = 0xA4 is
// never escaped): the frame is rejected and the rest of it is garbage.
TEST(XbeePublishedFrames, Ap1FrameWithReservedByteIsRejectedInAp2) {
  XbeeDecoderCounters c;
  EXPECT_TRUE(decode(kAp2, kRxPacket, &c).empty());
  EXPECT_COUNTERS(c, .garbage_bytes = 8, .bad_escape = 1);
}

// ---- Known parser bugs in public XBee libraries ------------------------------------------------

// The published Transmit Request's checksum is 0x13, which AP=2 sends as 7D 33.
TEST(XbeeKnownBugs, EscapedChecksumByte) {
  const Bytes wire = {0x7E, 0x00, 0x16, 0x10, 0x01, 0x00, 0x7D, 0x33, 0xA2, 0x00,
                      0x40, 0x0A, 0x01, 0x27, 0xFF, 0xFE, 0x00, 0x00, 0x54, 0x78,
                      0x44, 0x61, 0x74, 0x61, 0x30, 0x41, 0x7D, 0x33};
  EXPECT_EQ(encode(kAp2, data_of(kTxRequest)), wire);
  XbeeDecoder decoder(kAp2);
  push_all_but_last(decoder, wire);
  ASSERT_EQ(decoder.push(wire.back()), XbeePush::kFrame);
  EXPECT_EQ(current_frame(decoder), data_of(kTxRequest));
  EXPECT_COUNTERS(decoder.counters(), .frames_good = 1);
}

TEST(XbeeKnownBugs, EscapedFrameId0x7D) {
  XbeeAtCommand np;
  np.frame_id = 0x7D;
  np.command[0] = 'N';
  np.command[1] = 'P';
  // 08 + 7D + 4E + 50 = 0x123; 0xFF - 0x23 = 0xDC.
  const Bytes ap2 = {0x7E, 0x00, 0x04, 0x08, 0x7D, 0x5D, 0x4E, 0x50, 0xDC};
  const Bytes ap1 = {0x7E, 0x00, 0x04, 0x08, 0x7D, 0x4E, 0x50, 0xDC};
  EXPECT_EQ(encode(kAp2, build(np)), ap2);
  EXPECT_EQ(encode(kAp1, build(np)), ap1);
  for (XbeeApiMode mode : {kAp1, kAp2}) {
    XbeeDecoderCounters c;
    const std::vector<Bytes> frames = decode(mode, mode == kAp2 ? ap2 : ap1, &c);
    ASSERT_EQ(frames.size(), 1u);
    EXPECT_COUNTERS(c, .frames_good = 1);
    XbeeAtCommand parsed;
    ASSERT_EQ(xbee_parse(frames[0].data(), frames[0].size(), parsed), XbeeParseError::kOk);
    EXPECT_EQ(parsed.frame_id, 0x7D);
    EXPECT_EQ(parsed.command[0], 'N');
    EXPECT_EQ(parsed.command[1], 'P');
    EXPECT_EQ(parsed.parameter_length, 0u);
  }
  // A Transmit Status answering that frame id.
  XbeeTransmitStatus st;
  st.frame_id = 0x7D;
  st.destination16 = 0x1234;
  const std::vector<Bytes> frames = decode(kAp2, encode(kAp2, build(st)), nullptr);
  ASSERT_EQ(frames.size(), 1u);
  XbeeTransmitStatus parsed;
  ASSERT_EQ(xbee_parse(frames[0].data(), frames[0].size(), parsed), XbeeParseError::kOk);
  EXPECT_EQ(parsed.frame_id, 0x7D);
}

// In AP=1 0x7E inside a frame is data; the frame must be delivered on its last byte, intact, and
// the frame after it must not be disturbed.
TEST(XbeeKnownBugs, DelimiterInsideAnAddressInAp1) {
  // 90 | 0013A2007E7E2BAA | 7E84 | 01 | 41 7E 42; sum 0x51A, checksum 0xFF - 0x1A = 0xE5.
  const Bytes wire = {0x7E, 0x00, 0x0F, 0x90, 0x00, 0x13, 0xA2, 0x00, 0x7E, 0x7E,
                      0x2B, 0xAA, 0x7E, 0x84, 0x01, 0x41, 0x7E, 0x42, 0xE5};
  XbeeDecoder decoder(kAp1);
  push_all_but_last(decoder, wire);
  ASSERT_EQ(decoder.push(wire.back()), XbeePush::kFrame);
  const Bytes data = current_frame(decoder);
  EXPECT_EQ(data, data_of(wire));
  XbeeReceivePacket rx;
  ASSERT_EQ(xbee_parse(data.data(), data.size(), rx), XbeeParseError::kOk);
  EXPECT_EQ(rx.source64, 0x0013A2007E7E2BAAull);
  EXPECT_EQ(rx.source16, 0x7E84);
  EXPECT_EQ(std::string(rx.rf_data, rx.rf_data + rx.rf_length), "A~B");
  EXPECT_EQ(encode(kAp1, build(rx)), wire);

  EXPECT_EQ(feed(decoder, kAtResponse), std::vector<Bytes>{data_of(kAtResponse)});
  EXPECT_COUNTERS(decoder.counters(), .frames_good = 2);
}

TEST(XbeeKnownBugs, TrailingByteAfterTheChecksum) {
  for (XbeeApiMode mode : {kAp1, kAp2}) {
    const Bytes first = encode(mode, data_of(kTxStatus));
    const Bytes second = encode(mode, data_of(kTxRequest));
    const std::vector<Bytes> expected = {data_of(kTxStatus), data_of(kTxRequest)};
    const std::uint8_t trailing_bytes[] = {0x00, 0x7D, 0x11, 0x13, 0xFF};
    for (std::uint8_t trailing : trailing_bytes) {
      XbeeDecoderCounters c;
      EXPECT_EQ(decode(mode, concat({first, {trailing}, second}), &c), expected);
      EXPECT_COUNTERS(c, .garbage_bytes = 1, .frames_good = 2);
    }
    // A trailing 0x7E starts a frame the real delimiter then ends: in AP=2 it is truncated, in AP=1
    // its length reads 7E 00 (oversize) and the real delimiter is found again inside it.
    XbeeDecoderCounters c;
    EXPECT_EQ(decode(mode, concat({first, {0x7E}, second}), &c), expected);
    if (mode == kAp2) {
      EXPECT_COUNTERS(c, .truncated = 1, .frames_good = 2);
    } else {
      EXPECT_COUNTERS(c, .oversize = 1, .frames_good = 2);
    }
  }
}

TEST(XbeeKnownBugs, EscapedLengthByte) {
  for (std::size_t length :
       {std::size_t{0x11}, std::size_t{0x13}, std::size_t{0x7D}, std::size_t{0x7E}}) {
    XbeeTransmitRequest tx;
    tx.frame_id = 9;
    tx.destination64 = 0x0013A20012345678ull;
    tx.rf_length = length - kXbeeTransmitRequestHeader;
    for (std::size_t i = 0; i < tx.rf_length; ++i) {
      tx.rf_data[i] = static_cast<std::uint8_t>('a' + i % 26);
    }
    const Bytes data = build(tx);
    ASSERT_EQ(data.size(), length);
    const Bytes ap2 = encode(kAp2, data);
    ASSERT_GE(ap2.size(), 4u);
    EXPECT_EQ(ap2[1], 0x00);
    EXPECT_EQ(ap2[2], 0x7D);
    EXPECT_EQ(ap2[3], static_cast<std::uint8_t>(length ^ 0x20));
    EXPECT_EQ(ap2, reference_wire(kAp2, data));
    for (XbeeApiMode mode : {kAp1, kAp2}) {
      XbeeDecoderCounters c;
      EXPECT_EQ(decode(mode, mode == kAp2 ? ap2 : encode(kAp1, data), &c), std::vector<Bytes>{data})
          << "length " << length;
      EXPECT_COUNTERS(c, .frames_good = 1);
    }
  }
}

// ---- Encoder -----------------------------------------------------------------------------------

TEST(XbeeEncoder, ReturnsZeroWhenTheBufferIsTooSmall) {
  const Bytes data = data_of(kTxRequest);
  for (XbeeApiMode mode : {kAp1, kAp2}) {
    const std::size_t needed = reference_wire(mode, data).size();
    std::uint8_t out[kXbeeMaxEncodedFrame];
    for (std::size_t capacity = 0; capacity < needed; ++capacity) {
      EXPECT_EQ(xbee_encode(mode, data.data(), data.size(), out, capacity), 0u) << capacity;
    }
    EXPECT_EQ(xbee_encode(mode, data.data(), data.size(), out, needed), needed);
  }
}

TEST(XbeeEncoder, RejectsEmptyAndOversizeFrameData) {
  std::uint8_t data[kXbeeMaxFrameData + 1] = {};
  std::uint8_t out[kXbeeMaxEncodedFrame + 4];
  for (XbeeApiMode mode : {kAp1, kAp2}) {
    EXPECT_EQ(xbee_encode(mode, data, 0, out, sizeof out), 0u);
    EXPECT_EQ(xbee_encode(mode, data, kXbeeMaxFrameData + 1, out, sizeof out), 0u);
    EXPECT_EQ(xbee_encode(mode, data, kXbeeMaxFrameData, out, sizeof out),
              kXbeeMaxFrameData + kXbeeFrameOverhead);
  }
}

TEST(XbeeEncoder, WorstCaseFitsTheNamedBound) {
  const Bytes data(kXbeeMaxFrameData, 0x7D);
  std::uint8_t out[kXbeeMaxEncodedFrame];
  const std::size_t n = xbee_encode(kAp2, data.data(), data.size(), out, sizeof out);
  EXPECT_EQ(n, reference_wire(kAp2, data).size());
  EXPECT_EQ(n, 1 + 2 + 2 * kXbeeMaxFrameData + 1);
  EXPECT_LE(n, kXbeeMaxEncodedFrame);
}

// ---- Builders and parsers ----------------------------------------------------------------------

TEST(XbeeParse, RejectsWrongTypeAndLengths) {
  const Bytes status = data_of(kTxStatus);
  XbeeTransmitStatus st;
  st.frame_id = 0xAA;  // sentinel: must survive every rejected parse
  EXPECT_EQ(xbee_parse(status.data(), 0, st), XbeeParseError::kWrongType);
  EXPECT_EQ(xbee_parse(nullptr, 7, st), XbeeParseError::kWrongType);
  EXPECT_EQ(xbee_parse(status.data(), status.size() - 1, st), XbeeParseError::kTooShort);
  Bytes longer = status;
  longer.push_back(0);
  EXPECT_EQ(xbee_parse(longer.data(), longer.size(), st), XbeeParseError::kTooLong);
  EXPECT_EQ(st.frame_id, 0xAA);

  XbeeReceivePacket rx;
  EXPECT_EQ(xbee_parse(status.data(), status.size(), rx), XbeeParseError::kWrongType);
  XbeeTransmitRequest tx;
  const Bytes request = data_of(kTxRequest);
  EXPECT_EQ(xbee_parse(request.data(), kXbeeTransmitRequestHeader - 1, tx),
            XbeeParseError::kTooShort);
  EXPECT_EQ(xbee_parse(request.data(), kXbeeTransmitRequestHeader, tx), XbeeParseError::kOk);
  EXPECT_EQ(tx.rf_length, 0u);
  EXPECT_EQ(xbee_parse(request.data(), request.size(), rx), XbeeParseError::kWrongType);

  Bytes big_rx(kXbeeReceivePacketHeader + kXbeeMaxRfData + 1, 0);
  big_rx[0] = 0x90;
  EXPECT_EQ(xbee_parse(big_rx.data(), big_rx.size(), rx), XbeeParseError::kTooLong);
  EXPECT_EQ(xbee_parse(big_rx.data(), big_rx.size() - 1, rx), XbeeParseError::kOk);
  EXPECT_EQ(rx.rf_length, kXbeeMaxRfData);
  EXPECT_EQ(xbee_parse(big_rx.data(), kXbeeReceivePacketHeader - 1, rx), XbeeParseError::kTooShort);

  XbeeAtCommand at;
  XbeeAtCommandResponse resp;
  const Bytes response = data_of(kAtResponse);
  EXPECT_EQ(xbee_parse(response.data(), response.size(), at), XbeeParseError::kWrongType);
  EXPECT_EQ(xbee_parse(response.data(), response.size() - 1, resp), XbeeParseError::kTooShort);
  Bytes big_at(kXbeeAtCommandHeader + kXbeeMaxAtData + 1, 0);
  big_at[0] = 0x08;
  EXPECT_EQ(xbee_parse(big_at.data(), big_at.size(), at), XbeeParseError::kTooLong);
  EXPECT_EQ(xbee_parse(big_at.data(), big_at.size() - 1, at), XbeeParseError::kOk);
  EXPECT_EQ(at.parameter_length, kXbeeMaxAtData);
}

TEST(XbeeBuild, ReturnsZeroWhenTheFrameDoesNotFit) {
  XbeeTransmitRequest tx;
  std::uint8_t out[kXbeeMaxFrameData];
  tx.rf_length = kXbeeMaxTransmitRfData;
  EXPECT_EQ(xbee_build(tx, out, sizeof out), kXbeeMaxFrameData);
  EXPECT_EQ(xbee_build(tx, out, sizeof out - 1), 0u);
  tx.rf_length = kXbeeMaxTransmitRfData + 1;  // fits the array, not an encodable frame
  EXPECT_EQ(xbee_build(tx, out, sizeof out), 0u);
  tx.rf_length = kXbeeMaxRfData + 1;
  EXPECT_EQ(xbee_build(tx, out, sizeof out), 0u);

  XbeeTransmitStatus st;
  EXPECT_EQ(xbee_build(st, out, kXbeeTransmitStatusLength - 1), 0u);
  EXPECT_EQ(xbee_build(st, nullptr, sizeof out), 0u);
  XbeeAtCommand at;
  at.parameter_length = kXbeeMaxAtData + 1;
  EXPECT_EQ(xbee_build(at, out, sizeof out), 0u);
  XbeeAtCommandResponse resp;
  resp.data_length = kXbeeMaxAtData;  // 5 + 124 > 128
  EXPECT_EQ(xbee_build(resp, out, sizeof out), 0u);
  XbeeReceivePacket rx;
  rx.rf_length = kXbeeMaxRfData;
  EXPECT_EQ(xbee_build(rx, out, sizeof out), kXbeeMaxFrameData);
}

// Every field of each typed frame as a member pointer, written here from the structs and not from
// the codec, so that one list fills a random frame and checks its round trip: v.fixed(field) for
// each fixed field, v.variable(array, length, longest that fits) for the variable part.
template <class V>
void frame_fields(const XbeeTransmitRequest*, V& v) {
  using F = XbeeTransmitRequest;
  v.fixed(&F::frame_id);
  v.fixed(&F::destination64);
  v.fixed(&F::destination16);
  v.fixed(&F::broadcast_radius);
  v.fixed(&F::options);
  v.variable(&F::rf_data, &F::rf_length, kXbeeMaxTransmitRfData);
}
template <class V>
void frame_fields(const XbeeTransmitStatus*, V& v) {
  using F = XbeeTransmitStatus;
  v.fixed(&F::frame_id);
  v.fixed(&F::destination16);
  v.fixed(&F::retry_count);
  v.fixed(&F::delivery_status);
  v.fixed(&F::discovery_status);
}
template <class V>
void frame_fields(const XbeeReceivePacket*, V& v) {
  using F = XbeeReceivePacket;
  v.fixed(&F::source64);
  v.fixed(&F::source16);
  v.fixed(&F::options);
  v.variable(&F::rf_data, &F::rf_length, kXbeeMaxRfData);
}
template <class V>
void frame_fields(const XbeeAtCommand*, V& v) {
  using F = XbeeAtCommand;
  v.fixed(&F::frame_id);
  v.fixed(&F::command);
  v.variable(&F::parameter, &F::parameter_length, kXbeeMaxAtData);
}
template <class V>
void frame_fields(const XbeeAtCommandResponse*, V& v) {
  using F = XbeeAtCommandResponse;
  v.fixed(&F::frame_id);
  v.fixed(&F::command);
  v.fixed(&F::status);
  v.variable(&F::data, &F::data_length, kXbeeMaxFrameData - kXbeeAtCommandResponseHeader);
}

template <class Frame>
struct FillRandomly {
  Frame& frame;
  std::mt19937& rng;

  template <class T>
  void fixed(T Frame::*field) {
    if constexpr (std::is_array_v<T>) {
      for (auto& b : frame.*field) b = random_byte(rng);
    } else {
      frame.*field = static_cast<T>((std::uint64_t{rng()} << 32) | rng());
    }
  }
  template <class Array>
  void variable(Array Frame::*data, std::size_t Frame::*length, std::size_t longest) {
    const int longest_int = static_cast<int>(longest);
    frame.*length =
        static_cast<std::size_t>(std::uniform_int_distribution<int>(0, longest_int)(rng));
    for (std::size_t k = 0; k < frame.*length; ++k) (frame.*data)[k] = random_byte(rng);
  }
};

template <class Frame>
struct ExpectSameFields {
  const Frame& sent;
  const Frame& parsed;

  template <class T>
  void fixed(T Frame::*field) {
    if constexpr (std::is_array_v<T>) {
      EXPECT_EQ(Bytes(std::begin(parsed.*field), std::end(parsed.*field)),
                Bytes(std::begin(sent.*field), std::end(sent.*field)));
    } else {
      EXPECT_EQ(parsed.*field, sent.*field);
    }
  }
  template <class Array>
  void variable(Array Frame::*data, std::size_t Frame::*length, std::size_t) {
    EXPECT_EQ(Bytes(parsed.*data, parsed.*data + parsed.*length),
              Bytes(sent.*data, sent.*data + sent.*length));
  }
};

// A random frame of the type through build -> encode -> decode -> parse.
template <class Frame>
void expect_random_frame_round_trips(XbeeApiMode mode, std::mt19937& rng) {
  Frame sent;
  FillRandomly<Frame> fill{sent, rng};
  frame_fields(&sent, fill);
  const std::vector<Bytes> frames = decode(mode, encode(mode, build(sent)), nullptr);
  ASSERT_EQ(frames.size(), 1u);
  Frame parsed;
  ASSERT_EQ(xbee_parse(frames[0].data(), frames[0].size(), parsed), XbeeParseError::kOk);
  ExpectSameFields<Frame> same{sent, parsed};
  frame_fields(&sent, same);
}

// Random field values survive build -> encode -> decode -> parse in both modes.
TEST(XbeeBuild, TypedFramesRoundTrip) {
  std::mt19937 rng(20240611);
  for (int i = 0; i < 1000; ++i) {
    const XbeeApiMode mode = i % 2 == 0 ? kAp1 : kAp2;
    expect_random_frame_round_trips<XbeeTransmitRequest>(mode, rng);
    expect_random_frame_round_trips<XbeeTransmitStatus>(mode, rng);
    expect_random_frame_round_trips<XbeeReceivePacket>(mode, rng);
    expect_random_frame_round_trips<XbeeAtCommand>(mode, rng);
    expect_random_frame_round_trips<XbeeAtCommandResponse>(mode, rng);
  }
}

}  // namespace
}  // namespace swarm::fw
