// Faults: a stage killed with SIGKILL at seeded random moments while it writes never leaves a
// manifest without its complete files, and a re-run into the same folder gives the bytes of an
// undisturbed run; a full disk (a 32 KiB tmpfs when mounting is allowed, RLIMIT_FSIZE always)
// and an unwritable output folder give exit code 1, a message naming the output, and no
// manifest.
#include <sys/mount.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <string>

#include "formats/log/log.h"
#include "formats/trajectory/tum.h"
#include "tests/reliability/reliability_util.h"
#include "tests/support/testing.h"

namespace strata::reliability {
namespace {
namespace fs = std::filesystem;

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

// A 1-second simulated ward log with RGB-D frames, made once per process.
const fs::path& SimLog() {
  static const fs::path log = [] {
    const fs::path dir = testing::ProcessScratchDir("faults-sim") / "log";
    const testing::CommandResult r = testing::RunCommand(
        Q(testing::ToolPath("sim")) + " " + Q(testing::SourceDir() / "examples/ward.json") +
        " --seed 5 --max-duration 1 --out " + Q(dir) + " 2>&1");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return dir;
  }();
  return log;
}

// The true trajectory at the scans' stamps (groundtruth.tum is at the odometry stamps),
// interpolated, as strata-rasterize's GRAPH input: LOG/../scan-poses.tum, made once.
const fs::path& ScanPoses() {
  static const fs::path path = [] {
    const log::LogReader reader(SimLog());
    const trajectory::Trajectory truth = reader.ReadGroundTruth();
    trajectory::Trajectory at_scans;
    size_t j = 0;
    for (const log::LaserScan& scan : reader.ReadScans()) {
      while (j + 2 < truth.size() && truth[j + 1].stamp < scan.stamp) ++j;
      const auto& a = truth[j];
      const auto& b = truth[j + 1];
      const double t = std::clamp((scan.stamp - a.stamp) / (b.stamp - a.stamp), 0.0, 1.0);
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.translation() = (1 - t) * a.pose.translation() + t * b.pose.translation();
      pose.linear() = Eigen::Quaterniond(a.pose.linear())
                          .slerp(t, Eigen::Quaterniond(b.pose.linear()))
                          .toRotationMatrix();
      at_scans.push_back({scan.stamp, pose});
    }
    const fs::path p = SimLog().parent_path() / "scan-poses.tum";
    trajectory::WriteTum(p, at_scans);
    return p;
  }();
  return path;
}

// Kills `argv` (its last two items are "--out DIR") `kills` times at seeded random moments of an
// undisturbed run's duration; after each kill the folder's manifests are consistent and a re-run
// into it gives the undisturbed bytes, stale temporaries of the killed run removed.
void KillAndRerun(std::vector<std::string> argv, const fs::path& base, int kills, uint32_t seed) {
  auto command = [&](const fs::path& out) {
    std::string c;
    for (size_t i = 0; i + 1 < argv.size(); ++i) c += Q(argv[i]) + " ";
    return c + Q(out) + " 2>&1";
  };
  const fs::path reference = base / "reference";
  int exit_code = -1;
  std::string output;
  const double duration = TimeCommand(command(reference), &exit_code, &output);
  ASSERT_EQ(exit_code, 0) << output;
  const auto expected = HashTree(reference);
  ASSERT_TRUE(expected.count("manifest.json"));

  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> moment(0.0, duration);
  int killed_runs = 0;
  for (int k = 0; k < kills; ++k) {
    const fs::path out = base / ("killed-" + std::to_string(k));
    const double at = moment(rng);
    argv.back() = out.string();
    const bool killed = RunAndKill(argv, at);
    killed_runs += killed ? 1 : 0;
    SCOPED_TRACE("kill " + std::to_string(k) + " after " + std::to_string(at) + " s" +
                 (killed ? "" : " (had already finished)"));
    const std::vector<std::string> problems = ManifestProblems(out);
    EXPECT_TRUE(problems.empty()) << problems.front();
    // The folder is never taken for complete while files are missing.
    if (killed && fs::exists(out / "manifest.json")) {
      const auto partial = HashTree(out);
      const auto diff = TreeDifferences(expected, partial);
      for (const std::string& d : diff) {
        EXPECT_EQ(d.find("only in the first"), std::string::npos) << "manifest present but " << d;
      }
    }
    // Whether or not the kill cut an atomic write (leaving NAME.tmp.PID.N.EXT), one such stale
    // temporary of a dead process is planted; the re-run must remove every one of them.
    fs::create_directories(out);
    std::ifstream pid_max_file("/proc/sys/kernel/pid_max");
    long long pid_max = 4194304;
    pid_max_file >> pid_max;
    const fs::path planted = out / ("manifest.json.tmp." + std::to_string(pid_max + 1) + ".0.json");
    { std::ofstream(planted) << "{\"cut\": "; }
    const testing::CommandResult rerun = testing::RunCommand(command(out));
    ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
    EXPECT_FALSE(fs::exists(planted));
    const std::vector<std::string> diff = TreeDifferences(expected, HashTree(out));
    EXPECT_TRUE(diff.empty()) << "re-run after a kill differs from an undisturbed run in "
                              << diff.size() << " files, first " << diff.front();
  }
  EXPECT_GE(killed_runs, 1) << "no run was interrupted";
}

TEST(Faults, SimKilledWhileWriting) {
  const fs::path base = testing::ScratchDir();
  KillAndRerun(
      {testing::ToolPath("sim").string(), (testing::SourceDir() / "examples/ward.json").string(),
       "--seed", "5", "--max-duration", "1", "--out", ""},
      base, 3, 11);
}

TEST(Faults, RasterizeKilledWhileWriting) {
  ASSERT_TRUE(fs::exists(SimLog() / "manifest.json"));
  const fs::path base = testing::ScratchDir();
  KillAndRerun({testing::ToolPath("rasterize").string(), ScanPoses().string(), SimLog().string(),
                "--out", ""},
               base, 4, 12);
}

// A tmpfs of 32 KiB mounted for one test, unmounted at the end (skipped without the right).
class SmallMount {
 public:
  SmallMount(const fs::path& dir, unsigned long flags) : dir_(dir) {
    fs::create_directories(dir);
    mounted_ = ::mount("tmpfs", dir.c_str(), "tmpfs", flags, "size=32k") == 0;
  }
  ~SmallMount() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }

