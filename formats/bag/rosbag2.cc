// rosbag2: a folder with metadata.yaml and split files, or one .db3. The sqlite3 storage (.db3)
// is read here; the mcap storage (storage_identifier mcap) hands each split to the MCAP reader.
// Tables topics(id, name, type, serialization_format, offered_qos_profiles) and messages(id,
// topic_id, timestamp, data); schema v4 (2023) adds schema, metadata and
// message_definitions(topic_type, encoding, encoded_message_definition). Compression (metadata
// compression_format "zstd"): mode MESSAGE compresses each data blob, mode FILE each split file.
// Databases are read through Debian's libsqlite3, metadata.yaml through yaml-cpp.
#include <sqlite3.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>
#include <zstd.h>

#include <atomic>
#include <cstring>
#include <fstream>
#include <map>
#include <set>

#include "common/error.h"
#include "common/file_io.h"
#include "formats/bag/compression.h"
#include "formats/bag/file.h"
#include "formats/bag/readers.h"

namespace strata::bag::detail {
namespace {

namespace fs = std::filesystem;

constexpr uint8_t kZstdMagic[4] = {0x28, 0xb5, 0x2f, 0xfd};
constexpr uint64_t kMaxMessageBytes = uint64_t{1} << 30;

bool IsZstd(std::span<const uint8_t> data) {
  return data.size() >= 4 && std::memcmp(data.data(), kZstdMagic, 4) == 0;
}

// A URI for sqlite3_open_v2: read-only and immutable, so nothing (journal, -shm) is written beside
// a bag in a read-only folder.
std::string SqliteUri(const fs::path& path) {
  std::string uri = "file:";
  for (const char ch : fs::absolute(path).string()) {
    if (ch == '%' || ch == '?' || ch == '#') {
      char hex[4];
      std::snprintf(hex, sizeof hex, "%%%02X", static_cast<unsigned char>(ch));
      uri += hex;
    } else {
      uri += ch;
    }
  }
  return uri + "?mode=ro&immutable=1";
}

// The SQLite header's own size check (https://www.sqlite.org/fileformat.html, section 1.3): SQLite
// reads pages past the end of a truncated file as missing rather than failing, so a truncated
// database is refused here, with the offset where it ends.
void CheckSqliteHeader(const RandomFile& file) {
  uint8_t h[100];
  if (file.size() < sizeof h) {
    throw ErrorAtOffset(file.path(), file.size(),
                        "the file ends inside the 100-byte SQLite header (truncated?)");
  }
  file.Read(0, sizeof h, h, "the SQLite header");
  if (std::memcmp(h, "SQLite format 3\0", 16) != 0) {
    throw ErrorAtOffset(file.path(), 0,
                        "expected the SQLite header 'SQLite format 3' of a rosbag2 database");
  }
  auto be16 = [&](int at) { return uint32_t{h[at]} << 8 | h[at + 1]; };
  auto be32 = [&](int at) { return be16(at) << 16 | be16(at + 2); };
  const uint64_t page_size = be16(16) == 1 ? 65536 : be16(16);
  if (page_size < 512 || (page_size & (page_size - 1)) != 0) {
    throw ErrorAtOffset(file.path(), 16,
                        "an SQLite page size of " + std::to_string(page_size) +
                            " (expected a power of two from 512)");
  }
  const uint64_t pages = be32(28);
  const bool count_valid = pages != 0 && be32(24) == be32(92);
  if (count_valid && file.size() < pages * page_size) {
    throw ErrorAtOffset(file.path(), file.size(),
                        "the SQLite header declares " + std::to_string(pages) + " pages of " +
                            std::to_string(page_size) + " bytes (" +
                            std::to_string(pages * page_size) +
                            " bytes), the file ends here (truncated?)");
  }
  if (file.size() % page_size != 0) {
    throw ErrorAtOffset(file.path(), file.size() - file.size() % page_size,
                        "the file is not a whole number of " + std::to_string(page_size) +
                            "-byte SQLite pages (truncated?)");
  }
}

class Database {
 public:
  // `bytes` set: the database is these bytes (SQLite's in-memory deserialisation), named `path`.
  explicit Database(const fs::path& path,
                    std::shared_ptr<const std::vector<uint8_t>> bytes = nullptr)
      : path_(path), bytes_(std::move(bytes)) {
    CheckSqliteHeader(bytes_ ? RandomFile(bytes_, path) : RandomFile(path));
    const std::string uri = bytes_ ? std::string(":memory:") : SqliteUri(path);
    int rc = sqlite3_open_v2(uri.c_str(), &db_, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr);
    if (rc == SQLITE_OK && bytes_) {
      auto* data = const_cast<unsigned char*>(bytes_->data());
      rc = sqlite3_deserialize(db_, "main", data, static_cast<sqlite3_int64>(bytes_->size()),
                               static_cast<sqlite3_int64>(bytes_->size()),
                               SQLITE_DESERIALIZE_READONLY);
    }
    if (rc != SQLITE_OK) {
      const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw ErrorInFile(path, "cannot open as an SQLite database: " + why);
    }
  }
  ~Database() { sqlite3_close(db_); }
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  sqlite3_stmt* Prepare(const std::string& sql, const char* what) const {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
      sqlite3_finalize(stmt);
      throw Fail(std::string("not a rosbag2 database (") + what + "): " + sqlite3_errmsg(db_));
    }
    return stmt;
  }
  bool HasTable(const std::string& name) const {
    sqlite3_stmt* s =
        Prepare("SELECT 1 FROM sqlite_master WHERE type='table' AND name=?", "its table list");
    sqlite3_bind_text(s, 1, name.c_str(), -1, SQLITE_TRANSIENT);
    const int rc = sqlite3_step(s);
    sqlite3_finalize(s);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
      throw Fail(std::string("reading its table list: ") + sqlite3_errmsg(db_));
    return rc == SQLITE_ROW;
  }
  // Steps `stmt`: true for a row, false when done; an SQLite error (a corrupt page) throws.
  bool Step(sqlite3_stmt* stmt, const char* what) const {
    const int rc = sqlite3_step(stmt);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw Fail(std::string("reading ") + what + ": " + sqlite3_errmsg(db_) +
               " (SQLite reports no byte offset)");
  }
  Error Fail(const std::string& what) const { return ErrorInFile(path_, what); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  std::shared_ptr<const std::vector<uint8_t>> bytes_;
  sqlite3* db_ = nullptr;
};

struct Statement {
  sqlite3_stmt* stmt = nullptr;
  ~Statement() { sqlite3_finalize(stmt); }
};

std::string Text(sqlite3_stmt* s, int column) {
  const unsigned char* t = sqlite3_column_text(s, column);
  return t ? std::string(reinterpret_cast<const char*>(t), sqlite3_column_bytes(s, column))
           : std::string();
}

// A split file decompressed (per-file zstd) into a private temporary file, removed with it.
class TempFile {
 public:
  TempFile(const fs::path& compressed) {
    static std::atomic<int> counter{0};
    path_ = fs::temp_directory_path() / ("strata-rosbag2-" + std::to_string(::getpid()) + "-" +
                                         std::to_string(counter++) + ".db3");
    RandomFile in(compressed);
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    if (!out)
      throw ErrorInFile(path_, "cannot create a temporary file for the decompressed split file");
    std::unique_ptr<ZSTD_DStream, size_t (*)(ZSTD_DStream*)> z(ZSTD_createDStream(),
                                                               ZSTD_freeDStream);
    ZSTD_initDStream(z.get());
    std::vector<uint8_t> buf_in(ZSTD_DStreamInSize()), buf_out(ZSTD_DStreamOutSize());
    uint64_t pos = 0;
    size_t rc = 1;
    while (pos < in.size()) {
      const uint64_t n = std::min<uint64_t>(buf_in.size(), in.size() - pos);
      in.Read(pos, n, buf_in.data(), "zstd data");
      ZSTD_inBuffer input{buf_in.data(), n, 0};
      bool full = false;
      while (input.pos < input.size || full) {
        ZSTD_outBuffer output{buf_out.data(), buf_out.size(), 0};
        rc = ZSTD_decompressStream(z.get(), &output, &input);
        if (ZSTD_isError(rc)) {
          Remove();
          throw ErrorAtOffset(compressed, pos + input.pos,
                              std::string("bad zstd data: ") + ZSTD_getErrorName(rc));
        }
        out.write(reinterpret_cast<const char*>(buf_out.data()),
                  static_cast<std::streamsize>(output.pos));
        full = output.pos == output.size;
      }
      pos += n;
    }
    out.close();
    if (rc != 0 || !out) {
      Remove();
      throw ErrorAtOffset(compressed, in.size(),
                          "the zstd-compressed split file ends inside a frame (truncated?)");
    }
  }
  ~TempFile() { Remove(); }
  const fs::path& path() const { return path_; }

