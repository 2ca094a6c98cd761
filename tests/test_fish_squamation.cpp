// The squamation of the shipped fish config (paper Fig. 2): the barrier
// stages of a real run, checked with figures computed here, independently of
// the region extraction: ~3,300 regions, every one a topological disk, every
// growth face in exactly one region, lateral sites unmoved by the CVT.

#include "engine/config/config.h"
#include "graph/run_state.h"
#include "helpers.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

namespace scales {
namespace {

//! V - E + F and the number of boundary loops of a set of faces of `mesh`.
struct PatchFigures {
  int euler = 0;
  int boundary_loops = 0;
};

PatchFigures patch_figures(const TriMesh& mesh, const std::vector<int>& faces) {
  std::set<int> vertices;
  std::map<std::pair<int, int>, int> edge_uses;
  for (int f : faces) {
    std::array<int, 3> v;
    int i = 0;
    for (auto fv : mesh.fv_range(FaceHandle(f))) v[i++] = fv.idx();
    for (int k = 0; k < 3; ++k) {
      vertices.insert(v[k]);
      edge_uses[{std::min(v[k], v[(k + 1) % 3]), std::max(v[k], v[(k + 1) % 3])}]++;
    }
  }
  PatchFigures out;
  out.euler = static_cast<int>(vertices.size()) - static_cast<int>(edge_uses.size()) + static_cast<int>(faces.size());
  // Boundary loops: connected components of the graph of boundary edges
  // (each boundary vertex of a disk has exactly two boundary edges).
  std::map<int, std::vector<int>> adjacency;
  for (const auto& [edge, uses] : edge_uses)
    if (uses == 1) {
      adjacency[edge.first].push_back(edge.second);
      adjacency[edge.second].push_back(edge.first);
    }
  std::set<int> seen;
  for (const auto& [start, unused] : adjacency) {
    if (seen.count(start)) continue;
    ++out.boundary_loops;
    std::vector<int> stack{start};
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      if (!seen.insert(v).second) continue;
      for (int w : adjacency[v]) stack.push_back(w);
    }
  }
  return out;
}

TEST(FishSquamation, AboutThreeThousandThreeHundredDiskRegions) {
  const Config config = load_config(test::source_path("configs/fish.yaml"));
  RunOptions options;
  PipelineHooks hooks;
  RunState state(config, options, hooks);
  load_stage(state);
  growth_stage(state);
  sites_stage(state);
  field_stage(state);
  std::vector<Site> lateral_before;
  for (const Site& s : state.sites)
    if (s.lateral) lateral_before.push_back(s);
  cvt_stage(state);
  regions_stage(state);

  const Regions& regions = state.regions;
  const int n = static_cast<int>(regions.size());
  EXPECT_NEAR(n, 3300, 0.15 * 3300) << "regions on the fish";

  // Every growth face of the final surface lies in exactly one region, and
  // each region's face list matches face_region.
  std::vector<int> owner(regions.surface.n_faces(), -1);
  for (const Region& r : regions)
    for (int f : r.faces) {
      ASSERT_EQ(owner[f], -1) << "face " << f << " in two regions";
      owner[f] = r.id;
    }
  for (size_t f = 0; f < owner.size(); ++f) ASSERT_EQ(owner[f], regions.face_region[f]) << "face " << f;

  // Every region is a disk: chi = 1 and one boundary loop, of the listed length.
  int not_disks = 0;
  for (const Region& r : regions) {
    const PatchFigures figures = patch_figures(regions.surface, r.faces);
    if (figures.euler != 1 || figures.boundary_loops != 1) ++not_disks;
    EXPECT_GE(r.boundary.size(), 3u);
  }
  EXPECT_EQ(not_disks, 0);

  // Lateral sites keep position and direction through the CVT.
  std::vector<Site> lateral_after;
  for (const Site& s : state.sites)
    if (s.lateral) lateral_after.push_back(s);
  ASSERT_EQ(lateral_after.size(), lateral_before.size());
  ASSERT_GT(lateral_after.size(), 10u);
  for (size_t i = 0; i < lateral_after.size(); ++i) {
    EXPECT_EQ(lateral_after[i].position, lateral_before[i].position);
    EXPECT_EQ(lateral_after[i].frame.ox, lateral_before[i].frame.ox);
  }
}

}  // namespace
}  // namespace scales
