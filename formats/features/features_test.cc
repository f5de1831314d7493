#include "formats/features/features.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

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
