// Fuzz target: tf2_msgs/TFMessage, ROS 1 or CDR (formats/rosmsg); see rosmsg_fuzz.h.
#include "tests/fuzz/rosmsg_fuzz.h"

namespace strata::fuzz {
const MessageTarget& Target() {
  static const MessageTarget t{"tf2_msgs/TFMessage",
                               [](rosmsg::Value& v, rosmsg::Dialect d) {
                                 const rosmsg::Schema& s = SchemaOf(d);
                                 rosmsg::Value ts =
                                     ZeroMessage(s, s.Get("geometry_msgs/TransformStamped"));
                                 At(ts, "header.frame_id").s = "base_link";
                                 At(ts, "child_frame_id").s = "laser";
                                 At(ts, "transform.translation.z").f = 0.2;
                                 At(ts, "transform.rotation.w").f = 1.0;
                                 At(v, "transforms").items = {ts, ts};
                               },
                               [](const rosmsg::Value& v) { rosmsg::ToTf(v, "fuzz"); }};
  return t;
}
}  // namespace strata::fuzz
STRATA_ROSMSG_FUZZ_TARGET()
