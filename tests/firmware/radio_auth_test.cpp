// radio_auth: SipHash-2-4 against the published reference vectors, the exact byte layout of a
// command tag, sensitivity of the tag to every input bit, and the key parser's refusals. Expected
// values come from the SipHash paper and its reference code, not from this implementation.
#include "swarm/firmware/radio_auth.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

namespace swarm::fw {
namespace {

// Key 00 01 .. 0f, as in the paper's appendix and the reference code's test.
MacKey reference_key() {
  MacKey k;
  for (int i = 0; i < kMacKeyBytes; ++i) k.bytes[i] = static_cast<std::uint8_t>(i);
  return k;
}

std::uint64_t le64(const std::uint8_t b[8]) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | b[i];
  return v;
}

// vectors_sip64 from the SipHash reference implementation (veorq/SipHash, vectors.h): entry i is
// SipHash-2-4 with the reference key of the message 00 01 .. (i-1), output bytes little-endian.
// Copied from two independent public copies of that table, which agree byte for byte.
constexpr std::uint8_t kReferenceVectors[64][8] = {
    {0x31, 0x0e, 0x0e, 0xdd, 0x47, 0xdb, 0x6f, 0x72},
    {0xfd, 0x67, 0xdc, 0x93, 0xc5, 0x39, 0xf8, 0x74},
    {0x5a, 0x4f, 0xa9, 0xd9, 0x09, 0x80, 0x6c, 0x0d},
    {0x2d, 0x7e, 0xfb, 0xd7, 0x96, 0x66, 0x67, 0x85},
    {0xb7, 0x87, 0x71, 0x27, 0xe0, 0x94, 0x27, 0xcf},
    {0x8d, 0xa6, 0x99, 0xcd, 0x64, 0x55, 0x76, 0x18},
    {0xce, 0xe3, 0xfe, 0x58, 0x6e, 0x46, 0xc9, 0xcb},
    {0x37, 0xd1, 0x01, 0x8b, 0xf5, 0x00, 0x02, 0xab},
    {0x62, 0x24, 0x93, 0x9a, 0x79, 0xf5, 0xf5, 0x93},
    {0xb0, 0xe4, 0xa9, 0x0b, 0xdf, 0x82, 0x00, 0x9e},
    {0xf3, 0xb9, 0xdd, 0x94, 0xc5, 0xbb, 0x5d, 0x7a},
    {0xa7, 0xad, 0x6b, 0x22, 0x46, 0x2f, 0xb3, 0xf4},
    {0xfb, 0xe5, 0x0e, 0x86, 0xbc, 0x8f, 0x1e, 0x75},
    {0x90, 0x3d, 0x84, 0xc0, 0x27, 0x56, 0xea, 0x14},
    {0xee, 0xf2, 0x7a, 0x8e, 0x90, 0xca, 0x23, 0xf7},
    {0xe5, 0x45, 0xbe, 0x49, 0x61, 0xca, 0x29, 0xa1},
    {0xdb, 0x9b, 0xc2, 0x57, 0x7f, 0xcc, 0x2a, 0x3f},
    {0x94, 0x47, 0xbe, 0x2c, 0xf5, 0xe9, 0x9a, 0x69},
    {0x9c, 0xd3, 0x8d, 0x96, 0xf0, 0xb3, 0xc1, 0x4b},
    {0xbd, 0x61, 0x79, 0xa7, 0x1d, 0xc9, 0x6d, 0xbb},
    {0x98, 0xee, 0xa2, 0x1a, 0xf2, 0x5c, 0xd6, 0xbe},
    {0xc7, 0x67, 0x3b, 0x2e, 0xb0, 0xcb, 0xf2, 0xd0},
    {0x88, 0x3e, 0xa3, 0xe3, 0x95, 0x67, 0x53, 0x93},
    {0xc8, 0xce, 0x5c, 0xcd, 0x8c, 0x03, 0x0c, 0xa8},
    {0x94, 0xaf, 0x49, 0xf6, 0xc6, 0x50, 0xad, 0xb8},
    {0xea, 0xb8, 0x85, 0x8a, 0xde, 0x92, 0xe1, 0xbc},
    {0xf3, 0x15, 0xbb, 0x5b, 0xb8, 0x35, 0xd8, 0x17},
    {0xad, 0xcf, 0x6b, 0x07, 0x63, 0x61, 0x2e, 0x2f},
    {0xa5, 0xc9, 0x1d, 0xa7, 0xac, 0xaa, 0x4d, 0xde},
    {0x71, 0x65, 0x95, 0x87, 0x66, 0x50, 0xa2, 0xa6},
    {0x28, 0xef, 0x49, 0x5c, 0x53, 0xa3, 0x87, 0xad},
    {0x42, 0xc3, 0x41, 0xd8, 0xfa, 0x92, 0xd8, 0x32},
    {0xce, 0x7c, 0xf2, 0x72, 0x2f, 0x51, 0x27, 0x71},
    {0xe3, 0x78, 0x59, 0xf9, 0x46, 0x23, 0xf3, 0xa7},
    {0x38, 0x12, 0x05, 0xbb, 0x1a, 0xb0, 0xe0, 0x12},
    {0xae, 0x97, 0xa1, 0x0f, 0xd4, 0x34, 0xe0, 0x15},
    {0xb4, 0xa3, 0x15, 0x08, 0xbe, 0xff, 0x4d, 0x31},
    {0x81, 0x39, 0x62, 0x29, 0xf0, 0x90, 0x79, 0x02},
    {0x4d, 0x0c, 0xf4, 0x9e, 0xe5, 0xd4, 0xdc, 0xca},
    {0x5c, 0x73, 0x33, 0x6a, 0x76, 0xd8, 0xbf, 0x9a},
    {0xd0, 0xa7, 0x04, 0x53, 0x6b, 0xa9, 0x3e, 0x0e},
    {0x92, 0x59, 0x58, 0xfc, 0xd6, 0x42, 0x0c, 0xad},
    {0xa9, 0x15, 0xc2, 0x9b, 0xc8, 0x06, 0x73, 0x18},
    {0x95, 0x2b, 0x79, 0xf3, 0xbc, 0x0a, 0xa6, 0xd4},
    {0xf2, 0x1d, 0xf2, 0xe4, 0x1d, 0x45, 0x35, 0xf9},
    {0x87, 0x57, 0x75, 0x19, 0x04, 0x8f, 0x53, 0xa9},
    {0x10, 0xa5, 0x6c, 0xf5, 0xdf, 0xcd, 0x9a, 0xdb},
    {0xeb, 0x75, 0x09, 0x5c, 0xcd, 0x98, 0x6c, 0xd0},
    {0x51, 0xa9, 0xcb, 0x9e, 0xcb, 0xa3, 0x12, 0xe6},
    {0x96, 0xaf, 0xad, 0xfc, 0x2c, 0xe6, 0x66, 0xc7},
    {0x72, 0xfe, 0x52, 0x97, 0x5a, 0x43, 0x64, 0xee},
    {0x5a, 0x16, 0x45, 0xb2, 0x76, 0xd5, 0x92, 0xa1},
    {0xb2, 0x74, 0xcb, 0x8e, 0xbf, 0x87, 0x87, 0x0a},
    {0x6f, 0x9b, 0xb4, 0x20, 0x3d, 0xe7, 0xb3, 0x81},
    {0xea, 0xec, 0xb2, 0xa3, 0x0b, 0x22, 0xa8, 0x7f},
    {0x99, 0x24, 0xa4, 0x3c, 0xc1, 0x31, 0x57, 0x24},
    {0xbd, 0x83, 0x8d, 0x3a, 0xaf, 0xbf, 0x8d, 0xb7},
    {0x0b, 0x1a, 0x2a, 0x32, 0x65, 0xd5, 0x1a, 0xea},
    {0x13, 0x50, 0x79, 0xa3, 0x23, 0x1c, 0xe6, 0x60},
    {0x93, 0x2b, 0x28, 0x46, 0xe4, 0xd7, 0x06, 0x66},
    {0xe1, 0x91, 0x5f, 0x5c, 0xb1, 0xec, 0xa4, 0x6c},
    {0xf3, 0x25, 0x96, 0x5c, 0xa1, 0x6d, 0x62, 0x9f},
    {0x57, 0x5f, 0xf2, 0x8e, 0x60, 0x38, 0x1b, 0xe5},
    {0x72, 0x45, 0x06, 0xeb, 0x4c, 0x32, 0x8a, 0x95},
};

TEST(SipHash24, PaperAppendixExample) {
  // Appendix A: 15-byte message 00 .. 0e.
  std::uint8_t msg[15];
  for (int i = 0; i < 15; ++i) msg[i] = static_cast<std::uint8_t>(i);
  EXPECT_EQ(siphash24(reference_key(), msg, sizeof msg), 0xa129ca6149be45e5ULL);
}

TEST(SipHash24, ReferenceVectorsForEveryLengthUpTo63) {
  std::uint8_t msg[64];
  for (int i = 0; i < 64; ++i) msg[i] = static_cast<std::uint8_t>(i);
  for (int len = 0; len < 64; ++len) {
    EXPECT_EQ(siphash24(reference_key(), msg, static_cast<std::size_t>(len)),
              le64(kReferenceVectors[len]))
        << "message length " << len;
  }
}

TEST(SipHash24, IncrementalUpdatesInAnySplitMatchTheVectors) {
  std::uint8_t msg[64];
  for (int i = 0; i < 64; ++i) msg[i] = static_cast<std::uint8_t>(i);
  for (int len = 0; len < 64; ++len) {
    const std::uint64_t want = le64(kReferenceVectors[len]);
    for (int cut = 0; cut <= len; ++cut) {
      SipHash24 h(reference_key());
      h.update(msg, static_cast<std::size_t>(cut));
      h.update(msg + cut, static_cast<std::size_t>(len - cut));
      EXPECT_EQ(h.finish(), want) << "length " << len << " split at " << cut;
    }
    SipHash24 bytewise(reference_key());
    for (int i = 0; i < len; ++i) bytewise.update(msg + i, 1);
    EXPECT_EQ(bytewise.finish(), want) << "length " << len << " fed byte by byte";
  }
}

TEST(SipHash24, LengthIsPartOfTheHash) {
  // Trailing zero bytes would vanish if only the padded words were hashed.
  const std::uint8_t zeros[9] = {};
  const std::uint64_t a = siphash24(reference_key(), zeros, 7);
  const std::uint64_t b = siphash24(reference_key(), zeros, 8);
  const std::uint64_t c = siphash24(reference_key(), zeros, 9);
  EXPECT_NE(a, b);
  EXPECT_NE(b, c);
}

// The tag of a command, built by hand from the documented layout:
// domain | vehicle id LE16 | session LE32 | sequence LE32 | payload, SipHash output little-endian.
TEST(CommandTag, IsSipHashOfTheDocumentedLayout) {
  const std::uint8_t payload[5] = {0xde, 0xad, 0xbe, 0xef, 0x42};
  std::uint8_t msg[11 + 5] = {0x01,                     // kCommand
                              0x34, 0x12,               // vehicle 0x1234
                              0x78, 0x56, 0x34, 0x12,   // session 0x12345678
                              0x04, 0x03, 0x02, 0x01};  // sequence 0x01020304
  std::memcpy(msg + 11, payload, sizeof payload);
  const std::uint64_t want = siphash24(reference_key(), msg, sizeof msg);
  const MacTag tag = compute_tag(reference_key(), MacDomain::kCommand, 0x1234, 0x12345678u,
                                 0x01020304u, payload, sizeof payload);
  std::uint8_t want_bytes[kMacBytes];
  for (int i = 0; i < kMacBytes; ++i) want_bytes[i] = static_cast<std::uint8_t>(want >> (8 * i));
  EXPECT_EQ(std::memcmp(tag.bytes, want_bytes, kMacBytes), 0);

  msg[0] = 0x02;  // kAck
  EXPECT_EQ(le64(compute_tag(reference_key(), MacDomain::kAck, 0x1234, 0x12345678u, 0x01020304u,
                             payload, sizeof payload)
                     .bytes),
            siphash24(reference_key(), msg, sizeof msg));
}

struct TagInput {
  MacKey key = reference_key();
  MacDomain domain = MacDomain::kCommand;
  std::uint16_t vehicle = 0x0102;
  std::uint32_t session = 0xa5a5a5a5u;
  std::uint32_t sequence = 0x0000beefu;
  std::uint8_t payload[88] = {};  // room for one byte more than a full command
  std::size_t length = 84;

