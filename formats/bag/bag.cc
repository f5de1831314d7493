#include "formats/bag/bag.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <fstream>

#include "common/error.h"
#include "formats/bag/readers.h"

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

namespace {
Container DetectBytes(const char* head, size_t got, const std::filesystem::path& path) {
  auto starts = [&](std::string_view magic) {
    return got >= magic.size() && std::memcmp(head, magic.data(), magic.size()) == 0;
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
}  // namespace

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
  return DetectBytes(head.data(), static_cast<size_t>(in.gcount()), path);
}

const Connection* Reader::FindConnection(uint32_t id) const {
  for (const Connection& c : connections()) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

namespace {
std::unique_ptr<Reader> OpenSource(Container container, const detail::Source& source) {
  switch (container) {
    case Container::kRos1:
      return detail::OpenRos1(source);
    case Container::kRosbag2:
      return detail::OpenRosbag2(source);
    case Container::kMcap:
      return detail::OpenMcap(source);
  }
  throw ErrorInFile(source.path, "unknown container");
}
}  // namespace

std::unique_ptr<Reader> Reader::Open(const std::filesystem::path& path) {
  return OpenSource(DetectContainer(path), {path, nullptr});
}

std::unique_ptr<Reader> Reader::OpenBytes(std::vector<uint8_t> bytes,
                                          const std::filesystem::path& name) {
  auto shared = std::make_shared<const std::vector<uint8_t>>(std::move(bytes));
  const Container container = DetectBytes(reinterpret_cast<const char*>(shared->data()),
                                          std::min<size_t>(shared->size(), 16), name);
  return OpenSource(container, {name, shared});
}

namespace detail {

namespace {
// The entry of `topic` in `summary`, added when new.
TopicSummary& TopicOf(Summary* summary, const std::string& topic) {
  for (TopicSummary& t : summary->topics) {
    if (t.topic == topic) return t;
  }
  summary->topics.emplace_back();
  summary->topics.back().topic = topic;
  return summary->topics.back();
}
}  // namespace

void CountMessages(Summary* summary, const Connection& connection, uint64_t count, int64_t first_ns,
                   int64_t last_ns) {
  if (count == 0) return;
  TopicSummary& topic = TopicOf(summary, connection.topic);
  if (topic.message_count == 0 || first_ns < topic.first_time_ns) topic.first_time_ns = first_ns;
  if (topic.message_count == 0 || last_ns > topic.last_time_ns) topic.last_time_ns = last_ns;
  topic.message_count += count;
  summary->message_count += count;
}

void SortConnections(std::vector<Connection>* connections,
                     std::unordered_map<uint32_t, size_t>* index) {
  std::sort(connections->begin(), connections->end(),
            [](const Connection& a, const Connection& b) { return a.id < b.id; });
  index->clear();
  for (size_t i = 0; i < connections->size(); ++i) (*index)[(*connections)[i].id] = i;
}

void FinishSummary(Summary* summary, const std::vector<Connection>& connections) {
  // Topics without messages are listed too, as `rosbag info` does.
  for (const Connection& c : connections) {
    TopicSummary* topic = &TopicOf(summary, c.topic);
    topic->connection_ids.push_back(c.id);
    if (std::find(topic->types.begin(), topic->types.end(), c.type) == topic->types.end()) {
      topic->types.push_back(c.type);
    }
  }
  std::sort(summary->topics.begin(), summary->topics.end(),
            [](const TopicSummary& a, const TopicSummary& b) { return a.topic < b.topic; });
  bool any = false;
  for (TopicSummary& t : summary->topics) {
    std::sort(t.connection_ids.begin(), t.connection_ids.end());
    if (t.message_count == 0) continue;
    if (!any || t.first_time_ns < summary->start_time_ns) summary->start_time_ns = t.first_time_ns;
    if (!any || t.last_time_ns > summary->end_time_ns) summary->end_time_ns = t.last_time_ns;
    any = true;
  }
}

void CountAllMessages(Reader& reader, Summary* summary) {
  reader.Rewind();
  MessageView m;
  while (reader.Next(&m))
    CountMessages(summary, *m.connection, 1, m.record_time_ns, m.record_time_ns);
  reader.Rewind();
}

}  // namespace detail

}  // namespace strata::bag
