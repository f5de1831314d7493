#include "formats/features/features.h"

#include <openssl/evp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "common/binary.h"
#include "common/error.h"
#include "common/file_io.h"

namespace strata::features {
namespace {

// Keypoint record: x, y, size, angle, response (f32), octave (i32), descriptor (32 bytes),
// valid (u8), point x, y, z (f32).
constexpr uint64_t kKeypointBytes = 6 * 4 + visual::kDescriptorBytes + 1 + 3 * 4;
// Cloud point: x, y, z (f32), r, g, b (u8).
constexpr uint64_t kCloudPointBytes = 3 * 4 + 3;

void Check(bool ok, const std::filesystem::path& name, uint64_t offset, const std::string& what) {
  if (!ok) throw ErrorAtOffset(name, offset, what);
}

float FiniteF32(ByteReader& r, const char* what) {
  const uint64_t at = r.offset();
  const float v = r.F32(what);
  Check(std::isfinite(v), r.file(), at, std::string(what) + " is not finite");
  return v;
}

void CheckEnd(const ByteReader& r, bool strict) {
  if (strict && r.remaining() != 0) {
    r.Fail(std::to_string(r.remaining()) + " unexpected bytes after the last record");
  }
}

}  // namespace

namespace {

void EncodeCamera(ByteWriter& w, const Intrinsics& in) {
  WriteRecord(w, [&](ByteWriter& c) {
    c.I32(in.width);
    c.I32(in.height);
    c.F64(in.fx);
    c.F64(in.fy);
    c.F64(in.cx);
    c.F64(in.cy);
  });
}

void EncodeKeyframe(ByteWriter& w, const Keyframe& k) {
  const size_t n = k.keypoints.size();
  if (k.descriptors.size() != n || k.valid.size() != n || k.points.size() != n) {
    throw Error("keyframe " + std::to_string(k.node_id) + ": " + std::to_string(n) +
                " keypoints need as many descriptors, validity flags and points");
  }
  WriteRecord(w, [&](ByteWriter& r) {
    r.I64(k.node_id);
    r.F64(k.stamp);
    r.I64(k.frame_index);
    r.U64(n);
    for (size_t i = 0; i < n; ++i) {
      const Keypoint& p = k.keypoints[i];
      r.F32(p.x);
      r.F32(p.y);
      r.F32(p.size);
      r.F32(p.angle);
      r.F32(p.response);
      r.I32(p.octave);
      r.Bytes(k.descriptors[i].data(), visual::kDescriptorBytes);
      r.U8(k.valid[i] ? 1 : 0);
      const Eigen::Vector3f q = k.valid[i] ? k.points[i] : Eigen::Vector3f::Zero();
      r.F32(q.x());
      r.F32(q.y());
      r.F32(q.z());
    }
  });
}

// The camera record's fields (`c` reads exactly the record).
Intrinsics DecodeCamera(ByteReader& c) {
  const std::filesystem::path& name = c.file();
  Intrinsics in;
  const uint64_t at = c.offset();
  in.width = c.I32("image width");
  in.height = c.I32("image height");
  Check(in.width > 0 && in.height > 0 && in.width <= static_cast<int32_t>(kMaxImageSide) &&
            in.height <= static_cast<int32_t>(kMaxImageSide),
        name, at,
        "image size " + std::to_string(in.width) + "x" + std::to_string(in.height) +
            " is not in 1.." + std::to_string(kMaxImageSide));
  for (double* v : {&in.fx, &in.fy}) {
    const uint64_t f_at = c.offset();
    *v = c.FiniteF64("focal length");
    Check(*v > 0.0, name, f_at, "focal length must be positive");
  }
  in.cx = c.FiniteF64("principal point x");
  in.cy = c.FiniteF64("principal point y");
  return in;
}

// A keyframe record's fields; `previous` is the node id of the keyframe before (none: null).
Keyframe DecodeKeyframe(ByteReader& in, const int64_t* previous) {
  const std::filesystem::path& name = in.file();
  Keyframe k;
  uint64_t at = in.offset();
  k.node_id = in.I64("node id");
  Check(k.node_id >= 0, name, at, "node id " + std::to_string(k.node_id) + " is negative");
  Check(previous == nullptr || k.node_id > *previous, name, at,
        "node id " + std::to_string(k.node_id) + " is not greater than the previous one");
  k.stamp = in.FiniteF64("stamp");
  at = in.offset();
  k.frame_index = in.I64("frame index");
  Check(k.frame_index >= 0, name, at, "frame index is negative");
  at = in.offset();
  const uint64_t n = in.Count("keypoint count", kKeypointBytes);
  Check(n <= kMaxKeypoints, name, at,
        "keypoint count " + std::to_string(n) + " exceeds " + std::to_string(kMaxKeypoints));
  k.keypoints.resize(n);
  k.descriptors.resize(n);
  k.valid.resize(n);
  k.points.resize(n);
  for (uint64_t j = 0; j < n; ++j) {
    Keypoint& p = k.keypoints[j];
    p.x = FiniteF32(in, "keypoint x");
    p.y = FiniteF32(in, "keypoint y");
    p.size = FiniteF32(in, "keypoint size");
    p.angle = FiniteF32(in, "keypoint angle");
    p.response = FiniteF32(in, "keypoint response");
    p.octave = in.I32("keypoint octave");
    in.Bytes(k.descriptors[j].data(), visual::kDescriptorBytes, "descriptor");
    at = in.offset();
    const uint8_t valid = in.U8("validity flag");
    Check(valid <= 1, name, at, "validity flag " + std::to_string(valid) + " is not 0 or 1");
    k.valid[j] = valid;
    at = in.offset();
    const float x = FiniteF32(in, "point x"), y = FiniteF32(in, "point y"),
                z = FiniteF32(in, "point z");
    Check(valid ? z > 0.0f : (x == 0.0f && y == 0.0f && z == 0.0f), name, at,
          valid ? "a valid point must have positive depth" : "an invalid point must be (0, 0, 0)");
    k.points[j] = {x, y, z};
  }
  return k;
}

}  // namespace

std::vector<uint8_t> EncodeFeatures(const FeatureFile& file) {
  ByteWriter w;
  EncodeCamera(w, file.intrinsics);
  w.U64(file.keyframes.size());
  for (const Keyframe& k : file.keyframes) EncodeKeyframe(w, k);
  return std::move(w.bytes());
}

void WriteFeatures(const std::filesystem::path& path, const FeatureFile& file) {
  WriteBinaryFile(path, kKind, kMajor, kMinor, EncodeFeatures(file));
}

FeatureFile DecodeFeatures(std::vector<uint8_t> bytes, const std::filesystem::path& name) {
  const BinaryFile bin = DecodeBinaryFile(std::move(bytes), name, kKind, kMajor);
  RecordReader records(bin, kMinor);
  FeatureFile file;
  records.Record("camera record", [&](ByteReader& c) { file.intrinsics = DecodeCamera(c); });
  const uint64_t count = records.in().Count("keyframe count", 8);
  file.keyframes.reserve(count);
  for (uint64_t i = 0; i < count; ++i) {
    const int64_t* previous = file.keyframes.empty() ? nullptr : &file.keyframes.back().node_id;
    records.Record("keyframe record",
                   [&](ByteReader& in) { file.keyframes.push_back(DecodeKeyframe(in, previous)); });
  }
  CheckEnd(records.in(), records.strict());
  return file;
}

FeatureFile ReadFeatures(const std::filesystem::path& path) {
  return DecodeFeatures(ReadFileBytes(path), path);
}

FeatureWriter::FeatureWriter(std::ostream& out, const Intrinsics& intrinsics,
                             uint64_t keyframe_count)
    : out_(out), count_(keyframe_count) {
  BinaryHeader header;
  header.kind = kKind;
  header.major = kMajor;
  header.minor = kMinor;
  ByteWriter w;
  EncodeCamera(w, intrinsics);
  w.U64(keyframe_count);
  payload_bytes_ = w.bytes().size();
  const std::vector<uint8_t> head = EncodeBinaryFile(header, w.bytes());  // payload size patched
  out_.write(reinterpret_cast<const char*>(head.data()), static_cast<std::streamsize>(head.size()));
}

void FeatureWriter::Add(const Keyframe& keyframe) {
  if (added_ >= count_) {
    throw Error("feature writer: more than the " + std::to_string(count_) + " keyframes declared");
  }
  if (keyframe.node_id <= last_node_id_) {
    throw Error("feature writer: node id " + std::to_string(keyframe.node_id) +
                " is not greater than the previous one");
  }
  ByteWriter w;
  EncodeKeyframe(w, keyframe);
  out_.write(reinterpret_cast<const char*>(w.bytes().data()),
             static_cast<std::streamsize>(w.bytes().size()));
  payload_bytes_ += w.bytes().size();
  last_node_id_ = keyframe.node_id;
  ++added_;
}

void FeatureWriter::Finish() {
  if (added_ != count_) {
    throw Error("feature writer: " + std::to_string(added_) + " keyframes added, " +
                std::to_string(count_) + " declared");
  }
  ByteWriter size;
  size.U64(payload_bytes_);
  const std::streampos end = out_.tellp();
  out_.seekp(24);  // payload size (common/binary.h)
  out_.write(reinterpret_cast<const char*>(size.bytes().data()), 8);
  out_.seekp(end);
  if (!out_) throw Error("feature writer: cannot patch the payload size (stream not seekable?)");
}

void WriteFeaturesStreamed(const std::filesystem::path& path, const Intrinsics& intrinsics,
                           uint64_t keyframe_count,
                           const std::function<void(FeatureWriter&)>& produce) {
  WriteFileAtomic(path, [&](std::ostream& out) {
    FeatureWriter writer(out, intrinsics, keyframe_count);
    produce(writer);
    writer.Finish();
  });
}

struct FeatureStream::State {
  std::unique_ptr<std::istream> in;
  std::filesystem::path name;
  uint64_t size = 0;  // bytes in the file
  uint64_t pos = 0;   // file offset of the next byte to read
  bool strict = true;
  Intrinsics intrinsics;
  uint64_t count = 0;
  uint64_t read = 0;
  int64_t last_node_id = 0;
  bool finished = false;
  std::string sha256;
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> digest{nullptr, EVP_MD_CTX_free};
  std::vector<uint8_t> buffer;

