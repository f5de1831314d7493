// Fuzz target: sensor_msgs/CompressedImage, ROS 1 or CDR, decoded as colour or depth (JPEG,
// PNG, compressedDepth) (formats/rosmsg); see rosmsg_fuzz.h.
#include <opencv2/imgcodecs.hpp>

#include "tests/fuzz/rosmsg_fuzz.h"

namespace strata::fuzz {
const MessageTarget& Target() {
  static const MessageTarget t{
      "sensor_msgs/CompressedImage",
      [](rosmsg::Value& v, rosmsg::Dialect) {
        // A 2x2 16-bit PNG behind the 12-byte compressedDepth header.
        const cv::Mat depth(2, 2, CV_16UC1, cv::Scalar(1000));
        std::vector<uchar> png;
        cv::imencode(".png", depth, png);
        At(v, "format").s = "16UC1; compressedDepth png";
        At(v, "data").s = std::string(12, '\0') + std::string(png.begin(), png.end());
      },
      [](const rosmsg::Value& v) {
        const rosmsg::CompressedImageMsg m = rosmsg::ToCompressedImage(v, "fuzz");
        if (rosmsg::IsDepthFormat(m.format)) {
          rosmsg::CompressedToDepth(m, "fuzz");
        } else {
          rosmsg::CompressedToColor(m, "fuzz");
        }
      }};
  return t;
}
}  // namespace strata::fuzz
STRATA_ROSMSG_FUZZ_TARGET()
