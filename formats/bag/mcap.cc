// MCAP (https://mcap.dev/spec), read by code written from the specification: no Debian package
// holds an MCAP library.
//
//   magic "\x89MCAP0\r\n", Header, data section, [summary section], [summary offsets], Footer,
//   magic. Records: u8 op, u64 content length, content (little endian; strings u32 length +
//   bytes; maps and arrays u32 byte length + entries). Readers skip records of unknown op and the
//   bytes a newer minor version appends to a known record. Schema 0x03 (id u16, name, encoding,
//   data), Channel 0x04 (id u16, schema_id u16, topic, message_encoding, metadata), Message 0x05
//   (channel_id u16, sequence u32, log_time u64, publish_time u64, data), Chunk 0x06
//   (start/end time, uncompressed_size u64, uncompressed_crc u32, compression "" / lz4 / zstd,
//   records u64 length + bytes), MessageIndex 0x07, ChunkIndex 0x08, Statistics 0x0B, DataEnd
//   0x0F (data section CRC), Footer 0x02 (summary_start, summary_offset_start, summary_crc).
#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <set>
#include <unordered_map>

#include "common/binary.h"
#include "common/error.h"
#include "formats/bag/compression.h"
#include "formats/bag/file.h"
#include "formats/bag/readers.h"

namespace strata::bag::detail {
namespace {

namespace fs = std::filesystem;

constexpr uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
constexpr uint8_t kOpHeader = 0x01, kOpFooter = 0x02, kOpSchema = 0x03, kOpChannel = 0x04,
                  kOpMessage = 0x05, kOpChunk = 0x06, kOpMessageIndex = 0x07, kOpChunkIndex = 0x08,
                  kOpStatistics = 0x0b, kOpDataEnd = 0x0f;
constexpr uint64_t kFooterRecordBytes = 1 + 8 + 20;
// Records held in memory whole (everything but chunks, which are bounded by their declared
// uncompressed size, and skipped records, which are streamed) are refused above this.
constexpr uint64_t kMaxRecordBytes = uint64_t{1} << 30;
constexpr uint64_t kCrcBlock = uint64_t{1} << 20;

uint32_t Crc(uint32_t crc, const uint8_t* data, size_t n) {
  return static_cast<uint32_t>(crc32_z(crc, data, n));
}

std::string Hex(uint8_t op) {
  const char* digits = "0123456789abcdef";
  return std::string("0x") + digits[op >> 4] + digits[op & 15];
}

// A u32 byte length (MCAP's maps, arrays and byte strings), checked against the bytes left.
uint64_t Length32(ByteReader& r, const char* what) {
  const uint64_t at = r.offset();
  const uint32_t n = r.U32(what);
  if (n > r.remaining()) {
    throw ErrorAtOffset(r.file(), at,
                        std::string(what) + " of " + std::to_string(n) +
                            " bytes needs more than the " + std::to_string(r.remaining()) +
                            " bytes left");
  }
  return n;
}

struct Schema {
  std::string name, encoding, data;
};

class McapReader : public Reader {
 public:
  explicit McapReader(const Source& source) : source_(source), file_(source.File()) {
    const fs::path& path = source.path;
    uint8_t magic[8];
    file_.Read(0, 8, magic, "the MCAP magic");
    if (std::memcmp(magic, kMagic, 8) != 0)
      throw ErrorAtOffset(path, 0, "expected the MCAP magic \\x89MCAP0\\r\\n");
    if (file_.size() < 8 + 9 + kFooterRecordBytes + 8) {
      throw ErrorAtOffset(
          path, file_.size(),
          "the file ends before an MCAP header, footer and closing magic fit (truncated?)");
    }
    file_.Read(file_.size() - 8, 8, magic, "the closing MCAP magic");
    if (std::memcmp(magic, kMagic, 8) != 0) {
      throw ErrorAtOffset(path, file_.size() - 8,
                          "expected the closing MCAP magic: the file is truncated or not finished");
    }
    uint8_t op;
    uint64_t len;
    RecordPrefix(8, &op, &len);
    if (op != kOpHeader)
      throw ErrorAtOffset(path, 8, "expected the Header record (op 0x01), found op " + Hex(op));
    std::vector<uint8_t> header;
    ReadContent(8, len, &header, "the Header record");
    ByteReader h(header.data(), header.size(), path, 8 + 9);
    profile_ = h.String("the header's profile");
    first_record_ = 8 + 9 + len;

    footer_at_ = file_.size() - 8 - kFooterRecordBytes;
    RecordPrefix(footer_at_, &op, &len);
    if (op != kOpFooter || len != 20) {
      throw ErrorAtOffset(
          path, footer_at_,
          "expected the Footer record (op 0x02, 20 bytes) before the closing magic");
    }
    std::vector<uint8_t> footer;
    file_.Read(footer_at_ + 9, 20, &footer, "the Footer record");
    summary_start_ = LoadU64(footer.data());
    summary_offset_start_ = LoadU64(footer.data() + 8);
    const uint32_t summary_crc = LoadU32(footer.data() + 16);
    if (summary_start_ != 0) {
      if (summary_start_ < first_record_ || summary_start_ > footer_at_) {
        throw ErrorAtOffset(path, footer_at_ + 9,
                            "the footer's summary_start " + std::to_string(summary_start_) +
                                " lies outside the file's records");
      }
      if (summary_offset_start_ != 0 &&
          (summary_offset_start_ < summary_start_ || summary_offset_start_ > footer_at_)) {
        throw ErrorAtOffset(path, footer_at_ + 17,
                            "the footer's summary_offset_start " +
                                std::to_string(summary_offset_start_) +
                                " lies outside the summary");
      }
      if (summary_crc != 0) {
        const uint32_t crc = CrcRange(summary_start_, footer_at_ + 9 + 16 - summary_start_, 0);
        if (crc != summary_crc) {
          throw ErrorAtOffset(path, footer_at_ + 25,
                              "summary CRC mismatch: the footer says " +
                                  std::to_string(summary_crc) + ", the bytes give " +
                                  std::to_string(crc));
        }
      }
      ReadSummary();
    }
    data_end_ = summary_start_ != 0 ? summary_start_ : footer_at_;
    if (summary_channels_ == 0) {
      // No channels in a summary: they are known only from the data section.
      MessageView m;
      scanning_ = true;
      Rewind();
      while (Next(&m)) {
      }
      scanning_ = false;
    }
    SortConnections(&connections_, &by_id_);
    opening_ = false;
    Rewind();
  }