 private:
  void Remove() {
    std::error_code ec;
    fs::remove(path_, ec);
  }
  fs::path path_;
};

struct SplitFile {
  fs::path path;      // as named (the .zstd file for per-file compression)
  int yaml_line = 0;  // where metadata.yaml names it (0: no metadata)
};

class Rosbag2Reader : public Reader {
 public:
  explicit Rosbag2Reader(const Source& source) : bytes_(source.bytes) {
    const fs::path& path = source.path;
    if (!bytes_ && fs::is_directory(path)) {
      ReadMetadata(path / "metadata.yaml");
    } else {
      splits_.push_back({path, 0});
    }
    if (mcap_storage_) {
      if (message_zstd_ || file_zstd_) {
        throw ErrorInFile(metadata_,
                          "rosbag2 compression on mcap storage (MCAP compresses its own chunks)");
      }
      OpenMcapSplits();
      Rewind();
      return;
    }
    // Every split's topics, merged by (name, type) into one list of connections.
    for (size_t i = 0; i < splits_.size(); ++i) {
      OpenSplit(i);
      ReadTopics(i);
    }
    CloseSplit();
    Rewind();
  }

  Container container() const override { return Container::kRosbag2; }
  const std::vector<Connection>& connections() const override { return connections_; }

  void Rewind() override {
    CloseSplit();
    split_ = 0;
    for (auto& r : mcap_readers_) r->Rewind();
  }

