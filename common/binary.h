#pragma once
// Our binary container: a fixed little-endian header written field by field, then a payload.
//
//   offset size  field
//   0      4     magic  "\x89STR"
//   4      1     major version (uint8) — part of the magic: a reader refuses a major it lacks
//   5      3     "\r\n\x1a" — catches text-mode and truncation-at-EOF corruption, as PNG does
//   8      4     kind, four ASCII characters naming the content (e.g. "SCAN", "FEAT")
//   12     2     minor version (uint16): readers accept any minor of a major they know and
//                skip what they do not understand (fields are only ever appended)
//   14     2     reserved, zero
//   16     4     header size in bytes (uint32, >= 32): the payload starts here
//   20     4     reserved, zero
//   24     8     payload size in bytes (uint64): the file must be exactly header + payload
//
// ByteWriter/ByteReader do the field-by-field encoding; the reader checks every length against
// the bytes that remain before it allocates, so absurd declared sizes fail cleanly.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace strata {

inline constexpr uint32_t kBinaryHeaderSize = 32;

struct BinaryHeader {
  uint8_t major = 1;
  std::string kind;  // exactly four ASCII characters
  uint16_t minor = 0;
  uint32_t header_size = kBinaryHeaderSize;
  uint64_t payload_size = 0;
};

class ByteWriter {
 public:
  void U8(uint8_t v) { bytes_.push_back(v); }
  void U16(uint16_t v) { Put(v); }
  void U32(uint32_t v) { Put(v); }
  void U64(uint64_t v) { Put(v); }
  void I32(int32_t v) { Put(static_cast<uint32_t>(v)); }
  void I64(int64_t v) { Put(static_cast<uint64_t>(v)); }
  void F32(float v);
  void F64(double v);
  void Bytes(const void* data, size_t size);
  // A length-prefixed (uint32) string.
  void String(std::string_view s);
  const std::vector<uint8_t>& bytes() const { return bytes_; }
  std::vector<uint8_t>& bytes() { return bytes_; }

 private:
  template <typename T>
  void Put(T v) {
    for (size_t i = 0; i < sizeof(T); ++i) bytes_.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  std::vector<uint8_t> bytes_;
};

// Reads fields from a byte range; every read past the end throws Error naming the file, the
// offset and the field expected there.
class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size, std::filesystem::path file, uint64_t base_offset = 0)
      : data_(data), size_(size), file_(std::move(file)), base_offset_(base_offset) {}

  uint8_t U8(const char* what);
  uint16_t U16(const char* what) { return static_cast<uint16_t>(Get(2, what)); }
  uint32_t U32(const char* what) { return static_cast<uint32_t>(Get(4, what)); }
  uint64_t U64(const char* what) { return Get(8, what); }
  int32_t I32(const char* what) { return static_cast<int32_t>(U32(what)); }
  int64_t I64(const char* what) { return static_cast<int64_t>(U64(what)); }
  float F32(const char* what);
  double F64(const char* what);
  // A finite double; NaN or infinity is an error naming the field.
  double FiniteF64(const char* what);
  void Bytes(void* out, size_t size, const char* what);
  std::string String(const char* what, uint32_t max_length = 1 << 20);
  // A count of elements of `element_bytes` each, refused if the remaining bytes cannot hold it.
  uint64_t Count(const char* what, uint64_t element_bytes);
  void Skip(size_t size, const char* what);

  size_t remaining() const { return size_ - pos_; }
  uint64_t offset() const { return base_offset_ + pos_; }
  const std::filesystem::path& file() const { return file_; }
  [[noreturn]] void Fail(const std::string& what) const;

 private:
  uint64_t Get(size_t n, const char* what);
  void Need(size_t n, const char* what) const;
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  std::filesystem::path file_;
  uint64_t base_offset_;
};

