// formats/bag on the real recordings of ../shared/data/rosbag (counts against the files' own
// indexes and metadata, ROS 1 messages against Debian's python3-rosbag) and on small fixtures
// written by independent tools (testdata/: python3-rosbag, Python's sqlite3 + zstd, npm
// @mcap/core + the lz4/zstd tools), plus the container half of issue 16's bad-input list.
#include "formats/bag/bag.h"

#include <sqlite3.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <sstream>

#include "common/error.h"
#include "common/file_io.h"
#include "tests/support/testing.h"

namespace strata::bag {
namespace {

namespace fs = std::filesystem;
using ::strata::testing::ErrorMessage;

fs::path TestData(const std::string& name) {
  return ::strata::testing::SourceDir() / "formats/bag/testdata" / name;
}

struct Message {
  std::string topic, type;
  int64_t time_ns;
  std::string sha256;
  bool operator==(const Message&) const = default;
  bool operator<(const Message& o) const {
    return std::tie(topic, time_ns, sha256, type) < std::tie(o.topic, o.time_ns, o.sha256, o.type);
  }
};

std::vector<Message> ReadAll(Reader& reader) {
  std::vector<Message> out;
  MessageView m;
  while (reader.Next(&m)) {
    out.push_back(
        {m.connection->topic, m.connection->type, m.record_time_ns,
         Sha256Hex(std::string_view(reinterpret_cast<const char*>(m.data.data()), m.data.size()))});
  }
  return out;
}

std::map<std::string, uint64_t> CountsByTopic(const std::vector<Message>& messages) {
  std::map<std::string, uint64_t> counts;
  for (const Message& m : messages) ++counts[m.topic];
  return counts;
}

std::map<std::string, uint64_t> CountsOf(const Summary& s) {
  std::map<std::string, uint64_t> counts;
  for (const TopicSummary& t : s.topics) counts[t.topic] = t.message_count;
  return counts;
}

// The summary from the index must agree with a count of the messages themselves, topic by topic
// (count, first and last record time).
void ExpectSummaryMatchesMessages(Reader& reader, const std::vector<Message>& messages) {
  const Summary s = reader.Summarize();
  EXPECT_EQ(s.message_count, messages.size());
  EXPECT_EQ(CountsOf(s), CountsByTopic(messages));
  for (const TopicSummary& t : s.topics) {
    int64_t first = INT64_MAX, last = INT64_MIN;
    for (const Message& m : messages) {
      if (m.topic == t.topic) first = std::min(first, m.time_ns), last = std::max(last, m.time_ns);
    }
    if (t.message_count == 0) continue;
    EXPECT_EQ(t.first_time_ns, first) << t.topic;
    EXPECT_EQ(t.last_time_ns, last) << t.topic;
  }
}

std::vector<uint8_t> Bytes(const fs::path& p) { return ReadFileBytes(p); }

// Replaces the first occurrence of `from` (after `start`) by `to` of the same length.
std::vector<uint8_t> Patch(std::vector<uint8_t> bytes, std::string_view from, std::string_view to,
                           size_t start = 0) {
  EXPECT_EQ(from.size(), to.size());
  const auto it = std::search(bytes.begin() + start, bytes.end(), from.begin(), from.end());
  EXPECT_NE(it, bytes.end()) << "pattern not found";
  if (it != bytes.end()) std::copy(to.begin(), to.end(), it);
  return bytes;
}

size_t Find(const std::vector<uint8_t>& bytes, std::string_view what, size_t start = 0) {
  const auto it = std::search(bytes.begin() + start, bytes.end(), what.begin(), what.end());
  return it == bytes.end() ? std::string::npos : static_cast<size_t>(it - bytes.begin());
}

// Opens and reads everything (messages and summary); the Error message, or "" when accepted.
std::string ReadError(std::vector<uint8_t> bytes, const std::string& name) {
  return ErrorMessage([&] {
    auto r = Reader::OpenBytes(std::move(bytes), name);
    ReadAll(*r);
    r->Summarize();
  });
}

// ---------------------------------------------------------------- ROS 1

struct Expected {
  const char* file;
  std::map<std::string, uint64_t> counts;  // from ../shared/data/SOURCES-rosbag.md
};

TEST(BagRos1, RealBagsCountsEqualTheirIndexes) {
  STRATA_DATA_OR_SKIP(dir, "rosbag/ros1");
  const std::vector<Expected> expected = {
      // The 2010 CCNY bag: its index records' data_len lies (5560 for 278 entries of 12 bytes);
      // the index is read as count x 12, so its counts come out right and in step with the data.
      {"ccny_scan_matcher_demo.bag", {{"/scan", 360}}},
      {"husky_robot_localization_test1.bag",
       {{"/husky_velocity_controller/odom", 3952}, {"/imu/data", 11865}, {"/fix", 989}}},
      {"embag_test.bag",
       {{"/base_scan", 5}, {"/base_pose_ground_truth", 5}, {"/luminar_pointcloud", 5}}},
      {"evo_tf_example.bag", {{"/tf", 517}, {"/tf_static", 1}}},
      {"kidnap_may16_before.bag",
       {{"/scan", 713}, {"/odom", 763}, {"/tf", 4414}, {"/cmd_vel", 682}}},
      {"kidnap_may16_after.bag",
       {{"/scan", 514}, {"/odom", 516}, {"/tf", 2630}, {"/cmd_vel", 514}}},
      {"spot_image_transport_raw.bag",
       {{"/spot/camera/frontleft/image", 1},
        {"/spot/camera/hand_color/image", 1},
        {"/spot/camera/hand_mono/image", 1},
        {"/spot/depth/frontleft/image", 1}}},
  };
  for (const Expected& e : expected) {
    SCOPED_TRACE(e.file);
    auto reader = Reader::Open(dir / e.file);
    EXPECT_EQ(reader->container(), Container::kRos1);
    const std::vector<Message> messages = ReadAll(*reader);
    EXPECT_EQ(CountsByTopic(messages), e.counts);
    EXPECT_TRUE(reader->Summarize().from_index);
    ExpectSummaryMatchesMessages(*reader, messages);
  }
  auto husky = Reader::Open(dir / "husky_robot_localization_test1.bag");
  const Summary s = husky->Summarize();
  EXPECT_EQ(s.compression, std::vector<std::string>{"bz2"});
  EXPECT_EQ(s.chunk_count, 10u);
  auto tf = Reader::Open(dir / "evo_tf_example.bag");
  EXPECT_EQ(tf->Summarize().compression, std::vector<std::string>{"lz4"});
  const Connection& c = tf->connections().front();
  EXPECT_EQ(c.encoding, "ros1");
  EXPECT_EQ(c.definition_encoding, "ros1msg");
  EXPECT_EQ(c.md5sum, "94810edda583a504dfda3829e70d7eec");  // tf2_msgs/TFMessage
  EXPECT_NE(c.definition.find("geometry_msgs/TransformStamped[] transforms"), std::string::npos);
}

// Every message, byte for byte (SHA-256), with its topic, type and record time, equal to what
// Debian's python3-rosbag reads from the same files.
TEST(BagRos1, EqualsPythonRosbag) {
  std::vector<fs::path> bags = {TestData("ros1_none.bag"), TestData("ros1_bz2.bag"),
                                TestData("ros1_lz4.bag")};
  const fs::path dir = ::strata::testing::DataPath("rosbag/ros1");
  if (!dir.empty()) {
    for (const char* f :
         {"ccny_scan_matcher_demo.bag", "husky_robot_localization_test1.bag", "embag_test.bag",
          "evo_tf_example.bag", "spot_image_transport_compressed.bag"}) {
      bags.push_back(dir / f);
    }
  }
  std::string command = "/usr/bin/python3 " + TestData("rosbag_dump.py").string();
  for (const fs::path& b : bags) command += " '" + b.string() + "'";
  const auto result = ::strata::testing::RunCommand(command + " 2>&1");
  ASSERT_EQ(result.exit_code, 0) << "python3-rosbag (tools/install-deps.sh) failed:\n"
                                 << result.output.substr(0, 2000);
  std::map<std::string, std::vector<Message>> python;
  std::istringstream lines(result.output);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream f(line);
    std::string file, topic, type, time, sha;
    std::getline(f, file, '\t');
    std::getline(f, topic, '\t');
    std::getline(f, type, '\t');
    std::getline(f, time, '\t');
    std::getline(f, sha, '\t');
    python[file].push_back({topic, type, std::stoll(time), sha});
  }
  for (const fs::path& b : bags) {
    SCOPED_TRACE(b.string());
    auto reader = Reader::Open(b);
    std::vector<Message> ours = ReadAll(*reader);
    std::vector<Message> theirs = python[b.string()];
    ASSERT_FALSE(theirs.empty());
    // python3-rosbag delivers in time order, we in file order.
    std::sort(ours.begin(), ours.end());
    std::sort(theirs.begin(), theirs.end());
    EXPECT_EQ(ours, theirs);
  }
}

TEST(BagRos1, FixturesAllCompressionsAndATopicOnTwoConnectionsOfTwoTypes) {
  std::vector<Message> first;
  for (const char* name : {"ros1_none.bag", "ros1_bz2.bag", "ros1_lz4.bag"}) {
    SCOPED_TRACE(name);
    auto reader = Reader::Open(TestData(name));
    const std::vector<Message> messages = ReadAll(*reader);
    EXPECT_EQ(messages.size(), 18u);
    if (first.empty()) first = messages;
    EXPECT_EQ(messages, first);  // the same bytes whatever the chunk compression
    std::vector<std::string> tf_types;
    for (const Connection& c : reader->connections()) {
      if (c.topic == "/tf") tf_types.push_back(c.type);
    }
    std::sort(tf_types.begin(), tf_types.end());
    EXPECT_EQ(tf_types, (std::vector<std::string>{"tf/tfMessage", "tf2_msgs/TFMessage"}));
    EXPECT_EQ(CountsByTopic(messages).at("/tf"), 6u);
    const Summary s = reader->Summarize();
    EXPECT_GT(s.chunk_count, 2u);
    ExpectSummaryMatchesMessages(*reader, messages);
    for (const TopicSummary& t : s.topics) {
      if (t.topic == "/tf") {
        EXPECT_EQ(t.types.size(), 2u);
      }
    }
    // Rewind starts again from the first message.
    reader->Rewind();
    EXPECT_EQ(ReadAll(*reader), messages);
  }
}

// A bag whose recorder died before writing the index (index_pos 0, no index section): the
// connections come from a scan of the chunks.
TEST(BagRos1, UnindexedBagIsScanned) {
  const std::vector<uint8_t> bag = Bytes(TestData("ros1_lz4.bag"));
  const size_t field = Find(bag, "index_pos=") + 10;
  uint64_t index_pos;
  std::memcpy(&index_pos, &bag[field], 8);
  std::vector<uint8_t> unindexed(bag.begin(), bag.begin() + index_pos);
  std::memset(&unindexed[field], 0, 8);
  auto reader = Reader::OpenBytes(unindexed, "unindexed.bag");
  const std::vector<Message> messages = ReadAll(*reader);
  EXPECT_EQ(messages, ReadAll(*Reader::Open(TestData("ros1_lz4.bag"))));
  EXPECT_EQ(reader->connections().size(), 4u);
  const Summary s = reader->Summarize();
  EXPECT_FALSE(s.from_index);
  EXPECT_EQ(s.compression, std::vector<std::string>{"lz4"});
  ExpectSummaryMatchesMessages(*reader, messages);
}

TEST(BagRos1, OldFormatAndOtherVersionsAreRefusedByName) {
  const fs::path dir = ::strata::testing::ScratchDir();
  WriteFileAtomic(dir / "old.bag", std::string("#ROSRECORD V1.2\n") + std::string(100, '\0'));
  EXPECT_NE(
      ErrorMessage([&] { Reader::Open(dir / "old.bag"); }).find("format 1.2 (#ROSRECORD V1.2)"),
      std::string::npos);
  std::vector<uint8_t> v3 = Patch(Bytes(TestData("ros1_none.bag")), "V2.0", "V3.0");
  EXPECT_NE(
      ReadError(v3, "v3.bag").find("v3.bag: offset 0: a ROS 1 bag of a version other than 2.0"),
      std::string::npos);
}

// ---------------------------------------------------------------- rosbag2

TEST(BagRosbag2, RealBagsCountsEqualMetadataYaml) {
  STRATA_DATA_OR_SKIP(dir, "rosbag/ros2");
  for (const char* name : {"turtlebot4_macfirst_floor_take_2", "evo_tf_example"}) {
    SCOPED_TRACE(name);
    std::map<std::string, uint64_t> metadata;
    const YAML::Node info =
        YAML::LoadFile((dir / name / "metadata.yaml").string())["rosbag2_bagfile_information"];
    for (const YAML::Node& t : info["topics_with_message_count"]) {
      metadata[t["topic_metadata"]["name"].as<std::string>()] = t["message_count"].as<uint64_t>();
    }
    auto reader = Reader::Open(dir / name);
    EXPECT_EQ(reader->container(), Container::kRosbag2);
    const std::vector<Message> messages = ReadAll(*reader);
    EXPECT_EQ(CountsByTopic(messages), metadata);
    EXPECT_EQ(messages.size(), info["message_count"].as<uint64_t>());
    ExpectSummaryMatchesMessages(*reader, messages);
    EXPECT_EQ(reader->Summarize().start_time_ns,
              info["starting_time"]["nanoseconds_since_epoch"].as<int64_t>());
    // The lone database reads the same.
    for (const auto& entry : fs::directory_iterator(dir / name)) {
      if (entry.path().extension() == ".db3") {
        EXPECT_EQ(ReadAll(*Reader::Open(entry.path())), messages);
      }
    }
  }
  auto turtlebot = Reader::Open(dir / "turtlebot4_macfirst_floor_take_2");
  EXPECT_EQ(CountsByTopic(ReadAll(*turtlebot)).at("/scan"), 357u);
  for (const Connection& c : turtlebot->connections()) {
    EXPECT_EQ(c.definition, "") << "the old schema stores no definitions";
    EXPECT_EQ(c.encoding, "cdr");
  }
  auto tf = Reader::Open(dir / "evo_tf_example");
  for (const Connection& c : tf->connections()) {
    EXPECT_EQ(c.type, "tf2_msgs/msg/TFMessage");
    EXPECT_EQ(c.definition_encoding, "ros2msg");  // schema v4's message_definitions
    EXPECT_NE(c.definition.find("geometry_msgs/TransformStamped[] transforms"), std::string::npos);
  }
}

// The same tf recording as ROS 1 and as rosbag2: the same topics and record times.
TEST(BagRosbag2, EvoTfRecordTimesEqualTheRos1Bag) {
  STRATA_DATA_OR_SKIP(ros1, "rosbag/ros1/evo_tf_example.bag");
  STRATA_DATA_OR_SKIP(ros2, "rosbag/ros2/evo_tf_example");
  auto times = [](const fs::path& p) {
    std::vector<std::pair<std::string, int64_t>> out;
    for (const Message& m : ReadAll(*Reader::Open(p))) out.push_back({m.topic, m.time_ns});
    std::sort(out.begin(), out.end());
    return out;
  };
  const auto a = times(ros1);
  EXPECT_EQ(a.size(), 518u);
  EXPECT_EQ(a, times(ros2));
}

std::vector<std::string> Texts(Reader& reader) {
  std::vector<std::string> out;
  MessageView m;
  while (reader.Next(&m)) {
    // CDR std_msgs/String: 4-byte encapsulation, u32 length with the NUL, the text.
    out.push_back(m.connection->topic + " " +
                  std::string(reinterpret_cast<const char*>(m.data.data()) + 8, m.data.size() - 9));
  }
  return out;
}

TEST(BagRosbag2, FixturesSplitFilesInOrderCompressionAndSchemas) {
  auto split = Reader::Open(TestData("rosbag2_split"));
  const std::vector<std::string> texts = Texts(*split);
  ASSERT_EQ(texts.size(), 9u);
  for (size_t i = 0; i < texts.size(); ++i) {
    EXPECT_EQ(texts[i],
              std::string(i % 3 ? "/chatter" : "/status") + " message " + std::to_string(i));
  }
  // The split files number their topics differently; one connection per topic all the same.
  EXPECT_EQ(split->connections().size(), 2u);
  EXPECT_EQ(split->Summarize().files.size(), 2u);
  EXPECT_EQ(split->connections()[0].definition, "string data\n");
  const std::vector<std::string> six(texts.begin(), texts.begin() + 6);
  for (const char* name : {"rosbag2_zstd_message", "rosbag2_zstd_file", "rosbag2_old_schema.db3",
                           "rosbag2_zstd_message/bag_0.db3"}) {
    SCOPED_TRACE(name);
    auto reader = Reader::Open(TestData(name));
    EXPECT_EQ(Texts(*reader), six);
    reader->Rewind();
    ExpectSummaryMatchesMessages(*reader, ReadAll(*reader));
  }
  EXPECT_EQ(Reader::Open(TestData("rosbag2_zstd_file"))->Summarize().compression,
            std::vector<std::string>{"zstd"});
  EXPECT_EQ(Reader::Open(TestData("rosbag2_old_schema.db3"))->connections()[0].definition, "");
}

// rosbag2's mcap storage: metadata.yaml beside MCAP split files, read in order as one bag.
TEST(BagRosbag2, McapStorageSplitsReadInOrder) {
  auto reader = Reader::Open(TestData("rosbag2_mcap"));
  EXPECT_EQ(reader->container(), Container::kRosbag2);
  EXPECT_EQ(Texts(*reader), Texts(*Reader::Open(TestData("mcap_zstd.mcap"))));
  EXPECT_EQ(reader->connections().size(), 2u);
  const Summary s = reader->Summarize();
  EXPECT_EQ(s.files.size(), 2u);
  EXPECT_EQ(s.compression, std::vector<std::string>{"zstd"});
  reader->Rewind();
  ExpectSummaryMatchesMessages(*reader, ReadAll(*reader));
}

TEST(BagRosbag2, NotARosbag2DatabaseAndAMissingSplitFile) {
  const fs::path dir = ::strata::testing::ScratchDir();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir / "other.db3").c_str(), &db), SQLITE_OK);
  sqlite3_exec(
      db,
      "CREATE TABLE songs(id INTEGER PRIMARY KEY, title TEXT); INSERT INTO songs VALUES (1, 'x');",
      nullptr, nullptr, nullptr);
  sqlite3_close(db);
  const std::string other = ErrorMessage([&] { Reader::Open(dir / "other.db3"); });
  EXPECT_NE(other.find((dir / "other.db3").string() + ": not a rosbag2 database (table topics"),
            std::string::npos)
      << other;

  fs::copy(TestData("rosbag2_split"), dir / "bag");
  fs::remove(dir / "bag/split_1.db3");
  const std::string missing = ErrorMessage([&] { Reader::Open(dir / "bag"); });
  EXPECT_NE(missing.find((dir / "bag/metadata.yaml").string() + ":"), std::string::npos) << missing;
  EXPECT_NE(missing.find("names the split file 'split_1.db3', which does not exist"),
            std::string::npos)
      << missing;

  std::string yaml = ReadFileText(TestData("rosbag2_zstd_message/metadata.yaml"));
  yaml.replace(yaml.find("compression_format: zstd"), 24, "compression_format: lz4x");
  fs::create_directories(dir / "lz4");
  fs::copy(TestData("rosbag2_zstd_message/bag_0.db3"), dir / "lz4/bag_0.db3");
  WriteFileAtomic(dir / "lz4/metadata.yaml", yaml);
  EXPECT_NE(ErrorMessage([&] {
              Reader::Open(dir / "lz4");
            }).find("compression_format 'lz4x' (expected zstd or none)"),
            std::string::npos);
}

