// Fuzz target: the RGB-D keyframe files (formats/features). Selector: 0 features.feat bytes
// (DecodeFeatures, and the streaming reader FeatureStream on the same bytes: both must give the
// same error text or the same keyframes, else abort), 1 clouds/<id>.ncl bytes (DecodeNodeCloud).
// Accepted files are encoded again.
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "common/binary.h"
#include "common/error.h"
#include "formats/features/features.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {
namespace {
// The whole file: our binary header around the payload the encoder returns.
std::string File(const char* kind, const std::vector<uint8_t>& payload,
                 uint16_t minor = features::kMinor) {
  BinaryHeader header;
  header.major = features::kMajor;
  header.kind = kind;
  header.minor = minor;
  const std::vector<uint8_t> bytes = EncodeBinaryFile(header, payload);
  return {bytes.begin(), bytes.end()};
}

// The whole file through FeatureStream: its error text, or "" and the keyframes re-encoded.
std::string Streamed(const std::vector<uint8_t>& bytes, std::vector<uint8_t>* encoded) {
  try {
    features::FeatureStream s(
        std::make_unique<std::istringstream>(std::string(bytes.begin(), bytes.end())), bytes.size(),
        "fuzz.feat");
    features::FeatureFile f;
    f.intrinsics = s.intrinsics();
    features::Keyframe k;
    while (s.Next(&k)) f.keyframes.push_back(std::move(k));
    *encoded = features::EncodeFeatures(f);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// A FEAT payload as a later minor could write it: 4 bytes appended to every record and 3 after
// the last one (a reader of this minor skips them; both readers must).
std::vector<uint8_t> NewerMinorPayload(const std::vector<uint8_t>& payload) {
  ByteReader r(payload.data(), payload.size(), "seed");
  ByteWriter w;
  auto record = [&] {
    const uint64_t n = r.U64("record");
    std::vector<uint8_t> body(n);
    r.Bytes(body.data(), n, "record");
    w.U64(n + 4);
    w.Bytes(body.data(), n);
    w.Bytes("XTRA", 4);
  };
  record();
  const uint64_t count = r.U64("count");
  w.U64(count);
  for (uint64_t i = 0; i < count; ++i) record();
  w.Bytes("END", 3);
  return std::move(w.bytes());
}

void Differ(const std::string& whole, const std::string& streamed) {
  std::fprintf(stderr, "DecodeFeatures and FeatureStream differ:\n  whole:    %s\n  streamed: %s\n",
               whole.c_str(), streamed.c_str());
  std::abort();
}

}  // namespace

std::vector<Seed> Seeds() {
  features::FeatureFile f;
  f.intrinsics = {640, 480, 525.0, 525.0, 319.5, 239.5};
  for (int k = 0; k < 2; ++k) {
    features::Keyframe kf;
    kf.node_id = 3 + k;
    kf.stamp = 10.0 + k;
    kf.frame_index = 5 * k;
    for (int i = 0; i < 2; ++i) {
      kf.keypoints.push_back({10.5f + i, 20.0f, 31.0f, 90.0f, 0.001f, i});
      visual::Descriptor d{};
      d[0] = static_cast<uint8_t>(i + k);
      kf.descriptors.push_back(d);
      kf.valid.push_back(i == 0 ? 1 : 0);
      kf.points.push_back(i == 0 ? Eigen::Vector3f(0.1f, 0.2f, 1.5f) : Eigen::Vector3f::Zero());
    }
    f.keyframes.push_back(kf);
  }
  features::NodeCloud c;
  c.node_id = 3;
  c.stamp = 10.0;
  c.voxel_m = 0.02f;
  c.points = {{0.1f, 0.2f, 1.0f}, {-0.3f, 0.0f, 2.5f}};
  c.colors = {{{1, 2, 3}}, {{200, 100, 50}}};
  return {
      {"seed-features.feat", WithSelector(0, File(features::kKind, features::EncodeFeatures(f)))},
      {"seed-features-newer-minor.feat",
       WithSelector(0, File(features::kKind, NewerMinorPayload(features::EncodeFeatures(f)),
                            features::kMinor + 1))},
      {"seed-cloud.ncl",
       WithSelector(1, File(features::kCloudKind, features::EncodeNodeCloud(c)))}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  using namespace strata::features;
  const Selected in = Select(data, size, 2);
  std::vector<uint8_t> bytes(in.rest.begin(), in.rest.end());
  Guard([&] {
    if (in.selector == 0) {
      std::vector<uint8_t> streamed_bytes;
      const std::string streamed = Streamed(bytes, &streamed_bytes);
      try {
        const std::vector<uint8_t> whole = EncodeFeatures(DecodeFeatures(bytes, "fuzz.feat"));
        if (!streamed.empty() || streamed_bytes != whole) Differ("accepted", streamed);
      } catch (const strata::Error& e) {
        if (streamed != e.what()) Differ(e.what(), streamed.empty() ? "accepted" : streamed);
        throw;
      }
    } else {
      EncodeNodeCloud(DecodeNodeCloud(std::move(bytes), "fuzz.ncl"));
    }
  });
  return 0;
}
