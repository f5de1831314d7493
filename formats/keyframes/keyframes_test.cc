#include "formats/keyframes/keyframes.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/file_io.h"
#include "tests/support/testing.h"

namespace strata::keyframes {
namespace {

using testing::ErrorMessage;

TEST(Keyframes, ExactBytesAndRoundTrip) {
  const std::vector<Keyframe> k = {{0, 0, 976052857.337}, {7, 12, 976052859.1}, {40, 95, 0.25}};
  const std::string text = Format(k);
  EXPECT_EQ(text,
            "# strata.keyframes 1\n# node_id scan_index stamp\n0 0 976052857.337\n"
            "7 12 976052859.1\n40 95 0.25\n");
  const auto dir = testing::ScratchDir();
  Write(dir / "keyframes.txt", k);
  EXPECT_EQ(ReadFileText(dir / "keyframes.txt"), text);
  const std::vector<Keyframe> back = Read(dir / "keyframes.txt");
  ASSERT_EQ(back.size(), k.size());
  for (size_t i = 0; i < k.size(); ++i) {
    EXPECT_EQ(back[i].node_id, k[i].node_id);
    EXPECT_EQ(back[i].scan_index, k[i].scan_index);
    EXPECT_EQ(back[i].stamp, k[i].stamp);  // the shortest text reads back exactly
  }
  // CRLF line ends, blank lines and comments are accepted.
  EXPECT_EQ(Parse("# strata.keyframes 1\r\n\r\n# c\r\n3 4 5.5\r\n", "k.txt").size(), 1u);
  EXPECT_TRUE(Parse("# strata.keyframes 1\n", "k.txt").empty());
}

TEST(Keyframes, BadInputNamesTheFileAndLine) {
  EXPECT_EQ(ErrorMessage([] { Parse("# strata.keyframes 1\n1 2 x\n", "k.txt"); }),
            "k.txt:2: expected 'node_id scan_index stamp', found '1 2 x'");
  EXPECT_NE(ErrorMessage([] {
              Parse("# strata.keyframes 1\n1 -2 3\n", "k.txt");
            }).find("k.txt:2: expected 'node_id scan_index stamp'"),
            std::string::npos);
  EXPECT_NE(
      ErrorMessage([] { Parse("# strata.keyframes 1\n1 2 3 4\n", "k.txt"); }).find("k.txt:2:"),
      std::string::npos);
  EXPECT_NE(
      ErrorMessage([] { Parse("# strata.keyframes 1\n1 2 nan\n", "k.txt"); }).find("k.txt:2:"),
      std::string::npos);
  EXPECT_EQ(ErrorMessage([] { Parse("# strata.keyframes 2\n1 2 3\n", "k.txt"); }),
            "k.txt:1: strata.keyframes version 2 is not supported (this build reads version 1)");
  EXPECT_NE(ErrorMessage([] {
              Parse("0 0 1.0\n", "k.txt");
            }).find("k.txt:1: expected '# strata.keyframes 1'"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] { Parse("", "k.txt"); }).find("k.txt: empty file"), std::string::npos);
  EXPECT_THROW(Read(testing::ScratchDir() / "missing.txt"), Error);
}

}  // namespace
}  // namespace strata::keyframes
