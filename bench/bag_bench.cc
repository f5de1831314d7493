// formats/bag's container readers and strata-import bag on the real recordings
// (STRATA_DATA/rosbag) and on 10x recordings made by repeating one with independent writers
// (bench/bag_bench_10x.py: python3-rosbag; Python's sqlite3 with the CDR stamps shifted by
// tests/bag/repeat_cdr.mjs; tests/bag/repeat_mcap.mjs: @mcap/core): messages/s and MB/s (file
// bytes) of Open + every message, against floors run on the same machine in the same run — the
// chunks' compressed bytes through the bzip2 / lz4 / zstd command-line tools, `cat` for
// uncompressed files, the sqlite3 tool reading every blob — and against Debian's python3-rosbag
// reading the ROS 1 bags; then the whole import (decode, TF, write the log) of every file it can
// import, 1x and 10x. Each run is its own process (wall and CPU from wait4, peak RSS from
// /usr/bin/time); best of 3 by wall time. Rates are per CPU second. Prints figures; asserts
// nothing.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <tuple>
#include <vector>

#include "common/file_io.h"
#include "formats/bag/bag.h"

namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Run {
  double wall_s = 0, cpu_s = 0, peak_mib = 0;
  uint64_t messages = 0;
  bool ok = false;
};

// Runs `child` (which returns the message count) in a forked process; its wall, CPU and peak RSS.
Run Measure(const std::function<uint64_t()>& child) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const auto start = Clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    uint64_t n = 0;
    try {
      n = child();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bag_bench: %s\n", e.what());
      _exit(1);
    }
    if (write(fds[1], &n, sizeof n) != sizeof n) _exit(1);
    _exit(0);
  }
  close(fds[1]);
  Run r;
  if (read(fds[0], &r.messages, sizeof r.messages) != sizeof r.messages) r.messages = 0;
  close(fds[0]);
  int status = 0;
  rusage u{};
  wait4(pid, &status, 0, &u);
  r.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  r.cpu_s =
      u.ru_utime.tv_sec + u.ru_utime.tv_usec * 1e-6 + u.ru_stime.tv_sec + u.ru_stime.tv_usec * 1e-6;
  r.peak_mib = u.ru_maxrss / 1024.0;
  r.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  return r;
}

// Runs a shell command. Its peak RSS comes from GNU time, whose child starts from time's small
// image: a child forked from this process would report this process's RSS (Linux keeps the
// high-water mark across exec).
Run Command(const std::string& shell) {
  const std::string rss_file =
      (fs::temp_directory_path() / ("strata-bag-bench-rss-" + std::to_string(getpid()))).string();
  Run r = Measure([&] {
    execl("/usr/bin/time", "time", "-f", "%M", "-o", rss_file.c_str(), "/bin/sh", "-c",
          shell.c_str(), static_cast<char*>(nullptr));
    _exit(127);
    return uint64_t{0};
  });
  std::ifstream in(rss_file);
  double kib = 0;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0]))) kib = std::stod(line);
  }
  std::remove(rss_file.c_str());
  r.peak_mib = kib / 1024.0;
  return r;
}

Run Best(const std::function<Run()>& f, int times = 3) {
  Run best;
  for (int i = 0; i < times; ++i) {
    const Run r = f();
    if (!r.ok) return r;
    if (!best.ok || r.wall_s < best.wall_s) best = r;
  }
  return best;
}

uint64_t ReadAll(const fs::path& path) {
  auto reader = strata::bag::Reader::Open(path);
  strata::bag::MessageView m;
  uint64_t n = 0, sum = 0;
  while (reader->Next(&m)) {
    ++n;
    if (!m.data.empty()) sum += m.data[m.data.size() / 2];  // touch the bytes
  }
  return n + (sum & 0);
}

uint64_t Size(const fs::path& p) {
  if (!fs::is_directory(p)) return fs::file_size(p);
  uint64_t s = 0;
  for (const auto& e : fs::directory_iterator(p)) s += e.is_regular_file() ? e.file_size() : 0;
  return s;
}

uint32_t U32(const std::vector<uint8_t>& b, size_t at) {
  uint32_t v;
  std::memcpy(&v, &b[at], 4);
  return v;
}

// The compressed payloads of a ROS 1 bag's chunks, concatenated (bzip2 and lz4 read concatenated
// streams / frames), for the command-line floor.
std::string Ros1ChunkPayloads(const fs::path& bag) {
  const std::vector<uint8_t> b = strata::ReadFileBytes(bag);
  std::string out;
  for (size_t at = 13; at + 8 <= b.size();) {
    const uint32_t header_len = U32(b, at);
    const size_t data_at = at + 8 + header_len;
    const uint32_t data_len = U32(b, at + 4 + header_len);
    bool chunk = false;
    size_t count = 0;
    for (size_t p = at + 4; p < at + 4 + header_len;) {
      const uint32_t len = U32(b, p);
      const std::string field(reinterpret_cast<const char*>(&b[p + 4]), len);
      if (field == std::string("op=\x05", 4)) chunk = true;
      if (field == std::string("op=\x04", 4)) count = SIZE_MAX;
      if (field.rfind("count=", 0) == 0 && len == 10)
        count = count == SIZE_MAX ? U32(b, p + 10) : count;
      p += 4 + len;
    }
    if (chunk) out.append(reinterpret_cast<const char*>(&b[data_at]), data_len);
    // Index data records are count x 12 bytes whatever data_len says (the CCNY bag).
    at = data_at + (count != 0 && count != SIZE_MAX ? count * 12 : data_len);
  }
  return out;
}

