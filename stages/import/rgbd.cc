// TUM RGB-D and ICL-NUIM / Redwood folders -> Strata log (RGB-D only, base = camera).
//
//   rgb.txt, depth.txt     "# comment" lines, then "stamp path" per line (TUM)
//   associations file      "stamp_rgb rgb_path stamp_depth depth_path" per line (TUM associate.py)
//   rgbd.match             "depth_path color_path" per line, no stamps (Open3D / Redwood)
//   intrinsics.txt         "# comment" lines, then "width height fx fy cx cy depth_scale"
//   groundtruth (TUM)      "stamp tx ty tz qx qy qz qw", camera-to-world
//   trajectory.log         Redwood: per frame "id id n" then 4 rows of the camera-to-world matrix
//
// See README.md for the association and ground-truth rules.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/text.h"
#include "formats/log/log.h"
#include "formats/trajectory/tum.h"
#include "stages/import/import.h"
#include "stages/import/import_util.h"

namespace strata::import {
namespace fs = std::filesystem;

namespace {

constexpr uint64_t kMaxIndexBytes = uint64_t{256} << 20;

struct Stamped {
  double stamp = 0;
  std::string path;  // relative to the dataset folder
  int64_t line = 0;
};

struct Frame {
  double stamp = 0;          // the depth image's stamp
  std::string color, depth;  // relative to the dataset folder
  fs::path index;            // file that named the images
  int64_t line = 0;
};

struct Intrinsics {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0, depth_scale = 0;
  std::string source;
};

double Number(const fs::path& file, int64_t line, std::string_view token, const char* what) {
  return text::FiniteNumber(file, line, token, what);
}

// The data lines of a text index: fields of each non-blank, non-'#' line with its number.
std::vector<std::pair<int64_t, std::vector<std::string_view>>> DataLines(const std::string& text) {
  std::vector<std::pair<int64_t, std::vector<std::string_view>>> out;
  text::Lines lines(text);
  std::string_view line;
  while (lines.Next(&line)) {
    auto fields = text::Fields(line);
    if (fields.empty() || fields[0].front() == '#') continue;
    out.emplace_back(lines.number(), std::move(fields));
  }
  return out;
}

void CheckIncreasing(const fs::path& file, int64_t line, double previous, double stamp,
                     bool have_previous) {
  if (have_previous && !(stamp > previous)) {
    char what[160];
    std::snprintf(what, sizeof what,
                  "stamp %.6f is not after the previous one %.6f (stamps must increase)", stamp,
                  previous);
    throw ErrorAtLine(file, line, what);
  }
}

// Checks that an image path from an index stays inside the dataset folder and exists.
void CheckImage(const fs::path& dir, const std::string& relative, const fs::path& index,
                int64_t line) {
  fs::path resolved;
  try {
    resolved = ResolveInside(dir, relative, index);
  } catch (const Error&) {
    throw ErrorAtLine(index, line,
                      "image path " + text::Quote(relative) +
                          " must be relative and stay inside the dataset folder");
  }
  std::error_code ec;
  if (!fs::is_regular_file(resolved, ec)) {
    throw ErrorAtLine(index, line, "image '" + relative + "' is missing");
  }
}

std::vector<Stamped> ReadStampedList(const fs::path& dir, const fs::path& file) {
  const std::string content = ReadFileText(file, kMaxIndexBytes);
  std::vector<Stamped> list;
  for (const auto& [n, fields] : DataLines(content)) {
    if (fields.size() != 2) {
      throw ErrorAtLine(
          file, n,
          "expected 2 fields 'timestamp filename', found " + std::to_string(fields.size()));
    }
    Stamped s{Number(file, n, fields[0], "timestamp"), std::string(fields[1]), n};
    CheckIncreasing(file, n, list.empty() ? 0 : list.back().stamp, s.stamp, !list.empty());
    CheckImage(dir, s.path, file, n);
    list.push_back(std::move(s));
  }
  return list;
}

// TUM associate.py: every pair closer than the tolerance is a candidate; the closest pairs are
// taken first, each image at most once; frames are ordered by stamp.
std::vector<Frame> Associate(const std::vector<Stamped>& rgb, const std::vector<Stamped>& depth,
                             double tolerance, const fs::path& depth_file) {
  struct Candidate {
    double diff;
    size_t r, d;
  };
  std::vector<Candidate> candidates;
  size_t start = 0;
  for (size_t r = 0; r < rgb.size(); ++r) {
    while (start < depth.size() && depth[start].stamp < rgb[r].stamp - tolerance) ++start;
    for (size_t d = start; d < depth.size() && depth[d].stamp <= rgb[r].stamp + tolerance; ++d) {
      candidates.push_back({std::abs(depth[d].stamp - rgb[r].stamp), r, d});
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    return std::tie(a.diff, a.r, a.d) < std::tie(b.diff, b.r, b.d);
  });
  std::vector<bool> used_r(rgb.size()), used_d(depth.size());
  std::vector<std::pair<size_t, size_t>> pairs;
  for (const Candidate& c : candidates) {
    if (used_r[c.r] || used_d[c.d]) continue;
    used_r[c.r] = used_d[c.d] = true;
    pairs.emplace_back(c.d, c.r);
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<Frame> frames;
  for (const auto& [d, r] : pairs) {
    frames.push_back({depth[d].stamp, rgb[r].path, depth[d].path, depth_file, depth[d].line});
  }
  return frames;
}

// "stamp_rgb rgb stamp_depth depth" (TUM); the frame takes the depth stamp.
std::vector<Frame> ReadAssociations(const fs::path& dir, const fs::path& file) {
  const std::string content = ReadFileText(file, kMaxIndexBytes);
  std::vector<Frame> frames;
  for (const auto& [n, fields] : DataLines(content)) {
    if (fields.size() != 4) {
      throw ErrorAtLine(file, n,
                        "expected 4 fields 'rgb_timestamp rgb_file depth_timestamp depth_file', "
                        "found " +
                            std::to_string(fields.size()));
    }
    Frame f;
    Number(file, n, fields[0], "rgb timestamp");
    f.stamp = Number(file, n, fields[2], "depth timestamp");
    f.color = std::string(fields[1]);
    f.depth = std::string(fields[3]);
    f.index = file;
    f.line = n;
    CheckIncreasing(file, n, frames.empty() ? 0 : frames.back().stamp, f.stamp, !frames.empty());
    CheckImage(dir, f.color, file, n);
    CheckImage(dir, f.depth, file, n);
    frames.push_back(std::move(f));
  }
  return frames;
}

// Open3D's rgbd.match: "depth color" per line, no stamps: frame i gets i / fps.
std::vector<Frame> ReadMatch(const fs::path& dir, const fs::path& file, double fps) {
  const std::string content = ReadFileText(file, kMaxIndexBytes);
  std::vector<Frame> frames;
  for (const auto& [n, fields] : DataLines(content)) {
    if (fields.size() != 2) {
      throw ErrorAtLine(
          file, n,
          "expected 2 fields 'depth_file color_file', found " + std::to_string(fields.size()));
    }
    Frame f;
    f.stamp = static_cast<double>(frames.size()) / fps;
    f.depth = std::string(fields[0]);
    f.color = std::string(fields[1]);
    f.index = file;
    f.line = n;
    CheckImage(dir, f.color, file, n);
    CheckImage(dir, f.depth, file, n);
    frames.push_back(std::move(f));
  }
  return frames;
}

Intrinsics ReadIntrinsicsFile(const fs::path& file) {
  const std::string content = ReadFileText(file, 1 << 20);
  const auto lines = DataLines(content);
  if (lines.empty()) throw ErrorInFile(file, "no 'width height fx fy cx cy depth_scale' line");
  const auto& [n, f] = lines.front();
  if (f.size() != 7) {
    throw ErrorAtLine(file, n,
                      "expected 7 fields 'width height fx fy cx cy depth_scale', found " +
                          std::to_string(f.size()));
  }
  Intrinsics in;
  const double w = Number(file, n, f[0], "width"), h = Number(file, n, f[1], "height");
  if (w != std::floor(w) || h != std::floor(h) || w < 1 || h < 1 || w > 32768 || h > 32768) {
    throw ErrorAtLine(file, n, "width and height must be integers in 1..32768");
  }
  in.width = static_cast<int>(w);
  in.height = static_cast<int>(h);
  in.fx = Number(file, n, f[2], "fx");
  in.fy = Number(file, n, f[3], "fy");
  in.cx = Number(file, n, f[4], "cx");
  in.cy = Number(file, n, f[5], "cy");
  in.depth_scale = Number(file, n, f[6], "depth_scale");
  if (!(in.fx > 0) || !(in.fy > 0) || !(in.depth_scale > 0)) {
    throw ErrorAtLine(file, n, "fx, fy and depth_scale must be positive");
  }
  in.source = file.filename().string();
  return in;
}

// TUM's published Kinect intrinsics (vision.in.tum.de/data/datasets/rgbd-dataset/file_formats):
// fr1 and fr2 images are distorted (this pinhole model ignores the distortion); fr3 images
// were undistorted by TUM. ICL-NUIM / Redwood: 525/525/319.5/239.5, millimetre depth.
Intrinsics Preset(const std::string& name) {
  if (name == "fr1") return {640, 480, 517.3, 516.5, 318.6, 255.3, 5000.0, "preset fr1"};
  if (name == "fr2") return {640, 480, 520.9, 521.0, 325.1, 249.7, 5000.0, "preset fr2"};
  if (name == "fr3") return {640, 480, 535.4, 539.2, 320.1, 247.6, 5000.0, "preset fr3"};
  if (name == "icl") return {640, 480, 525.0, 525.0, 319.5, 239.5, 1000.0, "preset icl"};
  throw UsageError("--preset must be fr1, fr2, fr3 or icl, not '" + name + "'");
}

Intrinsics ResolveIntrinsics(const RgbdOptions& o, const fs::path& dir, double default_scale) {
  Intrinsics in;
  const fs::path file = dir / "intrinsics.txt";
  std::error_code ec;
  if (!o.preset.empty()) {
    in = Preset(o.preset);
  } else if (fs::is_regular_file(file, ec)) {
    in = ReadIntrinsicsFile(file);
  } else {
    in.depth_scale = default_scale;
    in.source = "options";
  }
  // Explicit options override field by field.
  if (o.width > 0) in.width = o.width;
  if (o.height > 0) in.height = o.height;
  if (o.fx > 0) in.fx = o.fx;
  if (o.fy > 0) in.fy = o.fy;
  if (o.cx > 0) in.cx = o.cx;
  if (o.cy > 0) in.cy = o.cy;
  if (o.depth_scale > 0) in.depth_scale = o.depth_scale;
  if (!(in.fx > 0) || !(in.fy > 0) || !(in.cx > 0) || !(in.cy > 0)) {
    throw UsageError(
        "no camera intrinsics: pass --preset fr1|fr2|fr3|icl or --fx --fy --cx --cy "
        "(or put intrinsics.txt in the folder)");
  }
  return in;
}

// Opens both images of every frame: they must decode, colour 8-bit, depth 16-bit single
// channel, all of one size (taken from the first frame when the intrinsics do not give it).
void CheckImages(const fs::path& dir, const std::vector<Frame>& frames, Intrinsics* in) {
  for (const Frame& f : frames) {
    const cv::Mat color = cv::imread((dir / f.color).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat depth = cv::imread((dir / f.depth).string(), cv::IMREAD_UNCHANGED);
    if (color.empty()) throw ErrorAtLine(f.index, f.line, "cannot decode image '" + f.color + "'");
    if (depth.empty()) throw ErrorAtLine(f.index, f.line, "cannot decode image '" + f.depth + "'");
    if (color.depth() != CV_8U) {
      throw ErrorAtLine(f.index, f.line, "colour image '" + f.color + "' is not 8-bit");
    }
    if (depth.type() != CV_16UC1) {
      throw ErrorAtLine(f.index, f.line,
                        "depth image '" + f.depth + "' is not a 16-bit single-channel image");
    }
    if (in->width == 0) {
      in->width = depth.cols;
      in->height = depth.rows;
    }
    for (const cv::Mat* m : {&color, &depth}) {
      if (m->cols != in->width || m->rows != in->height) {
        throw ErrorAtLine(f.index, f.line,
                          "image '" + (m == &color ? f.color : f.depth) + "' is " +
                              std::to_string(m->cols) + "x" + std::to_string(m->rows) +
                              ", expected " + std::to_string(in->width) + "x" +
                              std::to_string(in->height));
      }
    }
  }
}

Eigen::Isometry3d Interpolate(const trajectory::StampedPose& a, const trajectory::StampedPose& b,
                              double t) {
  const double span = b.stamp - a.stamp;
  const double s = span > 0 ? (t - a.stamp) / span : 0.0;
  const Eigen::Quaterniond qa(a.pose.rotation()), qb(b.pose.rotation());
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = qa.slerp(s, qb).toRotationMatrix();
  pose.translation() = (1 - s) * a.pose.translation() + s * b.pose.translation();
  return pose;
}

// Ground truth at each frame stamp: interpolated between the poses bracketing it when both are
// within the tolerance, else the nearest pose within the tolerance, else none.
trajectory::Trajectory TruthAtFrames(const trajectory::Trajectory& gt,
                                     const std::vector<Frame>& frames, const std::string& mode,
                                     double tolerance, int64_t* interpolated) {
  trajectory::Trajectory out;
  for (const Frame& f : frames) {
    const double t = f.stamp;
    const auto it =
        std::lower_bound(gt.begin(), gt.end(), t,
                         [](const trajectory::StampedPose& p, double v) { return p.stamp < v; });
    const trajectory::StampedPose* next = it == gt.end() ? nullptr : &*it;
    const trajectory::StampedPose* prev = it == gt.begin() ? nullptr : &*(it - 1);
    if (next != nullptr && std::abs(next->stamp - t) < 1e-9) {
      out.push_back({t, next->pose});
      continue;
    }
    if (mode == "interpolate" && prev != nullptr && next != nullptr &&
        t - prev->stamp <= tolerance && next->stamp - t <= tolerance) {
      out.push_back({t, Interpolate(*prev, *next, t)});
      ++*interpolated;
      continue;
    }
    const trajectory::StampedPose* nearest = nullptr;
    for (const trajectory::StampedPose* c : {prev, next}) {
      if (c != nullptr && std::abs(c->stamp - t) <= tolerance &&
          (nearest == nullptr || std::abs(c->stamp - t) < std::abs(nearest->stamp - t))) {
        nearest = c;
      }
    }
    if (nearest != nullptr) out.push_back({t, nearest->pose});
  }
  return out;
}

// Redwood / Open3D .log: per pose a line "id id n" and 4 lines of the 4x4 camera-to-world
// matrix. Returns pose per frame id.
std::map<int64_t, Eigen::Isometry3d> ReadRedwoodLog(const fs::path& file) {
  const std::string content = ReadFileText(file, kMaxIndexBytes);
  const auto lines = DataLines(content);
  std::map<int64_t, Eigen::Isometry3d> poses;
  size_t i = 0;
  while (i < lines.size()) {
    const auto& [n, head] = lines[i];
    int64_t id = 0;
    if (head.size() != 3 || !text::ParseInt64(head[0], &id) || id < 0) {
      throw ErrorAtLine(file, n, "expected a pose header 'frame_id frame_id count'");
    }
    if (i + 5 > lines.size()) {
      throw ErrorAtLine(file, n, "truncated: a pose header needs 4 matrix rows after it");
    }
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      const auto& [rn, row] = lines[i + 1 + r];
      if (row.size() != 4) {
        throw ErrorAtLine(
            file, rn, "expected 4 numbers in a matrix row, found " + std::to_string(row.size()));
      }
      for (int c = 0; c < 4; ++c) m(r, c) = Number(file, rn, row[c], "matrix entry");
    }
    const Eigen::Matrix3d rot = m.topLeftCorner<3, 3>();
    if ((rot.transpose() * rot - Eigen::Matrix3d::Identity()).norm() > 1e-4 ||
        rot.determinant() < 0 || m.row(3).transpose() != Eigen::Vector4d(0, 0, 0, 1)) {
      throw ErrorAtLine(file, n,
                        "pose of frame " + std::to_string(id) +
                            " is not a rigid transform (rotation not orthonormal or "
                            "last row not 0 0 0 1)");
    }
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::Quaterniond(rot).normalized().toRotationMatrix();
    pose.translation() = m.topRightCorner<3, 1>();
    if (!poses.emplace(id, pose).second) {
      throw ErrorAtLine(file, n, "second pose for frame " + std::to_string(id));
    }
    i += 5;
  }
  return poses;
}

// Writes the RGB-D log: images copied under rgbd/ keeping their dataset-relative paths.
void WriteRgbdLog(const Options& options, const std::string& tool, const std::string& source,
                  const fs::path& dir, const std::vector<Frame>& frames, const Intrinsics& in,
                  const trajectory::Trajectory& truth, const std::vector<fs::path>& inputs,
                  Json effective, Json report) {
  log::LogInfo info;
  info.name = fs::weakly_canonical(fs::absolute(dir)).filename().string();
  info.source = source;
  info.time_base = source == "tum" ? "unix time (TUM stamps)" : "dataset stamps";
  log::CameraCalibration camera;
  camera.width = in.width;
  camera.height = in.height;
  camera.fx = in.fx;
  camera.fy = in.fy;
  camera.cx = in.cx;
  camera.cy = in.cy;
  camera.depth_scale = in.depth_scale;
  camera.depth_max_m = options.rgbd.depth_max_m;
  info.camera = camera;
  info.has_ground_truth = !truth.empty();

  log::LogWriter writer(options.out, info);
  std::set<std::string> copied;
  for (const Frame& f : frames) {
    log::RgbdFrame frame{f.stamp, "rgbd/" + f.color, "rgbd/" + f.depth};
    for (const auto& [from, to] :
         {std::pair{f.color, frame.color_path}, std::pair{f.depth, frame.depth_path}}) {
      if (to.find_first_of(" \t") != std::string::npos) {
        throw ErrorAtLine(f.index, f.line, "image path '" + from + "' contains whitespace");
      }
      if (copied.insert(to).second) {
        const fs::path target = options.out / to;
        EnsureWritableDirectory(target.parent_path());
        const std::vector<uint8_t> bytes = ReadFileBytes(dir / from, uint64_t{1} << 30);
        WriteFileAtomic(
            target, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
      }
    }
    writer.AddRgbdFrameFiles(frame);
  }
  if (!truth.empty()) writer.SetGroundTruth(truth);
  for (const fs::path& input : inputs) writer.AddInput(input, input.filename().string());
  effective["intrinsics_source"] = in.source;
  writer.SetProvenance(tool, effective);
  report["frames"] = frames.size();
  report["frames_with_groundtruth"] = truth.size();
  writer.SetReport(report);
  writer.Finish();
}

// The options shared by tum and icl as used: the intrinsics found.
Json CommonOptions(const RgbdOptions& o, const Intrinsics& in) {
  RgbdOptions used = o;
  used.width = in.width;
  used.height = in.height;
  used.fx = in.fx;
  used.fy = in.fy;
  used.cx = in.cx;
  used.cy = in.cy;
  used.depth_scale = in.depth_scale;
  return RgbdOptionTable().ToJson(used);
}

void CheckDir(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw ErrorInFile(dir, "not a folder");
}

void CheckRgbdOptions(const RgbdOptions& o) {
  CheckChoice(o.groundtruth_mode, {"interpolate", "nearest"}, "--groundtruth-mode");
  if (!(o.tolerance_s >= 0) || !(o.groundtruth_tolerance_s >= 0)) {
    throw UsageError("tolerances must be >= 0");
  }
  if (!(o.fps > 0)) throw UsageError("--fps must be positive");
  if (o.depth_max_m < 0) throw UsageError("--depth-max must be >= 0");
}

// Frames from an associations file, recorded as an input.
std::vector<Frame> UseAssociations(const fs::path& dir, const fs::path& file,
                                   std::vector<fs::path>* inputs) {
  inputs->push_back(file);
  return ReadAssociations(dir, file);
}

}  // namespace

void ImportTum(const Options& options, const std::string& tool) {
  const RgbdOptions& o = options.rgbd;
  CheckRgbdOptions(o);
  const fs::path& dir = options.input;
  CheckDir(dir);
  std::error_code ec;
  std::vector<fs::path> inputs;
  std::vector<Frame> frames;
  Json report = Json::object();
  std::string association;
  if (!o.associations.empty()) {
    frames = UseAssociations(dir, o.associations, &inputs);
    association = "associations file";
  } else if (fs::is_regular_file(dir / "rgb.txt", ec) &&
             fs::is_regular_file(dir / "depth.txt", ec)) {
    const auto rgb = ReadStampedList(dir, dir / "rgb.txt");
    const auto depth = ReadStampedList(dir, dir / "depth.txt");
    frames = Associate(rgb, depth, o.tolerance_s, dir / "depth.txt");
    inputs = {dir / "rgb.txt", dir / "depth.txt"};
    association = "nearest stamps (TUM associate.py)";
    report["rgb_images"] = rgb.size();
    report["depth_images"] = depth.size();
  } else if (fs::is_regular_file(dir / "associations.txt", ec)) {
    frames = UseAssociations(dir, dir / "associations.txt", &inputs);
    association = "associations file";
  } else {
    throw ErrorInFile(dir, "no rgb.txt + depth.txt and no associations.txt (pass --associations)");
  }
  if (frames.empty()) throw ErrorInFile(dir, "no RGB-D frames");
  Intrinsics in = ResolveIntrinsics(o, dir, 5000.0);
  CheckImages(dir, frames, &in);

  trajectory::Trajectory truth;
  int64_t interpolated = 0;
  const fs::path gt_file = !o.groundtruth.empty() ? o.groundtruth : dir / "groundtruth.txt";
  if (!o.groundtruth.empty() || fs::is_regular_file(gt_file, ec)) {
    const trajectory::Trajectory gt = trajectory::ReadTum(gt_file);
    truth = TruthAtFrames(gt, frames, o.groundtruth_mode, o.groundtruth_tolerance_s, &interpolated);
    inputs.push_back(gt_file);
    report["groundtruth_poses_read"] = gt.size();
  }
  Json effective = {{"source", "tum"}, {"association", association}};
  effective.update(TumOptionTable().ToJson(o));
  effective.update(CommonOptions(o, in));
  report["groundtruth_interpolated"] = interpolated;
  WriteRgbdLog(options, tool, "tum", dir, frames, in, truth, inputs, effective, report);
}

void ImportIcl(const Options& options, const std::string& tool) {
  const RgbdOptions& o = options.rgbd;
  CheckRgbdOptions(o);
  const fs::path& dir = options.input;
  CheckDir(dir);
  std::error_code ec;
  std::vector<fs::path> inputs;
  std::vector<Frame> frames;
  std::string index;
  if (!o.associations.empty()) {
    frames = UseAssociations(dir, o.associations, &inputs);
    index = "associations file";
  } else if (fs::is_regular_file(dir / "associations.txt", ec)) {
    frames = UseAssociations(dir, dir / "associations.txt", &inputs);
    index = "associations.txt";
  } else if (fs::is_regular_file(dir / "rgbd.match", ec)) {
    frames = ReadMatch(dir, dir / "rgbd.match", o.fps);
    inputs.push_back(dir / "rgbd.match");
    index = "rgbd.match (stamps = index / fps)";
  } else {
    throw ErrorInFile(dir, "no associations.txt and no rgbd.match (pass --associations)");
  }
  if (frames.empty()) throw ErrorInFile(dir, "no RGB-D frames");
  Intrinsics in = ResolveIntrinsics(o, dir, 1000.0);
  CheckImages(dir, frames, &in);

  // Poses: --poses (a .log is Redwood, anything else TUM), else trajectory.log, else a TUM
  // groundtruth*.txt in the folder.
  fs::path poses = o.poses;
  if (poses.empty() && fs::is_regular_file(dir / "trajectory.log", ec))
    poses = dir / "trajectory.log";
  if (poses.empty()) {
    std::vector<fs::path> candidates;
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (entry.is_regular_file() && name.rfind("groundtruth", 0) == 0) {
        candidates.push_back(entry.path());
      }
    }
    std::sort(candidates.begin(), candidates.end());
    if (candidates.size() > 1) {
      throw UsageError("several groundtruth*.txt files in " + dir.string() + ": pass --poses");
    }
    if (!candidates.empty()) poses = candidates.front();
  }
  trajectory::Trajectory truth;
  int64_t interpolated = 0;
  Json report = Json::object();
  if (!poses.empty()) {
    inputs.push_back(poses);
    if (poses.extension() == ".log") {
      const auto by_id = ReadRedwoodLog(poses);
      for (size_t i = 0; i < frames.size(); ++i) {
        const auto it = by_id.find(static_cast<int64_t>(i));
        if (it != by_id.end()) truth.push_back({frames[i].stamp, it->second});
      }
      if (by_id.size() > frames.size()) {
        throw ErrorInFile(poses, std::to_string(by_id.size()) + " poses for " +
                                     std::to_string(frames.size()) + " frames");
      }
      report["poses_read"] = by_id.size();
    } else {
      const trajectory::Trajectory gt = trajectory::ReadTum(poses);
      truth =
          TruthAtFrames(gt, frames, o.groundtruth_mode, o.groundtruth_tolerance_s, &interpolated);
      report["poses_read"] = gt.size();
    }
  }
  Json effective = {{"source", "icl"}, {"index", index}};
  effective.update(IclOptionTable().ToJson(o));
  effective.update(CommonOptions(o, in));
  report["groundtruth_interpolated"] = interpolated;
  WriteRgbdLog(options, tool, "icl", dir, frames, in, truth, inputs, effective, report);
}

}  // namespace strata::import