// ---------------------------------------------------------------- MCAP

TEST(BagMcap, RealFileCountsEqualItsSummary) {
  STRATA_DATA_OR_SKIP(path, "rosbag/mcap/evo_nav2_turtlebot.mcap");
  auto reader = Reader::Open(path);
  EXPECT_EQ(reader->container(), Container::kMcap);
  const std::vector<Message> messages = ReadAll(*reader);
  EXPECT_EQ(CountsByTopic(messages),
            (std::map<std::string, uint64_t>{
                {"/odom", 2639}, {"/tf", 5422}, {"/tf_static", 1}, {"/amcl_pose", 135}}));
  const Summary s = reader->Summarize();
  EXPECT_TRUE(s.from_index);  // message indexes, checked against the Statistics record
  EXPECT_EQ(s.compression, std::vector<std::string>{"zstd"});
  ExpectSummaryMatchesMessages(*reader, messages);
  for (const Connection& c : reader->connections()) {
    EXPECT_EQ(c.encoding, "cdr");
    EXPECT_EQ(c.definition_encoding, "ros2msg");
    if (c.topic == "/odom") {
      EXPECT_EQ(c.type, "nav_msgs/msg/Odometry");
    }
  }
}

TEST(BagMcap, FixturesAllCompressionsAndProfiles) {
  std::vector<std::string> first;
  for (const char* name :
       {"mcap_none.mcap", "mcap_lz4.mcap", "mcap_zstd.mcap", "mcap_unchunked.mcap"}) {
    SCOPED_TRACE(name);
    auto reader = Reader::Open(TestData(name));
    const std::vector<std::string> texts = Texts(*reader);
    ASSERT_EQ(texts.size(), 12u);
    if (first.empty()) first = texts;
    EXPECT_EQ(texts, first);
    reader->Rewind();
    ExpectSummaryMatchesMessages(*reader, ReadAll(*reader));
  }
  EXPECT_EQ(first[4], "/chatter message 4");
  auto ros1 = Reader::Open(TestData("mcap_ros1.mcap"));
  const Connection& c = ros1->connections().front();
  EXPECT_EQ(c.type, "std_msgs/String");
  EXPECT_EQ(c.encoding, "ros1");
  EXPECT_EQ(c.definition_encoding, "ros1msg");
  EXPECT_EQ(c.md5sum, "992ce8a1687cec8c8bd883ec73ca41d1");
  EXPECT_EQ(ReadAll(*ros1).size(), 12u);
}