  bool Next(MessageView* message) override {
    if (mcap_storage_) return NextMcap(message);
    for (;;) {
      if (!db_) {
        if (split_ >= splits_.size()) return false;
        OpenSplit(split_);
        messages_.stmt = db_->Prepare(
            "SELECT id, topic_id, timestamp, data FROM messages ORDER BY timestamp, id",
            "table messages(id, topic_id, timestamp, data)");
      }
      if (!db_->Step(messages_.stmt, "table messages")) {
        CloseSplit();
        ++split_;
        continue;
      }
      sqlite3_stmt* s = messages_.stmt;
      const int64_t id = sqlite3_column_int64(s, 0);
      const int64_t topic_id = sqlite3_column_int64(s, 1);
      const int64_t stamp = sqlite3_column_int64(s, 2);
      const auto* blob = static_cast<const uint8_t*>(sqlite3_column_blob(s, 3));
      const std::span<const uint8_t> data(blob, static_cast<size_t>(sqlite3_column_bytes(s, 3)));
      const auto& ids = topic_ids_[split_];
      const auto it = ids.find(topic_id);
      if (it == ids.end()) {
        throw db_->Fail("message row " + std::to_string(id) + " has topic_id " +
                        std::to_string(topic_id) + ", which table topics does not hold");
      }
      message->connection = &connections_[it->second];
      message->record_time_ns = stamp;
      message->file = file_name_;
      message->offset = static_cast<uint64_t>(id);
      message->offset_in_chunk = false;
      message->chunk_offset = 0;
      // Per-message compression: metadata says so, or (a lone .db3) the blob starts with the zstd
      // magic, which CDR (00 01 00 00) and ROS 1 data never do.
      if (message_zstd_ || (metadata_.empty() && IsZstd(data))) {
        DecompressZstdUnknownSize(data, kMaxMessageBytes, &buffer_, db_->path(),
                                  static_cast<uint64_t>(id), "zstd-compressed message (row id)");
        message->data = buffer_;
      } else {
        message->data = data;
      }
      return true;
    }
  }

  Summary Summarize() override {
    if (mcap_storage_) return SummarizeMcap();
    // Counts and times from each database's own rows (an indexed query; no blob is read).
    Summary s;
    s.container = Container::kRosbag2;
    s.from_index = true;
    s.compression = {message_zstd_ || file_zstd_ ? "zstd" : "none"};
    for (size_t i = 0; i < splits_.size(); ++i) {
      s.files.push_back(splits_[i].path);
      std::error_code ec;
      s.size_bytes += bytes_ ? bytes_->size() : fs::file_size(splits_[i].path, ec);
      std::unique_ptr<TempFile> temp;
      if (file_zstd_) temp = std::make_unique<TempFile>(splits_[i].path);
      const Database db(temp ? temp->path() : splits_[i].path, bytes_);
      Statement q{
          db.Prepare("SELECT topic_id, COUNT(*), MIN(timestamp), MAX(timestamp) FROM messages "
                     "GROUP BY topic_id",
                     "table messages")};
      while (db.Step(q.stmt, "table messages")) {
        const auto it = topic_ids_[i].find(sqlite3_column_int64(q.stmt, 0));
        if (it == topic_ids_[i].end())
          throw db.Fail("messages of a topic_id that table topics does not hold");
        const Connection& c = connections_[it->second];
        const int64_t n = sqlite3_column_int64(q.stmt, 1);
        const int64_t first = sqlite3_column_int64(q.stmt, 2);
        const int64_t last = sqlite3_column_int64(q.stmt, 3);
        CountMessages(&s, c, static_cast<uint64_t>(n), first, last);
      }
    }
    FinishSummary(&s, connections_);
    return s;
  }

