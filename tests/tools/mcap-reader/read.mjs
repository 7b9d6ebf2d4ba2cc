// An MCAP reader independent of the C++ writer, for the tests: `node read.mjs FILE.mcap`.
//
// Reads the whole file with @mcap/core's McapStreamReader (chunk CRCs validated), and, when the file
// is complete and has a summary, with McapIndexedReader too (summary CRC checked on open, chunk CRCs
// and message index entries checked while reading), and requires both to agree. The data section
// CRC in DataEnd, which neither reader checks, is checked here. A file without a footer (a writer
// that crashed) is read by the stream reader alone: every complete message before the cut.
//
// The file's layout is checked too, on the records @mcap/core parses (their file offsets follow from
// the stream reader's position, see readStream): a Header first; a chunk's message_start_time and
// message_end_time are its messages' earliest and latest log times (0 without messages), an
// uncompressed chunk's uncompressed_size is the length of its records; Message Index records follow
// their chunk, at most one per channel, and each entry lands on a Message record of that channel
// with that log time, no message twice; every Chunk Index describes a chunk of the data section (its
// offset, length, times, compression, sizes, and its Message Index records' offsets and length);
// the summary's records are grouped by opcode, the Summary Offset records come last and each one
// gives its group's start and length; the Footer's summary_start and summary_offset_start point at
// the first summary record and the first Summary Offset record (0 when there is none).
//
// Prints one JSON object (64-bit values as decimal strings):
//   {"indexed": bool,
//    "schemas": [{id, name, encoding, data_length}],
//    "channels": [{id, topic, schema_id, message_encoding, metadata}],
//    "messages": [{channel_id, sequence, log_time, publish_time, data_hex, decoded}],   (in file order)
//    "statistics": {message_count, schema_count, channel_count, attachment_count, metadata_count,
//                   chunk_count, message_start_time, message_end_time, channel_message_counts} | null,
//    "header": {profile, library},
//    "records": [{type, offset, length}],   the top-level records in file order; length: the whole record
//    "chunks": [{offset, length, message_start_time, message_end_time, compression, uncompressed_size,
//                uncompressed_crc, message_count, channels, message_index_offsets, message_index_length,
//                indexed_messages}],        the data section's complete chunks in file order; channels: the
//                                           ids of their messages; message_index_*: of the Message Index
//                                           records after the chunk (as a Chunk Index gives them);
//                                           indexed_messages: the entries in these
//    "chunk_indexes": n,                    Chunk Index records in the summary (0 without one)
//    "summary_offsets": [{group_opcode, group_start, group_length}],   in file order
//    "footer": {summary_start, summary_offset_start, summary_crc} | null,   null: the file has no Footer
//    "crcs": {chunks, data_section, summary},   the non-zero CRCs that were checked (0 means "not
//                                           available"): how many chunks', and whether the data
//                                           section's and the summary's
//    "inexact_records": n,                  records whose bytes are not what @mcap/core's McapRecordBuilder
//                                           writes for the fields read from them (e.g. extra bytes at
//                                           their end, which the spec allows for later fields); records
//                                           inside a chunk count too, the chunk's that follow an inexact
//                                           one are not compared (their offsets are not known)
//    "cut_bytes": n}                        bytes at the end that are no complete record (a file cut
//                                           inside one); 0 for a complete file
// Every message of an "omgidl" schema with "cdr" encoding is decoded with the IDL text stored in the
// file (Foxglove's own parser and CDR reader); `decoded` is the result. A message that does not
// decode is an error.
// Exits 1 with a message on stderr when the file is malformed (or cannot be read), 2 on bad usage.
import { readFileSync } from "node:fs";
import process from "node:process";

import { McapIndexedReader, McapRecordBuilder, McapStreamReader, Opcode } from "@mcap/core";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";

const MAGIC = Uint8Array.of(0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a);
const RECORD_HEAD = 1 + 8;  // opcode, content length

if (process.argv.length !== 3) {
  process.stderr.write("usage: node read.mjs FILE.mcap\n");
  process.exit(2);
}
const path = process.argv[2];

class Malformed extends Error {}

