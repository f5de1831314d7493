#pragma once
// The TF tree of a recording (/tf and /tf_static): each child frame has one parent; a static link
// holds one transform, a dynamic link its samples over time. A lookup walks the chain between two
// frames through their common ancestor and interpolates each dynamic link at the asked stamp
// (linear translation, slerp rotation), as tf2 does; a stamp outside a dynamic link's samples
// (beyond `tolerance_s`) has no answer rather than an extrapolated one.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "formats/rosmsg/messages.h"
#include "stages/import/spill.h"

namespace strata::import {

class TfTree {
 public:
  // Adds a transform parent_from_child (header.frame_id <- child_frame_id). Throws Error
  // (naming `where`) when the child already has another parent.
  void Add(const rosmsg::TransformStampedMsg& t, bool is_static, const std::string& where);
  // Sorts the samples; call after the last Add and before lookups.
  void Finalize();
  // Keeps the dynamic links' samples out of memory (a long recording's /tf): from now on Add
  // writes them to a temporary file, and Load reads back only those that lookups will need.
  void SpillSamples();
  // After SpillSamples and the last Add: loads and sorts the samples of the dynamic links on
  // each (target, source) chain; a dynamic link not loaded has no answer in a lookup.
  void Load(const std::vector<std::pair<std::string, std::string>>& chains);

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
    uint32_t id = 0;  // its index in by_id_
    std::vector<Sample> samples;
  };
  // A dynamic sample in the spill file.
  struct SpilledSample {
    uint32_t link = 0, unused = 0;
    double stamp = 0;
    double translation[3] = {};
    double rotation[4] = {};  // x y z w
  };
  // The link between neighbours `a` and `b` of a chain (either may be the child).
  const Link* Between(const std::string& a, const std::string& b) const;
  std::optional<Eigen::Isometry3d> At(const Link& link, const std::string& child, double stamp,
                                      double tolerance, std::string* why) const;
  std::vector<std::string> PathToRoot(const std::string& frame) const;

  std::map<std::string, Link> links_;  // by child frame
  std::vector<Link*> by_id_;
  std::unique_ptr<RecordSpill> spill_;
  bool spilling_ = false;
};

}  // namespace strata::import
