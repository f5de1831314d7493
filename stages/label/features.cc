#include "stages/label/features.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>
#include <string>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"

namespace strata::label {
namespace fs = std::filesystem;
namespace {

constexpr const char* kObjectMetadata = "object.json";
constexpr const char* kObjectFormat = "strata.object";
constexpr int kObjectVersion = 1;
// Reference images larger than this (bytes) are refused before decoding.
constexpr uint64_t kMaxImageBytes = uint64_t{64} << 20;

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool IsImageFile(const fs::path& p) {
  const std::string ext = Lower(p.extension().string());
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

cv::Ptr<cv::ORB> MakeOrb(int features, int fast_threshold, int levels, double level_scale) {
  // edgeThreshold = patchSize = 31: the descriptor's sampling pattern needs the whole patch.
  return cv::ORB::create(features, static_cast<float>(level_scale), levels, 31, 0, 2,
                         cv::ORB::HARRIS_SCORE, 31, fast_threshold);
}

// A pixel centre x in an image resized by `s` is at (x + 0.5) / s - 0.5 in the original.
float Unscale(float v, double s) { return static_cast<float>((v + 0.5) / s - 0.5); }

double SizeField(const Json& json, const char* key, const fs::path& path,
                 const std::string& where) {
  const double v = JsonNumber(json, key, path, where);
  if (!std::isfinite(v) || v < 0.0 || v > 100.0) {
    throw ErrorInFile(
        path, where + "/" + key + " = " + std::to_string(v) + " is not a size in metres (0..100)");
  }
  return v;
}

// What object.json may say about an object.
struct Metadata {
  std::vector<std::string> images;  // reference image file names; empty = every image
};

// Reads object.json (formats/objectdb/README.md): name, aliases, physical size, images. Both
// `size_m` spellings are accepted: {"width", "height", "depth"} of the imaged face, or the
// world file's [x, y, z] box (strata-sim's export: the face is y wide and z high, x deep).
Metadata ReadMetadata(const fs::path& path, objectdb::Object* object) {
  const Json json = ReadJsonFile(path);
  if (!json.is_object()) throw ErrorInFile(path, "expected a JSON object");
  const std::string format = JsonString(json, "format", path);
  if (format != kObjectFormat) {
    throw ErrorInFile(path, "format is \"" + format + "\", expected \"" + kObjectFormat + "\"");
  }
  const int64_t version = JsonInteger(json, "version", path);
  if (version != kObjectVersion) {
    throw ErrorInFile(
        path, "version " + std::to_string(version) + " is not supported (this build reads 1)");
  }
  for (const auto& [key, value] : json.items()) {
    if (key != "format" && key != "version" && key != "name" && key != "aliases" &&
        key != "size_m" && key != "images") {
      throw ErrorInFile(path, "unknown field /" + key +
                                  " (expected format, version, name, aliases, size_m, images)");
    }
  }
  Metadata meta;
  if (json.contains("name")) {
    object->name = JsonString(json, "name", path);
    if (object->name.empty() || object->name.size() > objectdb::kMaxNameLength ||
        object->name.find_first_of("/\\\n") != std::string::npos) {
      throw ErrorInFile(path, "/name must be 1.." + std::to_string(objectdb::kMaxNameLength) +
                                  " bytes without '/', '\\' or newlines");
    }
  }
  if (json.contains("aliases")) {
    const Json& aliases = JsonArray(json, "aliases", path);
    for (size_t i = 0; i < aliases.size(); ++i) {
      if (!aliases[i].is_string() || aliases[i].get<std::string>().empty()) {
        throw ErrorInFile(path, "/aliases/" + std::to_string(i) + " must be a non-empty string");
      }
      object->aliases.push_back(aliases[i].get<std::string>());
    }
  }
  if (json.contains("size_m")) {
    const Json& size = json["size_m"];
    if (size.is_array()) {
      if (size.size() != 3) throw ErrorInFile(path, "/size_m must hold 3 numbers [x, y, z]");
      Json named = {{"x", size[0]}, {"y", size[1]}, {"z", size[2]}};
      object->depth_m = SizeField(named, "x", path, "/size_m");
      object->width_m = SizeField(named, "y", path, "/size_m");
      object->height_m = SizeField(named, "z", path, "/size_m");
    } else {
      const Json& named = JsonObject(json, "size_m", path);
      for (const auto& [key, value] : named.items()) {
        if (key != "width" && key != "height" && key != "depth") {
          throw ErrorInFile(path,
                            "unknown field /size_m/" + key + " (expected width, height, depth)");
        }
      }
      if (named.contains("width")) object->width_m = SizeField(named, "width", path, "/size_m");
      if (named.contains("height")) object->height_m = SizeField(named, "height", path, "/size_m");
      if (named.contains("depth")) object->depth_m = SizeField(named, "depth", path, "/size_m");
    }
  }
  if (json.contains("images")) {
    const Json& images = JsonArray(json, "images", path);
    for (size_t i = 0; i < images.size(); ++i) {
      const std::string where = "/images/" + std::to_string(i);
      const std::string image = JsonString(images[i], "path", path, where);
      if (image.empty() || image.find_first_of("/\\") != std::string::npos || image[0] == '.') {
        throw ErrorInFile(path, where + "/path must name a file inside the object's folder");
      }
      for (const auto& [key, value] : images[i].items()) {
        if (key != "path" && key != "face" && key != "width_m" && key != "height_m") {
          throw ErrorInFile(path, "unknown field " + where + "/" + key +
                                      " (expected path, face, width_m, height_m)");
        }
      }
      if (images[i].contains("width_m"))
        object->width_m = SizeField(images[i], "width_m", path, where);
      if (images[i].contains("height_m")) {
        object->height_m = SizeField(images[i], "height_m", path, where);
      }
      meta.images.push_back(image);
    }
  }
  return meta;
}

}  // namespace

cv::Mat ToGray(const cv::Mat& image) {
  if (image.type() == CV_8UC1) return image;
  cv::Mat gray;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else if (image.type() == CV_8UC4) {
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  } else {
    throw Error("expected an 8-bit gray, BGR or BGRA image, got OpenCV type " +
                std::to_string(image.type()));
  }
  return gray;
}

std::vector<objectdb::Level> ReferenceLevels(const ReferenceFeatureOptions& options) {
  std::vector<objectdb::Level> levels;
  for (const double tilt : options.tilts) {
    const int angles = tilt > 1.0 ? std::max(options.tilt_angles, 1) : 1;
    for (int a = 0; a < angles; ++a) {
      for (const double scale : options.scales) {
        levels.push_back({scale, tilt, 180.0 * a / angles});
      }
    }
  }
  return levels;
}

objectdb::View ComputeView(const cv::Mat& image, const ReferenceFeatureOptions& options) {
  const cv::Mat gray = ToGray(image);
  objectdb::View view;
  view.width = gray.cols;
  view.height = gray.rows;
  const float w = static_cast<float>(gray.cols), h = static_cast<float>(gray.rows);
  view.outline = {cv::Point2f(-0.5f, -0.5f), cv::Point2f(w - 0.5f, -0.5f),
                  cv::Point2f(w - 0.5f, h - 0.5f), cv::Point2f(-0.5f, h - 0.5f)};
  const std::vector<objectdb::Level> levels = ReferenceLevels(options);
  std::vector<cv::Mat> descriptors;
  const cv::Mat full_mask(gray.size(), CV_8UC1, cv::Scalar(255));
  for (size_t index = 0; index < levels.size(); ++index) {
    const objectdb::Level& level = levels[index];
    cv::Mat resized, mask;
    // level_from_reference (pixel centres): rotate, compress x by tilt, scale.
    cv::Matx23d affine;
    if (level.tilt == 1.0 && level.angle_deg == 0.0) {
      const cv::Size size(static_cast<int>(std::lround(gray.cols * level.scale)),
                          static_cast<int>(std::lround(gray.rows * level.scale)));
      if (size.width < options.min_level_side || size.height < options.min_level_side) continue;
      cv::resize(gray, resized, size, 0, 0, level.scale < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
      const double sx = static_cast<double>(size.width) / gray.cols;
      const double sy = static_cast<double>(size.height) / gray.rows;
      affine = cv::Matx23d(sx, 0, 0.5 * sx - 0.5, 0, sy, 0.5 * sy - 0.5);
    } else {
      const double a = level.angle_deg * M_PI / 180.0;
      const cv::Matx22d m = cv::Matx22d(level.scale / level.tilt, 0, 0, level.scale) *
                            cv::Matx22d(std::cos(a), -std::sin(a), std::sin(a), std::cos(a));
      double min_x = 1e18, min_y = 1e18, max_x = -1e18, max_y = -1e18;
      for (const cv::Point2f& c : view.outline) {
        const cv::Vec2d p = m * cv::Vec2d(c.x, c.y);
        min_x = std::min(min_x, p[0]);
        max_x = std::max(max_x, p[0]);
        min_y = std::min(min_y, p[1]);
        max_y = std::max(max_y, p[1]);
      }
      const cv::Size size(static_cast<int>(std::ceil(max_x - min_x)),
                          static_cast<int>(std::ceil(max_y - min_y)));
      if (size.width < options.min_level_side || size.height < options.min_level_side) continue;
      affine = cv::Matx23d(m(0, 0), m(0, 1), -0.5 - min_x, m(1, 0), m(1, 1), -0.5 - min_y);
      // Anti-aliasing along the compressed axis: blur the rotated (not yet compressed) image.
      const cv::Matx23d rotate(std::cos(a) * level.scale, -std::sin(a) * level.scale, 0,
                               std::sin(a) * level.scale, std::cos(a) * level.scale, 0);
      cv::Matx23d rot = rotate;
      rot(0, 2) = affine(0, 2) * level.tilt;
      rot(1, 2) = affine(1, 2);
      const cv::Size rot_size(static_cast<int>(std::ceil(size.width * level.tilt)), size.height);
      cv::Mat rotated, rotated_mask;
      cv::warpAffine(gray, rotated, rot, rot_size, cv::INTER_LINEAR, cv::BORDER_REFLECT101);
      cv::warpAffine(full_mask, rotated_mask, rot, rot_size, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
                     cv::Scalar(0));
      const double sigma = 0.8 * std::sqrt(level.tilt * level.tilt - 1.0);
      if (sigma > 0.0) cv::GaussianBlur(rotated, rotated, cv::Size(0, 0), sigma, 0.01);
      cv::resize(rotated, resized, size, 0, 0, cv::INTER_LINEAR);
      cv::resize(rotated_mask, mask, size, 0, 0, cv::INTER_NEAREST);
      // The exact map of that resize: x' = (x + 0.5) * size.width / rot_size.width - 0.5.
      const double fx = static_cast<double>(size.width) / rot_size.width;
      affine = cv::Matx23d(rot(0, 0) * fx, rot(0, 1) * fx, (rot(0, 2) + 0.5) * fx - 0.5, rot(1, 0),
                           rot(1, 1), rot(1, 2));
    }
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat d;
    MakeOrb(options.features_per_level, options.fast_threshold, 1, 1.2)
        ->detectAndCompute(resized, mask, keypoints, d);
    cv::Matx23d inverse;
    cv::invertAffineTransform(affine, inverse);
    for (cv::KeyPoint& k : keypoints) {
      const cv::Vec3d p(k.pt.x, k.pt.y, 1.0);
      k.pt.x = std::clamp(static_cast<float>((inverse.row(0) * p)(0)), -0.49f, w - 0.51f);
      k.pt.y = std::clamp(static_cast<float>((inverse.row(1) * p)(0)), -0.49f, h - 0.51f);
      k.size = static_cast<float>(k.size / level.scale);
      k.octave = static_cast<int>(index);
      view.keypoints.push_back(k);
    }
    if (!d.empty()) descriptors.push_back(d);
  }
  if (descriptors.empty()) {
    view.descriptors = cv::Mat(0, objectdb::kDescriptorBytes, CV_8UC1);
  } else {
    cv::vconcat(descriptors, view.descriptors);
  }
  return view;
}

objectdb::Database BuildDatabase(const fs::path& folder, const ReferenceFeatureOptions& options,
                                 std::vector<fs::path>* inputs) {
  if (!fs::is_directory(folder)) throw ErrorInFile(folder, "not a folder of object folders");
  if (options.scales.empty()) throw UsageError("the reference pyramid needs at least one scale");
  objectdb::Database db;
  db.settings.levels = ReferenceLevels(options);
  db.settings.features_per_level = options.features_per_level;
  db.settings.fast_threshold = options.fast_threshold;
  std::vector<fs::path> object_dirs;
  for (const fs::directory_entry& e : fs::directory_iterator(folder)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    if (e.is_directory()) {
      object_dirs.push_back(e.path());
    } else if (name == "manifest.json" || name == "README.md") {
      continue;  // strata-sim's export lists its objects there; the folders are what counts
    } else {
      throw ErrorInFile(e.path(),
                        "unexpected file: an object database holds one folder per object");
    }
  }
  std::sort(object_dirs.begin(), object_dirs.end());
  if (object_dirs.empty()) throw ErrorInFile(folder, "no object folders");
  for (const fs::path& dir : object_dirs) {
    objectdb::Object object;
    object.name = dir.filename().string();
    if (object.name.size() > objectdb::kMaxNameLength) {
      throw ErrorInFile(
          dir, "object name longer than " + std::to_string(objectdb::kMaxNameLength) + " bytes");
    }
    std::vector<fs::path> images;
    Metadata meta;
    for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (name.empty() || name[0] == '.') continue;
      if (name == kObjectMetadata) {
        meta = ReadMetadata(e.path(), &object);
        if (inputs != nullptr) inputs->push_back(e.path());
      } else if (IsImageFile(e.path())) {
        images.push_back(e.path());
      } else {
        throw ErrorInFile(e.path(),
                          "unexpected file: expected reference images (.png, .jpg) "
                          "and an optional object.json");
      }
    }
    std::sort(images.begin(), images.end());
    if (!meta.images.empty()) {  // object.json lists the views: exactly those, in its order
      images.clear();
      for (const std::string& name : meta.images) {
        if (!fs::is_regular_file(dir / name)) {
          throw ErrorInFile(dir / kObjectMetadata, "lists image " + name + ", which is missing");
        }
        images.push_back(dir / name);
      }
    }
    if (images.empty()) throw ErrorInFile(dir, "object folder has no reference image");
    for (const fs::path& path : images) {
      const std::vector<uint8_t> bytes = ReadFileBytes(path, kMaxImageBytes);
      if (inputs != nullptr) inputs->push_back(path);
      cv::Mat image;
      try {
        image = cv::imdecode(bytes, cv::IMREAD_COLOR);
      } catch (const cv::Exception& e) {
        throw ErrorInFile(path, std::string("cannot decode the image: ") + e.what());
      }
      if (image.empty()) throw ErrorInFile(path, "cannot decode the image (expected PNG or JPEG)");
      objectdb::View view = ComputeView(image, options);
      view.source = path.filename().string();
      if (view.keypoints.size() < 8) {
        throw ErrorInFile(path, "only " + std::to_string(view.keypoints.size()) +
                                    " ORB keypoints: too small or too plain to be recognised");
      }
      object.views.push_back(std::move(view));
    }
    db.objects.push_back(std::move(object));
  }
  std::sort(db.objects.begin(), db.objects.end(),
            [](const objectdb::Object& a, const objectdb::Object& b) { return a.name < b.name; });
  for (size_t i = 1; i < db.objects.size(); ++i) {
    if (db.objects[i].name == db.objects[i - 1].name) {
      throw ErrorInFile(folder, "two objects are named \"" + db.objects[i].name + "\"");
    }
  }
  return db;
}

SceneFeatures ComputeSceneFeatures(const cv::Mat& image, const SceneFeatureOptions& options) {
  const cv::Mat gray = ToGray(image);
  SceneFeatures scene;
  scene.image_size = gray.size();
  cv::Mat input = gray;
  const double s = options.upsample;
  if (s != 1.0) {
    cv::resize(gray, input,
               cv::Size(static_cast<int>(std::lround(gray.cols * s)),
                        static_cast<int>(std::lround(gray.rows * s))),
               0, 0, s < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
  MakeOrb(options.features, options.fast_threshold, options.levels, options.level_scale)
      ->detectAndCompute(input, cv::noArray(), scene.keypoints, scene.descriptors);
  if (s != 1.0) {
    const double sx = static_cast<double>(input.cols) / gray.cols;
    const double sy = static_cast<double>(input.rows) / gray.rows;
    for (cv::KeyPoint& k : scene.keypoints) {
      k.pt.x = Unscale(k.pt.x, sx);
      k.pt.y = Unscale(k.pt.y, sy);
      k.size = static_cast<float>(k.size / s);
    }
  }
  if (scene.descriptors.empty())
    scene.descriptors = cv::Mat(0, objectdb::kDescriptorBytes, CV_8UC1);
  return scene;
}

}  // namespace strata::label