  Container container() const override { return Container::kMcap; }
  const std::vector<Connection>& connections() const override { return connections_; }

  void Rewind() override {
    pos_ = first_record_;
    in_chunk_ = false;
    chunk_.clear();
    chunk_pos_ = 0;
    done_ = false;
    crc_ = Crc(0, nullptr, 0);
    crc_ = CrcRange(0, first_record_, crc_);
  }

  bool Next(MessageView* message) override {
    for (;;) {
      if (in_chunk_) {
        if (chunk_pos_ < chunk_.size()) {
          if (ChunkRecord(message)) return true;
          continue;
        }
        in_chunk_ = false;
      }
      if (done_) return false;
      if (pos_ >= data_end_) {
        // A file without DataEnd (allowed when the data section runs up to the summary).
        done_ = true;
        return false;
      }
      if (TopRecord(message)) return true;
    }
  }

  Summary Summarize() override;

 private:
  void RecordPrefix(uint64_t at, uint8_t* op, uint64_t* len) const {
    uint8_t p[9];
    file_.Read(at, 9, p, "a record's op code and length");
    *op = p[0];
    *len = LoadU64(p + 1);
    if (*len > file_.size() - at - 9) {
      throw ErrorAtOffset(file_.path(), at,
                          "a record (op " + Hex(*op) + ") of " + std::to_string(*len) +
                              " bytes runs past the end of the file (truncated?)");
    }
  }
  void ReadContent(uint64_t at, uint64_t len, std::vector<uint8_t>* out, const char* what) const {
    if (len > kMaxRecordBytes)
      throw ErrorAtOffset(file_.path(), at,
                          std::string(what) + " of " + std::to_string(len) +
                              " bytes is larger than this reader holds in memory (1 GiB)");
    file_.Read(at + 9, len, out, what);
  }
  uint32_t CrcRange(uint64_t offset, uint64_t n, uint32_t crc) {
    for (uint64_t done = 0; done < n;) {
      const uint64_t k = std::min(kCrcBlock, n - done);
      file_.Read(offset + done, k, &crc_buffer_, "bytes covered by a CRC");
      crc = Crc(crc, crc_buffer_.data(), k);
      done += k;
    }
    return crc;
  }

