#include "formats/features/features.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "common/binary.h"
#include "common/error.h"
#include "common/file_io.h"
#include "tests/support/testing.h"

namespace strata::features {
namespace {

FeatureFile SmallFile() {
  FeatureFile f;
  f.intrinsics = {640, 480, 535.4, 539.2, 320.1, 247.6};
  for (int id : {0, 3}) {
    Keyframe k;
    k.node_id = id;
    k.stamp = 100.5 + id;
    k.frame_index = id * 2;
    for (int i = 0; i < 3; ++i) {
      k.keypoints.push_back({10.5f + i, 20.25f, 31.0f, 90.0f + i, 0.001f * (i + 1), i});
      visual::Descriptor d;
      for (int b = 0; b < visual::kDescriptorBytes; ++b) d[b] = uint8_t(b * 7 + i + id);
      k.descriptors.push_back(d);
      k.valid.push_back(i != 1);
      k.points.push_back(i != 1 ? Eigen::Vector3f(0.1f * i, -0.2f, 1.5f) : Eigen::Vector3f::Zero());
    }
    f.keyframes.push_back(k);
  }
  return f;
}

std::vector<uint8_t> Encode(const FeatureFile& f) {
  BinaryHeader header;
  header.kind = kKind;
  header.major = kMajor;
  header.minor = kMinor;
  return EncodeBinaryFile(header, EncodeFeatures(f));
}

std::string DecodeError(std::vector<uint8_t> bytes) {
  try {
    DecodeFeatures(std::move(bytes), "f.feat");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

// Layout of SmallFile(): header 32, camera record 8 + 40, keyframe count 8, then the first
// keyframe record: length 8, node id 8, stamp 8, frame index 8, keypoint count 8, keypoints.
constexpr size_t kFirstKeypoint = 32 + 48 + 8 + 8 + 32;
constexpr size_t kKeypointBytes = 24 + 32 + 1 + 12;

TEST(Features, RoundTripIsExact) {
  const FeatureFile f = SmallFile();
  const auto bytes = Encode(f);
  EXPECT_EQ(bytes.size(), kFirstKeypoint + 3 * kKeypointBytes + 8 + 32 + 3 * kKeypointBytes);
  const FeatureFile g = DecodeFeatures(bytes, "f.feat");
  ASSERT_EQ(g.keyframes.size(), 2u);
  EXPECT_EQ(g.intrinsics.fx, 535.4);
  EXPECT_EQ(g.keyframes[1].node_id, 3);
  EXPECT_EQ(g.keyframes[1].frame_index, 6);
  EXPECT_EQ(g.keyframes[1].descriptors[2], f.keyframes[1].descriptors[2]);
  EXPECT_EQ(g.keyframes[0].valid, (std::vector<uint8_t>{1, 0, 1}));
  EXPECT_EQ(g.keyframes[0].points[2], f.keyframes[0].points[2]);
  EXPECT_EQ(g.keyframes[0].keypoints[2].octave, 2);
  EXPECT_EQ(Encode(g), bytes);
  // The first keypoint's x sits where the spec says.
  float x;
  std::memcpy(&x, bytes.data() + kFirstKeypoint, 4);
  EXPECT_EQ(x, 10.5f);
  // And through a file, written atomically.
  const auto dir = testing::ScratchDir();
  WriteFeatures(dir / "f.feat", f);
  EXPECT_EQ(ReadFileBytes(dir / "f.feat"), bytes);
}

TEST(Features, RefusesBadInput) {
  const auto good = Encode(SmallFile());
  auto truncated = good;
  truncated.resize(good.size() - 5);
  EXPECT_NE(DecodeError(truncated).find("f.feat"), std::string::npos);
  auto wrong_kind = good;
  std::memcpy(wrong_kind.data() + 8, "SCAN", 4);
  EXPECT_NE(DecodeError(wrong_kind).find("FEAT"), std::string::npos);
  auto major = good;
  major[4] = 7;
  EXPECT_NE(DecodeError(major).find("major version 7"), std::string::npos);
  auto nan = good;
  const float q = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(nan.data() + kFirstKeypoint + 24 + 32 + 1 + 8, &q, 4);  // point z
  EXPECT_NE(DecodeError(nan).find("point z is not finite"), std::string::npos);
  EXPECT_NE(DecodeError(nan).find("offset " + std::to_string(kFirstKeypoint + 65)),
            std::string::npos)
      << DecodeError(nan);
  auto flag = good;
  flag[kFirstKeypoint + 56] = 2;
  EXPECT_NE(DecodeError(flag).find("validity flag 2"), std::string::npos);
  auto invalid_with_point = good;
  invalid_with_point[kFirstKeypoint + kKeypointBytes + 56] = 1;  // keypoint 1 has z = 0
  EXPECT_NE(DecodeError(invalid_with_point).find("positive depth"), std::string::npos);
  auto absurd = good;
  const uint64_t huge = uint64_t{1} << 40;
  std::memcpy(absurd.data() + kFirstKeypoint - 8, &huge, 8);  // keypoint count
  EXPECT_NE(DecodeError(absurd).find("keypoint count"), std::string::npos);
  FeatureFile unordered = SmallFile();
  unordered.keyframes[1].node_id = 0;
  EXPECT_NE(DecodeError(Encode(unordered)).find("not greater than the previous"),
            std::string::npos);
  FeatureFile mismatched = SmallFile();
  mismatched.keyframes[0].valid.pop_back();
  EXPECT_THROW(EncodeFeatures(mismatched), Error);
}

// The stream writer through a stringstream: the bytes of the whole-file writer.
std::vector<uint8_t> StreamEncode(const FeatureFile& f) {
  std::stringstream out;
  FeatureWriter w(out, f.intrinsics, f.keyframes.size());
  for (const Keyframe& k : f.keyframes) w.Add(k);
  w.Finish();
  const std::string text = out.str();
  return {text.begin(), text.end()};
}

FeatureStream StreamOf(const std::vector<uint8_t>& bytes, std::string sha256 = {}) {
  return FeatureStream(
      std::make_unique<std::istringstream>(std::string(bytes.begin(), bytes.end())), bytes.size(),
      "f.feat", std::move(sha256));
}

// All keyframes of a stream (the error message, or "" when the whole file was accepted).
std::string StreamError(const std::vector<uint8_t>& bytes, FeatureFile* out = nullptr,
                        std::string sha256 = {}) {
  try {
    FeatureStream s = StreamOf(bytes, std::move(sha256));
    FeatureFile f;
    f.intrinsics = s.intrinsics();
    Keyframe k;
    while (s.Next(&k)) f.keyframes.push_back(k);
    EXPECT_FALSE(s.Next(&k));  // stays at the end
    if (out) *out = f;
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(FeatureStream, WriterBytesEqualEncodeFeatures) {
  const FeatureFile f = SmallFile();
  EXPECT_EQ(StreamEncode(f), Encode(f));
  FeatureFile empty;
  empty.intrinsics = f.intrinsics;
  EXPECT_EQ(StreamEncode(empty), Encode(empty));
  // Through a file, atomically.
  const auto dir = testing::ScratchDir();
  WriteFeaturesStreamed(dir / "f.feat", f.intrinsics, 2, [&](FeatureWriter& w) {
    for (const Keyframe& k : f.keyframes) w.Add(k);
  });
  EXPECT_EQ(ReadFileBytes(dir / "f.feat"), Encode(f));
}

TEST(FeatureStream, WriterRefusesMisuseAndLeavesNoFile) {
  const FeatureFile f = SmallFile();
  std::stringstream out;
  FeatureWriter w(out, f.intrinsics, 1);
  w.Add(f.keyframes[0]);
  EXPECT_THROW(w.Add(f.keyframes[1]), Error);  // more than declared
  std::stringstream out2;
  FeatureWriter w2(out2, f.intrinsics, 2);
  w2.Add(f.keyframes[1]);
  EXPECT_THROW(w2.Add(f.keyframes[0]), Error);  // node ids must increase
  EXPECT_THROW(w2.Finish(), Error);             // one of two added
  const auto dir = testing::ScratchDir();
  EXPECT_THROW(WriteFeaturesStreamed(dir / "f.feat", f.intrinsics, 3,
                                     [&](FeatureWriter& w) { w.Add(f.keyframes[0]); }),
               Error);
  EXPECT_TRUE(std::filesystem::is_empty(dir)) << "no file, no temporary";
}

TEST(FeatureStream, RoundTripIsExact) {
  const FeatureFile f = SmallFile();
  const auto bytes = Encode(f);
  FeatureStream s = StreamOf(bytes);
  EXPECT_EQ(s.intrinsics().fy, 539.2);
  EXPECT_EQ(s.keyframe_count(), 2u);
  FeatureFile g;
  ASSERT_EQ(StreamError(bytes, &g, Sha256Hex(std::string(bytes.begin(), bytes.end()))), "");
  g.intrinsics = f.intrinsics;
  EXPECT_EQ(Encode(g), bytes);
  const FeatureFile whole = DecodeFeatures(bytes, "f.feat");
  ASSERT_EQ(g.keyframes.size(), whole.keyframes.size());
  EXPECT_EQ(g.keyframes[1].points, whole.keyframes[1].points);
  EXPECT_EQ(g.keyframes[1].descriptors, whole.keyframes[1].descriptors);
}

TEST(FeatureStream, ChecksTheDigestAtTheEnd) {
  const auto bytes = Encode(SmallFile());
  const std::string error = StreamError(bytes, nullptr, std::string(64, '0'));
  EXPECT_NE(error.find("f.feat"), std::string::npos) << error;
  EXPECT_NE(error.find("SHA-256 differs"), std::string::npos) << error;
}

// Every truncation and every single-byte corruption gives the stream reader the same answer as
// the whole-file decoder: the same error text (file, byte offset, what) or the same keyframes.
TEST(FeatureStream, SameErrorsAsDecodeFeatures) {
  const auto good = Encode(SmallFile());
  size_t errors = 0;
  for (size_t n = 0; n < good.size(); ++n) {
    std::vector<uint8_t> cut(good.begin(), good.begin() + n);
    const std::string whole = DecodeError(cut), streamed = StreamError(cut);
    ASSERT_NE(whole, "no error") << n;
    ASSERT_EQ(streamed, whole) << "truncated to " << n;
    errors += streamed.find("offset") != std::string::npos;
  }
  EXPECT_EQ(errors, good.size());  // every one names its byte offset
  for (size_t at = 0; at < good.size(); ++at) {
    for (uint8_t value : {uint8_t{0x00}, uint8_t{0x7f}, uint8_t{0xff}}) {
      auto bad = good;
      if (bad[at] == value) continue;
      bad[at] = value;
      const std::string whole = DecodeError(bad);
      FeatureFile g;
      const std::string streamed = StreamError(bad, &g);
      if (whole == "no error") {
        ASSERT_EQ(streamed, "") << "byte " << at;
        ASSERT_EQ(Encode(g).size(), good.size());
      } else {
        ASSERT_EQ(streamed, whole) << "byte " << at << " = " << int(value);
      }
    }
  }
  // Bytes after the last record, and a newer minor's longer records (skipped, not refused).
  auto trailing = good;
  trailing.insert(trailing.end(), {1, 2, 3});
  const uint64_t payload = trailing.size() - 32;
  std::memcpy(trailing.data() + 24, &payload, 8);
  EXPECT_NE(StreamError(trailing).find("3 unexpected bytes after the last record"),
            std::string::npos);
  EXPECT_EQ(StreamError(trailing), DecodeError(trailing));
  trailing[12] = kMinor + 1;
  EXPECT_EQ(StreamError(trailing), "");
}

TEST(FeatureStream, RefusesUnknownVersionAndMissingFile) {
  auto major = Encode(SmallFile());
  major[4] = 2;
  const std::string error = StreamError(major);
  EXPECT_NE(error.find("f.feat: offset 4: major version 2 of FEAT files is not supported"),
            std::string::npos)
      << error;
  try {
    FeatureStream s(testing::ScratchDir() / "missing.feat");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.feat: no such file"), std::string::npos)
        << e.what();
  }
}

TEST(NodeCloud, RoundTripAndBadInput) {
  NodeCloud c;
  c.node_id = 12;
  c.stamp = 3.25;
  c.voxel_m = 0.02f;
  c.points = {{0.1f, 0.2f, 1.0f}, {-0.5f, 0.0f, 2.5f}};
  c.colors = {{{255, 0, 10}}, {{1, 2, 3}}};
  BinaryHeader header;
  header.kind = kCloudKind;
  header.major = kMajor;
  const auto bytes = EncodeBinaryFile(header, EncodeNodeCloud(c));
  EXPECT_EQ(bytes.size(), 32u + 8 + 20 + 8 + 2 * 15);
  const NodeCloud d = DecodeNodeCloud(bytes, "c.ncl");
  EXPECT_EQ(d.node_id, 12);
  EXPECT_EQ(d.points[1], c.points[1]);
  EXPECT_EQ(d.colors[0], c.colors[0]);
  EXPECT_EQ(NodeCloudPath(12), "clouds/000012.ncl");
  auto inf = bytes;
  const float v = std::numeric_limits<float>::infinity();
  std::memcpy(inf.data() + 32 + 28 + 8 + 15, &v, 4);
  EXPECT_THROW(DecodeNodeCloud(inf, "c.ncl"), Error);
  auto absurd = bytes;
  const uint64_t huge = uint64_t{1} << 40;
  std::memcpy(absurd.data() + 32 + 28, &huge, 8);
  try {
    DecodeNodeCloud(absurd, "c.ncl");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("point count"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace strata::features