 private:
  // rosbag2's mcap storage: each split file is an MCAP file, read by the MCAP reader; channels are
  // merged by (topic, type) across the splits as sqlite3 topics are.
  void OpenMcapSplits() {
    for (size_t i = 0; i < splits_.size(); ++i) {
      mcap_readers_.push_back(OpenMcap({splits_[i].path, nullptr}));
      topic_ids_.emplace_back();
      for (const Connection& channel : mcap_readers_.back()->connections()) {
        topic_ids_[i][channel.id] = Merge(channel);
      }
    }
  }

  // The index of the connection for (topic, type), added when new.
  size_t Merge(Connection c) {
    for (size_t k = 0; k < connections_.size(); ++k) {
      if (connections_[k].topic == c.topic && connections_[k].type == c.type) return k;
    }
    c.id = static_cast<uint32_t>(connections_.size());
    connections_.push_back(std::move(c));
    return connections_.size() - 1;
  }

  bool NextMcap(MessageView* message) {
    while (split_ < mcap_readers_.size()) {
      if (mcap_readers_[split_]->Next(message)) {
        message->connection = &connections_[topic_ids_[split_].at(message->connection->id)];
        return true;
      }
      ++split_;
    }
    return false;
  }

  Summary SummarizeMcap() {
    Summary s;
    s.container = Container::kRosbag2;
    s.from_index = true;
    std::set<std::string> compression;
    for (size_t i = 0; i < mcap_readers_.size(); ++i) {
      const Summary part = mcap_readers_[i]->Summarize();
      s.files.push_back(splits_[i].path);
      s.size_bytes += part.size_bytes;
      s.chunk_count += part.chunk_count;
      s.from_index = s.from_index && part.from_index;
      compression.insert(part.compression.begin(), part.compression.end());
      for (const TopicSummary& t : part.topics) {
        if (t.message_count == 0) continue;
        const size_t k = topic_ids_[i].at(t.connection_ids.front());
        CountMessages(&s, connections_[k], t.message_count, t.first_time_ns, t.last_time_ns);
      }
    }
    s.compression.assign(compression.begin(), compression.end());
    FinishSummary(&s, connections_);
    return s;
  }

