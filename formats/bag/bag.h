#pragma once
// Robot recording containers, read without a ROS installation: ROS 1 bag v2.0, rosbag2 (sqlite3)
// and MCAP. This layer only frames messages: it hands out each message's serialised bytes with its
// connection (topic, type, definition); decoding them is formats/rosmsg's job. Spec: README.md.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace strata::bag {

enum class Container { kRos1, kRosbag2, kMcap };
// "ros1", "rosbag2", "mcap".
const char* ContainerName(Container container);

// Recognises the container from the bytes (ROS 1 magic, SQLite header, MCAP magic), not the name;
// a folder is a rosbag2 bag when it holds metadata.yaml. Throws strata::Error otherwise (an old
// `#ROSRECORD V1.2` bag is refused by name).
Container DetectContainer(const std::filesystem::path& path);

// One ROS 1 connection, rosbag2 topic or MCAP channel.
struct Connection {
  uint32_t id = 0;    // unique within the reader (the file's own id where it has one)
  std::string topic;  // "/scan"
  std::string
      type;  // as the file writes it: "sensor_msgs/LaserScan" or "sensor_msgs/msg/LaserScan"
  std::string encoding;             // message serialisation: "ros1" or "cdr"
  std::string definition;           // message definition text the file carries; "" when none
  std::string definition_encoding;  // "ros1msg", "ros2msg", "ros2idl"; "" when no definition
  std::string md5sum;               // ROS 1 only ("" elsewhere)
  std::string callerid;             // ROS 1 only, the recording node where the file names it
  bool latching = false;            // ROS 1 "latching=1" (e.g. /tf_static)
};

// One message as the container holds it. `data` and the pointers stay valid until the next Next()
// (or the reader's destruction); copy what must live longer.
struct MessageView {
  const Connection* connection = nullptr;
  int64_t record_time_ns =
      0;  // the container's record/log time since the epoch, not the header stamp
  std::span<const uint8_t> data;  // the serialised message
  std::string_view file;          // the file it came from (a split file for rosbag2)
  uint64_t offset = 0;  // byte offset of its record in `file` (rosbag2: the message row id)
  bool offset_in_chunk =
      false;                  // true: `offset` is inside the decompressed chunk at `chunk_offset`
  uint64_t chunk_offset = 0;  // byte offset of the enclosing chunk record in `file` (0 when none)
};

// What `rosbag info` / `ros2 bag info` print. Counts and times come from the file's own indexes,
// summary section or metadata where present (`from_index`), else from one scan of every record.
struct TopicSummary {
  std::string topic;
  std::vector<std::string>
      types;  // usually one; a ROS 1 topic may come on connections of two types
  std::vector<uint32_t> connection_ids;
  uint64_t message_count = 0;
  int64_t first_time_ns = 0;  // record times; 0 when the topic has no messages
  int64_t last_time_ns = 0;
};
struct Summary {
  Container container = Container::kRos1;
  std::vector<std::filesystem::path> files;  // the files read, in order
  uint64_t size_bytes = 0;                   // their total size
  std::vector<std::string>
      compression;  // chunk/message/file compressions used, sorted: "bz2", "lz4", "none", "zstd"
  uint64_t chunk_count = 0;  // ROS 1 / MCAP chunks (0 for rosbag2)
  uint64_t message_count = 0;
  int64_t start_time_ns = 0;  // earliest and latest record time; 0 when the bag is empty
  int64_t end_time_ns = 0;
  bool from_index = false;
  std::vector<TopicSummary> topics;  // sorted by topic name
};

// A streaming reader: memory is bounded by the largest chunk (ROS 1, MCAP) or message (rosbag2)
// plus fixed buffers, not by the size of the bag.
class Reader {
 public:
  // `path`: a ROS 1 .bag, a rosbag2 folder (metadata.yaml + split .db3 files, read in the order
  // metadata.yaml lists them) or one rosbag2 .db3, or an .mcap file. Reads the connections (from
  // the index / summary where present, else by a scan) and leaves the reader before the first
  // message.
  static std::unique_ptr<Reader> Open(const std::filesystem::path& path);
  // The same over a whole file's bytes in memory (a ROS 1 bag, an MCAP file or one rosbag2
  // database), `name` naming it in errors: for fuzz targets and tests.
  static std::unique_ptr<Reader> OpenBytes(std::vector<uint8_t> bytes,
                                           const std::filesystem::path& name);
  virtual ~Reader() = default;

  virtual Container container() const = 0;
  // Every connection of the bag, known after Open, in id order.
  virtual const std::vector<Connection>& connections() const = 0;
  // The connection with `id`, or nullptr.
  const Connection* FindConnection(uint32_t id) const;

  // The next message in file order (ROS 1 / MCAP: records in the order they are stored, chunk
  // after chunk; rosbag2: split file after split file, each by timestamp then row id). Record times
  // may go backwards across chunks or topics: sorting is the caller's job. Returns false at the
  // end. Throws strata::Error naming the file and byte offset on a malformed container.
  virtual bool Next(MessageView* message) = 0;

  // Rewinds to before the first message.
  virtual void Rewind() = 0;

  // The bag's summary; does not move the read position.
  virtual Summary Summarize() = 0;
};

}  // namespace strata::bag
