// XBee streaming decoder: AP=1 and AP=2 round trips hold for random frames (including frames made
// only of bytes that need escaping), and the decoder recovers from garbage, truncation, bad lengths,
// bad checksums and bad escapes with its counters telling exactly what it saw.
#include "xbee_frame_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

namespace swarm::fw {
namespace {

using namespace xbee_test;

// ---- Streaming decoder: round trips ------------------------------------------------------------

// 10,000 random frames back to back in one stream, a third of them made only of bytes that need
// escaping; the encoder must agree with the reference encoder and the decoder must return every
// frame and nothing else.
TEST(XbeeDecoder, RandomFramesRoundTripInBothModes) {
  for (XbeeApiMode mode : {kAp1, kAp2}) {
    std::mt19937 rng(12345);
    std::vector<Bytes> frames;
    Bytes stream;
    for (int i = 0; i < 10000; ++i) {
      frames.push_back(random_frame_data(rng, i % 3));
      const Bytes wire = encode(mode, frames.back());
      ASSERT_EQ(wire, reference_wire(mode, frames.back())) << "frame " << i;
      if (mode == kAp2) {
        for (std::size_t k = 1; k < wire.size(); ++k) {
          ASSERT_NE(wire[k], 0x7E);
          ASSERT_NE(wire[k], 0x11);
          ASSERT_NE(wire[k], 0x13);
        }
      }
      stream.insert(stream.end(), wire.begin(), wire.end());
    }
    XbeeDecoderCounters c;
    const std::vector<Bytes> decoded = decode(mode, stream, &c);
    EXPECT_TRUE(decoded == frames) << "mode " << int(mode);
    EXPECT_COUNTERS(c, .frames_good = 10000);
  }
}

TEST(XbeeDecoder, LongestFrameIsAccepted) {
  for (XbeeApiMode mode : {kAp1, kAp2}) {
    const Bytes data(kXbeeMaxFrameData, 0x7E);
    XbeeDecoderCounters c;
    EXPECT_EQ(decode(mode, encode(mode, data), &c), std::vector<Bytes>{data});
    EXPECT_COUNTERS(c, .frames_good = 1);
  }
}

TEST(XbeeDecoder, FrameIsAvailableUntilTheNextPush) {
  XbeeDecoder decoder(kAp2);
  for (std::uint8_t b : kAtResponse) decoder.push(b);
  ASSERT_EQ(decoder.frame_length(), 5u);
  EXPECT_EQ(Bytes(decoder.frame_data(), decoder.frame_data() + 5), data_of(kAtResponse));
  decoder.push(0x7E);
  EXPECT_EQ(decoder.frame_length(), 0u);
  EXPECT_EQ(decoder.frame_data(), nullptr);
}

TEST(XbeeDecoder, ResetDropsThePartialFrameAndKeepsCounters) {
  for (XbeeApiMode mode : {kAp1, kAp2}) {
    XbeeDecoder decoder(mode);
    EXPECT_EQ(feed(decoder, {0x00}).size(), 0u);
    const Bytes partial(kTxStatus.begin(), kTxStatus.begin() + 6);
    EXPECT_EQ(feed(decoder, partial).size(), 0u);
    decoder.reset();
    EXPECT_EQ(feed(decoder, {0x42}).size(), 0u);  // outside any frame again
    EXPECT_EQ(feed(decoder, kAtResponse), std::vector<Bytes>{data_of(kAtResponse)});
    EXPECT_COUNTERS(decoder.counters(), .garbage_bytes = 2, .frames_good = 1);
    EXPECT_EQ(decoder.mode(), mode);
  }
}

// ---- Streaming decoder: recovery ---------------------------------------------------------------

TEST(XbeeDecoder, GarbageBeforeAndBetweenFrames) {
  for (XbeeApiMode mode : {kAp1, kAp2}) {
    std::mt19937 rng(777);
    std::vector<Bytes> frames;
    Bytes stream;
    std::uint32_t garbage = 0;
    for (int i = 0; i < 500; ++i) {
      // Garbage without a delimiter, including escapes and XON/XOFF, up to 40 bytes.
      Bytes junk = random_bytes(rng, rng() % 41, i % 3);
      for (std::uint8_t& b : junk) {
        if (b == 0x7E) b = 0x7D;
      }
      garbage += static_cast<std::uint32_t>(junk.size());
      frames.push_back(random_frame_data(rng, i % 3));
      stream = concat({stream, junk, encode(mode, frames.back())});
    }
    XbeeDecoderCounters c;
    EXPECT_TRUE(decode(mode, stream, &c) == frames);
    EXPECT_COUNTERS(c, .garbage_bytes = garbage, .frames_good = 500);
  }
}

// A frame cut after every possible number of bytes, then a complete one. In AP=2 the new delimiter
// ends the cut frame at once; it counts as truncated unless the cut fell right after an escape.
TEST(XbeeDecoder, TruncationAtEveryLengthAp2) {
  const std::vector<Bytes> cut_frames = {kTxStatusAp2, encode(kAp2, data_of(kTxRequest)),
                                         encode(kAp2, data_of(kRxPacket)),
                                         encode(kAp2, Bytes(60, 0x13))};
  for (const Bytes& cut : cut_frames) {
    for (std::size_t k = 1; k < cut.size(); ++k) {
      XbeeDecoderCounters c;
      const Bytes stream = concat({prefix(cut, k), kTxStatusAp2});
      EXPECT_EQ(decode(kAp2, stream, &c), std::vector<Bytes>{data_of(kTxStatus)}) << k;
      if (cut[k - 1] == 0x7D) {
        EXPECT_COUNTERS(c, .bad_escape = 1, .frames_good = 1);
      } else {
        EXPECT_COUNTERS(c, .truncated = 1, .frames_good = 1);
      }
    }
  }
}

// In AP=1 the cut frame cannot be told from data: it fails when its length has arrived, and the
// complete frame is found again inside it. Cut frame: AT Command Response (9 bytes); complete
// frame: Transmit Status (11 bytes), then zeros.
TEST(XbeeDecoder, TruncationAtEveryLengthAp1) {
  const std::uint32_t kPadding = 200;
  for (std::size_t k = 1; k < kAtResponse.size(); ++k) {
    XbeeDecoderCounters c;
    const Bytes stream = concat({prefix(kAtResponse, k), kTxStatus, Bytes(kPadding, 0x00)});
    EXPECT_EQ(decode(kAp1, stream, &c), std::vector<Bytes>{data_of(kTxStatus)}) << k;
    if (k == 1) {
      // 7E | 7E 00: length 0x7E00.
      EXPECT_COUNTERS(c, .garbage_bytes = kPadding, .oversize = 1, .frames_good = 1);
    } else if (k == 2) {
      // 7E 00 | 7E: length 126, so the false frame covers the real one and 126 + 4 - 2 - 11 = 117
      // zeros; the real frame is delivered when it fails, and the rest of it is re-examined.
      EXPECT_COUNTERS(c, .garbage_bytes = kPadding - 117, .bad_checksum = 1, .frames_good = 1);
    } else {
      EXPECT_COUNTERS(c, .garbage_bytes = kPadding, .bad_checksum = 1, .frames_good = 1);
    }
  }
}

// A stray delimiter with a plausible length in AP=1 swallows the next two frames; both are still
// delivered, in order, once the false frame has failed.
TEST(XbeeDecoder, StrayDelimiterInAp1DoesNotLoseTheFramesItCovers) {
  const Bytes stray = {0x7E, 0x00, 0x20};  // 32 bytes of frame data: 36 in all
  const std::uint32_t kPadding = 40;
  XbeeDecoderCounters c;
  const Bytes stream = concat({stray, kTxStatus, kAtResponse, Bytes(kPadding, 0x00)});
  const std::vector<Bytes> expected = {data_of(kTxStatus), data_of(kAtResponse)};
  EXPECT_EQ(decode(kAp1, stream, &c), expected);
  // The false frame covers 36 - 3 - 11 - 9 = 13 zeros; the frames it held come out on the next two
  // pushes, which are covered as well.
  EXPECT_COUNTERS(c, .garbage_bytes = kPadding - 13 - 1, .bad_checksum = 1, .frames_good = 2);

  EXPECT_EQ(decode(kAp2, concat({stray, kTxStatusAp2, kAtResponse}), &c), expected);
  EXPECT_COUNTERS(c, .truncated = 1, .frames_good = 2);
}

TEST(XbeeDecoder, RunOfDelimiters) {
  XbeeDecoderCounters c;
  const Bytes stream = concat({{0x7E, 0x7E, 0x7E}, kAtResponse});
  EXPECT_EQ(decode(kAp2, stream, &c), std::vector<Bytes>{data_of(kAtResponse)});
  EXPECT_COUNTERS(c, .truncated = 3, .frames_good = 1);
  // AP=1: lengths 7E7E, 7E7E, 7E00 are all oversize.
  EXPECT_EQ(decode(kAp1, stream, &c), std::vector<Bytes>{data_of(kAtResponse)});
  EXPECT_COUNTERS(c, .oversize = 3, .frames_good = 1);
}

TEST(XbeeDecoder, OversizeAndEmptyLengths) {
  const Bytes body(20, 0x55);
  for (XbeeApiMode mode : {kAp1, kAp2}) {
    for (unsigned length : {unsigned{kXbeeMaxFrameData} + 1, 0x0100u, 0x1111u, 0xFFFFu}) {
      XbeeDecoderCounters c;
      // The header claims `length`; the 20 body bytes and the checksum are then garbage.
      const Bytes stream = concat({reference_wire(mode, body, length), kAtResponse});
      EXPECT_EQ(decode(mode, stream, &c), std::vector<Bytes>{data_of(kAtResponse)}) << length;
      EXPECT_COUNTERS(c, .garbage_bytes = 21, .oversize = 1, .frames_good = 1);
    }
    XbeeDecoderCounters c;
    const Bytes empty = {0x7E, 0x00, 0x00, 0xFF};
    EXPECT_EQ(decode(mode, concat({empty, kAtResponse}), &c),
              std::vector<Bytes>{data_of(kAtResponse)});
    EXPECT_COUNTERS(c, .garbage_bytes = 1, .empty = 1, .frames_good = 1);
  }
}

TEST(XbeeDecoder, BadChecksums) {
  for (XbeeApiMode mode : {kAp1, kAp2}) {
    for (const Bytes& wire : {kTxRequest, kRxPacket, kAtResponse, kTxStatus}) {
      const Bytes data = data_of(wire);
      const auto good = static_cast<std::uint8_t>(wire.back());
      // Wrong checksum, and a corrupted data byte with the original checksum.
      Bytes corrupted = data;
      corrupted[corrupted.size() / 2] ^= 0x01;
      for (const Bytes& bad : {reference_wire(mode, data, {}, static_cast<std::uint8_t>(good + 1)),
                               reference_wire(mode, corrupted, {}, good)}) {
        XbeeDecoderCounters c;
        EXPECT_EQ(decode(mode, concat({bad, encode(mode, data)}), &c), std::vector<Bytes>{data});
        EXPECT_COUNTERS(c, .bad_checksum = 1, .frames_good = 1);
      }
    }
  }
}

TEST(XbeeDecoder, BadEscapes) {
  XbeeDecoderCounters c;
  // 7D 41 would be 0x61, which is never escaped; the rest of that frame is garbage.
  const Bytes not_allowed = {0x7E, 0x00, 0x05, 0x88, 0x7D, 0x41, 0x42, 0x44, 0x00, 0xF0};
  EXPECT_EQ(decode(kAp2, concat({not_allowed, kAtResponse}), &c),
            std::vector<Bytes>{data_of(kAtResponse)});
  EXPECT_COUNTERS(c, .garbage_bytes = 4, .bad_escape = 1, .frames_good = 1);
  // 7D 7D: the second escape is not an escaped byte either.
  const Bytes double_escape = {0x7E, 0x00, 0x05, 0x88, 0x7D, 0x7D, 0x5D};
  EXPECT_EQ(decode(kAp2, concat({double_escape, kAtResponse}), &c),
            std::vector<Bytes>{data_of(kAtResponse)});
  EXPECT_COUNTERS(c, .garbage_bytes = 1, .bad_escape = 1, .frames_good = 1);
  // 7D 7E: the delimiter wins and starts the next frame.
  const Bytes escape_then_delimiter = {0x7E, 0x00, 0x05, 0x88, 0x7D};
  EXPECT_EQ(decode(kAp2, concat({escape_then_delimiter, kAtResponse}), &c),
            std::vector<Bytes>{data_of(kAtResponse)});
  EXPECT_COUNTERS(c, .bad_escape = 1, .frames_good = 1);
  // An escape in the length field.
  const Bytes escaped_length_bad = {0x7E, 0x00, 0x7D, 0x00};
  EXPECT_EQ(decode(kAp2, concat({escaped_length_bad, kAtResponse}), &c),
            std::vector<Bytes>{data_of(kAtResponse)});
  EXPECT_COUNTERS(c, .bad_escape = 1, .frames_good = 1);
}

// Random byte streams, some of them dense in reserved bytes, then a valid frame. AP=2 must return
// that very frame on its last byte whatever came before.
TEST(XbeeDecoder, RandomStreamsThenAValidFrameAp2) {
  std::mt19937 rng(4242);
  std::uint64_t delimiters = 0;
  XbeeDecoder decoder(kAp2);
  std::uint32_t frames_returned = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Bytes junk = random_bytes(rng, rng() % 400, trial % 3);
    for (std::uint8_t b : junk) {
      delimiters += b == 0x7E;
      if (decoder.push(b) == XbeePush::kFrame) {
        ++frames_returned;
        ASSERT_LE(decoder.frame_length(), kXbeeMaxFrameData);
        ASSERT_NE(decoder.frame_data(), nullptr);
      }
    }
    const Bytes data = random_frame_data(rng, trial % 3);
    const Bytes wire = encode(kAp2, data);
    ++delimiters;
    push_all_but_last(decoder, wire);
    ASSERT_EQ(decoder.push(wire.back()), XbeePush::kFrame) << "trial " << trial;
    ++frames_returned;
    ASSERT_EQ(current_frame(decoder), data);
  }
  // Every delimiter started exactly one frame and every frame ended in exactly one counter; one
  // more delimiter ends the frame still in progress, if any.
  decoder.push(0x7E);
  ++delimiters;
  const XbeeDecoderCounters& c = decoder.counters();
  EXPECT_EQ(c.frames_good, frames_returned);
  EXPECT_EQ(std::uint64_t{c.frames_good} + c.bad_checksum + c.oversize + c.empty + c.truncated +
                c.bad_escape + 1,
            delimiters);
}

// AP=1: a false frame can run up to kXbeeMaxUnescapedFrame bytes past the junk, so the last of
// three copies of a frame longer than half that is always returned on its last byte; the first copy
// is returned too except when a false frame's checksum happens to be right (1 in 256).
TEST(XbeeDecoder, RandomStreamsThenAValidFrameAp1) {
  std::mt19937 rng(99);
  XbeeDecoder decoder(kAp1);
  int first_copy_returned = 0;
  constexpr int kTrials = 3000;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Bytes junk = random_bytes(rng, rng() % 400, trial % 3);
    feed(decoder, junk);
    Bytes data = random_bytes(rng, 66 + rng() % 62, 0);
    for (std::uint8_t& b : data) {
      if (b == 0x7E) b = 0x7F;  // so that no false frame can start inside a copy
    }
    const Bytes wire = encode(kAp1, data);
    const std::vector<Bytes> returned = feed(decoder, concat({wire, wire}));
    int copies = 0;
    for (const Bytes& f : returned) copies += f == data;
    first_copy_returned += copies == 2;
    push_all_but_last(decoder, wire);
    ASSERT_EQ(decoder.push(wire.back()), XbeePush::kFrame) << "trial " << trial;
    ASSERT_EQ(current_frame(decoder), data);
  }
  EXPECT_GE(first_copy_returned, kTrials * 99 / 100);
}

