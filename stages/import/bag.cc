// ROS 1 bags, rosbag2 folders / .db3 files and MCAP files -> Strata log.
//
// Two passes over the container (formats/bag streams it; nothing holds the bag):
//  1. every message of a type the log can use is decoded: the chosen LaserScan and Odometry
//     topics go to temporary spill files in file order (stages/import/spill.h), /tf and
//     /tf_static fill the TF tree (its dynamic samples spilled too), CameraInfo and the first
//     image of each image topic give sizes and encodings; each stream keeps only its header
//     stamps in memory (8 bytes a message), for the stamp order;
//  2. only when the log gets RGB-D frames: the chosen colour and depth images are decoded and
//     written as PNGs under their final index (the association is known from pass 1).
// The scans and odometry are then read back from the spills in stamp order straight into the
// log writer, which streams them to their files, so memory does not grow with the bag's length
// beyond the stamps. A message's location (file, offset, topic) is made only for an error or a
// report, by reading the bag again to it. Everything is written into a sibling staging folder
// that is renamed to --out at the end, so bad input leaves nothing behind. Spec:
// stages/import/README.md "ROS bags".
#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/text.h"
#include "formats/bag/bag.h"
#include "formats/log/log.h"
#include "formats/rosmsg/builtin.h"
#include "formats/rosmsg/decode.h"
#include "formats/rosmsg/definition.h"
#include "formats/rosmsg/messages.h"
#include "formats/trajectory/tum.h"
#include "stages/import/import.h"
#include "stages/import/import_util.h"
#include "stages/import/spill.h"
#include "stages/import/tf_tree.h"