  // The next `n` bytes of the file into `buffer` (the caller checked they exist).
  const uint8_t* Read(uint64_t n) {
    buffer.resize(n);
    in->read(reinterpret_cast<char*>(buffer.data()), static_cast<std::streamsize>(n));
    if (static_cast<uint64_t>(in->gcount()) != n) {
      throw ErrorAtOffset(name, pos + static_cast<uint64_t>(in->gcount()),
                          "short read (file changed while being read?)");
    }
    if (digest) EVP_DigestUpdate(digest.get(), buffer.data(), n);
    pos += n;
    return buffer.data();
  }
  uint64_t left() const { return size - pos; }
  // A u64 count at `pos` of elements of `element_bytes`, refused like ByteReader::Count.
  uint64_t Count(const char* what, uint64_t element_bytes) {
    const uint64_t at = pos;
    if (left() < 8) {
      ByteReader r(Read(left()), buffer.size(), name, at);
      r.U64(what);  // throws: truncated
    }
    ByteReader r(Read(8), 8, name, at);
    const uint64_t n = r.U64(what);
    if (element_bytes > 0 && n > left() / element_bytes) {
      throw ErrorAtOffset(name, at,
                          std::string(what) + " of " + std::to_string(n) + " needs more than the " +
                              std::to_string(left()) + " bytes left");
    }
    return n;
  }
  // ReadRecord on the stream: `body` gets a reader over exactly the record's bytes.
  template <typename F>
  void Record(const char* what, F&& body) {
    const uint64_t n = Count(what, 1);
    const uint64_t start = pos;
    ByteReader inner(Read(n), n, name, start);
    body(inner);
    if (strict && inner.remaining() != 0) {
      inner.Fail(std::to_string(inner.remaining()) + " unexpected bytes at the end of the " + what);
    }
  }
};

FeatureStream::FeatureStream(const std::filesystem::path& path, std::string sha256) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw ErrorInFile(path, "no such file");
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) throw ErrorInFile(path, "cannot read size: " + ec.message());
  auto in = std::make_unique<std::ifstream>(path, std::ios::binary);
  if (!*in) throw ErrorInFile(path, "cannot open");
  *this = FeatureStream(std::move(in), size, path, std::move(sha256));
}