  void AddSchema(ByteReader& r) {
    const uint16_t id = r.U16("the schema id");
    if (id == 0) r.Fail("schema id 0 is reserved (no schema)");
    Schema s;
    s.name = r.String("the schema name");
    s.encoding = r.String("the schema encoding");
    const uint32_t n = static_cast<uint32_t>(Length32(r, "the schema data"));
    s.data.resize(n);
    r.Bytes(s.data.data(), n, "the schema data");
    const auto it = schemas_.find(id);
    if (it != schemas_.end()) {
      if (it->second.name != s.name || it->second.encoding != s.encoding ||
          it->second.data != s.data) {
        r.Fail("schema " + std::to_string(id) + " declared again with other contents");
      }
      return;
    }
    schemas_[id] = std::move(s);
  }

  void AddChannel(ByteReader& r) {
    Connection c;
    c.id = r.U16("the channel id");
    const uint16_t schema_id = r.U16("the channel's schema id");
    c.topic = r.String("the channel topic");
    c.encoding = r.String("the channel message_encoding");
    const uint64_t map_bytes = Length32(r, "the channel metadata");
    const uint64_t map_end = r.remaining() - map_bytes;
    std::map<std::string, std::string> metadata;
    while (r.remaining() > map_end) {
      std::string key = r.String("a channel metadata key");
      metadata[key] = r.String("a channel metadata value");
    }
    if (r.remaining() != map_end) r.Fail("the channel metadata runs past its declared length");
    if (schema_id != 0) {
      const auto s = schemas_.find(schema_id);
      if (s == schemas_.end())
        r.Fail("channel " + std::to_string(c.id) + " refers to schema " +
               std::to_string(schema_id) + ", which no earlier Schema record declares");
      c.type = s->second.name;
      c.definition = s->second.data;
      c.definition_encoding = s->second.encoding;
    }
    c.md5sum = metadata.count("md5sum") ? metadata["md5sum"] : "";
    c.callerid = metadata.count("callerid") ? metadata["callerid"] : "";
    c.latching = metadata.count("latching") && metadata["latching"] == "1";
    const auto it = by_id_.find(c.id);
    if (it != by_id_.end()) {
      const Connection& old = connections_[it->second];
      if (old.topic != c.topic || old.type != c.type || old.encoding != c.encoding) {
        r.Fail("channel " + std::to_string(c.id) + " declared again as " + c.topic + ", first as " +
               old.topic);
      }
      return;
    }
    if (!opening_ || (!scanning_ && summary_channels_ == 0 && !in_summary_)) {
      r.Fail("channel " + std::to_string(c.id) + " (" + c.topic +
             ") is not in the summary section");
    }
    if (in_summary_) ++summary_channels_;
    by_id_[c.id] = connections_.size();
    connections_.push_back(std::move(c));
  }