// A file whose footer points to no summary: schemas and channels come from a scan.
TEST(BagMcap, FileWithoutSummaryIsScanned) {
  std::vector<uint8_t> bytes = Bytes(TestData("mcap_lz4.mcap"));
  std::memset(&bytes[bytes.size() - 8 - 20], 0, 20);  // summary_start, summary_offset_start, crc
  auto reader = Reader::OpenBytes(bytes, "nosummary.mcap");
  EXPECT_EQ(reader->connections().size(), 2u);
  const std::vector<Message> messages = ReadAll(*reader);
  EXPECT_EQ(messages, ReadAll(*Reader::Open(TestData("mcap_lz4.mcap"))));
  EXPECT_FALSE(reader->Summarize().from_index);
  ExpectSummaryMatchesMessages(*reader, messages);
}

// Records of op codes the reader does not know are skipped, as the specification says (here
// the MessageIndex records of a chunked file turned into ops 0x42 and 0x85; the DataEnd CRC set
// to 0, "not computed", since the op bytes are covered by it).
TEST(BagMcap, UnknownOpCodesAreSkipped) {
  std::vector<uint8_t> bytes = Bytes(TestData("mcap_none.mcap"));
  const auto expected = Texts(*Reader::OpenBytes(bytes, "a.mcap"));
  int changed = 0;
  for (size_t at = 8; at + 9 < bytes.size();) {
    const uint8_t op = bytes[at];
    uint64_t len = 0;
    std::memcpy(&len, &bytes[at + 1], 8);
    if (op == 0x07) bytes[at] = changed++ % 2 ? 0x85 : 0x42;
    if (op == 0x0f) {
      std::memset(&bytes[at + 9], 0, 4);
      break;
    }
    at += 9 + len;
  }
  EXPECT_GE(changed, 2);
  EXPECT_EQ(Texts(*Reader::OpenBytes(bytes, "a.mcap")), expected);
}