namespace strata::import {
namespace fs = std::filesystem;

namespace {

enum class Kind { kScan, kOdometry, kImage, kCompressed, kCameraInfo, kTf, kOther };

Kind KindOf(const std::string& type) {
  const std::string t = rosmsg::NormaliseTypeName(type);
  if (t == "sensor_msgs/LaserScan") return Kind::kScan;
  if (t == "nav_msgs/Odometry") return Kind::kOdometry;
  if (t == "sensor_msgs/Image") return Kind::kImage;
  if (t == "sensor_msgs/CompressedImage") return Kind::kCompressed;
  if (t == "sensor_msgs/CameraInfo") return Kind::kCameraInfo;
  if (t == "tf2_msgs/TFMessage" || t == "tf/tfMessage") return Kind::kTf;
  return Kind::kOther;
}

// A connection with its decoder. A definition problem is kept and raised only when a message of
// the connection is needed, so a broken definition of an unused topic does not stop the import.
struct Decoder {
  const bag::Connection* connection = nullptr;
  Kind kind = Kind::kOther;
  rosmsg::Encoding encoding = rosmsg::Encoding::kRos1;
  std::optional<rosmsg::Schema> schema;
  std::string error;
};

std::string Where(const bag::MessageView& m) {
  std::string w = std::string(m.file) + ": offset " + std::to_string(m.offset);
  if (m.offset_in_chunk) w += " of the chunk at offset " + std::to_string(m.chunk_offset);
  return w + ": topic " + m.connection->topic;
}

// The decoders name the message they decode in their errors. Pass 1 gives them this marker
// instead of the message's location, which is made (Where) only when an error is thrown.
const std::string& Here() {
  static const std::string here = "\x1f(message)\x1f";
  return here;
}

std::string Located(std::string text, const bag::MessageView& m) {
  const std::string& here = Here();
  std::string where;
  for (size_t at = text.find(here); at != std::string::npos; at = text.find(here, at)) {
    if (where.empty()) where = Where(m);
    text.replace(at, here.size(), where);
    at += where.size();
  }
  return text;
}

Decoder MakeDecoder(const bag::Connection& c, const std::string& file) {
  Decoder d;
  d.connection = &c;
  d.kind = KindOf(c.type);
  if (d.kind == Kind::kOther) return d;
  const std::string where = file + ": topic " + c.topic;
  try {
    if (c.encoding == "ros1") {
      d.encoding = rosmsg::Encoding::kRos1;
    } else if (c.encoding == "cdr") {
      d.encoding = rosmsg::Encoding::kCdr;
    } else {
      throw Error(where + ": message encoding '" + c.encoding + "' is not ros1 or cdr");
    }
    const rosmsg::Dialect dialect =
        d.encoding == rosmsg::Encoding::kRos1 ? rosmsg::Dialect::kRos1 : rosmsg::Dialect::kRos2;
    if (c.definition.empty()) {
      d.schema = rosmsg::BuiltinSchema(c.type, dialect);
    } else {
      if (c.definition_encoding == "ros2idl") {
        throw Error(where + ": ros2idl message definitions are not supported (ros1msg, ros2msg)");
      }
      const rosmsg::Dialect def_dialect =
          c.definition_encoding == "ros2msg" ? rosmsg::Dialect::kRos2
          : c.definition_encoding == "ros1msg" || c.definition_encoding.empty()
              ? dialect
              : throw Error(where + ": definition encoding '" + c.definition_encoding + "'");
      d.schema = rosmsg::ParseDefinition(c.type, c.definition, def_dialect, where);
      if (!c.md5sum.empty() && c.md5sum != "*" && def_dialect == rosmsg::Dialect::kRos1) {
        const std::string md5 = rosmsg::Ros1Md5(*d.schema);
        if (md5 != c.md5sum) {
          throw Error(where + ": the definition of " + c.type + " has md5sum " + md5 +
                      " but the connection says " + c.md5sum);
        }
      }
      rosmsg::CheckAgainstBuiltin(*d.schema, where);
    }
  } catch (const Error& e) {
    d.schema.reset();
    d.error = e.what();
  }
  return d;
}

struct Topic {
  std::string name;
  Kind kind = Kind::kOther;
  std::set<std::string> types;
  uint64_t count = 0;
  std::string frame;        // header.frame_id of the first message
  std::string child_frame;  // Odometry child_frame_id of the first message
  std::string encoding;     // Image encoding / CompressedImage format of the first message
  int width = 0, height = 0;
  bool depth = false;  // an image topic holding depth
  std::optional<rosmsg::CameraInfoMsg> camera_info;
  std::vector<double> stamps;  // header stamps of the messages decoded, file order
};

std::string Join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

// The topic of `kind` to use: the option's, else the only candidate; several -> UsageError (exit
// 2) listing them; none -> "".
std::string Choose(const std::map<std::string, Topic>& topics,
                   const std::map<std::string, uint64_t>& counts,
                   const std::function<bool(const Topic&)>& fits, const std::string& option_value,
                   const char* option, const char* what) {
  std::vector<std::string> candidates;
  for (const auto& [name, t] : topics) {
    if (!fits(t)) continue;
    const auto n = counts.find(name);
    candidates.push_back(name + " (" + std::to_string(n == counts.end() ? 0 : n->second) +
                         " messages)");
  }
  if (!option_value.empty()) {
    const auto it = topics.find(option_value);
    if (it == topics.end() || !fits(it->second)) {
      throw UsageError(
          std::string(option) + " " + option_value + ": no " + what +
          " topic of that name; candidates: " + (candidates.empty() ? "none" : Join(candidates)));
    }
    return option_value;
  }
  if (candidates.size() > 1) {
    throw UsageError(std::string("several ") + what + " topics: " + Join(candidates) +
                     "; choose one with " + option);
  }
  if (candidates.empty()) return "";
  return candidates.front().substr(0, candidates.front().find(" ("));
}

std::string FormatSeconds(double s) { return text::FormatStamp(s); }

// The locations (Where) of a stream's messages, by index in the stream's file order.
using LocateFn = std::function<std::vector<std::string>(const std::vector<size_t>& indices)>;

// Header stamps of a stream in stamp order: messages out of order in the file are sorted; a jump
// (backwards or forwards by more than `jump_s` against the previous message in file order) is
// reported with its offset and, under the "error" policy, refused; under "drop" a message that
// jumps away from both neighbours is dropped, as is a repeated stamp. Returns indices into
// `stamps`.
std::vector<size_t> OrderStream(const std::vector<double>& stamps, const std::string& policy,
                                double jump_s, const std::string& name, Json* report,
                                const LocateFn& locate) {
  const size_t n = stamps.size();
  std::vector<bool> drop(n, false);
  std::vector<size_t> jumped;
  auto jump_text = [&](size_t i, const std::string& where) {
    const double d = stamps[i] - stamps[i - 1];
    return where + ": header stamp " + FormatSeconds(stamps[i]) + " jumps " +
           (d < 0 ? "backwards" : "forwards") + " from " + FormatSeconds(stamps[i - 1]) +
           " (more than --stamp-jump " + FormatSeconds(jump_s) + " s)";
  };
  for (size_t i = 1; i < n; ++i) {
    const double d = stamps[i] - stamps[i - 1];
    if (std::abs(d) <= jump_s) continue;
    if (policy == "error") {
      throw Error(jump_text(i, locate({i}).front()) +
                  "; --unordered-stamps drop drops such messages");
    }
    jumped.push_back(i);
    const bool isolated = i + 1 < n ? std::abs(stamps[i + 1] - stamps[i]) > jump_s : true;
    if (isolated) drop[i] = true;
  }
  Json jumps = Json::array();
  if (!jumped.empty()) {
    const std::vector<std::string> where = locate(jumped);
    for (size_t k = 0; k < jumped.size(); ++k) jumps.push_back(jump_text(jumped[k], where[k]));
  }
  std::vector<size_t> order;
  for (size_t i = 0; i < n; ++i) {
    if (!drop[i]) order.push_back(i);
  }
  size_t reordered = 0;
  for (size_t k = 1; k < order.size(); ++k) {
    if (stamps[order[k]] < stamps[order[k - 1]]) ++reordered;
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return stamps[a] < stamps[b]; });
  std::vector<size_t> kept;
  size_t repeated = 0;
  for (size_t i : order) {
    if (!kept.empty() && !(stamps[i] > stamps[kept.back()])) {
      if (policy == "error") {
        const std::vector<std::string> where = locate({i, kept.back()});
        throw Error(where[0] + ": header stamp " + FormatSeconds(stamps[i]) +
                    " repeats the stamp of " + where[1] +
                    " (stamps must increase; --unordered-stamps drop keeps the first)");
      }
      ++repeated;
      continue;
    }
    kept.push_back(i);
  }
  (*report)[name] = {{"messages", n},
                     {"kept", kept.size()},
                     {"reordered", reordered},
                     {"repeated_stamps_dropped", repeated},
                     {"jumps", jumps}};
  return kept;
}

double Yaw(const Eigen::Matrix3d& r) { return std::atan2(r(1, 0), r(0, 0)); }

Pose2 PlanarPose(const Eigen::Isometry3d& p) {
  return {p.translation().x(), p.translation().y(), Yaw(p.linear())};
}

struct Survey {
  std::map<std::string, Topic> topics;  // topics of the kinds the log can use
  std::map<std::string, std::map<std::string, uint64_t>> skipped;  // topic -> type -> count
  TfTree tf;
  uint64_t tf_messages = 0;
  // The chosen scan topic: its first message, and every message's ranges (no return as +inf),
  // file order.
  std::optional<rosmsg::LaserScanMsg> first_scan;
  std::unique_ptr<RecordSpill> scans;
  // The chosen odometry topic: odom_from_child of each message (position x y z, orientation
  // x y z w), file order.
  std::unique_ptr<RecordSpill> odometry;
  // Messages that do not fit their stream (another beam count, another child frame): the error
  // to raise if the message is kept, by index in the stream.
  std::map<size_t, std::string> scan_errors, odometry_errors;
};

// Copies a folder of object folders (the source of strata-label build-db) to `to`; returns the
// files copied, in name order. Only folders and regular files: the copy holds no links.
std::vector<fs::path> CopyObjectDatabase(const fs::path& from, const fs::path& to) {
  std::vector<fs::path> files;
  bool any_object = false;
  for (const auto& e : fs::recursive_directory_iterator(from)) {
    if (e.is_directory()) {
      any_object = any_object || e.path().parent_path() == from;
    } else if (e.is_regular_file()) {
      files.push_back(e.path());
    }
  }
  if (!any_object) {
    throw ErrorInFile(from, "--object-database: not a folder of object folders (none inside)");
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    const fs::path target = to / f.lexically_relative(from);
    fs::create_directories(target.parent_path());
    fs::copy_file(f, target);
  }
  return files;
}

class BagImport {
 public:
  BagImport(const Options& options, const std::string& tool)
      : o_(options), b_(options.bag), tool_(tool) {}