  MacTag tag() const {
    return compute_tag(key, domain, vehicle, session, sequence, payload, length);
  }
};

TEST(CommandTag, ChangesWithEveryBitOfEveryInput) {
  TagInput base;
  for (std::size_t i = 0; i < base.length; ++i) base.payload[i] = static_cast<std::uint8_t>(3 * i);
  const MacTag ref = base.tag();
  int checked = 0;
  for (int b = 0; b < 16; ++b) {
    TagInput t = base;
    t.vehicle = static_cast<std::uint16_t>(t.vehicle ^ (1u << b));
    EXPECT_FALSE(tags_equal(t.tag(), ref)) << "vehicle bit " << b;
    ++checked;
  }
  for (int b = 0; b < 32; ++b) {
    TagInput t = base;
    t.session ^= 1u << b;
    EXPECT_FALSE(tags_equal(t.tag(), ref)) << "session bit " << b;
    TagInput u = base;
    u.sequence ^= 1u << b;
    EXPECT_FALSE(tags_equal(u.tag(), ref)) << "sequence bit " << b;
    checked += 2;
  }
  for (std::size_t i = 0; i < base.length; ++i) {
    for (int b = 0; b < 8; ++b) {
      TagInput t = base;
      t.payload[i] = static_cast<std::uint8_t>(t.payload[i] ^ (1u << b));
      EXPECT_FALSE(tags_equal(t.tag(), ref)) << "payload byte " << i << " bit " << b;
      ++checked;
    }
  }
  for (int i = 0; i < kMacKeyBytes; ++i) {
    for (int b = 0; b < 8; ++b) {
      TagInput t = base;
      t.key.bytes[i] = static_cast<std::uint8_t>(t.key.bytes[i] ^ (1u << b));
      EXPECT_FALSE(tags_equal(t.tag(), ref)) << "key byte " << i << " bit " << b;
      ++checked;
    }
  }
  {
    TagInput t = base;
    t.domain = MacDomain::kAck;
    EXPECT_FALSE(tags_equal(t.tag(), ref)) << "domain";
    TagInput shorter = base;
    shorter.length = base.length - 1;
    EXPECT_FALSE(tags_equal(shorter.tag(), ref)) << "payload length";
    TagInput longer = base;
    longer.length = base.length + 1;  // the extra byte is 0
    EXPECT_FALSE(tags_equal(longer.tag(), ref)) << "payload with a zero byte appended";
    checked += 3;
  }
  EXPECT_EQ(checked, 16 + 64 + 84 * 8 + 128 + 3);
}

TEST(CommandTag, EmptyPayloadMayBeNull) {
  const std::uint8_t none[1] = {0};
  EXPECT_TRUE(tags_equal(compute_tag(reference_key(), MacDomain::kAck, 1, 2, 3, nullptr, 0),
                         compute_tag(reference_key(), MacDomain::kAck, 1, 2, 3, none, 0)));
}

TEST(CommandTag, CompareAndVerify) {
  TagInput in;
  const MacTag good = in.tag();
  EXPECT_TRUE(tags_equal(good, good));
  EXPECT_TRUE(verify_tag(in.key, in.domain, in.vehicle, in.session, in.sequence, in.payload,
                         in.length, good));
  for (int i = 0; i < kMacBytes; ++i) {
    MacTag bad = good;
    bad.bytes[i] = static_cast<std::uint8_t>(bad.bytes[i] ^ 0x80);
    EXPECT_FALSE(tags_equal(good, bad)) << "byte " << i;
    EXPECT_FALSE(verify_tag(in.key, in.domain, in.vehicle, in.session, in.sequence, in.payload,
                            in.length, bad))
        << "byte " << i;
  }
}

bool parse(const char* text, MacKey& out) { return parse_mac_key(text, std::strlen(text), out); }

TEST(ParseMacKey, ReadsThePaperKeyInEitherCase) {
  MacKey k;
  ASSERT_TRUE(parse("000102030405060708090a0b0c0d0e0f", k));
  EXPECT_EQ(std::memcmp(k.bytes, reference_key().bytes, kMacKeyBytes), 0);
  MacKey upper;
  ASSERT_TRUE(parse("000102030405060708090A0B0C0D0E0F", upper));
  EXPECT_EQ(std::memcmp(upper.bytes, reference_key().bytes, kMacKeyBytes), 0);
  MacKey mixed;
  ASSERT_TRUE(parse("fFeEdDcCbBaA99887766554433221100", mixed));
  EXPECT_EQ(mixed.bytes[0], 0xff);
  EXPECT_EQ(mixed.bytes[5], 0xaa);
  EXPECT_EQ(mixed.bytes[15], 0x00);
}

TEST(ParseMacKey, RefusesBadInputAndLeavesTheKeyAlone) {
  const MacKey before = reference_key();
  const char* bad[] = {
      "",
      "000102030405060708090a0b0c0d0e0",    // 31 digits
      "000102030405060708090a0b0c0d0e0f0",  // 33 digits
      "0x0102030405060708090a0b0c0d0e0f",   // prefix
      "000102030405060708090a0b0c0d0e0g",   // not hex
      "00010203040506070809 a0b0c0d0e0f",   // space
      "000102030405060708090a0b0c0d0e-f",
      "00000000000000000000000000000000",  // the unfilled template
  };
  for (const char* text : bad) {
    MacKey k = before;
    EXPECT_FALSE(parse(text, k)) << '"' << text << '"';
    EXPECT_EQ(std::memcmp(k.bytes, before.bytes, kMacKeyBytes), 0) << '"' << text << '"';
  }
  MacKey k = before;
  EXPECT_FALSE(parse_mac_key(nullptr, 32, k));
  // Length is what the caller says, not where a NUL is: a YAML string may hold one.
  const char with_nul[33] = "000102030405060708090a0b0c0d0e0f";
  EXPECT_FALSE(parse_mac_key(with_nul, 33, k));
  char embedded[33];
  std::memcpy(embedded, with_nul, 33);
  embedded[7] = '\0';
  EXPECT_FALSE(parse_mac_key(embedded, 32, k));
  EXPECT_EQ(std::memcmp(k.bytes, before.bytes, kMacKeyBytes), 0);
}

TEST(ParseMacKey, EveryNonHexCharacterAtEveryPositionIsRefused) {
  char text[kMacKeyHexDigits];
  for (int pos = 0; pos < kMacKeyHexDigits; ++pos) {
    for (int c = 0; c < 256; ++c) {
      const char ch = static_cast<char>(c);
      const bool hex =
          (ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f') || (ch >= 'A' && ch <= 'F');
      if (hex) continue;
      std::memset(text, '1', sizeof text);
      text[pos] = ch;
      MacKey k;
      EXPECT_FALSE(parse_mac_key(text, sizeof text, k)) << "char " << c << " at " << pos;
    }
  }
}

}  // namespace
}  // namespace swarm::fw
