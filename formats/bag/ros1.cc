// ROS 1 bag format 2.0 (http://wiki.ros.org/Bags/Format/2.0), read by our own code rather than
// Debian's librosbag-storage-dev: see README.md for the reasons.
//
//   "#ROSBAG V2.0\n", then records: u32 header_len, header (fields u32 len + "name=value"),
//   u32 data_len, data; little endian. Ops: 0x03 bag header (index_pos u64, conn_count u32,
//   chunk_count u32; data is padding), 0x05 chunk (compression, size u32; data holds 0x02/0x07
//   records), 0x07 connection (conn u32, topic; data is a connection header of fields), 0x02
//   message data (conn u32, time = u32 sec + u32 nsec), 0x04 index data (ver 1, conn, count; data
//   count x (time u64, offset u32)), 0x06 chunk info (ver 1, chunk_pos u64, start_time, end_time,
//   count; data count x (conn u32, count u32)). The index section (connections, chunk infos)
//   starts at index_pos, after the last chunk.
#include <algorithm>
#include <cstring>
#include <map>
#include <optional>
#include <set>
#include <string_view>
#include <unordered_map>

#include "common/error.h"
#include "formats/bag/compression.h"
#include "formats/bag/file.h"
#include "formats/bag/readers.h"

namespace strata::bag::detail {
namespace {

constexpr std::string_view kMagic = "#ROSBAG V2.0\n";
constexpr uint8_t kOpMessage = 0x02, kOpBagHeader = 0x03, kOpIndex = 0x04, kOpChunk = 0x05,
                  kOpChunkInfo = 0x06, kOpConnection = 0x07;
// Bounds on declared lengths, far above what rosbag writes (4 KiB headers, 768 KiB chunks), so a
// lying length fails before it allocates.
constexpr uint32_t kMaxHeaderBytes = 16u << 20;

std::string Hex(uint8_t op) {
  const char* digits = "0123456789abcdef";
  return std::string("0x") + digits[op >> 4] + digits[op & 15];
}

struct Field {
  std::string_view name;
  std::span<const uint8_t> value;
};

// A record header's fields; `where` names the record in errors.
class Fields {
 public:
  Fields(std::span<const uint8_t> bytes, const std::filesystem::path& file, uint64_t offset,
         std::string where)
      : file_(file), offset_(offset), where_(std::move(where)) {
    size_t p = 0;
    while (p < bytes.size()) {
      if (bytes.size() - p < 4)
        Fail(p, "a field length (4 bytes), found " + std::to_string(bytes.size() - p));
      const uint32_t len = LoadU32(bytes.data() + p);
      if (len > bytes.size() - p - 4) {
        Fail(p, "a field of " + std::to_string(len) + " bytes, only " +
                    std::to_string(bytes.size() - p - 4) + " remain in the header");
      }
      const auto* f = reinterpret_cast<const char*>(bytes.data() + p + 4);
      const void* eq = std::memchr(f, '=', len);
      if (eq == nullptr) Fail(p, "a field of the form name=value");
      const size_t name_len = static_cast<const char*>(eq) - f;
      fields_.push_back(
          {std::string_view(f, name_len), bytes.subspan(p + 4 + name_len + 1, len - name_len - 1)});
      p += 4 + len;
    }
  }

  std::optional<std::span<const uint8_t>> Find(std::string_view name) const {
    for (const Field& f : fields_) {
      if (f.name == name) return f.value;
    }
    return std::nullopt;
  }
  std::span<const uint8_t> Need(std::string_view name, size_t size) const {
    const auto v = Find(name);
    if (!v) Fail(0, "field '" + std::string(name) + "'");
    if (size != 0 && v->size() != size) {
      Fail(0, "field '" + std::string(name) + "' of " + std::to_string(size) + " bytes, found " +
                  std::to_string(v->size()));
    }
    return *v;
  }
  uint8_t Op() const { return Need("op", 1)[0]; }
  uint32_t U32(std::string_view name) const { return LoadU32(Need(name, 4).data()); }
  uint64_t U64(std::string_view name) const { return LoadU64(Need(name, 8).data()); }
  int64_t Time(std::string_view name) const {
    const auto v = Need(name, 8);
    return int64_t{LoadU32(v.data())} * 1000000000 + LoadU32(v.data() + 4);
  }
  std::string String(std::string_view name) const {
    const auto v = Need(name, 0);
    return std::string(reinterpret_cast<const char*>(v.data()), v.size());
  }
  std::string StringOr(std::string_view name) const {
    const auto v = Find(name);
    return v ? std::string(reinterpret_cast<const char*>(v->data()), v->size()) : std::string();
  }

