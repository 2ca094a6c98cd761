// The squamation of real runs on the sphere and the bent cylinder (paper
// Fig. 10): the final sites are spaced gamma apart on average, and at
// alpha = 0 most regions are hexagons (six neighbours), as a CVT gives.

#include "engine/config/config.h"
#include "graph/run_state.h"

#include <gtest/gtest.h>

#include <limits>
#include <set>

namespace scales {
namespace {

//! Mean distance from each site to its nearest other site (brute force: a check, not the engine's grid).
double mean_nearest_neighbour(const std::vector<Site>& sites) {
  double sum = 0;
  for (size_t i = 0; i < sites.size(); ++i) {
    double best = std::numeric_limits<double>::max();
    for (size_t j = 0; j < sites.size(); ++j)
      if (i != j) best = std::min(best, (sites[i].position - sites[j].position).norm());
    sum += best;
  }
  return sum / static_cast<double>(sites.size());
}

//! Per region, the regions it shares an edge with, read off the final surface.
std::vector<std::set<int>> region_neighbours(const Regions& regions) {
  std::vector<std::set<int>> out(regions.size());
  const TriMesh& mesh = regions.surface;
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const int a = regions.face_region[mesh.face_handle(mesh.halfedge_handle(e, 0)).idx()];
    const int b = regions.face_region[mesh.face_handle(mesh.halfedge_handle(e, 1)).idx()];
    if (a >= 0 && b >= 0 && a != b) {
      out[a].insert(b);
      out[b].insert(a);
    }
  }
  return out;
}

struct Case {
  const char* name;
  const char* yaml;
  double gamma;
};

class SquamationShapes : public ::testing::TestWithParam<Case> {};

TEST_P(SquamationShapes, SitesAreGammaApartAndRegionsMostlyHexagons) {
  const Case& c = GetParam();
  const Config config = parse_config(c.yaml, ".");
  RunOptions options;
  PipelineHooks hooks;
  RunState state(config, options, hooks);
  run_squamation(state);

  const double mean = mean_nearest_neighbour(state.sites);
  EXPECT_NEAR(mean, c.gamma, 0.10 * c.gamma) << c.name << ": mean nearest-neighbour distance";

  const auto neighbours = region_neighbours(state.regions);
  int interior = 0, hexagons = 0;
  for (const Region& r : state.regions) {
    if (r.site.lateral) continue;  // lateral sites are pinned to the line: not CVT cells
    ++interior;
    hexagons += neighbours[r.id].size() == 6;
  }
  ASSERT_GT(interior, 100);
  EXPECT_GE(hexagons, 0.70 * interior) << c.name << ": " << hexagons << " of " << interior << " have six neighbours";
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, SquamationShapes,
    ::testing::Values(
        Case{"sphere",
             "mesh: builtin:sphere\n"
             "lateral_line: {polyline: [[0, -1, 0], [0.7071, -0.7071, 0], [1, 0, 0], [0.7071, 0.7071, 0], [0, 1, 0]]}\n"
             "scales: {gamma: 0.15}\n",
             0.15},
        Case{"bent_cylinder",
             "mesh: builtin:bent_cylinder\n"
             "lateral_line: {polyline: [[0.0508, 0.5, 0.5059], [0.4448, 0.5, 1.4379], [1.1706, 0.5, 2.1428]]}\n"
             "scales: {gamma: 0.15}\n",
             0.15}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace scales
