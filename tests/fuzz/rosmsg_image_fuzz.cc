// Fuzz target: sensor_msgs/Image, ROS 1 or CDR, read as colour or depth (formats/rosmsg); see
// rosmsg_fuzz.h.
#include "tests/fuzz/rosmsg_fuzz.h"

namespace strata::fuzz {
const MessageTarget& Target() {
  static const MessageTarget t{"sensor_msgs/Image",
                               [](rosmsg::Value& v, rosmsg::Dialect) {
                                 At(v, "height").f = 2;
                                 At(v, "width").f = 2;
                                 At(v, "encoding").s = "16UC1";
                                 At(v, "step").f = 4;
                                 At(v, "data").s =
                                     std::string("\x10\x27\x00\x00\xff\x00\x01\x02", 8);
                               },
                               [](const rosmsg::Value& v) {
                                 const rosmsg::ImageMsg m = rosmsg::ToImage(v, "fuzz");
                                 if (rosmsg::IsDepthEncoding(m.encoding)) {
                                   rosmsg::ImageToDepth(m, "fuzz");
                                 } else {
                                   rosmsg::ImageToColor(m, "fuzz");
                                 }
                               }};
  return t;
}
}  // namespace strata::fuzz
STRATA_ROSMSG_FUZZ_TARGET()
