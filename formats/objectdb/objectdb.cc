#include "formats/objectdb/objectdb.h"

#include <cmath>
#include <set>

#include "common/binary.h"
#include "common/error.h"
#include "common/file_io.h"

namespace strata::objectdb {
namespace {

// Bytes of one keypoint record: x, y, size, angle, response (F32) and the level index (U32).
constexpr uint64_t kKeypointBytes = 6 * 4;
constexpr uint32_t kMaxLevels = 1024;
constexpr uint32_t kMaxAliases = 1024;

void Check(bool ok, const std::filesystem::path& name, uint64_t offset, const std::string& what) {
  if (!ok) throw ErrorAtOffset(name, offset, what);
}

void CheckName(const std::string& s, const char* what, const ByteReader& r, uint64_t at) {
  Check(!s.empty(), r.file(), at, std::string(what) + " is empty");
  for (const char c : s) {
    Check(c != '/' && c != '\\' && c != '\0' && c != '\n', r.file(), at,
          std::string(what) + " \"" + s + "\" contains a '/', '\\', newline or NUL character");
  }
}

float FiniteF32(ByteReader& r, const char* what) {
  const uint64_t at = r.offset();
  const float v = r.F32(what);
  Check(std::isfinite(v), r.file(), at, std::string(what) + " is not finite");
  return v;
}

}  // namespace

std::vector<uint8_t> EncodePayload(const Database& database) {
  ByteWriter w;
  WriteRecord(w, [&](ByteWriter& s) {
    s.String(database.settings.detector);
    s.U32(static_cast<uint32_t>(database.settings.levels.size()));
    for (const Level& level : database.settings.levels) {
      s.F64(level.scale);
      s.F64(level.tilt);
      s.F64(level.angle_deg);
    }
    s.I32(database.settings.features_per_level);
    s.I32(database.settings.fast_threshold);
  });
  w.U64(database.objects.size());
  for (const Object& object : database.objects) {
    WriteRecord(w, [&](ByteWriter& o) {
      o.String(object.name);
      o.U32(static_cast<uint32_t>(object.aliases.size()));
      for (const std::string& alias : object.aliases) o.String(alias);
      o.F64(object.width_m);
      o.F64(object.height_m);
      o.F64(object.depth_m);
      o.U64(object.views.size());
      for (const View& view : object.views) {
        WriteRecord(o, [&](ByteWriter& v) {
          v.String(view.source);
          v.I32(view.width);
          v.I32(view.height);
          for (const cv::Point2f& p : view.outline) {
            v.F32(p.x);
            v.F32(p.y);
          }
          const size_t n = view.keypoints.size();
          if (view.descriptors.rows != static_cast<int>(n) ||
              (n > 0 &&
               (view.descriptors.cols != kDescriptorBytes || view.descriptors.type() != CV_8UC1))) {
            throw Error("object " + object.name + " view " + view.source + ": " +
                        std::to_string(n) + " keypoints need a " + std::to_string(n) + "x" +
                        std::to_string(kDescriptorBytes) + " CV_8UC1 descriptor matrix");
          }
          v.U64(n);
          for (const cv::KeyPoint& k : view.keypoints) {
            v.F32(k.pt.x);
            v.F32(k.pt.y);
            v.F32(k.size);
            v.F32(k.angle);
            v.F32(k.response);
            v.U32(static_cast<uint32_t>(k.octave));
          }
          for (size_t i = 0; i < n; ++i) {
            v.Bytes(view.descriptors.ptr<uint8_t>(static_cast<int>(i)), kDescriptorBytes);
          }
        });
      }
    });
  }
  return std::move(w.bytes());
}

void WriteDatabase(const std::filesystem::path& path, const Database& database) {
  WriteBinaryFile(path, kKind, kMajor, kMinor, EncodePayload(database));
}

Database DecodeDatabase(std::vector<uint8_t> bytes, const std::filesystem::path& name) {
  const BinaryFile file = DecodeBinaryFile(std::move(bytes), name, kKind, kMajor);
  RecordReader records(file, kMinor);
  ByteReader& r = records.in();
  Database db;
  records.Record("feature settings", [&](ByteReader& s) {
    uint64_t at = s.offset();
    db.settings.detector = s.String("detector name", kMaxNameLength);
    Check(db.settings.detector == "ORB", name, at,
          "detector \"" + db.settings.detector + "\" is not supported (this build reads ORB)");
    at = s.offset();
    const uint32_t level_count = s.U32("level count");
    Check(level_count >= 1 && level_count <= kMaxLevels, name, at,
          "level count " + std::to_string(level_count) + " is not in 1.." +
              std::to_string(kMaxLevels));
    for (uint32_t i = 0; i < level_count; ++i) {
      Level level;
      at = s.offset();
      level.scale = s.FiniteF64("level scale");
      Check(level.scale > 0.0 && level.scale <= 16.0, name, at,
            "level scale " + std::to_string(level.scale) + " is not in (0, 16]");
      at = s.offset();
      level.tilt = s.FiniteF64("level tilt");
      Check(level.tilt >= 1.0 && level.tilt <= 16.0, name, at,
            "level tilt " + std::to_string(level.tilt) + " is not in [1, 16]");
      at = s.offset();
      level.angle_deg = s.FiniteF64("level angle");
      Check(level.angle_deg >= -360.0 && level.angle_deg <= 360.0, name, at,
            "level angle " + std::to_string(level.angle_deg) + " is not in [-360, 360] degrees");
      db.settings.levels.push_back(level);
    }
    db.settings.features_per_level = s.I32("features per level");
    db.settings.fast_threshold = s.I32("FAST threshold");
  });
  const uint64_t count_at = r.offset();
  const uint64_t object_count = r.Count("object count", 8);
  std::set<std::string> names;
  for (uint64_t i = 0; i < object_count; ++i) {
    Object object;
    records.Record("object record", [&](ByteReader& o) {
      uint64_t at = o.offset();
      object.name = o.String("object name", kMaxNameLength);
      CheckName(object.name, "object name", o, at);
      Check(names.insert(object.name).second, name, at,
            "object name \"" + object.name + "\" appears twice");
      Check(names.size() == 1 || *names.rbegin() == object.name, name, at,
            "object \"" + object.name + "\" is out of order (objects are sorted by name)");
      at = o.offset();
      const uint32_t alias_count = o.U32("alias count");
      Check(
          alias_count <= kMaxAliases, name, at,
          "alias count " + std::to_string(alias_count) + " exceeds " + std::to_string(kMaxAliases));
      for (uint32_t a = 0; a < alias_count; ++a) {
        at = o.offset();
        object.aliases.push_back(o.String("alias", kMaxNameLength));
        Check(!object.aliases.back().empty(), name, at, "alias is empty");
      }
      for (double* size : {&object.width_m, &object.height_m, &object.depth_m}) {
        at = o.offset();
        *size = o.FiniteF64("physical size");
        Check(*size >= 0.0, name, at, "physical size is negative");
      }
      const uint64_t view_count = o.Count("view count", 8);
      for (uint64_t v = 0; v < view_count; ++v) {
        View view;
        records.Record(o, "view record", [&](ByteReader& in) {
          at = in.offset();
          view.source = in.String("view source", kMaxNameLength);
          CheckName(view.source, "view source", in, at);
          at = in.offset();
          view.width = in.I32("view width");
          view.height = in.I32("view height");
          Check(view.width > 0 && view.height > 0 &&
                    view.width <= static_cast<int32_t>(kMaxImageSide) &&
                    view.height <= static_cast<int32_t>(kMaxImageSide),
                name, at,
                "view size " + std::to_string(view.width) + "x" + std::to_string(view.height) +
                    " is not in 1.." + std::to_string(kMaxImageSide));
          for (cv::Point2f& p : view.outline) {
            p.x = FiniteF32(in, "outline x");
            p.y = FiniteF32(in, "outline y");
          }
          const uint64_t n = in.Count("keypoint count", kKeypointBytes + kDescriptorBytes);
          view.keypoints.resize(n);
          for (cv::KeyPoint& k : view.keypoints) {
            at = in.offset();
            k.pt.x = FiniteF32(in, "keypoint x");
            k.pt.y = FiniteF32(in, "keypoint y");
            Check(k.pt.x > -1.0f && k.pt.y > -1.0f && k.pt.x < view.width && k.pt.y < view.height,
                  name, at,
                  "keypoint (" + std::to_string(k.pt.x) + ", " + std::to_string(k.pt.y) +
                      ") is outside the " + std::to_string(view.width) + "x" +
                      std::to_string(view.height) + " reference image");
            k.size = FiniteF32(in, "keypoint size");
            k.angle = FiniteF32(in, "keypoint angle");
            k.response = FiniteF32(in, "keypoint response");
            at = in.offset();
            const uint32_t level = in.U32("keypoint level index");
            Check(level < db.settings.levels.size(), name, at,
                  "keypoint level index " + std::to_string(level) + " but the file has " +
                      std::to_string(db.settings.levels.size()) + " levels");
            k.octave = static_cast<int>(level);
          }
          view.descriptors.create(static_cast<int>(n), kDescriptorBytes, CV_8UC1);
          for (uint64_t k = 0; k < n; ++k) {
            in.Bytes(view.descriptors.ptr<uint8_t>(static_cast<int>(k)), kDescriptorBytes,
                     "descriptor");
          }
        });
        object.views.push_back(std::move(view));
      }
    });
    db.objects.push_back(std::move(object));
  }
  if (records.strict() && r.remaining() != 0) {
    throw ErrorAtOffset(name, r.offset(),
                        std::to_string(r.remaining()) + " bytes after the last of " +
                            std::to_string(object_count) + " objects (count at offset " +
                            std::to_string(count_at) + ")");
  }
  return db;
}

Database ReadDatabase(const std::filesystem::path& path) {
  return DecodeDatabase(ReadFileBytes(path), path);
}

}  // namespace strata::objectdb