  void Run() {
    CheckChoice(b_.unordered_stamps, {"error", "drop"}, "--unordered-stamps");
    if (!(b_.stamp_jump_s > 0)) throw UsageError("--stamp-jump must be positive");
    if (!(b_.depth_max_m >= 0)) throw UsageError("--depth-max must not be negative");
    reader_ = bag::Reader::Open(o_.input);
    file_ = o_.input.string();
    for (const bag::Connection& c : reader_->connections()) {
      decoders_.emplace(c.id, MakeDecoder(c, file_));
      if (decoders_.at(c.id).kind == Kind::kOther) continue;
      Topic& t = survey_.topics[c.topic];
      t.name = c.topic;
      t.kind = decoders_.at(c.id).kind;
      t.types.insert(rosmsg::NormaliseTypeName(c.type));
    }
    for (const bag::TopicSummary& t : reader_->Summarize().topics) {
      counts_[t.topic] = t.message_count;
    }
    // Scan and odometry topics are known from the types alone.
    scan_topic_ = Choose(
        survey_.topics, counts_, [](const Topic& t) { return t.kind == Kind::kScan; },
        b_.scan_topic, "--scan-topic", "sensor_msgs/LaserScan");
    if (b_.odom_topic != "/tf") {
      odom_topic_ = Choose(
          survey_.topics, counts_, [](const Topic& t) { return t.kind == Kind::kOdometry; },
          b_.odom_topic, "--odom-topic", "nav_msgs/Odometry");
    }
    if (!b_.list) survey_.tf.SpillSamples();
    Pass1();
    if (b_.list) {
      List();
      return;
    }
    Plan();
    LoadTf();
    Write();
  }

 private:
  const Decoder& DecoderOf(const bag::MessageView& m) const {
    return decoders_.at(m.connection->id);
  }

  rosmsg::Value Decode(const bag::MessageView& m, const std::string& where) {
    const Decoder& d = DecoderOf(m);
    if (!d.schema) throw Error(d.error);
    return rosmsg::Decode(
        *d.schema, std::string_view(reinterpret_cast<const char*>(m.data.data()), m.data.size()),
        d.encoding, where);
  }

  void Pass1() {
    bag::MessageView m;
    while (reader_->Next(&m)) {
      const Decoder& d = DecoderOf(m);
      const std::string& topic = m.connection->topic;
      if (d.kind == Kind::kOther) {
        ++survey_.skipped[topic][rosmsg::NormaliseTypeName(m.connection->type)];
        continue;
      }
      Topic& t = survey_.topics.at(topic);
      ++t.count;
      const bool needed = d.kind == Kind::kTf || topic == scan_topic_ || topic == odom_topic_ ||
                          d.kind == Kind::kImage || d.kind == Kind::kCompressed ||
                          d.kind == Kind::kCameraInfo;
      if (!needed || b_.list) {
        if (b_.list && t.count == 1 && d.schema) Peek(m, t);
        continue;
      }
      try {
        Use(m, d, t);
      } catch (const Error& e) {
        throw Error(Located(e.what(), m));
      }
    }
    survey_.tf.Finalize();
  }

  // Pass 1 on one message the log may use; errors name Here(), the message.
  void Use(const bag::MessageView& m, const Decoder& d, Topic& t) {
    const std::string& where = Here();
    const rosmsg::Value v = Decode(m, where);
    switch (d.kind) {
      case Kind::kScan: {
        rosmsg::LaserScanMsg s = rosmsg::ToLaserScan(v, where);
        if (t.count == 1) t.frame = s.header.frame_id;
        const size_t index = t.stamps.size();
        t.stamps.push_back(s.header.Seconds());
        if (!survey_.first_scan) {
          survey_.first_scan = s;
          survey_.scans = std::make_unique<RecordSpill>(sizeof(float) * s.ranges.size());
        }
        const rosmsg::LaserScanMsg& first = *survey_.first_scan;
        if (s.ranges.size() != first.ranges.size() || s.angle_min != first.angle_min ||
            s.angle_increment != first.angle_increment) {
          survey_.scan_errors[index] =
              Where(m) + ": scan of " + std::to_string(s.ranges.size()) + " beams from " +
              std::to_string(s.angle_min) + " rad, the first had " +
              std::to_string(first.ranges.size()) + " from " + std::to_string(first.angle_min);
          s.ranges.assign(first.ranges.size(), 0.0f);
        }
        for (float& r : s.ranges) {
          r = std::isfinite(r) && r >= 0 && r < s.range_max
                  ? r
                  : std::numeric_limits<float>::infinity();
        }
        survey_.scans->Append(s.ranges.data());
        break;
      }
      case Kind::kOdometry: {
        const rosmsg::OdometryMsg s = rosmsg::ToOdometry(v, where);
        if (t.count == 1) {
          t.frame = s.header.frame_id;
          t.child_frame = s.child_frame_id;
        }
        const size_t index = t.stamps.size();
        t.stamps.push_back(s.header.Seconds());
        if (s.child_frame_id != t.child_frame) {
          survey_.odometry_errors[index] =
              Where(m) + ": odometry of " + s.header.frame_id + " -> " + s.child_frame_id +
              ", the topic's first message was " + t.frame + " -> " + t.child_frame;
        }
        if (!survey_.odometry) survey_.odometry = std::make_unique<RecordSpill>(7 * sizeof(double));
        const Eigen::Vector4d& q = s.orientation.coeffs();
        const double record[7] = {
            s.position.x(), s.position.y(), s.position.z(), q[0], q[1], q[2], q[3]};
        survey_.odometry->Append(record);
        break;
      }
      case Kind::kTf: {
        const bool is_static = m.connection->topic == "/tf_static" || m.connection->latching;
        for (const rosmsg::TransformStampedMsg& ts : rosmsg::ToTf(v, where).transforms) {
          survey_.tf.Add(ts, is_static, where);
        }
        ++survey_.tf_messages;
        break;
      }
      case Kind::kImage: {
        const rosmsg::ImageMsg img = rosmsg::ToImage(v, where);
        if (t.count == 1) {
          t.frame = img.header.frame_id;
          t.encoding = img.encoding;
          t.width = static_cast<int>(img.width);
          t.height = static_cast<int>(img.height);
          t.depth = rosmsg::IsDepthEncoding(img.encoding);
        } else if (static_cast<int>(img.width) != t.width ||
                   static_cast<int>(img.height) != t.height) {
          throw Error(where + ": image is " + std::to_string(img.width) + "x" +
                      std::to_string(img.height) + ", the topic's first was " +
                      std::to_string(t.width) + "x" + std::to_string(t.height));
        }
        t.stamps.push_back(img.header.Seconds());
        break;
      }
      case Kind::kCompressed: {
        const rosmsg::CompressedImageMsg img = rosmsg::ToCompressedImage(v, where);
        if (t.count == 1) {
          t.frame = img.header.frame_id;
          t.encoding = img.format;
          t.depth = rosmsg::IsDepthFormat(img.format);
          const cv::Mat pic = t.depth ? rosmsg::CompressedToDepth(img, where)
                                      : rosmsg::CompressedToColor(img, where);
          t.width = pic.cols;
          t.height = pic.rows;
        }
        t.stamps.push_back(img.header.Seconds());
        break;
      }
      case Kind::kCameraInfo: {
        rosmsg::CameraInfoMsg info = rosmsg::ToCameraInfo(v, where);
        if (t.count == 1) {
          t.frame = info.header.frame_id;
          t.camera_info = info;
        }
        t.stamps.push_back(info.header.Seconds());
        break;
      }
      case Kind::kOther:
        break;
    }
  }