// ---------------------------------------------------------------- bad input

// Every truncation of each small fixture is a strata::Error naming the file and a byte offset.
TEST(BagBadInput, EveryTruncationPointIsAClearError) {
  for (const char* name : {"ros1_none.bag", "ros1_bz2.bag", "ros1_lz4.bag", "mcap_none.mcap",
                           "mcap_lz4.mcap", "mcap_zstd.mcap", "mcap_unchunked.mcap",
                           "rosbag2_old_schema.db3", "rosbag2_split/split_0.db3"}) {
    SCOPED_TRACE(name);
    const std::vector<uint8_t> whole = Bytes(TestData(name));
    ASSERT_EQ(ReadError(whole, name), "");
    size_t failures = 0;
    for (size_t n = 0; n < whole.size(); ++n) {
      const std::string error =
          ReadError(std::vector<uint8_t>(whole.begin(), whole.begin() + n), name);
      const bool clear = error.rfind(std::string(name) + ": offset ", 0) == 0;
      if (!clear && failures++ < 3) ADD_FAILURE() << "truncated at " << n << ": '" << error << "'";
    }
    EXPECT_EQ(failures, 0u);
  }
}

TEST(BagBadInput, WrongMagic) {
  std::vector<uint8_t> garbage(64, 'x');
  EXPECT_EQ(ReadError(garbage, "x.bag").rfind("x.bag: offset 0: not a robot recording", 0), 0u);
  EXPECT_EQ(ReadError({}, "empty.bag").rfind("empty.bag: offset 0: not a robot recording", 0), 0u);
  // The closing MCAP magic, damaged.
  std::vector<uint8_t> mcap = Bytes(TestData("mcap_zstd.mcap"));
  mcap.back() = 'X';
  EXPECT_NE(ReadError(mcap, "m.mcap").find("expected the closing MCAP magic"), std::string::npos);
}