  [[noreturn]] void Fail(size_t at, const std::string& expected) const {
    throw ErrorAtOffset(file_, offset_ + at, where_ + ": expected " + expected);
  }

 private:
  const std::filesystem::path& file_;
  uint64_t offset_;
  std::string where_;
  std::vector<Field> fields_;
};

int64_t TimeOf(const uint8_t* p) { return int64_t{LoadU32(p)} * 1000000000 + LoadU32(p + 4); }

// Where a record sits, for errors: in the file, or inside a decompressed chunk.
std::string ChunkPlace(uint64_t in_chunk) {
  return "record at offset " + std::to_string(in_chunk) + " of the chunk's decompressed data";
}

class Ros1Reader : public Reader {
 public:
  explicit Ros1Reader(const Source& source) : source_(source), file_(source.File()) {
    const std::filesystem::path& path = source.path;
    std::vector<uint8_t> magic;
    file_.Read(0, kMagic.size(), &magic, "the ROS 1 bag magic");
    if (std::memcmp(magic.data(), kMagic.data(), kMagic.size()) != 0) {
      throw ErrorAtOffset(path, 0, "expected the ROS 1 bag magic #ROSBAG V2.0");
    }
    uint64_t data_offset = 0;
    uint32_t data_len = 0;
    const Fields header = ReadTopHeader(kMagic.size(), &data_offset, &data_len, buffer_);
    if (header.Op() != kOpBagHeader) {
      throw ErrorAtOffset(path, kMagic.size(),
                          "expected the bag header record (op 0x03), found op " + Hex(header.Op()));
    }
    index_pos_ = header.U64("index_pos");
    const uint32_t conn_count = header.U32("conn_count");
    const uint32_t chunk_count = header.U32("chunk_count");
    first_record_ = data_offset + data_len;
    if (first_record_ > file_.size()) {
      throw ErrorAtOffset(path, data_offset,
                          "the bag header's padding runs past the end of the file (truncated?)");
    }
    if (index_pos_ != 0) {
      if (index_pos_ < first_record_ || index_pos_ >= file_.size()) {
        throw ErrorAtOffset(path, kMagic.size(),
                            "the bag header's index_pos " + std::to_string(index_pos_) +
                                " lies outside the file's " + std::to_string(file_.size()) +
                                " bytes (truncated?)");
      }
      ReadIndexSection();
      if (connections_.size() != conn_count || chunk_infos_.size() != chunk_count) {
        throw ErrorAtOffset(path, index_pos_,
                            "the bag header declares " + std::to_string(conn_count) +
                                " connections and " + std::to_string(chunk_count) +
                                " chunks, the index section holds " +
                                std::to_string(connections_.size()) + " and " +
                                std::to_string(chunk_infos_.size()));
      }
      data_end_ = index_pos_;
    } else {
      // An unindexed bag (recording killed before closing): connections only inside the chunks.
      data_end_ = file_.size();
      MessageView m;
      Rewind();
      scanning_ = true;
      while (Next(&m)) {
      }
      scanning_ = false;
    }
    SortConnections(&connections_, &by_id_);
    opening_ = false;
    Rewind();
  }

  Container container() const override { return Container::kRos1; }
  const std::vector<Connection>& connections() const override { return connections_; }

  void Rewind() override {
    pos_ = first_record_;
    chunk_.clear();
    chunk_pos_ = 0;
    in_chunk_ = false;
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
      if (pos_ >= data_end_) return false;
      if (TopRecord(message)) return true;
    }
  }

  Summary Summarize() override;

 private:
  // Reads a top-level record's header at `offset`; leaves the data's offset and length.
  Fields ReadTopHeader(uint64_t offset, uint64_t* data_offset, uint32_t* data_len,
                       std::vector<uint8_t>& storage) const {
    uint8_t len_bytes[4];
    file_.Read(offset, 4, len_bytes, "a record's header length");
    const uint32_t header_len = LoadU32(len_bytes);
    if (header_len > kMaxHeaderBytes || header_len > file_.size() - offset - 4) {
      throw ErrorAtOffset(file_.path(), offset,
                          "a record header of " + std::to_string(header_len) +
                              " bytes runs past the end of the file (truncated?)");
    }
    file_.Read(offset + 4, header_len, &storage, "a record header");
    file_.Read(offset + 4 + header_len, 4, len_bytes, "a record's data length");
    *data_len = LoadU32(len_bytes);
    *data_offset = offset + 8 + header_len;
    return Fields(storage, file_.path(), offset + 4, "record at offset " + std::to_string(offset));
  }