  // The locations of messages of `topic` by index in its file order, found by reading the bag
  // again (only for errors and the report's jumps).
  std::vector<std::string> Locate(const std::string& topic, const std::vector<size_t>& indices) {
    std::map<size_t, std::vector<size_t>> wanted;  // message index -> positions in `indices`
    for (size_t k = 0; k < indices.size(); ++k) wanted[indices[k]].push_back(k);
    std::vector<std::string> where(indices.size(), file_ + ": topic " + topic);
    reader_->Rewind();
    bag::MessageView m;
    size_t index = 0, found = 0;
    while (found < wanted.size() && reader_->Next(&m)) {
      if (m.connection->topic != topic) continue;
      const auto it = wanted.find(index++);
      if (it == wanted.end()) continue;
      for (size_t k : it->second) where[k] = Where(m);
      ++found;
    }
    return where;
  }

  LocateFn LocateOn(const std::string& topic) {
    return [this, topic](const std::vector<size_t>& indices) { return Locate(topic, indices); };
  }

  // The TF samples the lookups of Write need: the sensors' mounts, the odometry from /tf, the
  // ground truth.
  void LoadTf() {
    std::vector<std::pair<std::string, std::string>> chains;
    if (!scan_topic_.empty()) chains.push_back({base_frame_, survey_.topics.at(scan_topic_).frame});
    if (!depth_topic_.empty()) {
      chains.push_back({base_frame_, survey_.topics.at(depth_topic_).frame});
    }
    if (odom_topic_.empty() && !odometry_source_.empty())
      chains.push_back({odom_frame_, base_frame_});
    if (!b_.groundtruth_frame.empty()) chains.push_back({b_.groundtruth_frame, base_frame_});
    survey_.tf.Load(chains);
  }

  // --list: the first message's frame, encoding and size (errors shown, not raised).
  void Peek(const bag::MessageView& m, Topic& t) {
    try {
      const std::string where = Where(m);
      const rosmsg::Value v = Decode(m, where);
      const Kind k = DecoderOf(m).kind;
      if (k == Kind::kScan) t.frame = rosmsg::ToLaserScan(v, where).header.frame_id;
      if (k == Kind::kOdometry) {
        const rosmsg::OdometryMsg o = rosmsg::ToOdometry(v, where);
        t.frame = o.header.frame_id;
        t.child_frame = o.child_frame_id;
      }
      if (k == Kind::kImage) {
        const rosmsg::ImageMsg img = rosmsg::ToImage(v, where);
        t.frame = img.header.frame_id;
        t.encoding = img.encoding;
        t.depth = rosmsg::IsDepthEncoding(img.encoding);
      }
      if (k == Kind::kCompressed) {
        const rosmsg::CompressedImageMsg img = rosmsg::ToCompressedImage(v, where);
        t.frame = img.header.frame_id;
        t.encoding = img.format;
        t.depth = rosmsg::IsDepthFormat(img.format);
      }
      if (k == Kind::kCameraInfo) {
        t.camera_info = rosmsg::ToCameraInfo(v, where);
        t.frame = t.camera_info->header.frame_id;
      }
    } catch (const Error& e) {
      t.encoding = std::string("(") + e.what() + ")";
    }
  }

  bool IsColor(const Topic& t) const {
    return (t.kind == Kind::kImage || t.kind == Kind::kCompressed) && !t.depth && t.count > 0;
  }
  bool IsDepth(const Topic& t) const {
    return (t.kind == Kind::kImage || t.kind == Kind::kCompressed) && t.depth && t.count > 0;
  }

