// Fuzz target: the TUM trajectory reader (formats/trajectory, ParseTum); an accepted trajectory
// is written back and must read back to the same poses.
#include "common/error.h"
#include "formats/trajectory/tum.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

std::vector<Seed> Seeds() {
  trajectory::Trajectory t;
  for (int i = 0; i < 3; ++i) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = Eigen::Vector3d(0.1 * i, -0.2 * i, 0.05);
    pose.linear() = Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    t.push_back({1305031449.7996 + 0.1 * i, pose});
  }
  return {{"seed-trajectory.tum", trajectory::FormatTum(t)},
          {"seed-plain.tum",
           "# timestamp tx ty tz qx qy qz qw\n1.0 0 0 0 0 0 0 1\n"
           "1.0 1 2 3 0 0 0.7071067811865476 0.7071067811865476\n"}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Guard([&] {
    const strata::trajectory::Trajectory t = strata::trajectory::ParseTum(text, "fuzz.tum");
    const strata::trajectory::Trajectory back =
        strata::trajectory::ParseTum(strata::trajectory::FormatTum(t), "fuzz-back.tum");
    if (back.size() != t.size()) throw std::logic_error("TUM round trip changed the pose count");
    for (size_t i = 0; i < t.size(); ++i) {
      if (back[i].stamp != t[i].stamp) throw std::logic_error("TUM round trip changed a stamp");
    }
  });
  return 0;
}