  void ReadSummary() {
    in_summary_ = true;
    const uint64_t end = summary_offset_start_ != 0 ? summary_offset_start_ : footer_at_;
    std::vector<uint8_t> content;
    for (uint64_t at = summary_start_; at < end;) {
      uint8_t op;
      uint64_t len;
      RecordPrefix(at, &op, &len);
      if (len > end - at - 9)
        throw ErrorAtOffset(
            file_.path(), at,
            "a summary record of " + std::to_string(len) + " bytes runs past the summary section");
      if (op == 0) throw ErrorAtOffset(file_.path(), at, "op code 0x00 is not an MCAP record");
      if (op == kOpSchema || op == kOpChannel || op == kOpChunkIndex || op == kOpStatistics) {
        ReadContent(at, len, &content, "a summary record");
        ByteReader r(content.data(), content.size(), file_.path(), at + 9);
        if (op == kOpSchema) AddSchema(r);
        if (op == kOpChannel) AddChannel(r);
        if (op == kOpChunkIndex) ReadChunkIndex(r);
        if (op == kOpStatistics) {
          has_statistics_ = true;
          statistics_messages_ = r.U64("the statistics message_count");
        }
      }
      at += 9 + len;
    }
    in_summary_ = false;
  }

  struct ChunkIndex {
    uint64_t chunk_at = 0;
    std::string compression;
    std::vector<std::pair<uint16_t, uint64_t>> message_indexes;  // channel, offset
  };
  void ReadChunkIndex(ByteReader& r) {
    ChunkIndex c;
    r.U64("the chunk index message_start_time");
    r.U64("the chunk index message_end_time");
    c.chunk_at = r.U64("the chunk index chunk_start_offset");
    r.U64("the chunk index chunk_length");
    const uint64_t map_bytes = Length32(r, "the chunk index message_index_offsets");
    if (map_bytes % 10 != 0)
      r.Fail("message_index_offsets of " + std::to_string(map_bytes) +
             " bytes, not a whole number of 10-byte entries");
    for (uint64_t i = 0; i < map_bytes; i += 10) {
      const uint16_t channel = r.U16("a message index channel");
      c.message_indexes.push_back({channel, r.U64("a message index offset")});
    }
    r.U64("the chunk index message_index_length");
    c.compression = r.String("the chunk index compression");
    chunk_indexes_.push_back(std::move(c));
  }

  const Connection& ChannelOf(uint16_t id, ByteReader& r) const {
    const auto it = by_id_.find(id);
    if (it == by_id_.end())
      r.Fail("a message on channel " + std::to_string(id) + ", which no Channel record declares");
    return connections_[it->second];
  }

  // A Message record's fields; data is the rest of `r`'s bytes at `data`.
  bool FillMessage(ByteReader& r, const uint8_t* content, MessageView* message) {
    const uint16_t channel = r.U16("the message channel_id");
    r.U32("the message sequence");
    const uint64_t log_time = r.U64("the message log_time");
    r.U64("the message publish_time");
    const Connection& c = ChannelOf(channel, r);
    if (scanning_) return false;
    const size_t start = static_cast<size_t>(r.offset() - r_base_);
    message->connection = &c;
    message->record_time_ns = static_cast<int64_t>(log_time);
    message->data = std::span<const uint8_t>(content + start, r.remaining());
    message->file = file_.name();
    return true;
  }

