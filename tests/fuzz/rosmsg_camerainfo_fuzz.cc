// Fuzz target: sensor_msgs/CameraInfo, ROS 1 or CDR (formats/rosmsg); see rosmsg_fuzz.h.
#include "tests/fuzz/rosmsg_fuzz.h"

namespace strata::fuzz {
const MessageTarget& Target() {
  static const MessageTarget t{"sensor_msgs/CameraInfo",
                               [](rosmsg::Value& v, rosmsg::Dialect d) {
                                 const bool ros1 = d == rosmsg::Dialect::kRos1;
                                 At(v, "width").f = 640;
                                 At(v, "height").f = 480;
                                 At(v, "distortion_model").s = "plumb_bob";
                                 At(v, ros1 ? "D" : "d").numbers = {0.1, -0.2, 0, 0, 0.05};
                                 At(v, ros1 ? "K" : "k").numbers = {525,   0, 319.5, 0, 525,
                                                                    239.5, 0, 0,     1};
                               },
                               [](const rosmsg::Value& v) { rosmsg::ToCameraInfo(v, "fuzz"); }};
  return t;
}
}  // namespace strata::fuzz
STRATA_ROSMSG_FUZZ_TARGET()
