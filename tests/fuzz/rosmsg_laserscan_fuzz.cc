// Fuzz target: sensor_msgs/LaserScan, ROS 1 or CDR (formats/rosmsg); see rosmsg_fuzz.h.
#include "tests/fuzz/rosmsg_fuzz.h"

namespace strata::fuzz {
const MessageTarget& Target() {
  static const MessageTarget t{"sensor_msgs/LaserScan",
                               [](rosmsg::Value& v, rosmsg::Dialect) {
                                 At(v, "angle_min").f = -1.5;
                                 At(v, "angle_increment").f = 0.5;
                                 At(v, "range_max").f = 10;
                                 At(v, "ranges").numbers = {1.0, 2.0, 3.0};
                                 At(v, "header.frame_id").s = "laser";
                               },
                               [](const rosmsg::Value& v) { rosmsg::ToLaserScan(v, "fuzz"); }};
  return t;
}
}  // namespace strata::fuzz
STRATA_ROSMSG_FUZZ_TARGET()