  void ReadMetadata(const fs::path& yaml_path) {
    metadata_ = yaml_path;
    YAML::Node root;
    try {
      root = YAML::LoadFile(yaml_path.string());
    } catch (const YAML::Exception& e) {
      throw ErrorAtLine(yaml_path, e.mark.line + 1, "not valid YAML: " + e.msg);
    }
    try {
      const YAML::Node info = root["rosbag2_bagfile_information"];
      if (!info || !info.IsMap())
        throw ErrorAtLine(yaml_path, 1, "expected the map rosbag2_bagfile_information");
      const std::string storage =
          info["storage_identifier"] ? info["storage_identifier"].as<std::string>() : "sqlite3";
      if (storage == "mcap") {
        mcap_storage_ = true;
      } else if (storage != "sqlite3") {
        throw ErrorAtLine(yaml_path, info["storage_identifier"].Mark().line + 1,
                          "storage_identifier '" + storage + "' (expected sqlite3 or mcap)");
      }
      const std::string format =
          info["compression_format"] ? info["compression_format"].as<std::string>() : "";
      const std::string mode =
          info["compression_mode"] ? info["compression_mode"].as<std::string>() : "";
      if (!format.empty() && format != "zstd") {
        throw ErrorAtLine(yaml_path, info["compression_format"].Mark().line + 1,
                          "compression_format '" + format + "' (expected zstd or none)");
      }
      if (!format.empty()) {
        if (mode == "MESSAGE" || mode == "message") {
          message_zstd_ = true;
        } else if (mode == "FILE" || mode == "file") {
          file_zstd_ = true;
        } else {
          throw ErrorAtLine(yaml_path,
                            info["compression_mode"] ? info["compression_mode"].Mark().line + 1 : 1,
                            "compression_mode '" + mode + "' (expected FILE or MESSAGE)");
        }
      }
      const YAML::Node files = info["relative_file_paths"];
      if (!files || !files.IsSequence() || files.size() == 0) {
        throw ErrorAtLine(yaml_path, info.Mark().line + 1,
                          "expected relative_file_paths, a list of the split files");
      }
      for (const YAML::Node& f : files) {
        const int line = f.Mark().line + 1;
        const std::string name = f.as<std::string>();
        fs::path p;
        try {
          p = ResolveInside(yaml_path.parent_path(), name, yaml_path);
        } catch (const Error& e) {
          throw ErrorAtLine(yaml_path, line, e.what());
        }
        std::error_code ec;
        if (!fs::is_regular_file(p, ec)) {
          throw ErrorAtLine(yaml_path, line,
                            "names the split file '" + name + "', which does not exist");
        }
        splits_.push_back({p, line});
      }
    } catch (const YAML::Exception& e) {
      throw ErrorAtLine(yaml_path, e.mark.line + 1, "unexpected value: " + e.msg);
    }
  }

  void OpenSplit(size_t i) {
    CloseSplit();
    if (file_zstd_) temp_ = std::make_unique<TempFile>(splits_[i].path);
    db_ = std::make_unique<Database>(temp_ ? temp_->path() : splits_[i].path, bytes_);
    file_name_ = splits_[i].path.string();
  }

  void CloseSplit() {
    sqlite3_finalize(messages_.stmt);
    messages_.stmt = nullptr;
    db_.reset();
    temp_.reset();
  }

  void ReadTopics(size_t split) {
    std::map<std::string, std::pair<std::string, std::string>>
        definitions;  // type -> encoding, text
    if (db_->HasTable("message_definitions")) {
      Statement q{db_->Prepare(
          "SELECT topic_type, encoding, encoded_message_definition FROM message_definitions",
          "table message_definitions")};
      while (db_->Step(q.stmt, "table message_definitions")) {
        std::string encoding = Text(q.stmt, 1);
        std::string text = Text(q.stmt, 2);
        if (text.empty() || (encoding != "ros2msg" && encoding != "ros2idl"))
          encoding.clear(), text.clear();
        definitions[Text(q.stmt, 0)] = {encoding, text};
      }
    }
    Statement q{db_->Prepare("SELECT id, name, type, serialization_format FROM topics ORDER BY id",
                             "table topics(id, name, type, serialization_format)")};
    if (!db_->HasTable("messages"))
      throw db_->Fail("not a rosbag2 database: it has no table messages");
    topic_ids_.emplace_back();
    while (db_->Step(q.stmt, "table topics")) {
      Connection c;
      c.topic = Text(q.stmt, 1);
      c.type = Text(q.stmt, 2);
      c.encoding = Text(q.stmt, 3);
      const auto d = definitions.find(c.type);
      if (d != definitions.end()) {
        c.definition_encoding = d->second.first;
        c.definition = d->second.second;
      }
      const size_t index = Merge(std::move(c));
      topic_ids_[split][sqlite3_column_int64(q.stmt, 0)] = index;
    }
  }

  std::shared_ptr<const std::vector<uint8_t>> bytes_;  // a lone database in memory
  fs::path metadata_;
  std::vector<SplitFile> splits_;
  bool message_zstd_ = false;
  bool file_zstd_ = false;
  bool mcap_storage_ = false;
  std::vector<std::unique_ptr<Reader>> mcap_readers_;  // mcap storage: one per split
  std::vector<Connection> connections_;
  std::vector<std::map<int64_t, size_t>> topic_ids_;  // per split: topics.id -> connection index
  // Reading state.
  size_t split_ = 0;
  std::unique_ptr<TempFile> temp_;
  std::unique_ptr<Database> db_;
  Statement messages_;
  std::string file_name_;
  std::vector<uint8_t> buffer_;
};

}  // namespace

std::unique_ptr<Reader> OpenRosbag2(const Source& source) {
  return std::make_unique<Rosbag2Reader>(source);
}

}  // namespace strata::bag::detail