FeatureStream::FeatureStream(std::unique_ptr<std::istream> in, uint64_t size,
                             std::filesystem::path name, std::string sha256)
    : s_(std::make_unique<State>()) {
  State& s = *s_;
  s.in = std::move(in);
  s.size = size;
  s.name = std::move(name);
  s.sha256 = std::move(sha256);
  if (!s.sha256.empty()) {
    s.digest.reset(EVP_MD_CTX_new());
    if (!s.digest || EVP_DigestInit_ex(s.digest.get(), EVP_sha256(), nullptr) != 1) {
      throw Error("SHA-256 failed");
    }
  }
  const uint64_t head = std::min<uint64_t>(size, kBinaryHeaderSize);
  const BinaryHeader header = DecodeBinaryHeader(s.Read(head), head, size, s.name, kKind, kMajor);
  s.Read(header.header_size - head);  // a longer header of a later version: skipped
  s.strict = header.minor <= kMinor;
  s.Record("camera record", [&](ByteReader& c) { s.intrinsics = DecodeCamera(c); });
  s.count = s.Count("keyframe count", 8);
}

FeatureStream::~FeatureStream() = default;
FeatureStream::FeatureStream(FeatureStream&&) noexcept = default;
FeatureStream& FeatureStream::operator=(FeatureStream&&) noexcept = default;

