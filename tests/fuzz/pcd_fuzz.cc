// Fuzz target: the PCD reader (formats/cloud ReadPcd, PCL behind it) on a file.
#include "common/file_io.h"
#include "formats/cloud/cloud.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

std::vector<Seed> Seeds() {
  cloud::Cloud c;
  c.points = {{0.1f, 0.2f, 0.3f, 10, 20, 30, cloud::kLabelGround},
              {1.0f, -1.0f, 0.5f, 200, 100, 50, cloud::kLabelObstacle}};
  c.width = 2;
  const std::filesystem::path path = ScratchFolder() / "seed.pcd";
  cloud::WritePcd(path, c, "fuzz seed");
  return {{"seed-compressed.pcd", ReadFileText(path)},
          {"seed-ascii.pcd",
           "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
           "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n0 0 0\n1 2 nan\n"}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  const std::filesystem::path path = ScratchFolder() / "cloud.pcd";
  WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  Guard([&] { strata::cloud::ReadPcd(path); });
  return 0;
}
