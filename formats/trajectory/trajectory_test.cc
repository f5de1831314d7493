#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>

#include "common/error.h"
#include "common/file_io.h"
#include "common/text.h"
#include "formats/trajectory/tum.h"
#include "tests/support/testing.h"

namespace strata::trajectory {
namespace {
namespace fs = std::filesystem;

StampedPose Pose(double stamp, double x, double y, double z, double angle,
                 const Eigen::Vector3d& axis) {
  StampedPose p{stamp, Eigen::Isometry3d::Identity()};
  p.pose.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  p.pose.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

TEST(Tum, WritesTheDocumentedBytes) {
  // 180 degrees about z has w = 0; 90 degrees about -x would print w < 0 without canonicalising.
  const Trajectory t = {Pose(1305031449.7996, 1.2334, -0.0113, 1.6941, 0.0, {0, 0, 1}),
                        Pose(1305031449.8096, 0.0, 2.5, -0.25, M_PI / 2, {-1, 0, 0})};
  EXPECT_EQ(FormatTum(t),
            "# strata.trajectory 1 (TUM: timestamp tx ty tz qx qy qz qw)\n"
            "1305031449.799600 1.233400000 -0.011300000 1.694100000 0.000000000 0.000000000 "
            "0.000000000 1.000000000\n"
            "1305031449.809600 0.000000000 2.500000000 -0.250000000 -0.707106781 0.000000000 "
            "0.000000000 0.707106781\n");
}

TEST(Tum, RoundTripWithinPrintedPrecision) {
  Trajectory t;
  for (int i = 0; i < 50; ++i) {
    t.push_back(Pose(1000.0 + 0.033 * i, 0.1 * i, std::sin(i), -0.3 * i, 0.37 * i - 3.0,
                     {std::cos(i), 1.0, 0.5 * i}));
  }
  const fs::path file = testing::ScratchDir() / "t.tum";
  WriteTum(file, t);
  const Trajectory back = ReadTum(file);
  ASSERT_EQ(back.size(), t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ(back[i].stamp, t[i].stamp);  // stamps round-trip exactly
    EXPECT_LT((back[i].pose.translation() - t[i].pose.translation()).norm(), 1e-9);
    EXPECT_LT((back[i].pose.linear() - t[i].pose.linear()).norm(), 1e-8);
  }
  // Writing what was read gives the same bytes.
  EXPECT_EQ(FormatTum(back), ReadFileText(file));
}

TEST(Tum, OutputIsWhatEvoAndTheTumScriptsRead) {
  // evo reads with csv.reader(delimiter=' ') and '#' comments; TUM's associate.py splits on
  // spaces: 8 columns separated by exactly one space, no trailing space, comments start with '#'.
  const Trajectory t = {Pose(1.5, 1, 2, 3, 0.1, {1, 2, 3}), Pose(2.5, -1, -2, -3, -2.0, {0, 1, 0})};
  const std::string out = FormatTum(t);
  text::Lines lines(out);
  std::string_view line;
  int poses = 0;
  while (lines.Next(&line)) {
    if (line.front() == '#') continue;
    ++poses;
    EXPECT_EQ(text::Fields(line).size(), 8u) << line;
    EXPECT_EQ(line.find("  "), std::string_view::npos) << line;
    EXPECT_NE(line.back(), ' ');
    EXPECT_EQ(line.find('\t'), std::string_view::npos);
  }
  EXPECT_EQ(poses, 2);
}

TEST(Tum, AcceptsCommentsTabsAndRepeatedStamps) {
  const Trajectory t = ParseTum(
      "# ground truth trajectory\n\n1.0\t1 2 3\t0 0 0 1\t\r\n  # indented comment\n"
      "1.0 0 0 0 0 0 0.7071 0.7071\n2.0 0 0 0 0 0 0 1.05e0\n",
      "mem.txt");
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[0].pose.translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_NEAR(Eigen::Quaterniond(t[1].pose.rotation()).z(), std::sqrt(0.5), 1e-12);
}

TEST(Tum, RefusesBadInputNamingTheLine) {
  auto error = [](const std::string& text) {
    return testing::ErrorMessage([&] { ParseTum(text, "g.txt"); });
  };
  EXPECT_EQ(error("# c\n1 0 0 0 0 0 0 nan\n"), "g.txt:2: qw is 'nan', expected a finite number");
  EXPECT_EQ(error("1 0 inf 0 0 0 0 1\n"), "g.txt:1: ty is 'inf', expected a finite number");
  EXPECT_EQ(error("1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n"),
            "g.txt:2: expected 8 columns 'timestamp tx ty tz qx qy qz qw', found 7");
  EXPECT_EQ(error("1 0 0 0 0 0 0 1x\n"), "g.txt:1: expected a number for qw, found '1x'");
  EXPECT_EQ(error("1 0 0 0 0 0 0 0\n"),
            "g.txt:1: quaternion (qx qy qz qw) has norm 0: not a rotation (expected a unit "
            "quaternion, within 0.1)");
  EXPECT_EQ(error("5 0 0 0 0 0 0 1\n4.5 0 0 0 0 0 0 1\n"),
            "g.txt:2: timestamp 4.5 is before the previous 5.000000000 (stamps must not go "
            "backwards)");
  EXPECT_EQ(error("# strata.trajectory 2 (TUM)\n1 0 0 0 0 0 0 1\n"),
            "g.txt:1: strata.trajectory version 2 is not supported (this build reads version 1)");
  EXPECT_NE(testing::ErrorMessage([] { ReadTum("/nonexistent/x.tum"); }).find("/nonexistent/x.tum"),
            std::string::npos);
  Trajectory backwards = {Pose(2, 0, 0, 0, 0, {0, 0, 1}), Pose(1, 0, 0, 0, 0, {0, 0, 1})};
  EXPECT_NE(testing::ErrorMessage([&] { FormatTum(backwards); }).find("is before the previous"),
            std::string::npos);
}

TEST(TumRealData, ReadsTheTumBenchmarkFiles) {
  STRATA_DATA_OR_SKIP(root, "tum_groundtruth");
  const std::pair<const char*, size_t> files[] = {
      {"rgbd_dataset_freiburg1_xyz-groundtruth.txt", 3000},
      {"rgbd_dataset_freiburg1_desk-groundtruth.txt", 2335},
      {"rgbd_dataset_freiburg2_pioneer_360-groundtruth.txt", 21823},
      {"freiburg1_xyz-rgbdslam.txt", 788}};
  for (const auto& [name, count] : files) {
    const Trajectory t = ReadTum(root / name);
    EXPECT_EQ(t.size(), count) << name;
  }
  // First pose of fr1/desk: 1305031449.7996 1.2334 -0.0113 1.6941 0.7907 0.4393 -0.1770 -0.3879
  const Trajectory desk = ReadTum(root / "rgbd_dataset_freiburg1_desk-groundtruth.txt");
  EXPECT_DOUBLE_EQ(desk[0].stamp, 1305031449.7996);
  EXPECT_EQ(desk[0].pose.translation(), Eigen::Vector3d(1.2334, -0.0113, 1.6941));
  const Eigen::Quaterniond q0(desk[0].pose.rotation());
  const Eigen::Quaterniond expected =
      Eigen::Quaterniond(-0.3879, 0.7907, 0.4393, -0.1770).normalized();
  EXPECT_NEAR(std::abs(q0.dot(expected)), 1.0, 1e-12);
  // Written and read again: the same poses to 1e-9.
  const fs::path out = testing::ScratchDir() / "desk.tum";
  WriteTum(out, desk);
  const Trajectory back = ReadTum(out);
  ASSERT_EQ(back.size(), desk.size());
  double worst = 0;
  for (size_t i = 0; i < desk.size(); ++i) {
    EXPECT_EQ(back[i].stamp, desk[i].stamp);
    worst = std::max(worst, (back[i].pose.matrix() - desk[i].pose.matrix()).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 2e-9);
}

}  // namespace
}  // namespace strata::trajectory