const Intrinsics& FeatureStream::intrinsics() const { return s_->intrinsics; }
uint64_t FeatureStream::keyframe_count() const { return s_->count; }
uint64_t FeatureStream::keyframes_read() const { return s_->read; }
const std::filesystem::path& FeatureStream::name() const { return s_->name; }

bool FeatureStream::Next(Keyframe* keyframe) {
  State& s = *s_;
  if (s.finished) return false;
  if (s.read < s.count) {
    s.Record("keyframe record", [&](ByteReader& in) {
      *keyframe = DecodeKeyframe(in, s.read == 0 ? nullptr : &s.last_node_id);
    });
    s.last_node_id = keyframe->node_id;
    ++s.read;
    return true;
  }
  if (s.strict && s.left() != 0) {
    throw ErrorAtOffset(s.name, s.pos,
                        std::to_string(s.left()) + " unexpected bytes after the last record");
  }
  while (s.left() > 0) s.Read(std::min<uint64_t>(s.left(), 1 << 20));  // newer minor: skipped
  s.buffer = {};
  if (s.in->peek() != std::char_traits<char>::eof()) {
    throw ErrorAtOffset(s.name, s.pos, "file grew while being read");
  }
  if (s.digest) {
    std::array<unsigned char, EVP_MAX_MD_SIZE> d{};
    unsigned int length = 0;
    EVP_DigestFinal_ex(s.digest.get(), d.data(), &length);
    static constexpr char kHex[] = "0123456789abcdef";
    std::string hex;
    for (unsigned int i = 0; i < length; ++i) {
      hex.push_back(kHex[d[i] >> 4]);
      hex.push_back(kHex[d[i] & 15]);
    }
    if (hex != s.sha256) {
      throw ErrorInFile(s.name, "SHA-256 differs from the manifest (file changed after writing)");
    }
  }
  s.finished = true;
  return false;
}

FeatureStream OpenExtractFolder(const std::filesystem::path& dir, Manifest* manifest) {
  const std::filesystem::path manifest_path = dir / "manifest.json";
  Manifest m = ReadManifest(manifest_path, kManifestFormat, {kManifestVersion});
  const ManifestFile& ff = m.File("features", manifest_path);
  const std::filesystem::path path = ResolveInside(dir, ff.path, manifest_path);
  FeatureStream stream(path, ff.sha256);
  if (manifest) *manifest = std::move(m);
  return stream;
}

std::vector<uint8_t> EncodeNodeCloud(const NodeCloud& cloud) {
  if (cloud.colors.size() != cloud.points.size()) {
    throw Error("node cloud " + std::to_string(cloud.node_id) + ": points and colours differ");
  }
  ByteWriter w;
  WriteRecord(w, [&](ByteWriter& h) {
    h.I64(cloud.node_id);
    h.F64(cloud.stamp);
    h.F32(cloud.voxel_m);
  });
  w.U64(cloud.points.size());
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    w.F32(cloud.points[i].x());
    w.F32(cloud.points[i].y());
    w.F32(cloud.points[i].z());
    w.Bytes(cloud.colors[i].data(), 3);
  }
  return std::move(w.bytes());
}

