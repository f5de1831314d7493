#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "common/binary.h"
#include "common/cli.h"
#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/options.h"
#include "common/parallel.h"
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
  const std::vector<uint8_t> expected_header = {
      0x89, 'S', 'T', 'R', 1, '\r', '\n', 0x1a, 'T', 'E', 'S', 'T', 3, 0, 0, 0,
      32,   0,   0,   0,   0, 0,    0,    0,    18,  0,   0,   0,   0, 0, 0, 0};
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
  EXPECT_THROW(WriteFileAtomic(target,
                               [](std::ostream& out) {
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

// A process id that no process has (above the kernel's pid_max).
long long DeadPid() {
  std::ifstream in("/proc/sys/kernel/pid_max");
  long long pid_max = 4194304;
  in >> pid_max;
  return pid_max + 1;
}

TEST(StaleTemporaries, OnlyAtomicWriteNamesOfDeadProcessesAreRemoved) {
  const fs::path dir = testing::ScratchDir();
  const std::string dead = std::to_string(DeadPid());
  const std::string live = std::to_string(::getppid());  // the test's parent is running
  fs::create_directories(dir / "sub");
  const std::vector<std::string> stale = {"grid.pgm.tmp." + dead + ".0.pgm",
                                          "sub/scans.bin.tmp." + dead + ".17.bin",
                                          "sub/keyframes.tmp." + dead + ".2"};
  const std::vector<std::string> kept = {"grid.pgm",
                                         "grid.pgm.tmp." + live + ".0.pgm",  // a live writer
                                         "grid.pgm.tmp." + dead + ".0.png",  // not our form
                                         "grid.pgm.tmp." + dead + ".pgm",    // no counter
                                         "notes.tmp.txt",                    // a user's file
                                         ".tmp." + dead + ".0",              // no name
                                         "sub/a.tmp.x." + dead + ".0"};
  for (const auto& f : stale) WriteFileAtomic(dir / f, "x");
  for (const auto& f : kept) WriteFileAtomic(dir / f, "x");
  std::vector<fs::path> removed = RemoveStaleTemporaries(dir);
  std::vector<std::string> names;
  for (const auto& p : removed) names.push_back(p.lexically_relative(dir).string());
  std::sort(names.begin(), names.end());
  std::vector<std::string> expected = stale;
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(names, expected);
  for (const auto& f : stale) EXPECT_FALSE(fs::exists(dir / f)) << f;
  for (const auto& f : kept) EXPECT_TRUE(fs::exists(dir / f)) << f;
  EXPECT_TRUE(RemoveStaleTemporaries(dir / "missing").empty());
}

// Runs a cli::Tool with --out `out` whose body writes data.txt and then its manifest.
int RunToolWritingAManifest(const fs::path& out) {
  cli::Tool tool("strata-test", "test tool");
  fs::path out_option;
  tool.AddOutOption(&out_option);
  std::string a0 = "strata-test", a1 = "--out", a2 = out.string();
  char* argv[] = {a0.data(), a1.data(), a2.data()};
  return tool.Run(3, argv, [&] {
    EnsureWritableDirectory(out_option);
    WriteFileAtomic(out_option / "data.txt", "abc");
    Manifest m;
    m.format = "strata.test";
    m.tool = "strata-test";
    m.AddFile(out_option, "data", "data.txt");
    WriteManifest(out_option, m);
  });
}

TEST(CliTool, ResourcesAreWrittenBeforeTheManifest) {
  const fs::path out = testing::ScratchDir() / "out";
  ASSERT_EQ(RunToolWritingAManifest(out), cli::kExitOk);
  EXPECT_TRUE(fs::exists(out / "manifest.json"));
  const Json resources = ReadJsonFile(out / "resources.json");
  EXPECT_EQ(resources["format"], "strata.resources");
  EXPECT_EQ(resources["tool"], "strata-test");
}

TEST(CliTool, FailedResourcesWriteLeavesNoManifest) {
  // resources.json cannot be written (a non-empty folder has its name): exit 1, and nothing
  // claims the output is complete.
  const fs::path out = testing::ScratchDir() / "out";
  fs::create_directories(out / "resources.json/x");
  ::testing::internal::CaptureStderr();
  const int code = RunToolWritingAManifest(out);
  const std::string message = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(code, cli::kExitFailed);
  EXPECT_NE(message.find((out / "resources.json").string()), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(out / "manifest.json"));
  // The hook is cleared with the tool: a later WriteManifest is unaffected.
  Manifest m;
  m.format = "strata.test";
  WriteManifest(out, m);
  EXPECT_TRUE(fs::exists(out / "manifest.json"));
}

TEST(CliTool, AToolKeepingItsOwnResourcesFileIsNotOverwritten) {
  // strata-bundle writes a summary of every stage's resources.json: the tool's figures must not
  // replace it.
  const fs::path out = testing::ScratchDir() / "out";
  cli::Tool tool("strata-test", "test tool");
  fs::path out_option;
  tool.AddOutOption(&out_option);
  tool.KeepOwnResourcesFile();
  std::string a0 = "strata-test", a1 = "--out", a2 = out.string();
  char* argv[] = {a0.data(), a1.data(), a2.data()};
  ASSERT_EQ(tool.Run(3, argv,
                     [&] {
                       EnsureWritableDirectory(out_option);
                       WriteJsonFile(out_option / "resources.json",
                                     Json{{"format", "strata.resources_summary"}, {"version", 1}});
                     }),
            cli::kExitOk);
  EXPECT_EQ(ReadJsonFile(out / "resources.json").at("format"), "strata.resources_summary");
}

TEST(CliTool, StaleTemporariesOfTheOutFolderAreRemovedBeforeTheRun) {
  const fs::path out = testing::ScratchDir() / "out";
  const fs::path stale = out / ("data.txt.tmp." + std::to_string(DeadPid()) + ".0.txt");
  fs::create_directories(out);
  WriteFileAtomic(stale, "cut by a kill");
  ASSERT_EQ(RunToolWritingAManifest(out), cli::kExitOk);
  EXPECT_FALSE(fs::exists(stale));
}

TEST(Json, ParseErrorNamesFileAndOffset) {
  const std::string message = ErrorOf([] { ParseJson("{\"a\": [1,}", "m.json"); });
  EXPECT_NE(message.find("m.json: offset"), std::string::npos) << message;
}

TEST(ParallelFor, RunsEveryIndexOnceAtAnyThreadCount) {
  for (int threads : {1, 2, 5}) {
    std::vector<std::atomic<int>> runs(37);
    size_t last_done = 0;
    ParallelFor(
        runs.size(), threads, [&](size_t i) { ++runs[i]; },
        [&](size_t done) {
          EXPECT_GT(done, last_done);  // progress only grows, on the caller's thread
          last_done = done;
        });
    for (const auto& r : runs) EXPECT_EQ(r.load(), 1) << threads << " threads";
  }
  ParallelFor(0, 4, [](size_t) { FAIL() << "no job for an empty range"; });
}

TEST(ParallelFor, RethrowsTheFirstErrorAfterEveryThreadStopped) {
  std::atomic<int> started{0};
  EXPECT_THROW(ParallelFor(100, 2,
                           [&](size_t i) {
                             ++started;
                             if (i == 3) throw std::runtime_error("job 3");
                             std::this_thread::sleep_for(std::chrono::milliseconds(2));
                           }),
               std::runtime_error);
  EXPECT_LT(started.load(), 100);  // the others stop taking jobs
}

TEST(ParallelFor, PerWorkerStateIsIndexedByWorker) {
  for (int threads : {1, 2, 4}) {
    const size_t n = 200;
    const int workers = ParallelWorkers(n, threads);
    EXPECT_EQ(workers, threads);
    std::vector<std::vector<size_t>> seen(workers);  // each worker's own list, no locking
    ParallelFor(n, threads, [&](int worker, size_t i) {
      ASSERT_GE(worker, 0);
      ASSERT_LT(worker, workers);
      seen[worker].push_back(i);
    });
    std::vector<int> count(n, 0);
    for (const auto& s : seen) {
      for (size_t k = 1; k < s.size(); ++k) EXPECT_LT(s[k - 1], s[k]);  // handed out in order
      for (size_t i : s) ++count[i];
    }
    for (int c : count) EXPECT_EQ(c, 1);
  }
  EXPECT_EQ(ParallelWorkers(0, 4), 1);
  EXPECT_EQ(ParallelWorkers(3, 8), 3);
  EXPECT_EQ(ParallelWorkers(10, 0), 1);
}

TEST(ParallelForOrdered, EmitsInIndexOrderWithinTheWindow) {
  for (int threads : {1, 2, 3}) {
    const size_t n = 64, window = 4;
    std::atomic<size_t> emitted{0};
    std::atomic<size_t> max_ahead{0};
    std::vector<size_t> order;
    ParallelForOrdered<std::string>(
        n, threads, window,
        [&](int, size_t i) {
          const size_t ahead = i - emitted.load();
          size_t m = max_ahead.load();
          while (ahead > m && !max_ahead.compare_exchange_weak(m, ahead)) {
          }
          // Later items finish first sometimes: the emission order must not follow.
          if (i % 3 == 0) std::this_thread::sleep_for(std::chrono::microseconds(300));
          return std::to_string(i * i);
        },
        [&](size_t i, std::string&& value) {
          EXPECT_EQ(value, std::to_string(i * i));
          order.push_back(i);
          emitted.store(i + 1);
        });
    ASSERT_EQ(order.size(), n);
    for (size_t i = 0; i < n; ++i) EXPECT_EQ(order[i], i);
    EXPECT_LT(max_ahead.load(), window) << threads << " threads";
  }
}

TEST(ParallelForOrdered, AnErrorStopsTheLoopAndIsRethrown) {
  std::atomic<int> made{0};
  size_t emitted = 0;
  EXPECT_THROW(ParallelForOrdered<int>(
                   1000, 2, 4,
                   [&](int, size_t i) {
                     ++made;
                     if (i == 10) throw Error("item 10");
                     return static_cast<int>(i);
                   },
                   [&](size_t, int&&) { ++emitted; }),
               Error);
  EXPECT_LE(emitted, 10u);  // nothing after the failed item
  EXPECT_LT(made.load(), 1000);
}

TEST(WorkerPool, ChunksAreContiguousAndErrorsRethrown) {
  WorkerPool pool(3);
  EXPECT_EQ(pool.threads(), 3);
  for (int n : {1, 2, 3, 10}) {
    std::vector<int> chunk_of(n, -1);
    pool.For(n, [&](int chunk, int begin, int end) {
      for (int i = begin; i < end; ++i) chunk_of[i] = chunk;
    });
    for (int i = 0; i < n; ++i) {
      EXPECT_GE(chunk_of[i], 0);
      if (i > 0) EXPECT_GE(chunk_of[i], chunk_of[i - 1]);  // contiguous, in chunk order
    }
    EXPECT_EQ(chunk_of[n - 1], std::min(n, 3) - 1);
  }
  EXPECT_THROW(pool.For(9,
                        [](int chunk, int, int) {
                          if (chunk == 2) throw Error("chunk 2");
                        }),
               Error);
  // The pool still works after an error.
  std::atomic<int> sum{0};
  pool.ForEach(100, [&](int, size_t i) { sum += static_cast<int>(i); });
  EXPECT_EQ(sum.load(), 4950);
}

struct TableOptions {
  int count = 3;
  double size_m = 0.25;
  bool floor = true;
  bool by_motion = false;
  std::string mode = "fast";
  int threads = 0;
};

// One table gives the flags (names, defaults, --no- for on/off) and the manifest entry (keys in
// table order, threads left out).
TEST(OptionTable, FlagsAndManifestFromOneDescription) {
  const cli::OptionTable<TableOptions> table = {
      {"count", "--count", &TableOptions::count, "How many"},
      {"size_m", "--size", &TableOptions::size_m, "Size, m"},
      {"floor", "--floor", &TableOptions::floor, "Floor", cli::kOnOff},
      {"by_motion", "--by-motion", &TableOptions::by_motion, "By motion"},
      {"mode", "--mode", &TableOptions::mode, "Mode"},
      {"", "--threads", &TableOptions::threads, "Threads", cli::kNotInManifest}};
  TableOptions o;
  EXPECT_EQ(table.ToJson(o).dump(),
            R"({"count":3,"size_m":0.25,"floor":true,"by_motion":false,"mode":"fast"})");
  CLI::App app;
  table.AddFlags(app, &o);
  const char* argv[] = {"tool",        "--count", "7",      "--size", "0.5",       "--no-floor",
                        "--by-motion", "true",    "--mode", "slow",   "--threads", "2"};
  app.parse(static_cast<int>(std::size(argv)), const_cast<char**>(argv));
  EXPECT_EQ(o.count, 7);
  EXPECT_EQ(o.size_m, 0.5);
  EXPECT_FALSE(o.floor);
  EXPECT_TRUE(o.by_motion);
  EXPECT_EQ(o.mode, "slow");
  EXPECT_EQ(o.threads, 2);
  EXPECT_EQ(table.ToJson(o).dump(),
            R"({"count":7,"size_m":0.5,"floor":false,"by_motion":true,"mode":"slow"})");
  EXPECT_NE(app.help().find("--size FLOAT=0.25"), std::string::npos) << app.help();  // default
}

struct Inner {
  double radius_m = 1.0;
  uint8_t cost = 128;
};
struct NestedOptions {
  Inner inner;
  std::filesystem::path voice;
  bool astar = false;
};

// Members of a member, a uint8_t read and printed as a number, a path recorded as given or not,
// a flag's own check.
TEST(OptionTable, NestedFieldsBytesPathsAndChecks) {
  using Table = cli::OptionTable<NestedOptions>;
  const Table table = {
      {"voice", "--voice", &NestedOptions::voice, "Voice", cli::kGivenInManifest},
      {"radius_m", "--radius", Table::Member(&NestedOptions::inner, &Inner::radius_m), "Radius",
       cli::kValue, CLI::Range(0.0, 5.0)},
      {"cost", "--cost", Table::Member(&NestedOptions::inner, &Inner::cost), "Cost"},
      {"astar", "--astar", &NestedOptions::astar, "A*", cli::kOnOff}};
  NestedOptions o;
  EXPECT_EQ(table.ToJson(o).dump(), R"({"voice":false,"radius_m":1.0,"cost":128,"astar":false})");
  auto parse = [&](std::vector<const char*> args) {
    CLI::App app;
    table.AddFlags(app, &o);
    args.insert(args.begin(), "tool");
    app.parse(static_cast<int>(args.size()), const_cast<char**>(args.data()));
    return app.help();
  };
  const std::string help =
      parse({"--voice", "a.wav", "--radius", "2.5", "--cost", "200", "--astar"});
  EXPECT_EQ(o.voice, "a.wav");
  EXPECT_EQ(o.inner.radius_m, 2.5);
  EXPECT_EQ(o.inner.cost, 200);
  EXPECT_TRUE(o.astar);
  EXPECT_EQ(table.ToJson(o).dump(), R"({"voice":true,"radius_m":2.5,"cost":200,"astar":true})");
  EXPECT_NE(help.find("=128"), std::string::npos) << help;  // the default as a number
  EXPECT_THROW(parse({"--radius", "6"}), CLI::ValidationError);
  EXPECT_THROW(parse({"--cost", "300"}), CLI::ValidationError);
}

enum class Estimator { kRansac, kMagsac };
struct ListOptions {
  bool no_rgbd = false;
  bool export_objects = false;
  std::vector<double> scales = {2.0, 1.0};
  std::array<double, 3> up = {0.0, 0.0, 1.0};
  double floor_m = std::numeric_limits<double>::quiet_NaN();
  Estimator method = Estimator::kMagsac;
};

// A plain flag (no --no- form), a list of any length, a list of fixed length, a value found by
// the stage unless given ("auto"), an enum by its names.
TEST(OptionTable, FlagsListsAutoAndNames) {
  using Table = cli::OptionTable<ListOptions>;
  const Table table = {
      {"no_rgbd", "--no-rgbd", &ListOptions::no_rgbd, "No RGB-D", cli::kFlag},
      {"", "--export", &ListOptions::export_objects, "Export", cli::kFlag | cli::kNotInManifest},
      {"scales", "--scales", &ListOptions::scales, "Scales"},
      {"up", "--up", Table::Values(&ListOptions::up), "Up"},
      {"floor_m", "--floor", &ListOptions::floor_m, "Floor", cli::kAutoWhenNaN},
      {"method", "--method",
       Table::Names(&ListOptions::method,
                    {{"ransac", Estimator::kRansac}, {"magsac", Estimator::kMagsac}}),
       "Method"}};
  ListOptions o;
  EXPECT_EQ(table.ToJson(o).dump(),
            R"({"no_rgbd":false,"scales":[2.0,1.0],"up":[0.0,0.0,1.0],"floor_m":"auto",)"
            R"("method":"magsac"})");
  auto parse = [&](std::vector<const char*> args) {
    o = ListOptions();
    CLI::App app;
    table.AddFlags(app, &o);
    args.insert(args.begin(), "tool");
    app.parse(static_cast<int>(args.size()), const_cast<char**>(args.data()));
    return app.help();
  };
  const std::string help = parse({"--no-rgbd", "--export", "--scales", "3,1.5,1", "--up", "0", "-1",
                                  "0", "--floor", "0.25", "--method", "ransac"});
  EXPECT_EQ(table.ToJson(o).dump(),
            R"({"no_rgbd":true,"scales":[3.0,1.5,1.0],"up":[0.0,-1.0,0.0],"floor_m":0.25,)"
            R"("method":"ransac"})");
  EXPECT_TRUE(o.export_objects);
  EXPECT_EQ(help.find("--no-no-rgbd"), std::string::npos) << help;
  EXPECT_EQ(help.find("--no-export"), std::string::npos) << help;
  EXPECT_NE(help.find("auto"), std::string::npos) << help;
  EXPECT_NE(help.find("magsac"), std::string::npos) << help;
  parse({"--up", "1,0,0"});
  EXPECT_EQ(o.up[0], 1.0);
  EXPECT_EQ(o.up[2], 0.0);
  EXPECT_THROW(parse({"--up", "0", "1"}), CLI::ParseError);     // three values
  EXPECT_THROW(parse({"--method", "lmeds"}), CLI::ParseError);  // not a name
}

}  // namespace
}  // namespace strata