// Length-prefixed (u64) records, so a later minor version can append fields to a record and
// older readers skip them. WriteRecord: `body` fills the record.
template <typename F>
void WriteRecord(ByteWriter& w, F&& body) {
  ByteWriter inner;
  body(inner);
  w.U64(inner.bytes().size());
  w.Bytes(inner.bytes().data(), inner.bytes().size());
}

// ReadRecord: `body` gets a reader over exactly the record's bytes (`payload` is the buffer `r`
// reads, starting at file offset `payload_offset`). Bytes it leaves are fields of a newer minor
// and are skipped; with `strict` (a file of the minor this build writes) they are an error.
template <typename F>
void ReadRecord(ByteReader& r, const uint8_t* payload, uint64_t payload_offset, bool strict,
                const char* what, F&& body) {
  const uint64_t size = r.Count(what, 1);
  const uint64_t start = r.offset();
  ByteReader inner(payload + (start - payload_offset), size, r.file(), start);
  body(inner);
  if (strict && inner.remaining() != 0) {
    inner.Fail(std::to_string(inner.remaining()) + " unexpected bytes at the end of the " + what);
  }
  r.Skip(size, what);
}

// Serialises header + payload into one buffer (header_size = 32, payload_size = payload.size()).
std::vector<uint8_t> EncodeBinaryFile(const BinaryHeader& header,
                                      const std::vector<uint8_t>& payload);

// Writes header + payload atomically.
void WriteBinaryFile(const std::filesystem::path& path, const std::string& kind, uint8_t major,
                     uint16_t minor, const std::vector<uint8_t>& payload);

// A file read and checked: the magic, the kind, a known major version, the sizes against the
// file's length. `payload` is a reader positioned at the payload.
struct BinaryFile {
  BinaryHeader header;
  std::vector<uint8_t> bytes;
  std::filesystem::path name;  // for error messages
  ByteReader Payload() const;
};

// The payload of a decoded file read as records: the preamble every record reader shares.
// `reader_minor` is the newest minor version this build writes: a file of that minor or older
// must hold nothing this build does not know (strict); a newer minor may append fields to a
// record, which are skipped.
class RecordReader {
 public:
  RecordReader(const BinaryFile& file, uint16_t reader_minor)
      : in_(file.Payload()),
        payload_(file.bytes.data() + file.header.header_size),
        base_(file.header.header_size),
        strict_(file.header.minor <= reader_minor) {}
  ByteReader& in() { return in_; }
  bool strict() const { return strict_; }
  // ReadRecord on the payload.
  template <typename F>
  void Record(const char* what, F&& body) {
    ReadRecord(in_, payload_, base_, strict_, what, std::forward<F>(body));
  }
  // ReadRecord on a record being read (nested records).
  template <typename F>
  void Record(ByteReader& outer, const char* what, F&& body) {
    ReadRecord(outer, payload_, base_, strict_, what, std::forward<F>(body));
  }

 private:
  ByteReader in_;
  const uint8_t* payload_;
  uint64_t base_;
  bool strict_;
};

// Reads `path` and checks it is a `kind` file of major version `major`; throws Error otherwise
// ("FILE: offset 4: major version 7 of SCAN files is not supported (this build reads 1)").
BinaryFile ReadBinaryFile(const std::filesystem::path& path, const std::string& kind,
                          uint8_t major);
// The header checks of DecodeBinaryFile on the first `size` bytes of a file of `file_size` bytes
// (readers that stream a file: pass its first 32 bytes, or all of it when shorter). Same errors.
BinaryHeader DecodeBinaryHeader(const uint8_t* data, size_t size, uint64_t file_size,
                                const std::filesystem::path& name, const std::string& kind,
                                uint8_t major);
// Same checks on bytes already in memory (fuzz targets, tests).
BinaryFile DecodeBinaryFile(std::vector<uint8_t> bytes, const std::filesystem::path& name,
                            const std::string& kind, uint8_t major);

}  // namespace strata
