// Acceptance 2 of issue 17: a session of another building (examples/clinic.json) after a ward
// session, over 5 seeds: never aligned, no inter-session constraint accepted, the joint graph
// holds the ward alone (0 false merges).
#include <cstdio>

#include <gtest/gtest.h>

#include "common/manifest.h"
#include "tests/align/align_support.h"

namespace strata::align::test {
namespace {

TEST(AlignOtherWorld, AClinicSessionIsNeverMergedIntoTheWard) {
  const fs::path dir = testing::ScratchDir();
  const fs::path ward = dir / "ward";
  ASSERT_FALSE(
      SimulatedSession(ward, testing::SourceDir() / "examples/ward.json", "", 1, 130).empty());
  const size_t ward_nodes = posegraph::ReadGraphFolder(ward / "optimize").nodes.size();
  int false_merges = 0;
  for (int seed = 1; seed <= 5; ++seed) {
    const fs::path clinic = dir / ("clinic" + std::to_string(seed));
    ASSERT_FALSE(
        SimulatedSession(clinic, testing::SourceDir() / "examples/clinic.json", "", seed, 100)
            .empty());
    const fs::path out = dir / ("joint" + std::to_string(seed));
    const auto r = RunAlign({ward, clinic}, out, "--threads 2");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const Json audit = ReadJsonFile(out / "align.json");
    const Json& b = audit["sessions"][1];
    int accepted = 0, found = 0;
    for (const Json& c : audit["candidates"]) {
      accepted += c["accepted"].get<bool>();
      found += c["found"].get<bool>();
    }
    std::printf("seed %d: aligned %s, %d candidates found a pose, %d accepted: %s\n", seed,
                b["aligned"].get<bool>() ? "yes" : "no", found, accepted,
                b["reason"].get<std::string>().c_str());
    false_merges += b["aligned"].get<bool>();
    EXPECT_FALSE(b["aligned"].get<bool>()) << b.dump(2);
    EXPECT_EQ(accepted, 0);
    EXPECT_FALSE(b.contains("map_from_session"));
    // The joint graph: the ward's nodes only, no inter-session edge.
    const posegraph::Graph joint = posegraph::ReadGraphFolder(out);
    EXPECT_EQ(joint.nodes.size(), ward_nodes);
    for (const auto& n : joint.nodes) EXPECT_LT(n.id, kSessionIdStride);
  }
  std::printf("false merges: %d of 5\n", false_merges);
  EXPECT_EQ(false_merges, 0);
}

}  // namespace
}  // namespace strata::align::test