  // Index data (0x04) records: their data is count x 12 bytes, whatever data_len says (the 2010
  // CCNY bag's writer put a larger figure there; the reference reader also reads count x 12).
  uint64_t IndexDataLength(const Fields& f, uint64_t offset) const {
    const uint32_t ver = f.U32("ver");
    if (ver != 1)
      throw ErrorAtOffset(file_.path(), offset,
                          "index data record of version " + std::to_string(ver) + ", expected 1");
    return uint64_t{f.U32("count")} * 12;
  }

  void ReadIndexSection() {
    uint64_t pos = index_pos_;
    std::vector<uint8_t> data;
    while (pos < file_.size()) {
      uint64_t data_offset;
      uint32_t data_len;
      const Fields f = ReadTopHeader(pos, &data_offset, &data_len, buffer_);
      const uint8_t op = f.Op();
      if (op == kOpConnection) {
        file_.Read(data_offset, data_len, &data, "a connection record's data");
        AddConnection(f, data, data_offset);
      } else if (op == kOpChunkInfo) {
        const uint32_t ver = f.U32("ver");
        if (ver != 1)
          throw ErrorAtOffset(
              file_.path(), pos,
              "chunk info record of version " + std::to_string(ver) + ", expected 1");
        ChunkInfo info;
        info.pos = f.U64("chunk_pos");
        info.start_ns = f.Time("start_time");
        info.end_ns = f.Time("end_time");
        const uint32_t count = f.U32("count");
        if (uint64_t{count} * 8 != data_len) {
          throw ErrorAtOffset(file_.path(), data_offset - 4,
                              "chunk info data of " + std::to_string(uint64_t{count} * 8) +
                                  " bytes (count " + std::to_string(count) + " x 8), found " +
                                  std::to_string(data_len));
        }
        file_.Read(data_offset, data_len, &data, "a chunk info record's data");
        chunk_infos_.push_back(info);
      } else {
        throw ErrorAtOffset(file_.path(), pos,
                            "expected a connection (0x07) or chunk info (0x06) record in the index "
                            "section, found op " +
                                Hex(op));
      }
      pos = data_offset + data_len;
    }
  }

  // A connection record: header conn + topic, data a connection header.
  void AddConnection(const Fields& f, std::span<const uint8_t> data, uint64_t data_offset) {
    const uint32_t id = f.U32("conn");
    const std::string topic = f.String("topic");
    const Fields c(data, file_.path(), data_offset,
                   "connection header of connection " + std::to_string(id));
    Connection conn;
    conn.id = id;
    conn.topic = topic;
    conn.type = c.String("type");
    conn.md5sum = c.String("md5sum");
    conn.definition = c.StringOr("message_definition");
    conn.definition_encoding = conn.definition.empty() ? "" : "ros1msg";
    conn.encoding = "ros1";
    conn.callerid = c.StringOr("callerid");
    conn.latching = c.StringOr("latching") == "1";
    const auto it = by_id_.find(id);
    if (it != by_id_.end()) {
      const Connection& old = connections_[it->second];
      // Every chunk repeats the connections it uses: the same id must mean the same connection.
      if (old.topic != conn.topic || old.type != conn.type || old.md5sum != conn.md5sum) {
        throw ErrorAtOffset(file_.path(), data_offset,
                            "connection " + std::to_string(id) + " declared again as " +
                                conn.topic + " (" + conn.type + "), first as " + old.topic + " (" +
                                old.type + ")");
      }
      return;
    }
    if (!opening_) {
      throw ErrorAtOffset(file_.path(), data_offset,
                          "connection " + std::to_string(id) + " (" + conn.topic +
                              ") is not in the bag's index section");
    }
    by_id_[id] = connections_.size();
    connections_.push_back(std::move(conn));
  }