  void Plan() {
    const auto& topics = survey_.topics;
    if (!scan_topic_.empty() && topics.at(scan_topic_).count == 0) {
      throw Error(file_ + ": topic " + scan_topic_ + " (sensor_msgs/LaserScan) has zero messages");
    }
    if (!odom_topic_.empty() && topics.at(odom_topic_).count == 0) {
      throw Error(file_ + ": topic " + odom_topic_ + " (nav_msgs/Odometry) has zero messages");
    }
    rgb_topic_ = Choose(
        topics, counts_, [&](const Topic& t) { return IsColor(t); }, b_.rgb_topic, "--rgb-topic",
        "colour image");
    depth_topic_ = Choose(
        topics, counts_, [&](const Topic& t) { return IsDepth(t); }, b_.depth_topic,
        "--depth-topic", "depth image");
    if (rgb_topic_.empty() != depth_topic_.empty()) {
      if (!b_.rgb_topic.empty() || !b_.depth_topic.empty()) {
        throw UsageError("RGB-D frames need a colour and a depth topic: --rgb-topic " +
                         (rgb_topic_.empty() ? "(none)" : rgb_topic_) + ", --depth-topic " +
                         (depth_topic_.empty() ? "(none)" : depth_topic_));
      }
      report_["rgbd"] = "colour or depth images without the other: no RGB-D frames imported";
      rgb_topic_.clear();
      depth_topic_.clear();
    }
    if (!depth_topic_.empty()) {
      const std::string depth_frame = topics.at(depth_topic_).frame;
      const std::string rgb_frame = topics.at(rgb_topic_).frame;
      camera_info_topic_ = b_.camera_info_topic;
      if (camera_info_topic_.empty()) {
        // The CameraInfo of the depth image's frame (registered depth), else the colour's, else
        // the only one.
        std::vector<std::string> all, same_frame;
        for (const auto& [name, t] : topics) {
          if (t.kind != Kind::kCameraInfo || t.count == 0) continue;
          all.push_back(name);
          if (t.frame == depth_frame || t.frame == rgb_frame) same_frame.push_back(name);
        }
        const std::vector<std::string>& pick = same_frame.empty() ? all : same_frame;
        if (pick.size() > 1) {
          throw UsageError("several sensor_msgs/CameraInfo topics: " + Join(pick) +
                           "; choose one with --camera-info-topic");
        }
        if (pick.empty()) {
          throw Error(file_ + ": images on " + rgb_topic_ + " and " + depth_topic_ +
                      " but no sensor_msgs/CameraInfo topic with their intrinsics");
        }
        camera_info_topic_ = pick.front();
      }
      const auto it = topics.find(camera_info_topic_);
      if (it == topics.end() || it->second.kind != Kind::kCameraInfo) {
        throw UsageError("--camera-info-topic " + camera_info_topic_ +
                         ": no sensor_msgs/CameraInfo topic of that name");
      }
      if (!it->second.camera_info) {
        throw Error(file_ + ": topic " + camera_info_topic_ + " has zero messages");
      }
    }

    // Frames: the odometry's own, else the options', else the TF tree's.
    const TfTree& tf = survey_.tf;
    odom_frame_ = b_.odom_frame;
    base_frame_ = b_.base_frame;
    if (!odom_topic_.empty()) {
      const Topic& t = topics.at(odom_topic_);
      if (odom_frame_.empty()) odom_frame_ = t.frame;
      if (base_frame_.empty()) base_frame_ = t.child_frame;
    }
    if (odom_frame_.empty()) odom_frame_ = "odom";
    if (base_frame_.empty()) {
      for (const char* f : {"base_link", "base_footprint"}) {
        if (tf.HasFrame(f)) {
          base_frame_ = f;
          break;
        }
      }
    }
    if (base_frame_.empty() && tf.HasFrame(odom_frame_)) {
      std::vector<std::string> children;
      for (const std::string& f : tf.Frames()) {
        if (tf.Parent(f) == odom_frame_) children.push_back(f);
      }
      if (children.size() > 1) {
        throw UsageError("several frames below " + odom_frame_ + " in the TF tree: " +
                         Join(children) + "; choose the base with --base-frame");
      }
      if (!children.empty()) base_frame_ = children.front();
    }
    if (base_frame_.empty()) {
      // No odometry and no TF: the base is the first sensor's frame.
      base_frame_ = !scan_topic_.empty()    ? topics.at(scan_topic_).frame
                    : !depth_topic_.empty() ? topics.at(depth_topic_).frame
                                            : "base";
      report_["base_frame"] = "no odometry and no TF base: base = sensor frame " + base_frame_;
    }
    if (odom_topic_.empty() && b_.odom_topic != "/tf" && !tf.HasFrame(odom_frame_)) {
      odometry_source_ = "";
    } else if (odom_topic_.empty()) {
      if (tf.Chain(odom_frame_, base_frame_).empty()) {
        if (b_.odom_topic == "/tf") {
          throw Error(file_ + ": --odom-topic /tf: no " + odom_frame_ + " -> " + base_frame_ +
                      " chain in the TF tree (frames: " + Join(tf.Frames()) + ")");
        }
      } else {
        odometry_source_ = "/tf " + odom_frame_ + " -> " + base_frame_;
      }
    } else {
      odometry_source_ = "nav_msgs/Odometry on " + odom_topic_;
    }
    if (scan_topic_.empty() && depth_topic_.empty() && odometry_source_.empty()) {
      throw Error(file_ + ": no LaserScan, no RGB-D images and no odometry: nothing to import");
    }
  }

  // base_from_sensor from the TF tree at the stamps of the sensor's messages; identity when the
  // sensor is the base or the bag has no TF at all.
  Eigen::Isometry3d Extrinsic(const std::string& sensor_frame, const std::vector<double>& stamps,
                              const char* what, Json* out) {
    const TfTree& tf = survey_.tf;
    if (sensor_frame == base_frame_ || (tf.empty() && !sensor_frame.empty())) {
      (*out)["source"] = sensor_frame == base_frame_ ? "the sensor frame is the base"
                                                     : "no TF in the bag: identity";
      return Eigen::Isometry3d::Identity();
    }
    const std::vector<std::string> chain = tf.Chain(base_frame_, sensor_frame);
    if (chain.empty()) {
      throw Error(file_ + ": no TF chain from " + base_frame_ + " to the " + what + " frame '" +
                  sensor_frame + "' (frames: " + Join(tf.Frames()) +
                  "); --base-frame chooses the base");
    }
    (*out)["chain"] = chain;
    std::string why;
    if (tf.IsStatic(base_frame_, sensor_frame)) {
      (*out)["source"] = "static TF";
      return *tf.Lookup(base_frame_, sensor_frame, 0, 0, &why);
    }
    // A link that moves: interpolated at each message; the log holds one mount, so it must not
    // move by more than 1 cm / 0.01 rad over the recording.
    std::optional<Eigen::Isometry3d> first;
    double max_t = 0, max_r = 0;
    size_t found = 0;
    for (double s : stamps) {
      const auto p = tf.Lookup(base_frame_, sensor_frame, s, 0.5, &why);
      if (!p) continue;
      ++found;
      if (!first) first = p;
      max_t = std::max(max_t, (p->translation() - first->translation()).norm());
      max_r = std::max(max_r, Eigen::AngleAxisd(p->linear().transpose() * first->linear()).angle());
    }
    if (!first) {
      throw Error(file_ + ": base -> " + what + " transform at the " + what + " stamps: " + why);
    }
    (*out)["source"] = "TF interpolated at each message";
    (*out)["messages_with_transform"] = found;
    (*out)["max_translation_change_m"] = max_t;
    (*out)["max_rotation_change_rad"] = max_r;
    if (max_t > 0.01 || max_r > 0.01) {
      throw Error(file_ + ": the " + what + " moves on the base during the recording (" +
                  std::to_string(max_t) + " m, " + std::to_string(max_r) +
                  " rad): a Strata log holds one mount");
    }
    return *first;
  }