TEST(BagBadInput, UnknownRos1OpCode) {
  const std::vector<uint8_t> bag = Bytes(TestData("ros1_none.bag"));
  // The first chunk record (after the 4 KiB bag header): its op becomes 0x09.
  const size_t chunk = Find(bag, std::string("op=\x05", 4), 13 + 4096 - 100);
  ASSERT_NE(chunk, std::string::npos);
  std::vector<uint8_t> top = bag;
  top[chunk + 3] = 0x09;
  const std::string e1 = ReadError(top, "a.bag");
  EXPECT_NE(e1.find("unknown record op 0x09 (a ROS 1 bag v2.0 has ops 0x02 to 0x07)"),
            std::string::npos)
      << e1;
  EXPECT_EQ(e1.rfind("a.bag: offset 4117: ", 0), 0u) << e1;
  // A message record inside an uncompressed chunk.
  const size_t message = Find(bag, std::string("op=\x02", 4), chunk);
  std::vector<uint8_t> inner = bag;
  inner[message + 3] = 0x0b;
  const std::string e2 = ReadError(inner, "a.bag");
  EXPECT_NE(e2.find("a.bag: offset 4117: record at offset"), std::string::npos) << e2;
  EXPECT_NE(e2.find("found op 0x0b"), std::string::npos) << e2;
}

