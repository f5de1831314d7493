#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/binary.h"
#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "tests/support/testing.h"

namespace strata {
namespace {
namespace fs = std::filesystem;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Sha256, KnownVector) {
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(BinaryFile, RoundTripAndExactHeaderBytes) {
  ByteWriter w;
  w.U32(7);
  w.F64(1.5);
  w.String("hi");
  BinaryHeader h;
  h.kind = "TEST";
  h.major = 1;
  h.minor = 3;
  const std::vector<uint8_t> bytes = EncodeBinaryFile(h, w.bytes());
  ASSERT_EQ(bytes.size(), 32u + 4 + 8 + 4 + 2);
  const std::vector<uint8_t> expected_header = {0x89, 'S', 'T', 'R', 1, '\r', '\n', 0x1a,
                                                'T', 'E', 'S', 'T', 3, 0, 0, 0,
                                                32, 0, 0, 0, 0, 0, 0, 0,
                                                18, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(std::vector<uint8_t>(bytes.begin(), bytes.begin() + 32), expected_header);
  const BinaryFile file = DecodeBinaryFile(bytes, "mem", "TEST", 1);
  EXPECT_EQ(file.header.minor, 3);
  ByteReader r = file.Payload();
  EXPECT_EQ(r.U32("a"), 7u);
  EXPECT_EQ(r.F64("b"), 1.5);
  EXPECT_EQ(r.String("c"), "hi");
  EXPECT_EQ(r.remaining(), 0u);
}

TEST(BinaryFile, RefusesCorruptFiles) {
  BinaryHeader h;
  h.kind = "TEST";
  const std::vector<uint8_t> good = EncodeBinaryFile(h, std::vector<uint8_t>(16, 0));
  auto decode = [](std::vector<uint8_t> b, const std::string& kind = "TEST", uint8_t major = 1) {
    return ErrorOf([&] { DecodeBinaryFile(b, "f.bin", kind, major); });
  };
  EXPECT_NE(decode({good.begin(), good.end() - 1}).find("truncated or corrupt"), std::string::npos);
  EXPECT_NE(decode({good.begin(), good.begin() + 10}).find("truncated"), std::string::npos);
  std::vector<uint8_t> bad_magic = good;
  bad_magic[1] = 'X';
  EXPECT_NE(decode(bad_magic).find("wrong magic"), std::string::npos);
  std::vector<uint8_t> future = good;
  future[4] = 7;
  EXPECT_NE(decode(future).find("major version 7 of TEST files is not supported"),
            std::string::npos);
  EXPECT_NE(decode(good, "FEAT").find("expected FEAT"), std::string::npos);
}

TEST(ByteReader, RefusesAbsurdCountsBeforeAllocating) {
  ByteWriter w;
  w.U64(1'000'000'000);  // claims 10^9 points
  ByteReader r(w.bytes().data(), w.bytes().size(), "pts.bin");
  const std::string message = ErrorOf([&] { r.Count("point count", 12); });
  EXPECT_NE(message.find("pts.bin: offset 0: point count of 1000000000"), std::string::npos)
      << message;
}

TEST(ByteReader, RefusesNonFiniteValues) {
  ByteWriter w;
  w.F64(std::numeric_limits<double>::quiet_NaN());
  ByteReader r(w.bytes().data(), w.bytes().size(), "x.bin");
  EXPECT_NE(ErrorOf([&] { r.FiniteF64("x"); }).find("x is not finite"), std::string::npos);
}

TEST(AtomicWrite, FailureLeavesNoFile) {
  const fs::path dir = testing::ScratchDir();
  const fs::path target = dir / "out.txt";
  EXPECT_THROW(WriteFileAtomic(target, [](std::ostream& out) {
                 out << "partial";
                 throw Error("writer failed");
               }),
               Error);
  EXPECT_FALSE(fs::exists(target));
  EXPECT_TRUE(fs::is_empty(dir));  // no temporary file left behind
  WriteFileAtomic(target, "done");
  EXPECT_EQ(ReadFileText(target), "done");
}

TEST(AtomicWrite, UnwritableFolderIsAClearError) {
  const std::string message = ErrorOf([] { WriteFileAtomic("/proc/strata-no/x.txt", "x"); });
  EXPECT_NE(message.find("/proc/strata-no/x.txt"), std::string::npos) << message;
}

TEST(Manifest, RoundTripAndVersionCheck) {
  const fs::path dir = testing::ScratchDir();
  WriteFileAtomic(dir / "data.txt", "abc");
  Manifest m;
  m.format = "strata.test";
  m.version = 1;
  m.tool = "strata-test";
  m.tool_version = "0";
  m.options = {{"resolution_m", 0.05}};
  m.AddFile(dir, "data", "data.txt");
  WriteManifest(dir, m);
  const Manifest back = ReadManifest(dir, "strata.test", {1});
  EXPECT_EQ(back.files.at(0).sha256, Sha256Hex("abc"));
  EXPECT_EQ(back.options["resolution_m"], 0.05);
  const std::string wrong_version = ErrorOf([&] { ReadManifest(dir, "strata.test", {2}); });
  EXPECT_NE(wrong_version.find("strata.test version 1 is not supported"), std::string::npos);
  const std::string wrong_format = ErrorOf([&] { ReadManifest(dir, "strata.log", {1}); });
  EXPECT_NE(wrong_format.find("expected 'strata.log'"), std::string::npos);
}

TEST(Manifest, RefusesPathsThatLeaveTheFolder) {
  EXPECT_NE(ErrorOf([] { ResolveInside("/a", "/etc/passwd", "m.json"); }).find("absolute"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ResolveInside("/a", "x/../../y", "m.json"); }).find("'..' escape"),
            std::string::npos);
  EXPECT_EQ(ResolveInside("/a", "x/../y", "m.json"), fs::path("/a/y"));
}

TEST(Json, ParseErrorNamesFileAndOffset) {
  const std::string message = ErrorOf([] { ParseJson("{\"a\": [1,}", "m.json"); });
  EXPECT_NE(message.find("m.json: offset"), std::string::npos) << message;
}

}  // namespace
}  // namespace strata
