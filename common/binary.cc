#include "common/binary.h"

#include <cmath>

#include "common/error.h"
#include "common/file_io.h"

namespace strata {
namespace {
constexpr uint8_t kMagic[4] = {0x89, 'S', 'T', 'R'};
constexpr uint8_t kMagicTail[3] = {'\r', '\n', 0x1a};
}  // namespace

void ByteWriter::F32(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  U32(bits);
}

void ByteWriter::F64(double v) {
  uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  U64(bits);
}

void ByteWriter::Bytes(const void* data, size_t size) {
  const auto* p = static_cast<const uint8_t*>(data);
  bytes_.insert(bytes_.end(), p, p + size);
}

void ByteWriter::String(std::string_view s) {
  U32(static_cast<uint32_t>(s.size()));
  Bytes(s.data(), s.size());
}

void ByteReader::Fail(const std::string& what) const { throw ErrorAtOffset(file_, offset(), what); }

void ByteReader::Need(size_t n, const char* what) const {
  if (n > size_ - pos_) {
    Fail(std::string("truncated: expected ") + what + " (" + std::to_string(n) + " bytes), " +
         std::to_string(size_ - pos_) + " left");
  }
}

uint64_t ByteReader::Get(size_t n, const char* what) {
  Need(n, what);
  uint64_t v = 0;
  for (size_t i = 0; i < n; ++i) v |= static_cast<uint64_t>(data_[pos_ + i]) << (8 * i);
  pos_ += n;
  return v;
}

uint8_t ByteReader::U8(const char* what) { return static_cast<uint8_t>(Get(1, what)); }

float ByteReader::F32(const char* what) {
  const uint32_t bits = U32(what);
  float v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

double ByteReader::F64(const char* what) {
  const uint64_t bits = U64(what);
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

double ByteReader::FiniteF64(const char* what) {
  const uint64_t at = offset();
  const double v = F64(what);
  if (!std::isfinite(v)) throw ErrorAtOffset(file_, at, std::string(what) + " is not finite");
  return v;
}

void ByteReader::Bytes(void* out, size_t size, const char* what) {
  Need(size, what);
  std::memcpy(out, data_ + pos_, size);
  pos_ += size;
}

std::string ByteReader::String(const char* what, uint32_t max_length) {
  const uint32_t length = U32(what);
  if (length > max_length) {
    Fail(std::string(what) + " length " + std::to_string(length) + " exceeds " +
         std::to_string(max_length));
  }
  Need(length, what);
  std::string s(reinterpret_cast<const char*>(data_ + pos_), length);
  pos_ += length;
  return s;
}

uint64_t ByteReader::Count(const char* what, uint64_t element_bytes) {
  const uint64_t at = offset();
  const uint64_t n = U64(what);
  if (element_bytes > 0 && n > remaining() / element_bytes) {
    throw ErrorAtOffset(file_, at,
                        std::string(what) + " of " + std::to_string(n) + " needs more than the " +
                            std::to_string(remaining()) + " bytes left");
  }
  return n;
}

void ByteReader::Skip(size_t size, const char* what) {
  Need(size, what);
  pos_ += size;
}

std::vector<uint8_t> EncodeBinaryFile(const BinaryHeader& header,
                                      const std::vector<uint8_t>& payload) {
  if (header.kind.size() != 4) throw Error("binary kind must be four characters: " + header.kind);
  ByteWriter w;
  w.Bytes(kMagic, 4);
  w.U8(header.major);
  w.Bytes(kMagicTail, 3);
  w.Bytes(header.kind.data(), 4);
  w.U16(header.minor);
  w.U16(0);
  w.U32(kBinaryHeaderSize);
  w.U32(0);
  w.U64(payload.size());
  w.Bytes(payload.data(), payload.size());
  return std::move(w.bytes());
}

void WriteBinaryFile(const std::filesystem::path& path, const std::string& kind, uint8_t major,
                     uint16_t minor, const std::vector<uint8_t>& payload) {
  BinaryHeader header;
  header.kind = kind;
  header.major = major;
  header.minor = minor;
  const std::vector<uint8_t> bytes = EncodeBinaryFile(header, payload);
  WriteFileAtomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

ByteReader BinaryFile::Payload() const {
  return ByteReader(bytes.data() + header.header_size, header.payload_size, name,
                    header.header_size);
}

BinaryHeader DecodeBinaryHeader(const uint8_t* data, size_t size, uint64_t file_size,
                                const std::filesystem::path& name, const std::string& kind,
                                uint8_t major) {
  ByteReader r(data, size, name);
  uint8_t magic[4];
  r.Bytes(magic, 4, "magic");
  if (std::memcmp(magic, kMagic, 4) != 0) {
    throw ErrorAtOffset(name, 0, "not a strata binary file (wrong magic)");
  }
  BinaryHeader header;
  header.major = r.U8("major version");
  uint8_t tail[3];
  r.Bytes(tail, 3, "magic");
  if (std::memcmp(tail, kMagicTail, 3) != 0) {
    throw ErrorAtOffset(name, 5, "corrupt magic (file mangled by a text-mode transfer?)");
  }
  char kind_chars[4];
  r.Bytes(kind_chars, 4, "kind");
  header.kind.assign(kind_chars, 4);
  if (header.kind != kind) {
    throw ErrorAtOffset(name, 8, "is a " + header.kind + " file, expected " + kind);
  }
  if (header.major != major) {
    throw ErrorAtOffset(name, 4,
                        "major version " + std::to_string(header.major) + " of " + kind +
                            " files is not supported (this build reads " + std::to_string(major) +
                            ")");
  }
  header.minor = r.U16("minor version");
  r.U16("reserved");
  header.header_size = r.U32("header size");
  r.U32("reserved");
  header.payload_size = r.U64("payload size");
  if (header.header_size < kBinaryHeaderSize || header.header_size > file_size) {
    throw ErrorAtOffset(name, 16,
                        "header size " + std::to_string(header.header_size) + " is invalid");
  }
  const uint64_t expected = uint64_t{header.header_size} + header.payload_size;
  if (header.payload_size > file_size || expected != file_size) {
    throw ErrorAtOffset(name, 24,
                        "payload size " + std::to_string(header.payload_size) +
                            " does not match the file (" + std::to_string(file_size) +
                            " bytes in all): truncated or corrupt");
  }
  return header;
}

BinaryFile DecodeBinaryFile(std::vector<uint8_t> bytes, const std::filesystem::path& name,
                            const std::string& kind, uint8_t major) {
  BinaryFile file;
  file.header = DecodeBinaryHeader(bytes.data(), bytes.size(), bytes.size(), name, kind, major);
  file.bytes = std::move(bytes);
  file.name = name;
  return file;
}

BinaryFile ReadBinaryFile(const std::filesystem::path& path, const std::string& kind,
                          uint8_t major) {
  return DecodeBinaryFile(ReadFileBytes(path), path, kind, major);
}

}  // namespace strata