TEST(BagBadInput, BadMcapCrcs) {
  // A message byte inside an uncompressed chunk: the chunk's CRC.
  std::vector<uint8_t> chunk = Patch(Bytes(TestData("mcap_none.mcap")), "message 4", "massage 4");
  const std::string e1 = ReadError(chunk, "c.mcap");
  EXPECT_NE(e1.find("chunk CRC mismatch"), std::string::npos) << e1;
  EXPECT_EQ(e1.rfind("c.mcap: offset ", 0), 0u) << e1;
  // A message of an unchunked file: the data section CRC in DataEnd.
  std::vector<uint8_t> data =
      Patch(Bytes(TestData("mcap_unchunked.mcap")), "message 4", "massage 4");
  EXPECT_NE(ReadError(data, "d.mcap").find("data section CRC mismatch"), std::string::npos);
  // The summary (a topic name in its Channel records; the data section's are compressed).
  std::vector<uint8_t> summary = Bytes(TestData("mcap_zstd.mcap"));
  const size_t topic = Find(summary, "/status");
  ASSERT_NE(topic, std::string::npos);
  summary[topic + 1] = 'S';
  const std::string e3 = ReadError(summary, "s.mcap");
  EXPECT_EQ(
      e3.rfind("s.mcap: offset " + std::to_string(summary.size() - 12) + ": summary CRC mismatch",
               0),
      0u)
      << e3;
}

