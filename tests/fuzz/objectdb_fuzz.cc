// Fuzz target: the object database file (formats/objectdb, DecodeDatabase); an accepted
// database is encoded again.
#include <fstream>
#include <iterator>

#include "formats/objectdb/objectdb.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

std::vector<Seed> Seeds() {
  objectdb::Database db;
  db.settings.levels = {{1.0, 1.0, 0.0}, {0.5, 2.0, 45.0}};
  db.settings.features_per_level = 500;
  db.settings.fast_threshold = 20;
  objectdb::Object o;
  o.name = "box";
  o.aliases = {"parcel"};
  o.width_m = 0.3;
  o.height_m = 0.2;
  o.depth_m = 0.1;
  objectdb::View v;
  v.source = "front.png";
  v.width = 64;
  v.height = 48;
  v.outline = {cv::Point2f(0, 0), cv::Point2f(63, 0), cv::Point2f(63, 47), cv::Point2f(0, 47)};
  v.keypoints = {cv::KeyPoint(10.f, 12.f, 31.f, 45.f, 0.01f, 0),
                 cv::KeyPoint(30.f, 20.f, 62.f, 10.f, 0.02f, 1)};
  v.descriptors = cv::Mat(2, objectdb::kDescriptorBytes, CV_8UC1, cv::Scalar(7));
  o.views.push_back(v);
  db.objects.push_back(o);
  const std::filesystem::path path = ScratchFolder() / "seed.odb";
  objectdb::WriteDatabase(path, db);
  std::ifstream in(path, std::ios::binary);
  return {{"seed-objects.odb",
           std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>())}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  Guard([&] {
    strata::objectdb::EncodePayload(
        strata::objectdb::DecodeDatabase(std::vector<uint8_t>(data, data + size), "fuzz.odb"));
  });
  return 0;
}
