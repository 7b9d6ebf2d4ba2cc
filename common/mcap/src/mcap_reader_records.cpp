// The records of the data section: Schema, Channel and Message, alone or inside a Chunk.
#include "mcap_reader_impl.hpp"

namespace swarm::mcap {

using namespace detail;

void McapReader::Impl::add_schema(Fields f, std::uint64_t offset) {
  McapSchema s;
  s.id = f.u16("id");
  s.name = f.str("name");
  s.encoding = f.str("encoding");
  s.data = f.str("data");
  if (s.id == 0) return;  // invalid, to be ignored (spec)
  const auto [it, inserted] = schemas.emplace(s.id, s);
  if (!inserted && it->second != s) {
    error_at(offset, "Schema record at byte " + num(offset) + " (schema id " + num(s.id) + ", " +
                         quoted(s.name) + ") differs from an earlier Schema record with that id");
  }
}

void McapReader::Impl::add_channel(Fields f, std::uint64_t offset) {
  McapChannel c;
  c.id = f.u16("id");
  c.schema_id = f.u16("schema_id");
  c.topic = f.str("topic");
  c.message_encoding = f.str("message_encoding");
  c.metadata = f.string_map("metadata");
  if (c.schema_id != 0 && schemas.count(c.schema_id) == 0) {
    error_at(offset, "Channel record at byte " + num(offset) + " (channel id " + num(c.id) +
                         ", topic " + quoted(c.topic) + ") refers to schema id " +
                         num(c.schema_id) + ", which no earlier Schema record defines");
  }
  const auto [it, inserted] = channels.emplace(c.id, c);
  if (!inserted && it->second != c) {
    error_at(offset, "Channel record at byte " + num(offset) + " (channel id " + num(c.id) +
                         ", topic " + quoted(c.topic) +
                         ") differs from an earlier Channel record with that id");
  }
}

void McapReader::Impl::deliver(Fields f, std::uint64_t offset,
                               const std::function<void(const McapMessage&)>& on_message) {
  message.channel_id = f.u16("channel_id");
  message.sequence = f.u32("sequence");
  message.log_time_ns = f.u64("log_time");
  message.publish_time_ns = f.u64("publish_time");
  if (channels.count(message.channel_id) == 0) {
    error_at(offset, "Message record at byte " + num(offset) + " refers to channel id " +
                         num(message.channel_id) + ", which no earlier Channel record defines");
  }
  message.data.assign(f.rest(), f.rest() + f.left());
  ++message_count;
  if (on_message) on_message(message);
}

void McapReader::Impl::read_record(std::uint64_t offset, const RecordHead& head,
                                   std::uint32_t crc_before, Sections& sections,
                                   const std::function<void(const McapMessage&)>& on_message) {
  const std::uint8_t op = head.op;
  const std::uint64_t length = head.length;
  switch (op) {
    case kHeader:
      error_at(offset, "a second Header record at byte " + num(offset));
    case kChunk:
    case kMessage:
      if (sections.in_summary) {
        error_at(offset, record_at(op, offset) +
                             " comes after the Data End record (in the summary section)");
      }
      if (op == kChunk) {
        read_chunk(offset, length, on_message);
      } else {
        load(body, length, op, offset);
        deliver(Fields(path, op, offset, body.data(), body.size()), offset, on_message);
      }
      break;
    case kSchema:
    case kChannel:
      load(body, length, op, offset);
      if (op == kSchema) {
        add_schema(Fields(path, op, offset, body.data(), body.size()), offset);
      } else {
        add_channel(Fields(path, op, offset, body.data(), body.size()), offset);
      }
      break;
    case kDataEnd:
      read_data_end(offset, length, crc_before, sections);
      break;
    case kStatistics:
      check_statistics(offset, length, sections.in_summary);
      break;
    case kSummaryOffset:
      if (sections.in_summary && sections.first_summary_offset == 0)
        sections.first_summary_offset = offset;
      src->skip(length);
      break;
    default:
      src->skip(length);
      break;  // unknown, or of no use here: skipped
  }
}

void McapReader::Impl::read_chunk(std::uint64_t offset, std::uint64_t length,
                                  const std::function<void(const McapMessage&)>& on_message) {
  const auto too_short = [&](const char* field) {
    error_at(offset, "Chunk record at byte " + num(offset) + ": field '" + field +
                         "' runs past the end of the record (byte " +
                         num(offset + kRecordHead + length) + ")");
  };
  constexpr std::uint64_t kFixed =
      8 + 8 + 8 + 4 + 4;  // times, uncompressed size and crc, compression length
  if (length < kFixed)
    too_short(length < 24 ? "uncompressed_size" : length < 28 ? "uncompressed_crc" : "compression");
  std::array<std::uint8_t, kFixed> fixed{};
  src->read(fixed.data(), fixed.size());
  const std::uint64_t uncompressed_size = le(fixed.data() + 16, 8);
  const auto stored_crc = static_cast<std::uint32_t>(le(fixed.data() + 24, 4));
  const std::uint64_t compression_length = le(fixed.data() + 28, 4);
  std::uint64_t left = length - kFixed;
  if (compression_length > left) too_short("compression");
  std::string compression(static_cast<std::size_t>(compression_length), '\0');
  src->read(reinterpret_cast<std::uint8_t*>(compression.data()), compression_length);
  left -= compression_length;
  if (left < 8) too_short("records");
  std::array<std::uint8_t, 8> records_head{};
  src->read(records_head.data(), records_head.size());
  left -= 8;
  const std::uint64_t records_length = le(records_head.data(), 8);
  if (records_length > left) too_short("records");
  if (!compression.empty()) {
    error("chunk at byte " + num(offset) + " is compressed with " + quoted(compression) +
              ", which this reader does not support (it reads uncompressed chunks only)",
          Kind::kUnsupported, offset);
  }
  if (uncompressed_size != records_length) {
    error_at(offset, "chunk at byte " + num(offset) +
                         " is not compressed, but its uncompressed_size (" +
                         num(uncompressed_size) + ") differs from the length of its records (" +
                         num(records_length) + ")");
  }
  const std::uint64_t records_offset = src->pos();
  load(chunk, records_length, kChunk, offset);
  src->skip(left - records_length);  // fields added to Chunk records after this reader was written

  if (options.check_crcs && stored_crc != 0) {
    const std::uint32_t computed = crc32_update(0, chunk.data(), chunk.size());
    if (computed != stored_crc) {
      error_at(offset, "chunk at byte " + num(offset) + " fails its CRC (stored " +
                           hex(stored_crc, 8) + ", computed " + hex(computed, 8) + ")");
    }
  }

  read_chunk_records(offset, records_offset, on_message);
}

// The chunk's records, loaded into `chunk` from `records_offset` in the file: each must lie
// within it, and none may be of the kinds that only stand at the top level.
void McapReader::Impl::read_chunk_records(
    std::uint64_t offset, std::uint64_t records_offset,
    const std::function<void(const McapMessage&)>& on_message) {
  std::size_t rel = 0;
  while (rel < chunk.size()) {
    const std::uint64_t at = records_offset + rel;
    const std::size_t avail = chunk.size() - rel;
    if (avail < kRecordHead) {
      error_at(at, "chunk at byte " + num(offset) + ": its records end with " + num(avail) +
                       " stray bytes at byte " + num(at) + " (too few for a record)");
    }
    const std::uint8_t op = chunk[rel];
    const std::uint64_t len = le(chunk.data() + rel + 1, 8);
    if (len > avail - kRecordHead) {
      error_at(at, record_name(op) + " record at byte " + num(at) + " inside the chunk at byte " +
                       num(offset) + " declares " + num(len) +
                       " bytes of content, which run past the end of its chunk (byte " +
                       num(records_offset + chunk.size()) + ")");
    }
    const std::uint8_t* content = chunk.data() + rel + kRecordHead;
    const auto n = static_cast<std::size_t>(len);
    switch (op) {
      case kSchema:
        add_schema(Fields(path, op, at, content, n), at);
        break;
      case kChannel:
        add_channel(Fields(path, op, at, content, n), at);
        break;
      case kMessage:
        deliver(Fields(path, op, at, content, n), at, on_message);
        break;
      case kHeader:
      case kFooter:
      case kChunk:
      case kDataEnd:
        error_at(at, "unexpected " + record_name(op) + " record at byte " + num(at) +
                         " inside the chunk at byte " + num(offset));
      default:
        break;  // skipped, as the spec says for unknown opcodes
    }
    rel += kRecordHead + n;
  }
}

}  // namespace swarm::mcap