  bool TopRecord(MessageView* message) {
    const uint64_t at = pos_;
    uint8_t op;
    uint64_t len;
    RecordPrefix(at, &op, &len);
    if (len > data_end_ - at - 9) {
      throw ErrorAtOffset(file_.path(), at,
                          "a record (op " + Hex(op) + ") of " + std::to_string(len) +
                              " bytes runs past the data section's end at " +
                              std::to_string(data_end_));
    }
    pos_ = at + 9 + len;
    if (op == 0) throw ErrorAtOffset(file_.path(), at, "op code 0x00 is not an MCAP record");
    if (op == kOpDataEnd) {
      uint8_t crc_bytes[4] = {0, 0, 0, 0};
      if (len < 4)
        throw ErrorAtOffset(file_.path(), at,
                            "a DataEnd record of " + std::to_string(len) + " bytes (expected 4)");
      file_.Read(at + 9, 4, crc_bytes, "the data section CRC");
      const uint32_t expected = LoadU32(crc_bytes);
      if (expected != 0 && expected != crc_) {
        throw ErrorAtOffset(file_.path(), at + 9,
                            "data section CRC mismatch: DataEnd says " + std::to_string(expected) +
                                ", the bytes give " + std::to_string(crc_));
      }
      done_ = true;
      return false;
    }
    if (op != kOpSchema && op != kOpChannel && op != kOpMessage && op != kOpChunk) {
      // Other records (indexes, attachments, metadata) and unknown op codes are skipped, as the
      // specification asks; their bytes still count towards the data section CRC.
      crc_ = CrcRange(at, 9 + len, crc_);
      return false;
    }
    ReadContent(at, len, &record_, "a record");
    uint8_t prefix[9];
    file_.Read(at, 9, prefix, "a record's op code and length");
    crc_ = Crc(crc_, prefix, 9);
    crc_ = Crc(crc_, record_.data(), record_.size());
    ByteReader r(record_.data(), record_.size(), file_.path(), at + 9);
    r_base_ = at + 9;
    if (op == kOpSchema) {
      AddSchema(r);
      return false;
    }
    if (op == kOpChannel) {
      AddChannel(r);
      return false;
    }
    if (op == kOpMessage) {
      if (!FillMessage(r, record_.data(), message)) return false;
      message->offset = at;
      message->offset_in_chunk = false;
      message->chunk_offset = 0;
      return true;
    }
    // A chunk.
    r.U64("the chunk message_start_time");
    r.U64("the chunk message_end_time");
    const uint64_t size = r.U64("the chunk uncompressed_size");
    const uint32_t crc = r.U32("the chunk uncompressed_crc");
    const std::string compression = r.String("the chunk compression");
    const uint64_t records = r.Count("the chunk records", 1);
    Codec codec;
    if (compression.empty()) {
      codec = Codec::kNone;
    } else if (compression == "lz4") {
      codec = Codec::kLz4;
    } else if (compression == "zstd") {
      codec = Codec::kZstd;
    } else {
      throw ErrorAtOffset(
          file_.path(), at,
          "a chunk of unknown compression '" + compression + "' (expected \"\", lz4 or zstd)");
    }
    const size_t start = static_cast<size_t>(r.offset() - (at + 9));
    Decompress(codec, std::span<const uint8_t>(record_.data() + start, records), size, &chunk_,
               file_.path(), at,
               "chunk (" + (compression.empty() ? std::string("uncompressed") : compression) + ")");
    if (crc != 0) {
      const uint32_t got = Crc(Crc(0, nullptr, 0), chunk_.data(), chunk_.size());
      if (got != crc) {
        throw ErrorAtOffset(file_.path(), at,
                            "chunk CRC mismatch: the chunk says " + std::to_string(crc) +
                                ", its decompressed records give " + std::to_string(got));
      }
    }
    chunk_at_ = at;
    chunk_pos_ = 0;
    in_chunk_ = true;
    chunk_name_ = file_.name() + ": chunk at offset " + std::to_string(at) + ", decompressed";
    return false;
  }

  bool ChunkRecord(MessageView* message) {
    const uint64_t at = chunk_pos_;
    ByteReader prefix(chunk_.data() + at, chunk_.size() - at, chunk_name_, at);
    const uint8_t op = prefix.U8("a record's op code");
    const uint64_t len = prefix.U64("a record's length");
    if (len > prefix.remaining())
      prefix.Fail("a record (op " + Hex(op) + ") of " + std::to_string(len) +
                  " bytes runs past the chunk's end");
    chunk_pos_ = at + 9 + len;
    if (op == 0) prefix.Fail("op code 0x00 is not an MCAP record");
    ByteReader r(chunk_.data() + at + 9, len, chunk_name_, at + 9);
    r_base_ = at + 9;
    if (op == kOpSchema) {
      AddSchema(r);
    } else if (op == kOpChannel) {
      AddChannel(r);
    } else if (op == kOpMessage) {
      if (!FillMessage(r, chunk_.data() + at + 9, message)) return false;
      message->offset = at;
      message->offset_in_chunk = true;
      message->chunk_offset = chunk_at_;
      return true;
    }
    return false;  // other records in a chunk are skipped
  }

