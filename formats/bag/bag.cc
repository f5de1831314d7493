#include "formats/bag/bag.h"

#include <array>
#include <cstring>
#include <fstream>

#include "common/error.h"

namespace strata::bag {

const char* ContainerName(Container container) {
  switch (container) {
    case Container::kRos1:
      return "ros1";
    case Container::kRosbag2:
      return "rosbag2";
    case Container::kMcap:
      return "mcap";
  }
  return "?";
}

Container DetectContainer(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    if (std::filesystem::exists(path / "metadata.yaml", ec)) return Container::kRosbag2;
    throw ErrorInFile(path, "a folder without metadata.yaml is not a rosbag2 bag");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ErrorInFile(path, "cannot open");
  std::array<char, 16> head{};
  in.read(head.data(), head.size());
  const auto got = static_cast<size_t>(in.gcount());
  auto starts = [&](std::string_view magic) {
    return got >= magic.size() && std::memcmp(head.data(), magic.data(), magic.size()) == 0;
  };
  if (starts("#ROSBAG V2.0\n")) return Container::kRos1;
  if (starts("#ROSRECORD V1.2")) {
    throw ErrorAtOffset(path, 0,
                        "a ROS 1 bag of format 1.2 (#ROSRECORD V1.2); only v2.0 is read: convert "
                        "it with `rosbag fix` or `rosbag reindex` from ROS 1");
  }
  if (starts("#ROSBAG V")) {
    throw ErrorAtOffset(path, 0, "a ROS 1 bag of a version other than 2.0");
  }
  if (starts(std::string_view("\x89MCAP0\r\n", 8))) return Container::kMcap;
  if (starts(std::string_view("SQLite format 3\0", 16))) return Container::kRosbag2;
  throw ErrorAtOffset(path, 0,
                      "not a robot recording: expected the magic of a ROS 1 bag (#ROSBAG V2.0), "
                      "an MCAP file (\\x89MCAP0) or a rosbag2 SQLite database");
}

const Connection* Reader::FindConnection(uint32_t id) const {
  for (const Connection& c : connections()) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

std::unique_ptr<Reader> Reader::Open(const std::filesystem::path& path) {
  const Container container = DetectContainer(path);
  // The readers land one by one (ROS 1, rosbag2, MCAP); until then a recognised container is
  // refused by name rather than misread.
  throw ErrorInFile(path, std::string("reading ") + ContainerName(container) +
                              " bags is not available in this build yet");
}

}  // namespace strata::bag
