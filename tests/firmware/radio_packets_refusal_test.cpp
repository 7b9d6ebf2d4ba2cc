// radio_packets, bridge -> vehicle: a value out of range is refused, not clamped; and on decode
// every truncation, trailing byte, foreign version or type and unknown enum is refused without
// touching the output.
#include "radio_packets_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

namespace swarm::fw {
namespace {

using namespace packets_test;

// ---- Field extremes: bridge -> vehicle refuses -------------------------------------------------

TEST(RadioPackets, CommandAltitudeRangeIsRefusedNotClamped) {
  CommandPacket p = typical_command();
  EncodeReport r;
  CommandPacket out;
  p.body.altitude_m = max_value(kAltitudeQ);
  ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
  EXPECT_FLOAT_EQ(out.body.altitude_m, max_value(kAltitudeQ));
  p.body.altitude_m = 0;
  ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk);
  EXPECT_EQ(out.body.altitude_m, 0);

  const Real refused[] = {max_value(kAltitudeQ) + quantum(kAltitudeQ), -quantum(kAltitudeQ), kInf,
                          -kInf};
  for (Real v : refused) {
    p.body.altitude_m = v;
    EXPECT_TRUE(enc(p, &r).empty()) << v;
    EXPECT_EQ(r.saturated, 1) << v;
  }
  p.body.altitude_m = kNaN;
  EXPECT_TRUE(enc(p, &r).empty());
  EXPECT_EQ(r.not_finite, 1);
  p.body.altitude_m = 1;
  p.body.kind = static_cast<RadioCommandKind>(kRadioCommandKindCount);
  EXPECT_TRUE(enc(p).empty());
}

TEST(RadioPackets, ChunkValuesOutOfRangeAreRefused) {
  struct Edit {
    std::string name;
    std::function<void(TrajectoryChunkBody&)> apply;
    int saturated;
    int not_finite;
  };
  const Real pos_max = max_value(kPositionQ);
  const Real yaw_max = max_value(kYawQ);
  const std::vector<Edit> accepted = {
      {"pos max", [&](TrajectoryChunkBody& b) { b.points[1].position_m[0] = pos_max; }, 0, 0},
      {"pos min", [&](TrajectoryChunkBody& b) { b.points[1].position_m[2] = -pos_max; }, 0, 0},
      {"yaw max", [&](TrajectoryChunkBody& b) { b.points[0].yaw_rad = yaw_max; }, 0, 0},
      {"yaw min", [&](TrajectoryChunkBody& b) { b.points[2].yaw_rad = -yaw_max; }, 0, 0},
      {"dt max", [](TrajectoryChunkBody& b) { b.points[2].t_s = Real(65.535); }, 0, 0},
      {"t0 at the hour",
       [](TrajectoryChunkBody& b) {
         b.point_count = 1;
         b.points[0].t_s = 3600;
       },
       0, 0},
      {"equal times", [](TrajectoryChunkBody& b) { b.points[1].t_s = 0; }, 0, 0},
  };
  for (const Edit& e : accepted) {
    TrajectoryChunkPacket p = typical_chunk();
    e.apply(p.body);
    EncodeReport r;
    TrajectoryChunkPacket out;
    ASSERT_EQ(dec(enc(p, &r), out), PacketError::kOk) << e.name;
    EXPECT_EQ(r.saturated, 0) << e.name;
  }
  const std::vector<Edit> refused = {
      {"pos beyond",
       [&](TrajectoryChunkBody& b) { b.points[1].position_m[0] = pos_max + quantum(kPositionQ); },
       1, 0},
      {"pos below",
       [&](TrajectoryChunkBody& b) { b.points[0].position_m[1] = -pos_max - quantum(kPositionQ); },
       1, 0},
      {"yaw beyond", [&](TrajectoryChunkBody& b) { b.points[0].yaw_rad = yaw_max + Real(0.001); },
       1, 0},
      {"dt beyond", [](TrajectoryChunkBody& b) { b.points[2].t_s = Real(65.536); }, 1, 0},
      {"time backwards", [](TrajectoryChunkBody& b) { b.points[0].t_s = 1; }, 1, 0},
      {"negative t0", [](TrajectoryChunkBody& b) { b.points[0].t_s = Real(-0.001); }, 1, 0},
      {"beyond the hour",
       [](TrajectoryChunkBody& b) {
         b.point_count = 1;
         b.points[0].t_s = Real(3600.001);
       },
       1, 0},
      {"nan position", [](TrajectoryChunkBody& b) { b.points[2].position_m[1] = kNaN; }, 0, 1},
      {"nan yaw", [](TrajectoryChunkBody& b) { b.points[0].yaw_rad = kNaN; }, 0, 1},
      {"nan time", [](TrajectoryChunkBody& b) { b.points[1].t_s = kNaN; }, 0, 1},
      {"inf position", [](TrajectoryChunkBody& b) { b.points[0].position_m[0] = kInf; }, 1, 0},
  };
  for (const Edit& e : refused) {
    TrajectoryChunkPacket p = typical_chunk();
    e.apply(p.body);
    EncodeReport r;
    EXPECT_TRUE(enc(p, &r).empty()) << e.name;
    EXPECT_EQ(r.saturated, e.saturated) << e.name;
    EXPECT_EQ(r.not_finite, e.not_finite) << e.name;
  }
}

TEST(RadioPackets, ChunkCountsMustBeConsistent) {
  const std::vector<std::pair<std::string, std::function<void(TrajectoryChunkBody&)>>> bad = {
      {"handle 0", [](TrajectoryChunkBody& b) { b.plan_handle = 0; }},
      {"count 0", [](TrajectoryChunkBody& b) { b.chunk_count = 0; }},
      {"index = count", [](TrajectoryChunkBody& b) { b.chunk_index = b.chunk_count; }},
      {"count too big", [](TrajectoryChunkBody& b) { b.chunk_count = kMaxTrajectoryChunks + 1; }},
      {"too many points",
       [](TrajectoryChunkBody& b) { b.point_count = kTrajectoryPointsPerChunk + 1; }},
      {"no points, no start", [](TrajectoryChunkBody& b) { b.point_count = 0; }},
  };
  for (const auto& [name, apply] : bad) {
    TrajectoryChunkPacket p = typical_chunk();
    apply(p.body);
    EXPECT_TRUE(enc(p).empty()) << name;
  }
  TrajectoryChunkPacket p = typical_chunk();
  p.body.chunk_count = kMaxTrajectoryChunks;
  p.body.chunk_index = kMaxTrajectoryChunks - 1;
  TrajectoryChunkPacket out;
  ASSERT_EQ(dec(enc(p), out), PacketError::kOk);
  EXPECT_EQ(out.body.chunk_index, kMaxTrajectoryChunks - 1);
}

// ---- Refusals on decode ------------------------------------------------------------------------

// The decoder of the packet's own type on the bytes; a heartbeat has none, so kWrongType.
PacketError decode_as_own_type(const Bytes& b, RadioPacketType type) {
  PacketError e = PacketError::kWrongType;
  with_packet_of_type(type, [&](auto& p) { e = dec(b, p); });
  return e;
}

TEST(RadioPackets, EveryTruncationIsTooShort) {
  for (const Golden& g : all_packets()) {
    const auto type = static_cast<RadioPacketType>(g.bytes[1]);
    ASSERT_EQ(decode_as_own_type(g.bytes, type), PacketError::kOk) << g.name;
    for (std::size_t n = 0; n < g.bytes.size(); ++n) {
      const Bytes cut(g.bytes.begin(), g.bytes.begin() + static_cast<std::ptrdiff_t>(n));
      EXPECT_EQ(decode_as_own_type(cut, type), PacketError::kTooShort) << g.name << " at " << n;
    }
  }
  TelemetryPacket t;
  EXPECT_EQ(decode(nullptr, 32, t), PacketError::kTooShort);
}

TEST(RadioPackets, TrailingBytesAreTooLong) {
  for (const Golden& g : all_packets()) {
    const auto type = static_cast<RadioPacketType>(g.bytes[1]);
    for (std::size_t extra = 1; extra <= 40; ++extra) {
      Bytes longer = g.bytes;
      longer.insert(longer.end(), extra, std::uint8_t{0});
      EXPECT_EQ(decode_as_own_type(longer, type), PacketError::kTooLong) << g.name << " +" << extra;
    }
  }
}

TEST(RadioPackets, ForeignVersionIsRefused) {
  for (const Golden& g : all_packets()) {
    for (int v : {0, 1, 3, 0x7E, 255}) {
      Bytes b = g.bytes;
      b[0] = static_cast<std::uint8_t>(v);
      EXPECT_EQ(decode_as_own_type(b, static_cast<RadioPacketType>(g.bytes[1])),
                PacketError::kBadVersion)
          << g.name;
      RadioHeader h;
      EXPECT_EQ(peek_header(b.data(), b.size(), h), PacketError::kBadVersion);
    }
  }
}

TEST(RadioPackets, WrongTypeIsRefusedByEveryOtherDecoder) {
  for (const Golden& g : all_packets()) {
    for (int t = 1; t <= 8; ++t) {
      if (t == g.bytes[1]) continue;
      EXPECT_EQ(decode_as_own_type(g.bytes, static_cast<RadioPacketType>(t)),
                PacketError::kWrongType)
          << g.name << " as " << t;
      // Even when too short to be the other type.
      const Bytes header(g.bytes.begin(), g.bytes.begin() + 4);
      EXPECT_EQ(decode_as_own_type(header, static_cast<RadioPacketType>(t)),
                PacketError::kWrongType);
    }
    for (int bad : {0, 9, 0x90, 255}) {
      Bytes b = g.bytes;
      b[1] = static_cast<std::uint8_t>(bad);
      RadioHeader h;
      EXPECT_EQ(peek_header(b.data(), b.size(), h), PacketError::kWrongType);
      ReliableFrame f;
      EXPECT_EQ(decode_reliable(b.data(), b.size(), f), PacketError::kWrongType);
    }
  }
  ReliableFrame f;
  EXPECT_EQ(decode_reliable(kGoldenTelemetry.data(), kGoldenTelemetry.size(), f),
            PacketError::kWrongType);
}

TEST(RadioPackets, PeekHeader) {
  for (const Golden& g : all_packets()) {
    RadioHeader h;
    ASSERT_EQ(peek_header(g.bytes.data(), g.bytes.size(), h), PacketError::kOk);
    EXPECT_EQ(static_cast<std::uint8_t>(h.type), g.bytes[1]);
    EXPECT_EQ(h.vehicle_id, kVehicle);
    EXPECT_EQ(peek_header(g.bytes.data(), 3, h), PacketError::kTooShort);
  }
}

TEST(RadioPackets, VehicleIdZeroIsNeverValid) {
  for (const Golden& g : all_packets()) {
    Bytes b = g.bytes;
    b[2] = 0;
    b[3] = 0;
    EXPECT_EQ(decode_as_own_type(b, static_cast<RadioPacketType>(b[1])), PacketError::kOutOfRange)
        << g.name;
    RadioHeader h;
    EXPECT_EQ(peek_header(b.data(), b.size(), h), PacketError::kOutOfRange);
  }
  TelemetryPacket t = typical_telemetry();
  t.vehicle_id = 0;
  EXPECT_TRUE(enc(t).empty());
  StatusPacket s = typical_status();
  s.vehicle_id = 0;
  EXPECT_TRUE(enc(s).empty());
  CommandPacket c = typical_command();
  c.link.vehicle_id = 0;
  EXPECT_TRUE(enc(c).empty());
  // Id 65535 is an ordinary id.
  t.vehicle_id = 0xFFFF;
  TelemetryPacket out;
  ASSERT_EQ(dec(enc(t), out), PacketError::kOk);
  EXPECT_EQ(out.vehicle_id, 0xFFFF);
}

// Sets one byte of a golden packet and expects the decoder of its type to refuse it.
void expect_out_of_range(const Bytes& golden, std::size_t offset, std::uint8_t value,
                         const std::string& what) {
  Bytes b = golden;
  b[offset] = value;
  EXPECT_EQ(decode_as_own_type(b, static_cast<RadioPacketType>(b[1])), PacketError::kOutOfRange)
      << what;
}

TEST(RadioPackets, UnknownEnumsAndReservedBitsAreOutOfRange) {
  // Telemetry: the mode is the top nibble of byte 7.
  for (int mode = kFlightModeCount; mode < 16; ++mode) {
    expect_out_of_range(kGoldenTelemetry, 7, static_cast<std::uint8_t>(mode << 4), "tel mode");
  }
  for (int mode = kFlightModeCount; mode < 256; mode += 7) {
    expect_out_of_range(kGoldenStatus, 8, static_cast<std::uint8_t>(mode), "status mode");
    expect_out_of_range(kGoldenAck, 13, static_cast<std::uint8_t>(mode), "ack mode");
  }
  // Status flags: bits 2..4 the failsafe's cause (0..6), bits 5..7 its action (0..4).
  expect_out_of_range(kGoldenStatus, 9, static_cast<std::uint8_t>(7u << kStatusCauseShift),
                      "failsafe cause");
  for (unsigned action = 5; action < 8; ++action) {
    expect_out_of_range(kGoldenStatus, 9, static_cast<std::uint8_t>(action << kStatusActionShift),
                        "failsafe action");
  }
  for (int bit = 2; bit < 8; ++bit) {
    expect_out_of_range(kGoldenAck, 12, static_cast<std::uint8_t>(1u << bit), "ack flags");
  }
  for (int kind = kRadioCommandKindCount; kind < 256; kind += 5) {
    expect_out_of_range(kGoldenCommand, 12, static_cast<std::uint8_t>(kind), "command kind");
  }
  for (int reason = kAckReasonCount; reason < 256; reason += 5) {
    expect_out_of_range(kGoldenAck, 14, static_cast<std::uint8_t>(reason), "ack reason");
  }
  // Length prefixes above their maximum.
  expect_out_of_range(kGoldenStatus, 50, kMaxVehicleTypeChars + 1, "name length");
  expect_out_of_range(kGoldenAck, 21, kMaxAckTextChars + 1, "text length");
  expect_out_of_range(kGoldenChunk, 26, kTrajectoryPointsPerChunk + 1, "point count");
  // Characters that are not printable ASCII.
  for (int c : {0x00, 0x09, 0x1F, 0x7F, 0x80, 0xFF}) {
    expect_out_of_range(kGoldenStatus, 55, static_cast<std::uint8_t>(c), "name char");
    expect_out_of_range(kGoldenAck, 23, static_cast<std::uint8_t>(c), "text char");
  }
}

TEST(RadioPackets, VehicleBoundNaNCodesAndBadCountsAreOutOfRange) {
  // Command altitude 0xFFFF is the NaN code: a vehicle never gets NaN.
  Bytes b = kGoldenCommand;
  b[13] = 0xFF;
  b[14] = 0xFF;
  CommandPacket c;
  EXPECT_EQ(dec(b, c), PacketError::kOutOfRange);
  b[13] = 0xFE;  // 65.534 m: the largest altitude
  ASSERT_EQ(dec(b, c), PacketError::kOk);
  EXPECT_FLOAT_EQ(c.body.altitude_m, Real(65.534));

  // Chunk point 1 x (offset 37) and point 2 yaw (offset 53) set to -32768.
  for (std::size_t offset : {std::size_t{27}, std::size_t{37}, std::size_t{53}}) {
    Bytes k = kGoldenChunk;
    k[offset] = 0x00;
    k[offset + 1] = 0x80;
    expect_out_of_range(k, offset + 1, 0x80, "nan code at " + std::to_string(offset));
  }
  // Handle 0, count 0, index >= count, count above the maximum, a start-less empty chunk, a
  // start chunk with a time, times past the hour.
  {
    Bytes k = kGoldenChunk;
    k[12] = 0;
    k[13] = 0;
    TrajectoryChunkPacket out;
    EXPECT_EQ(dec(k, out), PacketError::kOutOfRange) << "handle 0";
  }
  expect_out_of_range(kGoldenChunk, 16, 0x00, "count 0");
  expect_out_of_range(kGoldenChunk, 14, 0x02, "index = count");
  {
    Bytes k = kGoldenChunk;
    k[16] = 0x01;  // count 4097
    k[17] = 0x10;
    TrajectoryChunkPacket out;
    EXPECT_EQ(dec(k, out), PacketError::kOutOfRange) << "count 4097";
    k[16] = 0x00;  // count 4096
    EXPECT_EQ(dec(k, out), PacketError::kOk);
  }
  {
    Bytes k = kGoldenStartChunk;
    k[18] = k[19] = k[20] = k[21] = 0;  // start step 0 and no points
    TrajectoryChunkPacket out;
    EXPECT_EQ(dec(k, out), PacketError::kOutOfRange) << "empty load";
    expect_out_of_range(kGoldenStartChunk, 22, 0x01, "t0 without points");
  }
  {
    // t0 = 3600000 ms is the last valid time; the second point 500 ms later is past the hour.
    Bytes k = kGoldenChunk;
    k[22] = 0x80;
    k[23] = 0xEE;
    k[24] = 0x36;
    k[25] = 0x00;
    TrajectoryChunkPacket out;
    EXPECT_EQ(dec(k, out), PacketError::kOutOfRange) << "past the hour";
    k[26] = 1;  // one point at exactly the hour
    k.erase(k.begin() + 27 + 8, k.end() - kMacBytes);
    ASSERT_EQ(dec(k, out), PacketError::kOk);
    EXPECT_FLOAT_EQ(out.body.points[0].t_s, 3600);
    k[22] = 0x81;
    EXPECT_EQ(dec(k, out), PacketError::kOutOfRange) << "t0 past the hour";
  }
}

TEST(RadioPackets, DecodeLeavesTheOutputUntouchedOnError) {
  TelemetryPacket t;
  t.vehicle_id = 999;
  Bytes b = kGoldenTelemetry;
  b[7] = 0xF0;
  EXPECT_EQ(dec(b, t), PacketError::kOutOfRange);
  EXPECT_EQ(t.vehicle_id, 999);

  StatusPacket s;
  s.control_steps = 999;
  b = kGoldenStatus;
  b.back() = 0x01;  // last name char
  EXPECT_EQ(dec(b, s), PacketError::kOutOfRange);
  EXPECT_EQ(s.control_steps, 999u);

  TrajectoryChunkPacket k;
  k.body.plan_handle = 999;
  k.mac.length = 5;
  b = kGoldenChunk;
  b[54] = 0x80;  // the last point's yaw becomes the NaN code
  b[53] = 0x00;
  EXPECT_EQ(dec(b, k), PacketError::kOutOfRange);
  EXPECT_EQ(k.body.plan_handle, 999);
  EXPECT_EQ(k.mac.length, 5u);

  CommandAckPacket a;
  a.link.sequence = 999;
  b = kGoldenAck;
  b.pop_back();
  EXPECT_EQ(dec(b, a), PacketError::kTooShort);
  EXPECT_EQ(a.link.sequence, 999u);
}

TEST(RadioPackets, EncodeHonoursCapacity) {
  std::uint8_t out[128];
  for (const Golden& g : all_packets()) {
    std::memset(out, 0xEE, sizeof out);
    const std::size_t n = g.bytes.size();
    std::size_t got = 0;
    const bool typed = with_packet_of_type(static_cast<RadioPacketType>(g.bytes[1]), [&](auto& p) {
      ASSERT_EQ(dec(g.bytes, p), PacketError::kOk);
      EXPECT_EQ(encode(p, out, n - 1), 0u);
      EXPECT_EQ(encode(p, nullptr, 128), 0u);
      got = encode(p, out, n);
    });
    EXPECT_TRUE(typed) << "a golden packet of a type without a packet struct: " << g.name;
    EXPECT_EQ(got, n) << g.name;
    EXPECT_EQ(Bytes(out, out + n), g.bytes) << g.name;
    EXPECT_EQ(out[n], 0xEE) << g.name;  // nothing written past the packet
  }
}

}  // namespace
}  // namespace swarm::fw
