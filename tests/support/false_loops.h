#pragma once
// Seeded random false loop closures for the back-end tests of issue 9 (the benchmark graphs in
// stages/optimize/false_loops_test.cc, the simulated log's graph in
// tests/reliability/false_loops_sim_test.cc).
#include <numbers>
#include <random>
#include <vector>

#include "formats/posegraph/posegraph.h"

namespace strata::testing {

// `clean` plus `count` switchable loop closures between random node pairs at least 10 nodes
// apart, with random relative poses (within 10 m, any yaw) and the information of a real loop
// closure of the same graph (of a real edge when it has none), so their weight does not give
// them away.
inline posegraph::Graph WithFalseLoops(const posegraph::Graph& clean, int count, unsigned seed) {
  posegraph::Graph g = clean;
  std::mt19937 rng(seed);
  std::vector<size_t> like;
  for (size_t k = 0; k < clean.edges.size(); ++k) {
    if (clean.edges[k].kind == posegraph::EdgeKind::kLoop) like.push_back(k);
  }
  for (size_t k = 0; like.empty() && k < clean.edges.size(); ++k) like.push_back(k);
  std::uniform_int_distribution<size_t> node(0, clean.nodes.size() - 1), pick(0, like.size() - 1);
  std::uniform_real_distribution<double> xy(-10.0, 10.0), yaw(-std::numbers::pi, std::numbers::pi);
  for (int added = 0; added < count;) {
    const size_t a = node(rng), b = node(rng);
    if (a + 10 > b) continue;
    posegraph::Edge e = clean.edges[like[pick(rng)]];
    e.from = clean.nodes[a].id;
    e.to = clean.nodes[b].id;
    e.kind = posegraph::EdgeKind::kLoop;
    e.switchable = true;
    e.measurement2 = {xy(rng), xy(rng), yaw(rng)};
    g.edges.push_back(e);
    ++added;
  }
  return g;
}

}  // namespace strata::testing