void WriteNodeCloud(const std::filesystem::path& path, const NodeCloud& cloud) {
  WriteBinaryFile(path, kCloudKind, kMajor, kMinor, EncodeNodeCloud(cloud));
}

NodeCloud DecodeNodeCloud(std::vector<uint8_t> bytes, const std::filesystem::path& name) {
  const BinaryFile bin = DecodeBinaryFile(std::move(bytes), name, kCloudKind, kMajor);
  RecordReader records(bin, kMinor);
  ByteReader& r = records.in();
  NodeCloud cloud;
  records.Record("cloud header record", [&](ByteReader& h) {
    const uint64_t at = h.offset();
    cloud.node_id = h.I64("node id");
    Check(cloud.node_id >= 0, name, at, "node id is negative");
    cloud.stamp = h.FiniteF64("stamp");
    const uint64_t v_at = h.offset();
    cloud.voxel_m = FiniteF32(h, "voxel size");
    Check(cloud.voxel_m >= 0.0f, name, v_at, "voxel size is negative");
  });
  const uint64_t n = r.Count("point count", kCloudPointBytes);
  cloud.points.resize(n);
  cloud.colors.resize(n);
  for (uint64_t i = 0; i < n; ++i) {
    const float x = FiniteF32(r, "point x"), y = FiniteF32(r, "point y"),
                z = FiniteF32(r, "point z");
    cloud.points[i] = {x, y, z};
    r.Bytes(cloud.colors[i].data(), 3, "colour");
  }
  CheckEnd(r, records.strict());
  return cloud;
}

NodeCloud ReadNodeCloud(const std::filesystem::path& path) {
  return DecodeNodeCloud(ReadFileBytes(path), path);
}

Eigen::Isometry3d BaseFromCamera(const Manifest& manifest, const std::filesystem::path& file) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (!manifest.extra.contains("base_from_camera")) return t;
  const Json& j = manifest.extra["base_from_camera"];
  const Json* tr = j.contains("translation") ? &j["translation"] : nullptr;
  const Json* q = j.contains("rotation_xyzw") ? &j["rotation_xyzw"] : nullptr;
  auto numbers = [](const Json* a, size_t n) {
    if (a == nullptr || !a->is_array() || a->size() != n) return false;
    for (const auto& v : *a) {
      if (!v.is_number() || !std::isfinite(v.get<double>())) return false;
    }
    return true;
  };
  if (!numbers(tr, 3) || !numbers(q, 4)) {
    throw ErrorInFile(file,
                      "/base_from_camera must hold \"translation\" [3] and \"rotation_xyzw\" [4]");
  }
  const Eigen::Quaterniond quat((*q)[3].get<double>(), (*q)[0].get<double>(), (*q)[1].get<double>(),
                                (*q)[2].get<double>());
  if (std::abs(quat.norm() - 1.0) > 1e-6) {
    throw ErrorInFile(file, "/base_from_camera/rotation_xyzw is not a unit quaternion");
  }
  t.linear() = quat.toRotationMatrix();
  t.translation() << (*tr)[0].get<double>(), (*tr)[1].get<double>(), (*tr)[2].get<double>();
  return t;
}

Json IsometryToJson(const Eigen::Isometry3d& t) {
  const Eigen::Quaterniond q(t.linear());
  return Json{{"translation", {t.translation().x(), t.translation().y(), t.translation().z()}},
              {"rotation_xyzw", {q.x(), q.y(), q.z(), q.w()}}};
}

FeatureFile ReadExtractFolder(const std::filesystem::path& dir, Manifest* manifest) {
  const std::filesystem::path manifest_path = dir / "manifest.json";
  const Manifest m = ReadManifest(manifest_path, kManifestFormat, {kManifestVersion});
  const ManifestFile& ff = m.File("features", manifest_path);
  const std::filesystem::path path = ResolveInside(dir, ff.path, manifest_path);
  if (Sha256OfFile(path) != ff.sha256) {
    throw ErrorInFile(path, "SHA-256 differs from the manifest (file changed after writing)");
  }
  if (manifest) *manifest = m;
  return ReadFeatures(path);
}

std::string NodeCloudPath(int64_t node_id) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%s/%06lld.ncl", kCloudFolder,
                static_cast<long long>(node_id));
  return buffer;
}

}  // namespace strata::features