// CRC-32 (IEEE, reflected 0xEDB88320), as zlib's crc32.
const CRC_TABLE = (() => {
  const table = new Uint32Array(256);
  for (let i = 0; i < 256; i++) {
    let c = i;
    for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    table[i] = c >>> 0;
  }
  return table;
})();
function crc32(bytes) {
  let c = 0xffffffff;
  for (let i = 0; i < bytes.length; i++) c = CRC_TABLE[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

function hex(u8) {
  return Buffer.from(u8.buffer, u8.byteOffset, u8.byteLength).toString("hex");
}

function messageJson(m) {
  return {
    channel_id: m.channelId,
    sequence: m.sequence,
    log_time: m.logTime,
    publish_time: m.publishTime,
    data_hex: hex(m.data),
  };
}

function schemaJson(s) {
  return { id: s.id, name: s.name, encoding: s.encoding, data_length: s.data.byteLength };
}

function channelJson(c) {
  return {
    id: c.id,
    topic: c.topic,
    schema_id: c.schemaId,
    message_encoding: c.messageEncoding,
    metadata: Object.fromEntries([...c.metadata.entries()].sort(([a], [b]) => (a < b ? -1 : a > b ? 1 : 0))),
  };
}

// Bigint-safe JSON: 64-bit values as decimal strings.
function stringify(value) {
  return JSON.stringify(value, (_key, v) =>
    typeof v === "bigint" ? v.toString() : ArrayBuffer.isView(v) && !(v instanceof DataView) ? Array.from(v) : v,
  );
}

function sameSchema(a, b) {
  return stringify(schemaJson(a)) === stringify(schemaJson(b)) && hex(a.data) === hex(b.data);
}

function sameChannel(a, b) {
  return stringify(channelJson(a)) === stringify(channelJson(b));
}

const OPCODES = {
  Header: Opcode.HEADER,
  Footer: Opcode.FOOTER,
  Schema: Opcode.SCHEMA,
  Channel: Opcode.CHANNEL,
  Message: Opcode.MESSAGE,
  Chunk: Opcode.CHUNK,
  MessageIndex: Opcode.MESSAGE_INDEX,
  ChunkIndex: Opcode.CHUNK_INDEX,
  Attachment: Opcode.ATTACHMENT,
  AttachmentIndex: Opcode.ATTACHMENT_INDEX,
  Statistics: Opcode.STATISTICS,
  Metadata: Opcode.METADATA,
  MetadataIndex: Opcode.METADATA_INDEX,
  SummaryOffset: Opcode.SUMMARY_OFFSET,
  DataEnd: Opcode.DATA_END,
};

function opcodeOf(record) {
  return record.type === "Unknown" ? record.opcode : OPCODES[record.type];
}

// The bytes McapRecordBuilder writes for a record's fields; undefined for an unknown record, and for
// an Attachment (the builder computes its CRC, which a file may leave 0).
function built(record) {
  const write = {
    Header: "writeHeader",
    Footer: "writeFooter",
    Schema: "writeSchema",
    Channel: "writeChannel",
    Message: "writeMessage",
    Chunk: "writeChunk",
    MessageIndex: "writeMessageIndex",
    ChunkIndex: "writeChunkIndex",
    AttachmentIndex: "writeAttachmentIndex",
    Statistics: "writeStatistics",
    Metadata: "writeMetadata",
    MetadataIndex: "writeMetadataIndex",
    SummaryOffset: "writeSummaryOffset",
    DataEnd: "writeDataEnd",
  }[record.type];
  if (!write) return undefined;
  const builder = new McapRecordBuilder();
  builder[write](record);
  return builder.buffer;
}

function sameBytes(a, b) {
  const buffer = (u8) => Buffer.from(u8.buffer, u8.byteOffset, u8.byteLength);
  return buffer(a).equals(buffer(b));
}

// A complete chunk of the data section, as the stream reader hands out its records.
function newChunk(record, offset, length) {
  return {
    record,
    offset,
    length,
    at: 0,  // offset in the chunk's records where the next record inside it starts
    exact: true,  // every record inside it so far is as McapRecordBuilder writes it: `at` is right
    messageCount: 0,
    lo: undefined,
    hi: undefined,
    channels: new Set(),
    messageAt: new Map(),  // offset in the records (bigint) -> {channelId, logTime, indexed}
    messageIndexOffsets: new Map(),  // channel id -> file offset (bigint) of its Message Index record
    messageIndexLength: 0n,
    indexedMessages: 0,
    chunkIndexed: false,
  };
}

// A record inside `chunk`; returns 1 when it is inexact (see "inexact_records").
function addToChunk(chunk, record) {
  let length;
  let inexact = 0;
  if (record.type === "Unknown") {
    length = RECORD_HEAD + record.data.byteLength;
  } else {
    const bytes = built(record);
    length = bytes.byteLength;
    if (chunk.exact && !sameBytes(bytes, chunk.record.records.subarray(chunk.at, chunk.at + length))) {
      chunk.exact = false;
      inexact = 1;
    }
  }
  if (record.type === "Message") {
    chunk.messageCount++;
    chunk.channels.add(record.channelId);
    if (chunk.lo === undefined || record.logTime < chunk.lo) chunk.lo = record.logTime;
    if (chunk.hi === undefined || record.logTime > chunk.hi) chunk.hi = record.logTime;
    if (chunk.exact) chunk.messageAt.set(BigInt(chunk.at), { channelId: record.channelId, logTime: record.logTime });
  }
  chunk.at += length;
  return inexact;
}

// A Message Index record at `offset` (whole record `length` bytes) after `chunk`.
function addMessageIndex(chunk, record, offset, length) {
  const where = `Message Index record at byte ${offset} (channel ${record.channelId})`;
  if (!chunk) throw new Malformed(`${where} does not follow a chunk or its Message Index records`);
  if (chunk.messageIndexOffsets.has(record.channelId)) {
    throw new Malformed(`${where} is the second for that channel after the chunk at byte ${chunk.offset}`);
  }
  chunk.messageIndexOffsets.set(record.channelId, BigInt(offset));
  chunk.messageIndexLength += BigInt(length);
  for (const [logTime, at] of record.records) {
    chunk.indexedMessages++;
    if (!chunk.exact) continue;  // where its records start is not known
    const message = chunk.messageAt.get(at);
    if (!message || message.channelId !== record.channelId || message.logTime !== logTime) {
      throw new Malformed(
        `${where}: its entry (log time ${logTime}, offset ${at}) is not a message of that channel with that log ` +
          `time in the chunk at byte ${chunk.offset}`,
      );
    }
    if (message.indexed) throw new Malformed(`${where}: the message at offset ${at} of its chunk is indexed twice`);
    message.indexed = true;
  }
}

function checkChunk(chunk) {
  const { record } = chunk;
  const [lo, hi] = chunk.messageCount > 0 ? [chunk.lo, chunk.hi] : [0n, 0n];
  if (record.messageStartTime !== lo || record.messageEndTime !== hi) {
    throw new Malformed(
      `chunk at byte ${chunk.offset}: message_start_time ${record.messageStartTime} and message_end_time ` +
        `${record.messageEndTime}, but its messages' log times run from ${lo} to ${hi}`,
    );
  }
  if (record.compression === "" && record.uncompressedSize !== BigInt(record.records.byteLength)) {
    throw new Malformed(
      `chunk at byte ${chunk.offset} is not compressed, but its uncompressed_size ${record.uncompressedSize} is not ` +
        `the length of its records (${record.records.byteLength})`,
    );
  }
}

function chunkJson(chunk) {
  const { record } = chunk;
  return {
    offset: BigInt(chunk.offset),
    length: BigInt(chunk.length),
    message_start_time: record.messageStartTime,
    message_end_time: record.messageEndTime,
    compression: record.compression,
    uncompressed_size: record.uncompressedSize,
    uncompressed_crc: record.uncompressedCrc,
    message_count: chunk.messageCount,
    channels: [...chunk.channels].sort((a, b) => a - b),
    message_index_offsets: Object.fromEntries(
      [...chunk.messageIndexOffsets.entries()].sort(([a], [b]) => a - b).map(([id, at]) => [String(id), at]),
    ),
    message_index_length: chunk.messageIndexLength,
    indexed_messages: chunk.indexedMessages,
  };
}

function readStream(bytes) {
  // With includeChunks the stream reader hands out each Chunk record, then the records inside it.
  // It is given the whole file at once, so its position (the file's length less bytesRemaining()) is
  // where the top-level record it just parsed ends: the records inside a chunk leave it unmoved.
  const reader = new McapStreamReader({ validateCrcs: true, includeChunks: true });
  reader.append(bytes);
  let header;
  let dataEnd;
  let footer;
  let inSummary = false;
  const schemas = new Map();
  const channels = new Map();
  const messages = [];
  const records = [];  // the top-level ones: {type, opcode, offset, length, record}
  const chunks = [];
  let chunk;  // the last chunk, while the records inside it, then its Message Index records, follow
  let end = MAGIC.length;  // where the last top-level record ends
  let inexact = 0;
  let chunkCrcs = 0;
  for (;;) {
    const record = reader.nextRecord();
    if (record === undefined) break;
    const now = bytes.byteLength - reader.bytesRemaining();
    if (now === end) {
      inexact += addToChunk(chunk, record);
    } else {
      const offset = end;
      const length = (record.type === "Footer" ? now - MAGIC.length : now) - offset;
      end = now;
      records.push({ type: record.type, opcode: opcodeOf(record), offset, length, record });
      const bytesBuilt = built(record);
      if (bytesBuilt && !sameBytes(bytesBuilt, bytes.subarray(offset, offset + length))) inexact++;
      if (record.type === "Chunk") {
        chunk = newChunk(record, offset, length);
        chunks.push(chunk);
        if (record.uncompressedCrc !== 0) chunkCrcs++;
      } else if (record.type === "MessageIndex") {
        addMessageIndex(chunk, record, offset, length);
      } else {
        chunk = undefined;
      }
    }
    switch (record.type) {
      case "Header":
        if (records.length !== 1) throw new Malformed(`the first record is a ${records[0].type}, not a Header`);
        header = record;
        break;
      case "Schema": {
        const known = schemas.get(record.id);
        if (known && !sameSchema(known, record)) throw new Malformed(`schema ${record.id} differs from an earlier one`);
        if (!known && inSummary) throw new Malformed(`schema ${record.id} is in the summary only`);
        schemas.set(record.id, known ?? { ...record, data: record.data.slice() });
        break;
      }
      case "Channel": {
        const known = channels.get(record.id);
        if (known && !sameChannel(known, record)) throw new Malformed(`channel ${record.id} differs from an earlier one`);
        if (!known && inSummary) throw new Malformed(`channel ${record.id} is in the summary only`);
        if (record.schemaId !== 0 && !schemas.has(record.schemaId)) {
          throw new Malformed(`channel ${record.id} refers to schema ${record.schemaId} before its Schema record`);
        }
        channels.set(record.id, known ?? record);
        break;
      }
      case "Message":
        if (inSummary) throw new Malformed("Message record after DataEnd");
        messages.push(messageJson(record));
        break;
      case "DataEnd":
        if (inSummary) throw new Malformed("second DataEnd record");
        inSummary = true;
        dataEnd = record;
        break;
      case "Footer":
        footer = record;
        break;
      default:
        break;
    }
    if (reader.done()) break;
  }
  if (!header) throw new Malformed("no Header record");
  chunks.forEach(checkChunk);
  return {
    done: reader.done(),
    cutBytes: reader.bytesRemaining(),
    header,
    dataEnd,
    footer,
    schemas,
    channels,
    messages,
    records,
    chunks,
    inexact,
    chunkCrcs,
  };
}

// The summary section of a complete file (the records between DataEnd and the Footer) against the
// Footer and its Summary Offset records. Returns the Summary Offset records as JSON.
function checkSummary(records, footer) {
  const dataEnd = records.findIndex((r) => r.type === "DataEnd");
  const summary = records.slice(dataEnd + 1, records.length - 1);
  const first = summary.findIndex((r) => r.type === "SummaryOffset");
  const grouped = first < 0 ? summary : summary.slice(0, first);
  const offsets = first < 0 ? [] : summary.slice(first);
  const stray = offsets.find((r) => r.type !== "SummaryOffset");
  if (stray) throw new Malformed(`${stray.type} record at byte ${stray.offset} after the Summary Offset records`);

  const start = BigInt(summary.length > 0 ? summary[0].offset : 0);
  if (footer.summaryStart !== start) {
    throw new Malformed(`Footer summary_start ${footer.summaryStart}, but the summary section starts at ${start}`);
  }
  const offsetStart = BigInt(offsets.length > 0 ? offsets[0].offset : 0);
  if (footer.summaryOffsetStart !== offsetStart) {
    throw new Malformed(
      `Footer summary_offset_start ${footer.summaryOffsetStart}, ` +
        `but the Summary Offset records start at ${offsetStart}`,
    );
  }

  const groups = new Map();  // opcode -> {start, length}
  let last;
  for (const r of grouped) {
    if (r.opcode !== last) {
      if (groups.has(r.opcode)) {
        throw new Malformed(`the summary's ${r.type} records are not one group (at byte ${r.offset})`);
      }
      groups.set(r.opcode, { start: BigInt(r.offset), length: 0n });
      last = r.opcode;
    }
    groups.get(r.opcode).length += BigInt(r.length);
  }
  const described = new Set();
  for (const { record: so, offset } of offsets) {
    const group = groups.get(so.groupOpcode);
    if (described.has(so.groupOpcode)) throw new Malformed(`a second Summary Offset for opcode ${so.groupOpcode}`);
    described.add(so.groupOpcode);
    if (!group || group.start !== so.groupStart || group.length !== so.groupLength) {
      throw new Malformed(
        `Summary Offset record at byte ${offset}: opcode ${so.groupOpcode} at ${so.groupStart}, ${so.groupLength} ` +
          `bytes, but the group is ${group ? `at ${group.start}, ${group.length} bytes` : "not in the summary"}`,
      );
    }
  }
  return offsets.map(({ record: so }) => ({
    group_opcode: so.groupOpcode,
    group_start: so.groupStart,
    group_length: so.groupLength,
  }));
}

// Every Chunk Index (as the indexed reader read them) against the chunk it points to.
function checkChunkIndexes(chunkIndexes, chunks) {
  const chunkAt = new Map(chunks.map((c) => [BigInt(c.offset), c]));
  for (const ci of chunkIndexes) {
    const where = `Chunk Index for byte ${ci.chunkStartOffset}`;
    const chunk = chunkAt.get(ci.chunkStartOffset);
    if (!chunk) throw new Malformed(`${where}: no chunk starts there`);
    if (chunk.chunkIndexed) throw new Malformed(`${where}: the second for that chunk`);
    chunk.chunkIndexed = true;
    const { record } = chunk;
    const differs = [
      ["message_start_time", ci.messageStartTime, record.messageStartTime],
      ["message_end_time", ci.messageEndTime, record.messageEndTime],
      ["chunk_length", ci.chunkLength, BigInt(chunk.length)],
      ["message_index_length", ci.messageIndexLength, chunk.messageIndexLength],
      ["compression", ci.compression, record.compression],
      ["compressed_size", ci.compressedSize, BigInt(record.records.byteLength)],
      ["uncompressed_size", ci.uncompressedSize, record.uncompressedSize],
      [
        "message_index_offsets",
        stringify([...ci.messageIndexOffsets.entries()].sort(([a], [b]) => a - b)),
        stringify([...chunk.messageIndexOffsets.entries()].sort(([a], [b]) => a - b)),
      ],
    ].filter(([, a, b]) => a !== b);
    if (differs.length > 0) {
      const [field, a, b] = differs[0];
      throw new Malformed(`${where}: ${field} is ${a}, but the chunk's is ${b}`);
    }
  }
}

async function readIndexed(bytes) {
  const readable = {
    size: async () => BigInt(bytes.byteLength),
    read: async (offset, size) => {
      if (offset < 0n || size < 0n || offset + size > BigInt(bytes.byteLength)) {
        throw new Malformed(`read of ${size} bytes at ${offset} is outside the file (${bytes.byteLength} bytes)`);
      }
      return bytes.subarray(Number(offset), Number(offset + size));
    },
  };
  const reader = await McapIndexedReader.Initialize({ readable });
  const messages = [];
  for await (const message of reader.readMessages({ validateCrcs: true })) messages.push(messageJson(message));
  return { reader, messages };
}

function sortedByValue(list) {
  return list.map((m) => stringify(m)).sort();
}

async function main() {
  let bytes;
  try {
    bytes = new Uint8Array(readFileSync(path));
  } catch (error) {
    throw new Malformed(error.message);
  }
  if (bytes.byteLength < MAGIC.length || MAGIC.some((b, i) => bytes[i] !== b)) {
    throw new Malformed("does not start with the MCAP magic");
  }

  const stream = readStream(bytes);
  let indexed = false;
  let statistics = null;
  let chunkIndexes = 0;
  let summaryOffsets = [];
  const crcs = { chunks: stream.chunkCrcs, data_section: false, summary: false };
  let schemas = [...stream.schemas.values()];
  let channels = [...stream.channels.values()];

  if (stream.done) {
    if (!stream.dataEnd) throw new Malformed("no DataEnd record before the Footer");
    if (stream.dataEnd.dataSectionCrc !== 0) {
      const at = stream.records.find((r) => r.type === "DataEnd").offset;
      const crc = crc32(bytes.subarray(0, at));
      if (crc !== stream.dataEnd.dataSectionCrc) {
        throw new Malformed(`incorrect data section CRC ${crc} (expected ${stream.dataEnd.dataSectionCrc})`);
      }
      crcs.data_section = true;
    }
    summaryOffsets = checkSummary(stream.records, stream.footer);
    if (stream.footer.summaryStart !== 0n) {
      const { reader, messages } = await readIndexed(bytes);
      indexed = true;
      crcs.summary = stream.footer.summaryCrc !== 0;  // checked by McapIndexedReader.Initialize
      checkChunkIndexes(reader.chunkIndexes, stream.chunks);
      chunkIndexes = reader.chunkIndexes.length;
      const a = sortedByValue(messages);
      const b = sortedByValue(stream.messages);
      if (a.length !== b.length || a.some((m, i) => m !== b[i])) {
        throw new Malformed(
          `indexed reader read ${messages.length} messages, stream reader ${stream.messages.length}, and they differ`,
        );
      }
      for (const s of reader.schemasById.values()) {
        const known = stream.schemas.get(s.id);
        if (!known || !sameSchema(known, s)) throw new Malformed(`summary schema ${s.id} not as in the data section`);
      }
      for (const c of reader.channelsById.values()) {
        const known = stream.channels.get(c.id);
        if (!known || !sameChannel(known, c)) throw new Malformed(`summary channel ${c.id} not as in the data section`);
      }
      schemas = [...reader.schemasById.values()];
      channels = [...reader.channelsById.values()];
      const st = reader.statistics;
      if (st) {
        statistics = {
          message_count: st.messageCount,
          schema_count: st.schemaCount,
          channel_count: st.channelCount,
          attachment_count: st.attachmentCount,
          metadata_count: st.metadataCount,
          chunk_count: st.chunkCount,
          message_start_time: st.messageStartTime,
          message_end_time: st.messageEndTime,
          channel_message_counts: Object.fromEntries(
            [...st.channelMessageCounts.entries()].sort(([a], [b]) => a - b).map(([id, n]) => [String(id), n]),
          ),
        };
      }
    }
  }

  if (!stream.done) {
    // Not an error: what a writer that crashed leaves. Said on stderr, for a person reading along.
    const end = stream.cutBytes > 0 ? `cut ${stream.cutBytes} bytes into a record` : "ending after a complete record";
    process.stderr.write(`read.mjs: ${path}: no footer (${end}): ${stream.messages.length} complete messages read\n`);
  }

  // Decode every message with the schema the file gives it.
  const readers = new Map();  // schema id -> MessageReader
  const channelById = new Map(channels.map((c) => [c.id, c]));
  const schemaById = new Map(schemas.map((sc) => [sc.id, sc]));
  stream.messages.forEach((m, index) => {
    const channel = channelById.get(m.channel_id);
    const schema = channel && schemaById.get(channel.schemaId);
    if (!schema || schema.encoding !== "omgidl" || channel.messageEncoding !== "cdr") return;
    let reader = readers.get(schema.id);
    if (!reader) {
      try {
        reader = new MessageReader(schema.name, parseIDL(new TextDecoder().decode(schema.data)));
      } catch (error) {
        throw new Malformed(`schema ${schema.id} (${schema.name}) does not parse as OMG IDL: ${error.message}`);
      }
      readers.set(schema.id, reader);
    }
    try {
      m.decoded = reader.readMessage(Buffer.from(m.data_hex, "hex"));
    } catch (error) {
      throw new Malformed(`message ${index} on ${channel.topic} does not decode with ${schema.name}: ${error.message}`);
    }
  });

  schemas.sort((a, b) => a.id - b.id);
  channels.sort((a, b) => a.id - b.id);
  process.stdout.write(
    stringify({
      indexed,
      schemas: schemas.map(schemaJson),
      channels: channels.map(channelJson),
      messages: stream.messages,
      statistics,
      header: { profile: stream.header.profile, library: stream.header.library },
      records: stream.records.map((r) => ({ type: r.type, offset: BigInt(r.offset), length: BigInt(r.length) })),
      chunks: stream.chunks.map(chunkJson),
      chunk_indexes: chunkIndexes,
      summary_offsets: summaryOffsets,
      footer: stream.footer
        ? {
            summary_start: stream.footer.summaryStart,
            summary_offset_start: stream.footer.summaryOffsetStart,
            summary_crc: stream.footer.summaryCrc,
          }
        : null,
      crcs,
      inexact_records: stream.inexact,
      cut_bytes: stream.cutBytes,
    }) + "\n",
  );
}

main().catch((error) => {
  process.stderr.write(`read.mjs: ${path}: ${error instanceof Error ? error.message : String(error)}\n`);
  process.exit(1);
});