  void Write() {
    const auto& topics = survey_.topics;
    log::LogInfo info;
    info.name =
        (o_.input.filename().empty() ? o_.input.parent_path().filename() : o_.input.filename())
            .stem()
            .string();
    info.source = "rosbag";  // the container is the inputs' role
    info.time_base = "unix (ROS header stamps)";
    Json streams = Json::object();
    Json calibration = Json::object();

    // Laser.
    std::vector<size_t> scan_order;
    bool flipped = false;
    if (!scan_topic_.empty()) {
      const Topic& t = topics.at(scan_topic_);
      scan_order = OrderStream(t.stamps, b_.unordered_stamps, b_.stamp_jump_s, "scans", &streams,
                               LocateOn(scan_topic_));
      const rosmsg::LaserScanMsg& first = *survey_.first_scan;
      std::vector<double> stamps;
      for (size_t i : scan_order) stamps.push_back(t.stamps[i]);
      Json c = Json::object();
      c["frame"] = t.frame;
      Eigen::Isometry3d base_from_laser = Extrinsic(t.frame, stamps, "laser", &c);
      // The scan plane must be level; a laser mounted upside down is mirrored (beam order
      // reversed) into a frame whose z is up.
      const double up = base_from_laser.linear()(2, 2);
      if (up < -0.99) {
        flipped = true;
        base_from_laser.linear() =
            base_from_laser.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).matrix();
        c["mirrored"] = "laser z points down: beams reversed into a z-up frame";
      } else if (up < 0.99) {
        throw Error(file_ + ": the laser frame '" + t.frame + "' is tilted (z axis at " +
                    std::to_string(std::acos(std::clamp(up, -1.0, 1.0))) +
                    " rad from the base's): a 2D scan needs a level laser");
      }
      log::LaserCalibration l;
      l.base_from_laser = PlanarPose(base_from_laser);
      l.mount_height_m = base_from_laser.translation().z();
      l.beam_count = static_cast<int>(first.ranges.size());
      const double last = first.angle_min + (l.beam_count - 1) * double{first.angle_increment};
      l.angle_min_rad = flipped ? -last : first.angle_min;
      l.angle_increment_rad = first.angle_increment;
      if (l.angle_increment_rad < 0) {
        throw Error(file_ + ": topic " + scan_topic_ + ": negative angle_increment");
      }
      l.range_min_m = first.range_min;
      l.range_max_m = first.range_max;
      info.laser = l;
      calibration["laser"] = c;
    }

    // Odometry: the order and the transform here, the samples read back into the writer.
    std::vector<size_t> odometry_order;
    Eigen::Isometry3d child_from_base = Eigen::Isometry3d::Identity();
    std::vector<double> tf_odometry_stamps;
    if (!odom_topic_.empty()) {
      const Topic& t = topics.at(odom_topic_);
      odometry_order = OrderStream(t.stamps, b_.unordered_stamps, b_.stamp_jump_s, "odometry",
                                   &streams, LocateOn(odom_topic_));
      // Odometry of another child frame is moved onto the base through the (static) TF tree.
      // (An empty child frame, as Stage's ground-truth odometry has, is taken as the base.)
      if (!t.child_frame.empty() && t.child_frame != base_frame_) {
        if (!survey_.tf.IsStatic(t.child_frame, base_frame_)) {
          throw Error(file_ + ": topic " + odom_topic_ + " is the odometry of '" + t.child_frame +
                      "', and no static TF links it to the base frame '" + base_frame_ + "'");
        }
        child_from_base = *survey_.tf.Lookup(t.child_frame, base_frame_, 0, 0);
      }
      if (!survey_.odometry_errors.empty()) {
        for (size_t i : odometry_order) {
          const auto e = survey_.odometry_errors.find(i);
          if (e != survey_.odometry_errors.end()) throw Error(e->second);
        }
      }
      info.has_odometry = !odometry_order.empty();
    } else if (!odometry_source_.empty()) {
      tf_odometry_stamps = survey_.tf.DynamicStamps(odom_frame_, base_frame_);
      odometry_order =
          OrderStream(tf_odometry_stamps, "drop", b_.stamp_jump_s, "odometry", &streams,
                      [&](const std::vector<size_t>& indices) {
                        return std::vector<std::string>(indices.size(), file_ + ": /tf");
                      });
      for (size_t i : odometry_order) {
        if (survey_.tf.Lookup(odom_frame_, base_frame_, tf_odometry_stamps[i], 0)) {
          info.has_odometry = true;
          break;
        }
      }
    }
    info.odometry_source = info.has_odometry ? odometry_source_ : "";

    // RGB-D: frames of the depth topic, each with the nearest colour image within 0.02 s (as
    // TUM's associate.py: closest pairs first, each image once).
    struct Pair {
      size_t depth = 0, color = 0;
      double stamp = 0;
    };
    std::vector<Pair> pairs;
    if (!depth_topic_.empty()) {
      const Topic& d = topics.at(depth_topic_);
      const Topic& c = topics.at(rgb_topic_);
      const rosmsg::CameraInfoMsg& ci = *topics.at(camera_info_topic_).camera_info;
      if (d.width != c.width || d.height != c.height) {
        throw Error(file_ + ": colour " + rgb_topic_ + " is " + std::to_string(c.width) + "x" +
                    std::to_string(c.height) + ", depth " + depth_topic_ + " is " +
                    std::to_string(d.width) + "x" + std::to_string(d.height) +
                    " (a Strata log holds registered depth of the colour's size)");
      }
      if (static_cast<int>(ci.width) != d.width || static_cast<int>(ci.height) != d.height) {
        throw Error(Locate(camera_info_topic_, {0}).front() + ": CameraInfo is for " +
                    std::to_string(ci.width) + "x" + std::to_string(ci.height) +
                    " images, the images are " + std::to_string(d.width) + "x" +
                    std::to_string(d.height));
      }
      const std::vector<size_t> depth_order =
          OrderStream(d.stamps, b_.unordered_stamps, b_.stamp_jump_s, "depth", &streams,
                      LocateOn(depth_topic_));
      const std::vector<size_t> color_order = OrderStream(
          c.stamps, b_.unordered_stamps, b_.stamp_jump_s, "color", &streams, LocateOn(rgb_topic_));
      // color_order is in stamp order: each depth image looks only at the colour images from
      // 0.02 s (and a margin for rounding) before it, so the pairing is not quadratic.
      std::vector<std::tuple<double, size_t, size_t>> candidates;
      for (size_t i : depth_order) {
        const double stamp = d.stamps[i];
        auto j = std::lower_bound(color_order.begin(), color_order.end(), stamp - 0.021,
                                  [&](size_t k, double s) { return c.stamps[k] < s; });
        for (; j != color_order.end() && c.stamps[*j] <= stamp + 0.021; ++j) {
          const double gap = std::abs(stamp - c.stamps[*j]);
          if (gap <= 0.02) candidates.emplace_back(gap, i, *j);
        }
      }
      std::sort(candidates.begin(), candidates.end());
      std::set<size_t> used_d, used_c;
      for (const auto& [gap, i, j] : candidates) {
        if (used_d.count(i) || used_c.count(j)) continue;
        used_d.insert(i);
        used_c.insert(j);
        pairs.push_back({i, j, d.stamps[i]});
      }
      std::sort(pairs.begin(), pairs.end(),
                [](const Pair& a, const Pair& b) { return a.stamp < b.stamp; });
      if (pairs.empty()) {
        throw Error(file_ + ": no colour image on " + rgb_topic_ +
                    " within 0.02 s of a depth "
                    "image on " +
                    depth_topic_);
      }
      log::CameraCalibration cam;
      cam.width = d.width;
      cam.height = d.height;
      cam.fx = ci.k[0];
      cam.fy = ci.k[4];
      cam.cx = ci.k[2];
      cam.cy = ci.k[5];
      // 32FC1 metres are stored in millimetres; 16-bit depth as it is, in the units it has.
      const bool float_depth = d.encoding.rfind("32FC1", 0) == 0;
      cam.depth_scale = float_depth ? 1000.0 : b_.depth_scale;
      cam.depth_max_m = b_.depth_max_m;
      std::vector<double> stamps;
      for (const Pair& p : pairs) stamps.push_back(p.stamp);
      Json cj = Json::object();
      cj["frame"] = d.frame;
      cj["camera_info"] = camera_info_topic_;
      cj["distortion_model"] = ci.distortion_model;
      cj["d"] = ci.d;
      cam.base_from_camera = Extrinsic(d.frame, stamps, "camera", &cj);
      info.camera = cam;
      calibration["camera"] = cj;
    }

