#include "stages/import/tf_tree.h"

#include <algorithm>
#include <cstring>
#include <set>

#include "common/error.h"

namespace strata::import {

void TfTree::Add(const rosmsg::TransformStampedMsg& t, bool is_static, const std::string& where) {
  const std::string& parent = t.header.frame_id;
  const std::string& child = t.child_frame_id;
  if (parent.empty() || child.empty() || parent == child) {
    throw Error(where + ": transform '" + parent + "' -> '" + child +
                "' needs two different, non-empty frames");
  }
  const auto [it, added] = links_.try_emplace(child);
  Link& link = it->second;
  if (added) {
    link.id = static_cast<uint32_t>(by_id_.size());
    by_id_.push_back(&link);
  }
  if (!link.parent.empty() && link.parent != parent) {
    throw Error(where + ": frame '" + child + "' has two parents, '" + link.parent + "' and '" +
                parent + "' (a TF tree gives each frame one parent)");
  }
  link.parent = parent;
  // A frame published on /tf_static stays static; a /tf_static message may be re-published.
  if (is_static) {
    link.is_static = true;
    link.samples.assign(1, Sample{t.header.Seconds(), t.translation, t.rotation});
  } else if (!link.is_static && spilling_) {
    if (!spill_) spill_ = std::make_unique<RecordSpill>(sizeof(SpilledSample));
    SpilledSample r;
    r.link = link.id;
    r.stamp = t.header.Seconds();
    for (int k = 0; k < 3; ++k) r.translation[k] = t.translation[k];
    for (int k = 0; k < 4; ++k) r.rotation[k] = t.rotation.coeffs()[k];
    spill_->Append(&r);
  } else if (!link.is_static) {
    link.samples.push_back({t.header.Seconds(), t.translation, t.rotation});
  }
}

void TfTree::SpillSamples() { spilling_ = true; }

void TfTree::Load(const std::vector<std::pair<std::string, std::string>>& chains) {
  std::vector<bool> wanted(by_id_.size(), false);
  bool any = false;
  for (const auto& [target, source] : chains) {
    const std::vector<std::string> chain = Chain(target, source);
    for (size_t i = 0; i + 1 < chain.size(); ++i) {
      const Link* link = Between(chain[i], chain[i + 1]);
      if (link && !link->is_static && link->samples.empty()) {
        wanted[link->id] = true;
        any = true;
      }
    }
  }
  if (!any || !spill_) return;
  // A link made static by a later /tf_static message keeps that one transform, as Add does.
  spill_->ForEach([&](const void* record) {
    SpilledSample r;
    std::memcpy(&r, record, sizeof r);
    Link& link = *by_id_.at(r.link);
    if (!wanted[r.link] || link.is_static) return;
    Sample sample;
    sample.stamp = r.stamp;
    sample.translation = Eigen::Vector3d(r.translation[0], r.translation[1], r.translation[2]);
    sample.rotation.coeffs() << r.rotation[0], r.rotation[1], r.rotation[2], r.rotation[3];
    link.samples.push_back(sample);
  });
  for (Link* link : by_id_) {
    if (!wanted[link->id]) continue;
    std::stable_sort(link->samples.begin(), link->samples.end(),
                     [](const Sample& a, const Sample& b) { return a.stamp < b.stamp; });
  }
}

const TfTree::Link* TfTree::Between(const std::string& a, const std::string& b) const {
  const auto up = links_.find(a);
  if (up != links_.end() && up->second.parent == b) return &up->second;
  const auto down = links_.find(b);
  return down == links_.end() ? nullptr : &down->second;
}

void TfTree::Finalize() {
  for (auto& [child, link] : links_) {
    std::stable_sort(link.samples.begin(), link.samples.end(),
                     [](const Sample& a, const Sample& b) { return a.stamp < b.stamp; });
  }
}

bool TfTree::HasFrame(const std::string& frame) const {
  if (links_.count(frame) != 0) return true;
  for (const auto& [child, link] : links_) {
    if (link.parent == frame) return true;
  }
  return false;
}

std::vector<std::string> TfTree::Frames() const {
  std::set<std::string> frames;
  for (const auto& [child, link] : links_) {
    frames.insert(child);
    frames.insert(link.parent);
  }
  return {frames.begin(), frames.end()};
}

std::string TfTree::Parent(const std::string& frame) const {
  const auto it = links_.find(frame);
  return it == links_.end() ? "" : it->second.parent;
}

std::vector<std::string> TfTree::PathToRoot(const std::string& frame) const {
  std::vector<std::string> path = {frame};
  std::set<std::string> seen = {frame};
  for (auto it = links_.find(frame); it != links_.end(); it = links_.find(it->second.parent)) {
    if (!seen.insert(it->second.parent).second) break;  // a cycle: stop at the repeat
    path.push_back(it->second.parent);
  }
  return path;
}

std::vector<std::string> TfTree::Chain(const std::string& target, const std::string& source) const {
  const std::vector<std::string> up_source = PathToRoot(source);
  const std::vector<std::string> up_target = PathToRoot(target);
  for (size_t i = 0; i < up_source.size(); ++i) {
    const auto j = std::find(up_target.begin(), up_target.end(), up_source[i]);
    if (j == up_target.end()) continue;
    std::vector<std::string> chain(up_source.begin(), up_source.begin() + i + 1);
    for (auto k = std::make_reverse_iterator(j); k != up_target.rend(); ++k) chain.push_back(*k);
    return chain;
  }
  return {};
}

bool TfTree::IsStatic(const std::string& target, const std::string& source) const {
  const std::vector<std::string> chain = Chain(target, source);
  for (size_t i = 0; i + 1 < chain.size(); ++i) {
    const Link* link = Between(chain[i], chain[i + 1]);
    if (link && !link->is_static) return false;
  }
  return !chain.empty();
}

std::vector<double> TfTree::DynamicStamps(const std::string& target,
                                          const std::string& source) const {
  const std::vector<std::string> chain = Chain(target, source);
  std::vector<double> stamps;
  for (size_t i = 0; i + 1 < chain.size(); ++i) {
    const Link* link = Between(chain[i], chain[i + 1]);
    if (!link || link->is_static) continue;
    for (const Sample& s : link->samples) stamps.push_back(s.stamp);
  }
  std::sort(stamps.begin(), stamps.end());
  stamps.erase(std::unique(stamps.begin(), stamps.end()), stamps.end());
  return stamps;
}

std::optional<Eigen::Isometry3d> TfTree::At(const Link& link, const std::string& child,
                                            double stamp, double tolerance,
                                            std::string* why) const {
  auto pose = [](const Eigen::Vector3d& t, const Eigen::Quaterniond& q) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = q.toRotationMatrix();
    p.translation() = t;
    return p;
  };
  const std::vector<Sample>& s = link.samples;
  if (s.empty()) {
    if (why) *why = "link " + link.parent + " -> " + child + " has no samples loaded";
    return std::nullopt;
  }
  if (link.is_static || s.size() == 1) {
    if (!link.is_static && std::abs(s[0].stamp - stamp) > tolerance) {
      if (why)
        *why = "link " + link.parent + " -> " + child + " has one sample, far from the stamp";
      return std::nullopt;
    }
    return pose(s[0].translation, s[0].rotation);
  }
  const auto after = std::lower_bound(s.begin(), s.end(), stamp,
                                      [](const Sample& a, double t) { return a.stamp < t; });
  if (after == s.begin() || after == s.end()) {
    const Sample& edge = after == s.begin() ? s.front() : s.back();
    if (std::abs(edge.stamp - stamp) > tolerance) {
      if (why) {
        *why = "link " + link.parent + " -> " + child +
               " has no sample around the stamp (it spans " + std::to_string(s.front().stamp) +
               " .. " + std::to_string(s.back().stamp) + ")";
      }
      return std::nullopt;
    }
    return pose(edge.translation, edge.rotation);
  }
  const Sample& b = *after;
  if (b.stamp == stamp) return pose(b.translation, b.rotation);  // exactly, not interpolated
  const Sample& a = *(after - 1);
  const double span = b.stamp - a.stamp;
  const double f = span > 0 ? (stamp - a.stamp) / span : 0.0;
  return pose(a.translation + f * (b.translation - a.translation), a.rotation.slerp(f, b.rotation));
}