  const Connection& ConnectionOf(uint32_t id, uint64_t offset, bool in_chunk) const {
    const auto it = by_id_.find(id);
    if (it == by_id_.end()) {
      throw ErrorAtOffset(file_.path(), in_chunk ? chunk_offset_ : offset,
                          (in_chunk ? ChunkPlace(offset) + ": " : std::string()) +
                              "a message of connection " + std::to_string(id) +
                              ", which the bag never declares");
    }
    return connections_[it->second];
  }

  // A message data record (header `f`, at `at` in the file or the current chunk) into `message`;
  // false while Open scans for connections.
  bool FillMessage(const Fields& f, std::span<const uint8_t> data, uint64_t at, bool in_chunk,
                   MessageView* message) const {
    const Connection& c = ConnectionOf(f.U32("conn"), at, in_chunk);
    const int64_t time = f.Time("time");
    if (scanning_) return false;
    message->connection = &c;
    message->record_time_ns = time;
    message->data = data;
    message->file = file_.name();
    message->offset = at;
    message->offset_in_chunk = in_chunk;
    message->chunk_offset = in_chunk ? chunk_offset_ : 0;
    return true;
  }

  // One top-level record at pos_; true when it was a message (filled in).
  bool TopRecord(MessageView* message) {
    const uint64_t at = pos_;
    uint64_t data_offset;
    uint32_t data_len;
    const Fields f = ReadTopHeader(at, &data_offset, &data_len, buffer_);
    const uint8_t op = f.Op();
    uint64_t length = data_len;
    if (op == kOpIndex) length = IndexDataLength(f, at);
    if (data_offset > data_end_ || length > data_end_ - data_offset) {
      throw ErrorAtOffset(file_.path(), at,
                          "a record whose " + std::to_string(length) + " data bytes run past " +
                              (data_end_ == index_pos_ ? std::string("the index section")
                                                       : std::string("the end of the file")) +
                              " at " + std::to_string(data_end_) + " (truncated?)");
    }
    pos_ = data_offset + length;
    switch (op) {
      case kOpChunk: {
        const std::string compression = f.String("compression");
        const uint32_t size = f.U32("size");
        Codec codec;
        if (compression == "none") {
          codec = Codec::kNone;
        } else if (compression == "bz2") {
          codec = Codec::kBz2;
        } else if (compression == "lz4") {
          codec = Codec::kLz4;
        } else {
          throw ErrorAtOffset(
              file_.path(), at,
              "a chunk of unknown compression '" + compression + "' (expected none, bz2 or lz4)");
        }
        if (codec == Codec::kNone) {
          if (size != length)
            throw ErrorAtOffset(file_.path(), at,
                                "an uncompressed chunk whose size field (" + std::to_string(size) +
                                    ") differs from its data length (" + std::to_string(length) +
                                    ")");
          file_.Read(data_offset, length, &chunk_, "a chunk's data");
        } else {
          file_.Read(data_offset, length, &compressed_, "a chunk's data");
          Decompress(codec, compressed_, size, &chunk_, file_.path(), at, compression + " chunk");
        }
        chunk_offset_ = at;
        chunk_pos_ = 0;
        compressions_.insert(compression);
        ++chunks_read_;
        in_chunk_ = true;
        return false;
      }
      case kOpConnection:
        file_.Read(data_offset, length, &data_, "a connection record's data");
        AddConnection(f, data_, data_offset);
        return false;
      case kOpIndex:
      case kOpChunkInfo:
        return false;
      case kOpMessage: {
        file_.Read(data_offset, length, &data_, "a message's data");
        return FillMessage(f, data_, at, false, message);
      }
      case kOpBagHeader:
        throw ErrorAtOffset(file_.path(), at, "a second bag header record (op 0x03)");
      default:
        throw ErrorAtOffset(
            file_.path(), at,
            "unknown record op " + Hex(op) + " (a ROS 1 bag v2.0 has ops 0x02 to 0x07)");
    }
  }