  Source source_;
  RandomFile file_;
  std::string profile_;
  uint64_t first_record_ = 0, footer_at_ = 0, summary_start_ = 0, summary_offset_start_ = 0,
           data_end_ = 0;
  bool opening_ = true, scanning_ = false, in_summary_ = false;
  uint64_t summary_channels_ = 0;
  bool has_statistics_ = false;
  uint64_t statistics_messages_ = 0;
  std::map<uint16_t, Schema> schemas_;
  std::vector<Connection> connections_;
  std::unordered_map<uint32_t, size_t> by_id_;
  std::vector<ChunkIndex> chunk_indexes_;
  // Reading state.
  uint64_t pos_ = 0;
  bool done_ = false;
  uint32_t crc_ = 0;
  std::vector<uint8_t> record_, chunk_, crc_buffer_;
  size_t chunk_pos_ = 0;
  uint64_t chunk_at_ = 0;
  uint64_t r_base_ = 0;
  bool in_chunk_ = false;
  std::string chunk_name_;
};

Summary McapReader::Summarize() {
  Summary s;
  s.container = Container::kMcap;
  s.files = {file_.path()};
  s.size_bytes = file_.size();
  std::set<std::string> compression;
  bool indexed = !chunk_indexes_.empty();
  for (const ChunkIndex& c : chunk_indexes_) {
    compression.insert(c.compression.empty() ? "none" : c.compression);
    if (c.message_indexes.empty()) indexed = false;
  }
  if (indexed) {
    // Every chunk's message index records give each channel's count and log times.
    std::vector<uint8_t> content;
    for (const ChunkIndex& c : chunk_indexes_) {
      for (const auto& [channel, at] : c.message_indexes) {
        if (at < first_record_ || at >= footer_at_)
          throw ErrorAtOffset(file_.path(), at,
                              "a message index offset outside the file's records");
        uint8_t op;
        uint64_t len;
        RecordPrefix(at, &op, &len);
        if (op != kOpMessageIndex)
          throw ErrorAtOffset(file_.path(), at,
                              "expected a MessageIndex record (op 0x07), found op " + Hex(op));
        ReadContent(at, len, &content, "a MessageIndex record");
        ByteReader r(content.data(), content.size(), file_.path(), at + 9);
        const uint16_t id = r.U16("the message index channel_id");
        if (id != channel)
          r.Fail("a message index of channel " + std::to_string(id) +
                 " where the chunk index says " + std::to_string(channel));
        const uint64_t bytes = Length32(r, "the message index entries");
        if (bytes % 16 != 0)
          r.Fail("message index entries of " + std::to_string(bytes) +
                 " bytes, not a whole number of 16-byte entries");
        const auto it = by_id_.find(id);
        if (it == by_id_.end())
          r.Fail("a message index of channel " + std::to_string(id) +
                 ", which no Channel record declares");
        for (uint64_t i = 0; i < bytes; i += 16) {
          const auto t = static_cast<int64_t>(r.U64("a message index log_time"));
          r.U64("a message index offset");
          CountMessages(&s, connections_[it->second], 1, t, t);
        }
      }
    }
    s.chunk_count = chunk_indexes_.size();
    s.from_index = true;
    if (has_statistics_ && statistics_messages_ != s.message_count) {
      throw ErrorAtOffset(file_.path(), summary_start_,
                          "the statistics record counts " + std::to_string(statistics_messages_) +
                              " messages, the message indexes " + std::to_string(s.message_count));
    }
  } else {
    McapReader fresh(source_);
    CountAllMessages(fresh, &s);
    s.chunk_count = chunk_indexes_.size();
  }
  if (compression.empty()) compression.insert("none");
  s.compression.assign(compression.begin(), compression.end());
  FinishSummary(&s, connections_);
  return s;
}

}  // namespace

std::unique_ptr<Reader> OpenMcap(const Source& source) {
  return std::make_unique<McapReader>(source);
}

}  // namespace strata::bag::detail