// A long random stream never crashes (run under ASan/UBSan in the asan preset) and whatever it
// returns is a checksum-valid frame of an allowed length.
TEST(XbeeDecoder, RandomBytesNeverBreakTheDecoder) {
  for (XbeeApiMode mode : {kAp1, kAp2}) {
    std::mt19937 rng(31337);
    XbeeDecoder decoder(mode);
    for (int i = 0; i < 1'000'000; ++i) {
      const std::uint8_t b = (i / 10000) % 2 == 0 ? random_byte(rng) : kReserved[rng() % 4];
      if (decoder.push(b) == XbeePush::kFrame) {
        ASSERT_GE(decoder.frame_length(), 1u);
        ASSERT_LE(decoder.frame_length(), kXbeeMaxFrameData);
      }
    }
    // 16 copies: more than a false AP=1 frame can cover, so the last one comes out on its last
    // byte.
    Bytes copies;
    for (int k = 0; k < 16; ++k) copies = concat({copies, kAtResponse});
    feed(decoder, Bytes(copies.begin(), copies.end() - 1));
    ASSERT_EQ(decoder.push(copies.back()), XbeePush::kFrame);
    EXPECT_EQ(current_frame(decoder), data_of(kAtResponse));
  }
}

}  // namespace
}  // namespace swarm::fw