  // One record of the current chunk at chunk_pos_.
  bool ChunkRecord(MessageView* message) {
    const uint64_t at = chunk_pos_;
    const size_t n = chunk_.size();
    auto fail = [&](uint64_t where, const std::string& what) { FailInChunk(where, what); };
    if (n - at < 4) fail(at, "expected a record's header length, the chunk ends");
    const uint32_t header_len = LoadU32(chunk_.data() + at);
    if (header_len > n - at - 4 || n - at - 4 - header_len < 4) {
      fail(at,
           "a record header of " + std::to_string(header_len) + " bytes runs past the chunk's end");
    }
    const uint32_t data_len = LoadU32(chunk_.data() + at + 4 + header_len);
    const uint64_t data_at = at + 8 + header_len;
    if (data_len > n - data_at)
      fail(at, "a record of " + std::to_string(data_len) + " data bytes runs past the chunk's end");
    const std::span<const uint8_t> header(chunk_.data() + at + 4, header_len);
    const std::span<const uint8_t> data(chunk_.data() + data_at, data_len);
    chunk_pos_ = data_at + data_len;
    {
      const Fields f(header, file_.path(), chunk_offset_, ChunkPlace(at));
      const uint8_t op = f.Op();
      if (op == kOpConnection) {
        AddConnection(f, data, chunk_offset_);
        return false;
      }
      if (op != kOpMessage)
        fail(at, "expected a message (0x02) or connection (0x07) record in a chunk, found op " +
                     Hex(op));
      return FillMessage(f, data, at, true, message);
    }
  }

  [[noreturn]] void FailInChunk(uint64_t where, const std::string& what) const {
    throw ErrorAtOffset(file_.path(), chunk_offset_, ChunkPlace(where) + ": " + what);
  }

  struct ChunkInfo {
    uint64_t pos = 0;
    int64_t start_ns = 0, end_ns = 0;
  };

  Source source_;
  RandomFile file_;
  uint64_t index_pos_ = 0;
  uint64_t first_record_ = 0;
  uint64_t data_end_ = 0;
  bool scanning_ = false;
  bool opening_ = true;  // connections may be added only while Open reads the index or scans
  std::vector<Connection> connections_;
  std::unordered_map<uint32_t, size_t> by_id_;
  std::vector<ChunkInfo> chunk_infos_;
  // Reading state.
  uint64_t pos_ = 0;
  std::vector<uint8_t> buffer_, data_, compressed_, chunk_;
  size_t chunk_pos_ = 0;
  uint64_t chunk_offset_ = 0;
  bool in_chunk_ = false;
  std::set<std::string> compressions_;  // seen while reading (for unindexed bags' summaries)
  uint64_t chunks_read_ = 0;
};

Summary Ros1Reader::Summarize() {
  Summary s;
  s.container = Container::kRos1;
  s.files = {file_.path()};
  s.size_bytes = file_.size();
  if (index_pos_ == 0) {
    Ros1Reader fresh(source_);
    CountAllMessages(fresh, &s);
    s.compression.assign(fresh.compressions_.begin(), fresh.compressions_.end());
    s.chunk_count = fresh.chunks_read_;
    FinishSummary(&s, connections_);
    return s;
  }
  // The index data records after each chunk give every connection's message count and times
  // without decompressing anything.
  s.from_index = true;
  std::set<std::string> compression;
  std::vector<uint8_t> header, data;
  uint64_t pos = first_record_;
  while (pos < data_end_) {
    uint64_t data_offset;
    uint32_t data_len;
    const Fields f = ReadTopHeader(pos, &data_offset, &data_len, header);
    const uint8_t op = f.Op();
    uint64_t length = data_len;
    if (op == kOpChunk) {
      compression.insert(f.String("compression"));
      ++s.chunk_count;
    } else if (op == kOpIndex) {
      length = IndexDataLength(f, pos);
      const Connection& c = ConnectionOf(f.U32("conn"), pos, false);
      file_.Read(data_offset, length, &data, "an index data record's entries");
      for (uint64_t i = 0; i < length; i += 12) {
        const int64_t t = TimeOf(data.data() + i);
        CountMessages(&s, c, 1, t, t);
      }
    } else if (op == kOpMessage) {
      const Connection& c = ConnectionOf(f.U32("conn"), pos, false);
      CountMessages(&s, c, 1, f.Time("time"), f.Time("time"));
    } else if (op != kOpConnection && op != kOpChunkInfo) {
      throw ErrorAtOffset(
          file_.path(), pos,
          "unknown record op " + Hex(op) + " (a ROS 1 bag v2.0 has ops 0x02 to 0x07)");
    }
    pos = data_offset + length;
  }
  s.compression.assign(compression.begin(), compression.end());
  FinishSummary(&s, connections_);
  return s;
}

}  // namespace

std::unique_ptr<Reader> OpenRos1(const Source& source) {
  return std::make_unique<Ros1Reader>(source);
}

}  // namespace strata::bag::detail