    // Ground truth: the TF of --groundtruth-frame to the base as the bag records it, at the
    // stamps of the chain's moving links (a motion-capture or simulator /tf at its own rate); a
    // chain that does not move is taken at each frame (or scan) stamp.
    trajectory::Trajectory truth;
    if (!b_.groundtruth_frame.empty()) {
      std::vector<double> stamps = survey_.tf.DynamicStamps(b_.groundtruth_frame, base_frame_);
      if (stamps.empty()) {
        for (const Pair& p : pairs) stamps.push_back(p.stamp);
      }
      if (stamps.empty()) {
        for (size_t i : scan_order) stamps.push_back(topics.at(scan_topic_).stamps[i]);
      }
      std::string why;
      for (double s : stamps) {
        const auto p = survey_.tf.Lookup(b_.groundtruth_frame, base_frame_, s, 0.02, &why);
        if (p) truth.push_back({s, *p});
      }
      if (truth.empty()) {
        throw Error(file_ + ": --groundtruth-frame " + b_.groundtruth_frame + ": no transform to " +
                    base_frame_ + " at its stamps (" + why + ")");
      }
      info.has_ground_truth = true;
      report_["groundtruth"] = {{"frame", b_.groundtruth_frame}, {"poses", truth.size()}};
    }

    // Write into a staging folder beside --out; rename at the end.
    const fs::path out = o_.out;
    const fs::path staging =
        out.parent_path() / (out.filename().string() + ".partial-" + std::to_string(::getpid()));
    std::error_code ec;
    fs::remove_all(staging, ec);
    try {
      std::vector<fs::path> objects;  // the object database's files, in name order
      if (!b_.object_database.empty()) {
        objects = CopyObjectDatabase(b_.object_database, staging / "objects");
        info.object_database = "objects";
      }
      log::LogWriter writer(staging, info);
      if (info.laser) {
        const Topic& t = topics.at(scan_topic_);
        const size_t beams = static_cast<size_t>(info.laser->beam_count);
        std::vector<float> ranges(beams);
        for (size_t i : scan_order) {
          const auto e = survey_.scan_errors.find(i);
          if (e != survey_.scan_errors.end()) throw Error(e->second);
          survey_.scans->Read(i, ranges.data());
          log::LaserScan scan;
          scan.stamp = t.stamps[i];
          scan.ranges.resize(beams);
          for (size_t k = 0; k < beams; ++k) {
            scan.ranges[k] = ranges[flipped ? beams - 1 - k : k];
            if (std::isinf(scan.ranges[k])) ++no_return_;
          }
          writer.AddScan(std::move(scan));
        }
      }
      if (!odom_topic_.empty()) {
        const std::vector<double>& stamps = topics.at(odom_topic_).stamps;
        double r[7];
        for (size_t i : odometry_order) {
          survey_.odometry->Read(i, r);
          Eigen::Quaterniond q;
          q.coeffs() << r[3], r[4], r[5], r[6];
          Eigen::Isometry3d odom_from_child = Eigen::Isometry3d::Identity();
          odom_from_child.linear() = q.toRotationMatrix();
          odom_from_child.translation() = Eigen::Vector3d(r[0], r[1], r[2]);
          writer.AddOdometry({stamps[i], PlanarPose(odom_from_child * child_from_base)});
        }
      } else if (!odometry_source_.empty()) {
        for (size_t i : odometry_order) {
          const double stamp = tf_odometry_stamps[i];
          const auto p = survey_.tf.Lookup(odom_frame_, base_frame_, stamp, 0);
          if (p) writer.AddOdometry({stamp, PlanarPose(*p)});
        }
      }
      if (!pairs.empty()) WriteImages(staging, pairs, writer);
      if (!truth.empty()) writer.SetGroundTruth(truth);
      // The inputs: the bag file, or a rosbag2 folder's metadata.yaml and split files.
      const std::string role = bag::ContainerName(reader_->container());
      if (fs::is_directory(o_.input)) writer.AddInput(o_.input / "metadata.yaml", role);
      for (const fs::path& f : reader_->Summarize().files) writer.AddInput(f, role);
      for (const fs::path& f : objects) writer.AddInput(f, "object_database");
      writer.SetProvenance(tool_, EffectiveOptions());
      writer.SetReport(Report(streams, calibration));
      writer.Finish();
    } catch (...) {
      fs::remove_all(staging, ec);
      throw;
    }
    // Replace an existing log (or an empty folder) by the new one.
    if (fs::exists(out, ec)) {
      if (!fs::is_directory(out) ||
          (!fs::is_empty(out) && !fs::exists(out / "manifest.json") &&
           !fs::exists(out / "scans.bin") && !fs::exists(out / "odometry.txt"))) {
        fs::remove_all(staging, ec);
        throw UsageError("--out " + out.string() + " exists and is not a Strata log folder");
      }
      fs::remove_all(out);
    }
    fs::rename(staging, out);
  }