std::optional<Eigen::Isometry3d> TfTree::Lookup(const std::string& target,
                                                const std::string& source, double stamp_s,
                                                double tolerance_s, std::string* why) const {
  const std::vector<std::string> chain = Chain(target, source);
  if (chain.empty()) {
    if (why) *why = "frames '" + target + "' and '" + source + "' are not connected in the TF tree";
    return std::nullopt;
  }
  // target_from_source = product over the chain source -> ... -> target.
  Eigen::Isometry3d target_from_source = Eigen::Isometry3d::Identity();
  for (size_t i = 0; i + 1 < chain.size(); ++i) {
    const std::string& from = chain[i];
    const std::string& to = chain[i + 1];
    std::optional<Eigen::Isometry3d> step;
    const auto up = links_.find(from);
    if (up != links_.end() && up->second.parent == to) {
      step = At(up->second, from, stamp_s, tolerance_s, why);  // to_from_from
    } else {
      const auto down = links_.find(to);
      step = At(down->second, to, stamp_s, tolerance_s, why);  // from_from_to
      if (step) step = step->inverse();
    }
    if (!step) return std::nullopt;
    target_from_source = *step * target_from_source;
  }
  // The product above is built source-first: to_from_source = step * previous.
  return target_from_source;
}

}  // namespace strata::import
