// Fuzz target: nav_msgs/Odometry, ROS 1 or CDR (formats/rosmsg); see rosmsg_fuzz.h.
#include "tests/fuzz/rosmsg_fuzz.h"

namespace strata::fuzz {
const MessageTarget& Target() {
  static const MessageTarget t{"nav_msgs/Odometry",
                               [](rosmsg::Value& v, rosmsg::Dialect) {
                                 At(v, "header.frame_id").s = "odom";
                                 At(v, "child_frame_id").s = "base_link";
                                 At(v, "pose.pose.position.x").f = 1.5;
                                 At(v, "pose.pose.orientation.w").f = 1.0;
                               },
                               [](const rosmsg::Value& v) { rosmsg::ToOdometry(v, "fuzz"); }};
  return t;
}
}  // namespace strata::fuzz
STRATA_ROSMSG_FUZZ_TARGET()