  template <typename Pair>
  void WriteImages(const fs::path& staging, const std::vector<Pair>& pairs,
                   log::LogWriter& writer) {
    // Which pass-1 index of each topic goes to which frame.
    std::map<size_t, size_t> depth_frame, color_frame;
    for (size_t f = 0; f < pairs.size(); ++f) {
      depth_frame[pairs[f].depth] = f;
      color_frame[pairs[f].color] = f;
    }
    std::map<std::string, size_t> seen;  // messages per topic so far in file order
    reader_->Rewind();
    fs::create_directories(staging / "rgbd");
    const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 3};
    auto path = [](size_t frame, const char* what) {
      char name[48];
      std::snprintf(name, sizeof name, "rgbd/%06zu-%s.png", frame, what);
      return std::string(name);
    };
    bag::MessageView m;
    while (reader_->Next(&m)) {
      const std::string& topic = m.connection->topic;
      if (topic != rgb_topic_ && topic != depth_topic_) continue;
      const size_t index = seen[topic]++;
      const bool is_depth = topic == depth_topic_;
      const auto& frames = is_depth ? depth_frame : color_frame;
      const auto it = frames.find(index);
      if (it == frames.end()) continue;
      const std::string where = Where(m);
      const rosmsg::Value v = Decode(m, where);
      cv::Mat picture;
      if (DecoderOf(m).kind == Kind::kImage) {
        const rosmsg::ImageMsg img = rosmsg::ToImage(v, where);
        picture = is_depth ? rosmsg::ImageToDepth(img, where) : rosmsg::ImageToColor(img, where);
      } else {
        const rosmsg::CompressedImageMsg img = rosmsg::ToCompressedImage(v, where);
        picture = is_depth ? rosmsg::CompressedToDepth(img, where)
                           : rosmsg::CompressedToColor(img, where);
      }
      const fs::path file = staging / path(it->second, is_depth ? "depth" : "color");
      WriteFileAtomicVia(file, [&](const fs::path& temp) {
        if (!cv::imwrite(temp.string(), picture, params)) {
          throw Error("cannot write " + temp.string());
        }
      });
    }
    for (size_t f = 0; f < pairs.size(); ++f) {
      writer.AddRgbdFrameFiles({pairs[f].stamp, path(f, "color"), path(f, "depth")});
    }
  }

  // The options as used: the topics and frames chosen, not the ones given.
  Json EffectiveOptions() const {
    BagOptions used = b_;
    used.scan_topic = scan_topic_;
    used.odom_topic = odom_topic_.empty() && !odometry_source_.empty() ? "/tf" : odom_topic_;
    used.rgb_topic = rgb_topic_;
    used.depth_topic = depth_topic_;
    used.camera_info_topic = camera_info_topic_;
    used.base_frame = base_frame_;
    used.odom_frame = odom_frame_;
    Json out = {{"source", "bag"}};
    out.update(BagOptionTable().ToJson(used));
    return out;
  }

  Json Report(const Json& streams, const Json& calibration) const {
    Json skipped = Json::object();
    for (const auto& [topic, types] : survey_.skipped) {
      for (const auto& [type, count] : types)
        skipped[topic] = {{"type", type}, {"messages", count}};
    }
    Json unused = Json::object();
    for (const auto& [name, t] : survey_.topics) {
      if (name == scan_topic_ || name == odom_topic_ || name == rgb_topic_ ||
          name == depth_topic_ || name == camera_info_topic_ || t.kind == Kind::kTf) {
        continue;
      }
      unused[name] = {{"type", *t.types.begin()}, {"messages", t.count}};
    }
    Json r = Json::object();
    r["streams"] = streams;
    r["calibration"] = calibration;
    r["tf_messages"] = survey_.tf_messages;
    r["no_return_readings"] = no_return_;
    if (!scan_topic_.empty() && !survey_.first_scan->intensities.empty()) {
      r["intensities"] = "present in the bag, not stored (scans.bin holds ranges only)";
    }
    r["skipped_types"] = skipped;
    r["unused_topics"] = unused;
    for (const auto& [k, v] : report_.items()) r[k] = v;
    return r;
  }

  void List() {
    const bag::Summary s = reader_->Summarize();
    std::ostream& out = std::cout;
    char line[512];
    out << "path:        " << o_.input.string() << "\n";
    out << "container:   " << bag::ContainerName(s.container) << "\n";
    out << "files:       " << s.files.size() << " (" << s.size_bytes << " bytes)\n";
    out << "compression: " << (s.compression.empty() ? "none" : Join(s.compression)) << "\n";
    if (s.chunk_count) out << "chunks:      " << s.chunk_count << "\n";
    std::snprintf(line, sizeof line, "duration:    %.3f s\nstart:       %s\nend:         %s\n",
                  1e-9 * static_cast<double>(s.end_time_ns - s.start_time_ns),
                  FormatSeconds(1e-9 * static_cast<double>(s.start_time_ns)).c_str(),
                  FormatSeconds(1e-9 * static_cast<double>(s.end_time_ns)).c_str());
    out << line;
    out << "messages:    " << s.message_count << "\n";
    out << "topics:\n";
    for (const bag::TopicSummary& t : s.topics) {
      std::snprintf(line, sizeof line, "  %-32s %8llu msgs  %s .. %s  : %s", t.topic.c_str(),
                    static_cast<unsigned long long>(t.message_count),
                    FormatSeconds(1e-9 * static_cast<double>(t.first_time_ns)).c_str(),
                    FormatSeconds(1e-9 * static_cast<double>(t.last_time_ns)).c_str(),
                    Join(t.types).c_str());
      out << line;
      const auto it = survey_.topics.find(t.topic);
      if (it != survey_.topics.end()) {
        if (!it->second.frame.empty()) out << "  frame " << it->second.frame;
        if (!it->second.child_frame.empty()) out << " -> " << it->second.child_frame;
        if (!it->second.encoding.empty()) out << "  " << it->second.encoding;
      }
      out << "\n";
    }
    out << "import would use:\n";
    try {
      Plan();
      auto show = [&](const char* what, const std::string& topic) {
        out << "  " << what << (topic.empty() ? "(none)" : topic) << "\n";
      };
      show("scans:       ", scan_topic_);
      show("odometry:    ", odometry_source_);
      show("colour:      ", rgb_topic_);
      show("depth:       ", depth_topic_);
      show("camera info: ", camera_info_topic_);
      out << "  frames:      base " << base_frame_ << ", odom " << odom_frame_ << "\n";
    } catch (const UsageError& e) {
      out << "  ambiguous: " << e.what() << "\n";
    } catch (const Error& e) {
      out << "  cannot import: " << e.what() << "\n";
    }
  }

  const Options& o_;
  const BagOptions& b_;
  const std::string& tool_;
  std::unique_ptr<bag::Reader> reader_;
  std::string file_;
  std::map<uint32_t, Decoder> decoders_;
  std::map<std::string, uint64_t> counts_;  // messages per topic (the container's summary)
  Survey survey_;
  std::string scan_topic_, odom_topic_, rgb_topic_, depth_topic_, camera_info_topic_;
  std::string base_frame_, odom_frame_, odometry_source_;
  Json report_ = Json::object();
  uint64_t no_return_ = 0;
};

}  // namespace

void ImportBag(const Options& options, const std::string& tool) { BagImport(options, tool).Run(); }

}  // namespace strata::import
