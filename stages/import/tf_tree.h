#pragma once
// The TF tree of a recording (/tf and /tf_static): each child frame has one parent; a static link
// holds one transform, a dynamic link its samples over time. A lookup walks the chain between two
// frames through their common ancestor and interpolates each dynamic link at the asked stamp
// (linear translation, slerp rotation), as tf2 does; a stamp outside a dynamic link's samples
// (beyond `tolerance_s`) has no answer rather than an extrapolated one.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "formats/rosmsg/messages.h"

namespace strata::import {

class TfTree {
 public:
  // Adds a transform parent_from_child (header.frame_id <- child_frame_id). Throws Error
  // (naming `where`) when the child already has another parent.
  void Add(const rosmsg::TransformStampedMsg& t, bool is_static, const std::string& where);
  // Sorts the samples; call after the last Add and before lookups.
  void Finalize();

  bool empty() const { return links_.empty(); }
  bool HasFrame(const std::string& frame) const;
  std::vector<std::string> Frames() const;  // sorted
  // The parent of `frame`, or "" for a root or unknown frame.
  std::string Parent(const std::string& frame) const;

  // target_from_source at `stamp_s`; nullopt when the frames are not connected or a dynamic link
  // on the chain has no sample within `tolerance_s` around the stamp; `why` then says which.
  std::optional<Eigen::Isometry3d> Lookup(const std::string& target, const std::string& source,
                                          double stamp_s, double tolerance_s,
                                          std::string* why = nullptr) const;
  // The chain from `source` up to `target` (frames in order), empty when not connected.
  std::vector<std::string> Chain(const std::string& target, const std::string& source) const;
  // True when every link of the chain is static.
  bool IsStatic(const std::string& target, const std::string& source) const;
  // The sample stamps of the dynamic links of the chain, sorted and unique.
  std::vector<double> DynamicStamps(const std::string& target, const std::string& source) const;

 private:
  struct Sample {
    double stamp = 0;
    Eigen::Vector3d translation;
    Eigen::Quaterniond rotation;
  };
  struct Link {
    std::string parent;
    bool is_static = false;
    std::vector<Sample> samples;
  };
  std::optional<Eigen::Isometry3d> At(const Link& link, const std::string& child, double stamp,
                                      double tolerance, std::string* why) const;
  std::vector<std::string> PathToRoot(const std::string& frame) const;

  std::map<std::string, Link> links_;  // by child frame
};

}  // namespace strata::import