 private:
  fs::path dir_;
  bool mounted_ = false;
};

std::string RasterizeInto(const fs::path& out, const std::string& prefix = "") {
  return prefix + Q(testing::ToolPath("rasterize")) + " " + Q(ScanPoses()) + " " + Q(SimLog()) +
         " --out " + Q(out) + " 2>&1";
}

// Regular files left in `dir`.
std::vector<std::string> FilesIn(const fs::path& dir) {
  std::vector<std::string> files;
  if (!fs::exists(dir)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files.push_back(e.path().filename().string());
  }
  return files;
}

TEST(Faults, FullDiskByFileSizeLimit) {
  ASSERT_TRUE(fs::exists(SimLog() / "manifest.json"));
  const fs::path out = testing::ScratchDir() / "out";
  // 16 KiB per file (grid.pgm is 17.6 KB); SIGXFSZ ignored so write() fails with EFBIG as on a full
  // disk.
  const testing::CommandResult r =
      testing::RunCommand("ulimit -f 16; trap '' XFSZ; " + RasterizeInto(out, "exec "));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(out.string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "manifest.json"));
  for (const std::string& f : FilesIn(out)) {
    EXPECT_EQ(f.find("tmp"), std::string::npos) << "temporary file left: " << f;
  }
}

TEST(Faults, FullDiskOnSmallTmpfs) {
  ASSERT_TRUE(fs::exists(SimLog() / "manifest.json"));
  const fs::path mount_point = testing::ScratchDir() / "small";
  SmallMount mount(mount_point, 0);
  if (!mount.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root)";
  const fs::path out = mount_point / "out";
  const testing::CommandResult r = testing::RunCommand(RasterizeInto(out));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(out.string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "manifest.json"));
  for (const std::string& f : FilesIn(out)) {
    EXPECT_EQ(f.find("tmp"), std::string::npos) << "temporary file left: " << f;
  }
}

TEST(Faults, UnwritableOutputFolder) {
  ASSERT_TRUE(fs::exists(SimLog() / "manifest.json"));
  const fs::path scratch = testing::ScratchDir();
  // Below a regular file: no one can create it, root included.
  const fs::path file = scratch / "a-file";
  testing::RunCommand("echo x > " + Q(file));
  const testing::CommandResult below = testing::RunCommand(RasterizeInto(file / "out"));
  EXPECT_EQ(below.exit_code, 1) << below.output;
  EXPECT_NE(below.output.find((file / "out").string()), std::string::npos) << below.output;

  // A read-only file system.
  const fs::path mount_point = scratch / "ro";
  SmallMount mount(mount_point, MS_RDONLY);
  if (!mount.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root)";
  const fs::path out = mount_point / "out";
  const testing::CommandResult r = testing::RunCommand(RasterizeInto(out));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(out.string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace strata::reliability
