#include "formats/features/features.h"

#include <cmath>
#include <cstdio>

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

std::vector<uint8_t> EncodeFeatures(const FeatureFile& file) {
  ByteWriter w;
  WriteRecord(w, [&](ByteWriter& c) {
    c.I32(file.intrinsics.width);
    c.I32(file.intrinsics.height);
    c.F64(file.intrinsics.fx);
    c.F64(file.intrinsics.fy);
    c.F64(file.intrinsics.cx);
    c.F64(file.intrinsics.cy);
  });
  w.U64(file.keyframes.size());
  for (const Keyframe& k : file.keyframes) {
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
  return std::move(w.bytes());
}

void WriteFeatures(const std::filesystem::path& path, const FeatureFile& file) {
  WriteBinaryFile(path, kKind, kMajor, kMinor, EncodeFeatures(file));
}

FeatureFile DecodeFeatures(std::vector<uint8_t> bytes, const std::filesystem::path& name) {
  const BinaryFile bin = DecodeBinaryFile(std::move(bytes), name, kKind, kMajor);
  ByteReader r = bin.Payload();
  const uint8_t* payload = bin.bytes.data() + bin.header.header_size;
  const uint64_t base = bin.header.header_size;
  const bool strict = bin.header.minor <= kMinor;
  FeatureFile file;
  ReadRecord(r, payload, base, strict, "camera record", [&](ByteReader& c) {
    const uint64_t at = c.offset();
    file.intrinsics.width = c.I32("image width");
    file.intrinsics.height = c.I32("image height");
    Check(file.intrinsics.width > 0 && file.intrinsics.height > 0 &&
              file.intrinsics.width <= static_cast<int32_t>(kMaxImageSide) &&
              file.intrinsics.height <= static_cast<int32_t>(kMaxImageSide),
          name, at,
          "image size " + std::to_string(file.intrinsics.width) + "x" +
              std::to_string(file.intrinsics.height) + " is not in 1.." +
              std::to_string(kMaxImageSide));
    for (double* v : {&file.intrinsics.fx, &file.intrinsics.fy}) {
      const uint64_t f_at = c.offset();
      *v = c.FiniteF64("focal length");
      Check(*v > 0.0, name, f_at, "focal length must be positive");
    }
    file.intrinsics.cx = c.FiniteF64("principal point x");
    file.intrinsics.cy = c.FiniteF64("principal point y");
  });
  const uint64_t count = r.Count("keyframe count", 8);
  file.keyframes.reserve(count);
  for (uint64_t i = 0; i < count; ++i) {
    Keyframe k;
    ReadRecord(r, payload, base, strict, "keyframe record", [&](ByteReader& in) {
      uint64_t at = in.offset();
      k.node_id = in.I64("node id");
      Check(k.node_id >= 0, name, at, "node id " + std::to_string(k.node_id) + " is negative");
      Check(file.keyframes.empty() || k.node_id > file.keyframes.back().node_id, name, at,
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
              valid ? "a valid point must have positive depth"
                    : "an invalid point must be (0, 0, 0)");
        k.points[j] = {x, y, z};
      }
    });
    file.keyframes.push_back(std::move(k));
  }
  CheckEnd(r, strict);
  return file;
}

FeatureFile ReadFeatures(const std::filesystem::path& path) {
  return DecodeFeatures(ReadFileBytes(path), path);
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
  ByteReader r = bin.Payload();
  const uint8_t* payload = bin.bytes.data() + bin.header.header_size;
  const uint64_t base = bin.header.header_size;
  const bool strict = bin.header.minor <= kMinor;
  NodeCloud cloud;
  ReadRecord(r, payload, base, strict, "cloud header record", [&](ByteReader& h) {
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
  CheckEnd(r, strict);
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
