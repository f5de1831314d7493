#include "formats/objectdb/objectdb.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "common/binary.h"
#include "common/error.h"
#include "common/file_io.h"
#include "tests/support/testing.h"

namespace strata::objectdb {
namespace {

Database SmallDatabase() {
  Database db;
  db.settings.levels = {{2.0, 1.0, 0.0}, {1.0, 2.0, 45.0}};
  db.settings.features_per_level = 500;
  db.settings.fast_threshold = 12;
  Object book;
  book.name = "book";
  book.aliases = {"the red book"};
  book.width_m = 0.21;
  book.height_m = 0.297;
  book.depth_m = 0.02;
  View view;
  view.source = "front.png";
  view.width = 40;
  view.height = 30;
  view.outline = {cv::Point2f(0, 0), cv::Point2f(40, 0), cv::Point2f(40, 30), cv::Point2f(0, 30)};
  view.keypoints = {cv::KeyPoint(cv::Point2f(10.5f, 20.25f), 15.5f, 90.0f, 0.001f, 0),
                    cv::KeyPoint(cv::Point2f(30.0f, 5.0f), 31.0f, 12.5f, 0.002f, 1)};
  view.descriptors = cv::Mat(2, kDescriptorBytes, CV_8UC1);
  for (int i = 0; i < 2 * kDescriptorBytes; ++i) view.descriptors.data[i] = uint8_t(i * 7 + 1);
  book.views.push_back(view);
  Object cup;
  cup.name = "cup";
  db.objects = {book, cup};
  return db;
}

std::vector<uint8_t> Encode(const Database& db) {
  BinaryHeader header;
  header.kind = kKind;
  header.major = kMajor;
  header.minor = kMinor;
  return EncodeBinaryFile(header, EncodePayload(db));
}

std::string DecodeError(std::vector<uint8_t> bytes) {
  try {
    DecodeDatabase(std::move(bytes), "db.odb");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

// Offset of the first keypoint's x in the payload-relative layout of SmallDatabase(): used by
// the corruption tests below. Computed from the spec in README.md.
size_t FirstKeypointOffset() {
  size_t o = kBinaryHeaderSize;
  o += 8 + (4 + 3) + 4 + 2 * 3 * 8 + 4 + 4;     // settings record
  o += 8;                                       // object count
  o += 8 + (4 + 4) + 4 + (4 + 12) + 3 * 8 + 8;  // object record header .. view count
  o += 8 + (4 + 9) + 4 + 4 + 8 * 4 + 8;         // view record .. keypoint count
  return o;
}

TEST(ObjectDbFormat, RoundTripsEveryField) {
  const Database db = SmallDatabase();
  const std::filesystem::path path = strata::testing::ScratchDir() / "db.odb";
  WriteDatabase(path, db);
  const Database back = ReadDatabase(path);
  ASSERT_EQ(back.objects.size(), 2u);
  EXPECT_EQ(back.settings.levels, db.settings.levels);
  EXPECT_EQ(back.settings.features_per_level, 500);
  EXPECT_EQ(back.settings.fast_threshold, 12);
  const Object& b = back.objects[0];
  EXPECT_EQ(b.name, "book");
  EXPECT_EQ(b.aliases, std::vector<std::string>{"the red book"});
  EXPECT_DOUBLE_EQ(b.width_m, 0.21);
  EXPECT_DOUBLE_EQ(b.height_m, 0.297);
  EXPECT_DOUBLE_EQ(b.depth_m, 0.02);
  ASSERT_EQ(b.views.size(), 1u);
  const View& v = b.views[0];
  EXPECT_EQ(v.source, "front.png");
  EXPECT_EQ(v.width, 40);
  EXPECT_EQ(v.height, 30);
  EXPECT_EQ(v.outline[2], cv::Point2f(40, 30));
  ASSERT_EQ(v.keypoints.size(), 2u);
  EXPECT_EQ(v.keypoints[0].pt, cv::Point2f(10.5f, 20.25f));
  EXPECT_EQ(v.keypoints[1].octave, 1);
  EXPECT_FLOAT_EQ(v.keypoints[1].angle, 12.5f);
  EXPECT_EQ(cv::norm(v.descriptors, db.objects[0].views[0].descriptors, cv::NORM_HAMMING), 0.0);
  EXPECT_EQ(back.objects[1].name, "cup");
  EXPECT_TRUE(back.objects[1].views.empty());
  // The same database gives the same bytes; the file is exactly header + payload.
  EXPECT_EQ(ReadFileBytes(path), Encode(db));
}

TEST(ObjectDbFormat, LayoutMatchesTheSpec) {
  const std::vector<uint8_t> bytes = Encode(SmallDatabase());
  // Header: magic, major 1, kind OBJD, minor 0.
  EXPECT_EQ(std::string(bytes.begin() + 8, bytes.begin() + 12), "OBJD");
  EXPECT_EQ(bytes[4], 1);
  // Settings record length: detector string (4+3), level count, 2 levels, 2 ints = 67 bytes.
  EXPECT_EQ(bytes[32], 67);
  EXPECT_EQ(std::string(bytes.begin() + 44, bytes.begin() + 47), "ORB");
  // First keypoint x = 10.5f (0x41280000, little-endian).
  const size_t k = FirstKeypointOffset();
  EXPECT_EQ(bytes[k + 0], 0x00);
  EXPECT_EQ(bytes[k + 1], 0x00);
  EXPECT_EQ(bytes[k + 2], 0x28);
  EXPECT_EQ(bytes[k + 3], 0x41);
  // Total: 32 header + 35+8 settings + 8 count + book record + cup record.
  const size_t view_record = (4 + 9) + 4 + 4 + 32 + 8 + 2 * (24 + 32);
  const size_t book_record = (4 + 4) + 4 + (4 + 12) + 24 + 8 + 8 + view_record;
  const size_t cup_record = (4 + 3) + 4 + 24 + 8;
  EXPECT_EQ(bytes.size(), 32 + 75 + 8 + 8 + book_record + 8 + cup_record);
}

TEST(ObjectDbFormat, RefusesWrongKindAndVersion) {
  std::vector<uint8_t> bytes = Encode(SmallDatabase());
  std::vector<uint8_t> kind = bytes;
  kind[8] = 'X';
  EXPECT_NE(DecodeError(kind).find("db.odb"), std::string::npos);
  std::vector<uint8_t> major = bytes;
  major[4] = 2;
  const std::string e = DecodeError(major);
  EXPECT_NE(e.find("major version 2"), std::string::npos) << e;
}

TEST(ObjectDbFormat, RefusesTruncationAtEveryLength) {
  const std::vector<uint8_t> bytes = Encode(SmallDatabase());
  for (size_t n = 0; n < bytes.size(); ++n) {
    std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + n);
    EXPECT_NE(DecodeError(cut), "no error") << n;
  }
  // A truncated payload whose header still claims the right size: the sizes disagree.
  std::vector<uint8_t> trailing = bytes;
  trailing.push_back(0);
  EXPECT_NE(DecodeError(trailing), "no error");
}

TEST(ObjectDbFormat, RefusesBadFieldsNamingTheOffset) {
  const std::vector<uint8_t> good = Encode(SmallDatabase());
  const size_t k = FirstKeypointOffset();
  {  // keypoint x = 1e6: outside the 40x30 image
    std::vector<uint8_t> b = good;
    const float big = 1e6f;
    std::memcpy(&b[k], &big, 4);
    const std::string e = DecodeError(b);
    EXPECT_NE(e.find("offset " + std::to_string(k)), std::string::npos) << e;
    EXPECT_NE(e.find("outside"), std::string::npos) << e;
  }
  {  // keypoint x = NaN
    std::vector<uint8_t> b = good;
    const float nan = std::nanf("");
    std::memcpy(&b[k], &nan, 4);
    EXPECT_NE(DecodeError(b).find("not finite"), std::string::npos);
  }
  {  // level index 7 of 2 levels
    std::vector<uint8_t> b = good;
    b[k + 20] = 7;
    const std::string e = DecodeError(b);
    EXPECT_NE(e.find("level index 7"), std::string::npos) << e;
  }
  {  // a tilt below 1
    Database db = SmallDatabase();
    db.settings.levels[1].tilt = 0.5;
    EXPECT_NE(DecodeError(Encode(db)).find("level tilt"), std::string::npos);
  }
  {  // absurd keypoint count: refused before allocating
    std::vector<uint8_t> b = good;
    b[k - 1] = 0x7f;
    const std::string e = DecodeError(b);
    EXPECT_NE(e.find("keypoint count"), std::string::npos) << e;
  }
  {  // two objects named "book": rename "cup" (3 chars) is impossible, so rename book to "cup"
    Database db = SmallDatabase();
    db.objects[0].name = "cup";
    const std::string e = DecodeError(Encode(db));
    EXPECT_NE(e.find("appears twice"), std::string::npos) << e;
  }
  {  // objects out of order
    Database db = SmallDatabase();
    std::swap(db.objects[0], db.objects[1]);
    EXPECT_NE(DecodeError(Encode(db)).find("out of order"), std::string::npos);
  }
  {  // a name with a slash
    Database db = SmallDatabase();
    db.objects[0].name = "a/b";
    EXPECT_NE(DecodeError(Encode(db)).find("contains a '/'"), std::string::npos);
  }
  {  // unknown detector
    Database db = SmallDatabase();
    db.settings.detector = "SIFT";
    EXPECT_NE(DecodeError(Encode(db)).find("SIFT"), std::string::npos);
  }
}

TEST(ObjectDbFormat, NewerMinorMayAppendFieldsToRecords) {
  // A minor-1 writer appended 4 bytes to the settings record: a reader of minor 0 skips them.
  std::vector<uint8_t> payload = EncodePayload(SmallDatabase());
  payload[0] += 4;
  payload.insert(payload.begin() + 8 + 67, {1, 2, 3, 4});
  BinaryHeader header;
  header.kind = kKind;
  header.minor = 1;
  const Database db = DecodeDatabase(EncodeBinaryFile(header, payload), "new.odb");
  EXPECT_EQ(db.objects.size(), 2u);
  // The same bytes claiming minor 0 are refused.
  header.minor = 0;
  const std::string e = DecodeError(EncodeBinaryFile(header, payload));
  EXPECT_NE(e.find("unexpected bytes"), std::string::npos) << e;
}

TEST(ObjectDbFormat, WriterRefusesMismatchedDescriptors) {
  Database db = SmallDatabase();
  db.objects[0].views[0].descriptors = cv::Mat(1, kDescriptorBytes, CV_8UC1);
  EXPECT_THROW(EncodePayload(db), Error);
}

}  // namespace
}  // namespace strata::objectdb