TEST(BagBadInput, UnknownCompression) {
  const std::string ros1 = ReadError(
      Patch(Bytes(TestData("ros1_lz4.bag")), "compression=lz4", "compression=lz5"), "a.bag");
  EXPECT_NE(ros1.find("a chunk of unknown compression 'lz5' (expected none, bz2 or lz4)"),
            std::string::npos)
      << ros1;
  const std::string mcap =
      ReadError(Patch(Bytes(TestData("mcap_zstd.mcap")), "zstd", "zsxd", 20), "a.mcap");
  EXPECT_NE(mcap.find("a.mcap: offset "), std::string::npos) << mcap;
  EXPECT_NE(mcap.find("a chunk of unknown compression 'zsxd'"), std::string::npos) << mcap;
}

TEST(BagBadInput, ChunkSizeFieldsThatLie) {
  const std::vector<uint8_t> bag = Bytes(TestData("ros1_lz4.bag"));
  const size_t size = Find(bag, "size=", 13 + 4096) + 5;
  for (const int delta : {-1, +1, +1000000}) {
    std::vector<uint8_t> lie = bag;
    uint32_t v;
    std::memcpy(&v, &lie[size], 4);
    v += delta;
    std::memcpy(&lie[size], &v, 4);
    const std::string e = ReadError(lie, "a.bag");
    EXPECT_EQ(e.rfind("a.bag: offset 4117: lz4 chunk: decompresses to", 0), 0u) << e;
    EXPECT_NE(e.find("its header declares"), std::string::npos) << e;
  }
  // An uncompressed chunk whose size differs from its data.
  std::vector<uint8_t> none = Bytes(TestData("ros1_none.bag"));
  none[Find(none, "size=", 13 + 4096) + 5] ^= 1;
  EXPECT_NE(ReadError(none, "n.bag").find("an uncompressed chunk whose size field"),
            std::string::npos);
  // MCAP uncompressed_size (the chunk record's third u64) one too large, and the record length
  // of the first chunk far past the file's end.
  std::vector<uint8_t> mcap = Bytes(TestData("mcap_zstd.mcap"));
  const size_t header_len = 9 + mcap[9];  // Header record: op, u64 length (< 256 here)
  const size_t chunk_at = 8 + header_len;
  ASSERT_EQ(mcap[chunk_at], 0x06);
  std::vector<uint8_t> mcap_lie = mcap;
  ++mcap_lie[chunk_at + 9 + 16];
  EXPECT_NE(
      ReadError(mcap_lie, "m.mcap")
          .find("m.mcap: offset " + std::to_string(chunk_at) + ": chunk (zstd): decompresses to"),
      std::string::npos)
      << ReadError(mcap_lie, "m.mcap");
  std::vector<uint8_t> too_long = mcap;
  too_long[chunk_at + 5] = 0x7f;
  EXPECT_NE(ReadError(too_long, "m.mcap").find("runs past"), std::string::npos)
      << ReadError(too_long, "m.mcap");
}

}  // namespace
}  // namespace strata::bag