// The compressed records of an MCAP file's chunks, concatenated (zstd / lz4 frames).
std::string McapChunkPayloads(const fs::path& file) {
  const std::vector<uint8_t> b = strata::ReadFileBytes(file);
  std::string out;
  for (size_t at = 8; at + 9 <= b.size() - 8;) {
    uint64_t len;
    std::memcpy(&len, &b[at + 1], 8);
    if (b[at] == 0x0f) break;
    if (b[at] == 0x06) {
      size_t p = at + 9 + 28;
      const uint32_t clen = U32(b, p);
      p += 4 + clen;
      uint64_t records;
      std::memcpy(&records, &b[p], 8);
      out.append(reinterpret_cast<const char*>(&b[p + 8]), records);
    }
    at += 9 + len;
  }
  return out;
}

struct Case {
  std::string name;
  fs::path path;
  std::string floor_name, floor_command;  // empty: no floor
  bool python = false;                    // also python3-rosbag
  bool import = false;                    // also strata-import bag (its header stamps increase)
};

// Rates per CPU second (user + system): the machine is shared, so wall time measures the load
// more than the reader; both are printed.
void Print(const char* who, const Run& r, uint64_t bytes, const Run* ours) {
  if (!r.ok) {
    std::printf("  %-22s failed\n", who);
    return;
  }
  std::printf("  %-22s %7.3f s wall %7.3f s cpu %9.0f msg/cpu-s %7.1f MB/cpu-s %6.1f MiB peak", who,
              r.wall_s, r.cpu_s, r.messages / std::max(r.cpu_s, 1e-3),
              bytes / 1e6 / std::max(r.cpu_s, 1e-3), r.peak_mib);
  if (ours && ours != &r)
    std::printf("  ours/this cpu %.2f", ours->cpu_s / std::max(r.cpu_s, 1e-3));
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--read") == 0) {
    // One reader run in a fresh process (so its peak RSS is its own).
    try {
      std::printf("%llu\n", static_cast<unsigned long long>(ReadAll(argv[2])));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bag_bench: %s\n", e.what());
      return 1;
    }
    return 0;
  }
  const std::string self = fs::canonical("/proc/self/exe").string();
  const fs::path import_tool = fs::path(self).parent_path() / "strata-import";
  const char* env = std::getenv("STRATA_DATA");
  const fs::path data = (env ? fs::path(env) : fs::path("../shared/data")) / "rosbag";
  if (!fs::exists(data / "ros1/husky_robot_localization_test1.bag")) {
    std::fprintf(stderr, "bag_bench: %s not found (set STRATA_DATA)\n", data.c_str());
    return 1;
  }
  const char* src_env = std::getenv("STRATA_SOURCE_DIR");
  const fs::path source = src_env ? fs::path(src_env) : fs::current_path();
  const fs::path scratch =
      fs::temp_directory_path() / ("strata-bag-bench-" + std::to_string(getpid()));
  fs::create_directories(scratch);

  // The 10x recordings.
  const fs::path husky = data / "ros1/husky_robot_localization_test1.bag";
  const fs::path turtlebot = data / "ros2/turtlebot4_macfirst_floor_take_2";
  const std::string make10 =
      "/usr/bin/python3 '" + (source / "bench/bag_bench_10x.py").string() + "' ";
  const fs::path husky10 = scratch / "husky_x10.bag", turtlebot10 = scratch / "turtlebot4_x10";
  if (std::system(
          (make10 + "ros1 '" + husky.string() + "' '" + husky10.string() + "' bz2").c_str()) != 0 ||
      std::system((make10 + "rosbag2 '" + turtlebot.string() + "' '" + turtlebot10.string() + "'")
                      .c_str()) != 0) {
    std::fprintf(stderr, "bag_bench: making the 10x recordings failed\n");
    return 1;
  }

  std::vector<Case> cases;
  auto floor_file = [&](const std::string& name, const std::string& bytes) {
    const fs::path p = scratch / name;
    strata::WriteFileAtomic(p, bytes);
    return p.string();
  };
  for (const auto& [name, path] : std::vector<std::pair<std::string, fs::path>>{
           {"ros1 husky bz2", husky}, {"ros1 husky bz2 x10", husky10}}) {
    cases.push_back({name, path, "bzip2 -dc chunks",
                     "bzip2 -dc '" +
                         floor_file(path.filename().string() + ".bz2", Ros1ChunkPayloads(path)) +
                         "' > /dev/null",
                     true, true});
  }
  cases.push_back({"ros1 embag lz4", data / "ros1/embag_test.bag", "lz4 -dc chunks",
                   "lz4 -dc '" +
                       floor_file("embag.lz4", Ros1ChunkPayloads(data / "ros1/embag_test.bag")) +
                       "' > /dev/null",
                   true});
  for (const char* f : {"ccny_scan_matcher_demo.bag", "kidnap_may16_before.bag"}) {
    cases.push_back({std::string("ros1 ") + f + " none", data / "ros1" / f, "cat",
                     "cat '" + (data / "ros1" / f).string() + "' > /dev/null", true, true});
  }
  for (const auto& [name, path] : std::vector<std::pair<std::string, fs::path>>{
           {"rosbag2 turtlebot4", turtlebot}, {"rosbag2 turtlebot4 x10", turtlebot10}}) {
    fs::path db;
    for (const auto& e : fs::directory_iterator(path)) {
      if (e.path().extension() == ".db3") db = e.path();
    }
    cases.push_back({name, path, "sqlite3 every blob",
                     "sqlite3 -readonly '" + db.string() +
                         "' \"SELECT count(*), sum(instr(data, x'0badc0de0badc0de')) FROM "
                         "messages\" > /dev/null",
                     false, true});
  }
  // MCAP: the real zstd file, and by @mcap/core (tests/bag/repeat_mcap.mjs) its 10x, its lz4
  // rewrite and the 10x of that.
  const fs::path mcap = data / "mcap/evo_nav2_turtlebot.mcap";
  const fs::path repeat = source / "tests/bag/repeat_mcap.mjs";
  std::vector<std::pair<std::string, fs::path>> mcaps = {{"mcap evo nav2 zstd", mcap}};
  if (fs::exists(source / "tests/bag/node_modules/@mcap/core")) {
    for (const auto& [name, compression, repeats] :
         std::vector<std::tuple<std::string, std::string, int>>{
             {"mcap evo nav2 zstd x10", "zstd", 10},
             {"mcap evo nav2 lz4 (rewritten)", "lz4", 1},
             {"mcap evo nav2 lz4 x10", "lz4", 10}}) {
      const fs::path out =
          scratch / ("nav2_" + compression + "_x" + std::to_string(repeats) + ".mcap");
      if (std::system(("node '" + repeat.string() + "' '" + mcap.string() + "' '" + out.string() +
                       "' " + compression + " " + std::to_string(repeats))
                          .c_str()) != 0) {
        std::fprintf(stderr, "bag_bench: %s failed\n", repeat.c_str());
        return 1;
      }
      mcaps.push_back({name, out});
    }
  } else {
    std::printf("(no 10x MCAP: tests/bag/node_modules missing; npm ci there)\n");
  }
  for (const auto& [name, path] : mcaps) {
    const bool lz4 = name.find("lz4") != std::string::npos;
    const std::string tool = lz4 ? "lz4" : "zstd";
    cases.push_back({name, path, tool + " -dc chunks",
                     tool + " -dc '" +
                         floor_file(path.filename().string() + (lz4 ? ".lz4" : ".zst"),
                                    McapChunkPayloads(path)) +
                         "' > /dev/null",
                     false, true});
  }

  std::printf(
      "bag_bench: Open + every message (Next), file MB/s; floors and peers on the same files\n");
  for (const Case& c : cases) {
    const uint64_t bytes = Size(c.path);
    std::printf("%s (%s, %.2f MB)\n", c.name.c_str(), c.path.filename().c_str(), bytes / 1e6);
    Run ours = Best(
        [&] { return Command("'" + self + "' --read '" + c.path.string() + "' > /dev/null"); });
    ours.messages = Measure([&] { return ReadAll(c.path); }).messages;
    Print("strata formats/bag", ours, bytes, nullptr);
    if (!c.floor_command.empty()) {
      Run floor = Best([&] { return Command(c.floor_command); });
      floor.messages = ours.messages;
      Print(c.floor_name.c_str(), floor, bytes, &ours);
    }
    if (c.python) {
      const std::string py =
          "/usr/bin/python3 -c \"import rosbag,sys\nn=0\nfor _ in "
          "rosbag.Bag(sys.argv[1]).read_messages(raw=True): n+=1\" '" +
          c.path.string() + "'";
      Run p = Best([&] { return Command(py); });
      p.messages = ours.messages;
      Print("python3-rosbag (raw)", p, bytes, &ours);
    }
    if (c.import) {
      const fs::path log = scratch / "log";
      Run i = Best([&] {
        return Command("'" + import_tool.string() + "' bag '" + c.path.string() + "' --out '" +
                       log.string() + "' > /dev/null");
      });
      i.messages = ours.messages;
      Print("strata-import bag", i, bytes, nullptr);
      fs::remove_all(log);
    }
  }
  fs::remove_all(scratch);
  return 0;
}
