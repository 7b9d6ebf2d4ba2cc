// McapReader on damaged copies of McapWriter's files: every truncation length of a small file, every
// single-bit flip of it, flips in an unclosed file. Bad input must end in a McapReadError naming
// the file, never in a crash, another exception or a huge allocation (run this under
// -fsanitize=address,undefined too).
#include "mcap_reader_test_support.hpp"

namespace swarm::mcap::test {
namespace {

TEST_F(McapReaderTest, EveryTruncationLength) {
  const std::string full = path("full.mcap");
  const Sample sample = small_file(full);
  const Bytes bytes = read_bytes(full);
  const std::size_t header_end = 8 + 9 + 4 + 4 + std::string("mav-swarm").size();
  const std::string file = path("prefix.mcap");
  write_bytes(file, bytes);
  std::size_t previous = sample.messages.size(), partial = 0;
  for (std::size_t n = bytes.size() + 1; n-- > 0;) {  // from the whole file down to 0 bytes
    ASSERT_EQ(::truncate(file.c_str(), static_cast<off_t>(n)), 0) << std::strerror(errno);
    try {
      const Result r = read_all(file);
      EXPECT_GE(n, header_end) << n;
      EXPECT_EQ(r.truncated, n < bytes.size()) << n;
      EXPECT_EQ(r.truncated, !r.warning.empty()) << n;
      EXPECT_TRUE(is_prefix(r.messages, sample.messages)) << n;
      EXPECT_LE(r.messages.size(), previous) << n;
      if (n == bytes.size()) {
        EXPECT_EQ(r.messages, sample.messages);
      }
      EXPECT_EQ(r.message_count, r.messages.size()) << n;
      previous = r.messages.size();
      if (!r.messages.empty() && r.messages.size() < sample.messages.size()) ++partial;
      if (r.truncated) {
        EXPECT_TRUE(contains(r.warning, file + ": truncated at byte " + std::to_string(n)))
            << r.warning;
      }
    } catch (const McapReadError& e) {
      const std::string what = e.what();
      EXPECT_LT(n, header_end) << n << ": " << what;
      EXPECT_EQ(what.rfind(file + ": ", 0), 0U) << what;
      EXPECT_TRUE(contains(what, "truncated") || contains(what, "magic")) << n << ": " << what;
    }
    if (n < bytes.size()) {  // not allowed: every cut is an error naming it
      try {
        (void)read_all(file, McapReadOptions{false, true});
        ADD_FAILURE() << n << ": no error without allow_truncated";
      } catch (const McapReadError& e) {
        const std::string what = e.what();
        EXPECT_TRUE(contains(what, "truncated") || contains(what, "magic")) << n << ": " << what;
      }
    }
  }
  EXPECT_EQ(previous, 0U);
  EXPECT_GT(partial, 0U);  // some cuts keep some of the chunks
}

// Every bit of a closed file, flipped alone: the magic, the CRCs (chunks, data section, summary)
// and the structure checks between them find each one.
TEST_F(McapReaderTest, EverySingleBitFlipIsFound) {
  const std::string full = path("full.mcap");
  const Sample sample = small_file(full);
  const Bytes bytes = read_bytes(full);
  const std::string file = path("flipped.mcap");
  write_bytes(file, bytes);
  std::size_t found = 0, unchecked_errors = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      patch_byte(file, i, static_cast<std::uint8_t>(bytes[i] ^ (1U << bit)));
      try {
        const Result r = read_all(file);
        // Allowed only with the right data; but every byte of this file is checked.
        EXPECT_EQ(r.messages, sample.messages) << "byte " << i << " bit " << bit;
        ADD_FAILURE() << "flip at byte " << i << " bit " << bit << " not found";
      } catch (const McapReadError& e) {
        ++found;
        EXPECT_EQ(std::string(e.what()).rfind(file + ": ", 0), 0U) << e.what();
      }
      // Without CRC checks: anything but a crash or another exception.
      try {
        (void)read_all(file, McapReadOptions{true, false});
      } catch (const McapReadError&) {
        ++unchecked_errors;
      }
    }
    patch_byte(file, i, bytes[i]);
  }
  EXPECT_EQ(found, bytes.size() * 8);
  EXPECT_GT(unchecked_errors, 0U);
}

TEST_F(McapReaderTest, BitFlipsInAnUnclosedFileNeverCrash) {
  const std::string file = path("open.mcap");
  SampleWriter w(file, 1500);
  w.write(40);
  w.writer.flush();
  const Bytes bytes = read_bytes(file);
  w.writer.close();
  const std::string flipped = path("flipped.mcap");
  write_bytes(flipped, bytes);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (int bit = 0; bit < 8; bit += 3) {
      patch_byte(flipped, i, static_cast<std::uint8_t>(bytes[i] ^ (1U << bit)));
      for (const bool crcs : {true, false}) {
        try {
          (void)read_all(flipped, McapReadOptions{true, crcs});
        } catch (const McapReadError& e) {
          EXPECT_EQ(std::string(e.what()).rfind(flipped + ": ", 0), 0U) << e.what();
        }
      }
    }
    patch_byte(flipped, i, bytes[i]);
  }
}

TEST_F(McapReaderTest, PayloadBitFlipInChunkIsACrcError) {
  const std::string file = path("payload.mcap");
  const std::uint8_t marker[] = {0xDE, 0xAD, 0xBE, 0xEF, 0x42, 0x42, 0x42, 0x42};
  {
    McapWriter w(file);
    const std::uint16_t c = w.add_channel(0, "/raw", "cdr");
    w.write(c, 1, 10, 10, marker, sizeof marker);
    w.close();
  }
  Bytes b = read_bytes(file);
  const auto at = std::search(b.begin(), b.end(), std::begin(marker), std::end(marker));
  ASSERT_NE(at, b.end());
  const std::size_t offset = static_cast<std::size_t>(at - b.begin());
  b[offset + 3] ^= 0x10;
  expect_error(b, {"chunk at byte 34 fails its CRC (stored 0x", ", computed 0x"});
  EXPECT_EQ(read_all(path("crafted.mcap"), McapReadOptions{true, false}).messages.at(0).data[3],
            0xEF ^ 0x10);
}

}  // namespace
}  // namespace swarm::mcap::test
