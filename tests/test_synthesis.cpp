// The whole per-region chain (paper 4): flatten -> fit -> cut -> stitch ->
// deform, on regions built in code with every built-in proxy.

#include "region_fixtures.h"

#include "engine/core/region_error.h"
#include "engine/proxies/proxy.h"
#include "graph/region_chain.h"
#include "stages/region/prepare_proxy.h"

#include "engine/config/config.h"
#include "engine/mesh/validation.h"
#include "graph/assembler.h"
#include "graph/run_state.h"
#include "helpers.h"

#include <tbb/parallel_for.h>

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <optional>
#include <string>

using namespace scales;
using namespace scales::test;

namespace {

constexpr double kSafety = 0.05;  // the config's default proxies.safety_height

long euler(std::size_t v, const std::vector<Tri>& tris) {
  std::vector<std::pair<int, int>> e;
  for (const Tri& t : tris) {
    for (int k = 0; k < 3; ++k) e.emplace_back(std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3]));
  }
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  return static_cast<long>(v) - static_cast<long>(e.size()) + static_cast<long>(tris.size());
}

struct Chain {
  FlatRegion flat;
  FitResult fit;
  ScaleMesh cut, stitched;
  ScalePatch patch;
};

Chain run_steps(const RegionCase& c, const PreparedProxy& p) {
  Chain ch;
  ch.flat = flatten(c.surface, c.region);
  ch.fit = fit(p, ch.flat);
  ch.cut = cut(p, ch.flat, ch.fit.similarity);
  ch.stitched = stitch(ch.cut, ch.flat, ch.fit.similarity);
  ch.patch = deform(ch.stitched, ch.flat, ch.fit.similarity, p);
  return ch;
}

//! Issue 4's checks on one synthesized patch. `surface_normal` is the exact
//! normal of the smooth surface the region samples.
void expect_scale(const RegionCase& c, const PreparedProxy& p, const Chain& ch,
                  const std::function<Vec3d(const Vec3d&)>& surface_normal) {
  const ScalePatch& s = ch.patch;
  // An oriented 2-manifold with one boundary loop.
  int rejected = 0;
  const TriMesh m = to_trimesh(s.points, s.triangles, rejected);
  EXPECT_EQ(rejected, 0);
  const Topology t = compute_topology(m);
  EXPECT_TRUE(t.manifold);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.boundary_loops, 1);
  // Its Euler characteristic is that of the kept part of the proxy (the
  // stitch ring is an annulus), and the whole raised part is kept.
  EXPECT_EQ(t.euler, euler(ch.cut.points.size(), ch.cut.triangles));
  EXPECT_EQ(t.euler, 1 - 2 * p.genus);
  EXPECT_EQ(s.genus, p.genus);
  // The boundary loop is the region's loop, id for id.
  const std::vector<int> loop = triangle_boundary_from(s.triangles, 0);
  ASSERT_EQ(loop.size(), c.region.boundary.size());
  for (std::size_t i = 0; i < loop.size(); ++i) EXPECT_EQ(s.global_id[loop[i]], c.region.boundary[i]);
  // Ring 1 is the surface's vertices bit for bit; ring 2 within 1e-9 of its mapped points.
  const std::size_t nb = c.region.boundary.size();
  for (std::size_t i = 0; i < nb; ++i) {
    EXPECT_EQ(s.points[i], c.surface.point(VertexHandle(c.region.boundary[i])));
  }
  for (std::size_t i = nb; i < s.points.size(); ++i) EXPECT_EQ(s.global_id[i], -1);
  for (int v : ch.stitched.ring2) {
    const Vec3d& q = ch.stitched.points[v];
    EXPECT_LT((s.points[v] - map_to_surface(ch.flat, ch.fit.similarity.invert(Vec2d(q[0], q[1])))).norm(), 1e-9);
  }
  // No skirt triangle flips against the surface normal at its centroid. A
  // skirt triangle: a face of the stitch ring (both its rings lie on the
  // surface), or a cut face with every corner at most the safety height in
  // the stitched scale and facing up there (its normal within 60 degrees of
  // +z); the feet of lofts and arches below the safety height face sideways
  // or down. Not the step where ring 2 is cut through a foot (a ring-2 corner
  // above z = 0): pinning ring 2 to the surface (paper 4.2) drops it by its
  // height, and the cut triangles there stand up as a wall (on four_prong on
  // the cap, three cut slivers of 1e-7..1e-5 of the proxy's area lean 2
  // degrees past vertical).
  std::vector<char> raised_ring2(ch.stitched.points.size(), 0);
  for (int v : ch.stitched.ring2) raised_ring2[v] = ch.stitched.points[v][2] > 0;
  int skirt = 0;
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    const Tri& f = s.triangles[t];
    const bool ring_face = ch.stitched.source_face[t] < 0;
    bool low = true;
    for (int v : f) low = low && ch.stitched.points[v][2] <= kSafety && !raised_ring2[v];
    const Vec3d& b = ch.stitched.points[f[0]];
    const Vec3d np = (ch.stitched.points[f[1]] - b) % (ch.stitched.points[f[2]] - b);
    if (!ring_face && (!low || !(np[2] > 0.5 * np.norm()))) continue;
    const Vec3d& a = s.points[f[0]];
    const Vec3d n = (s.points[f[1]] - a) % (s.points[f[2]] - a);
    EXPECT_GT(n | surface_normal((a + s.points[f[1]] + s.points[f[2]]) / 3), 0) << "skirt face flips";
    ++skirt;
  }
  EXPECT_GE(skirt, static_cast<int>(nb));  // at least the stitch ring
  // The proxy's per-face UVs reach the patch.
  EXPECT_EQ(s.face_uv.size(), p.face_uv.empty() ? 0u : s.triangles.size());
}

}  // namespace

TEST(Synthesis, EveryBuiltinProxyOnHexagonElongatedAndCap) {
  struct Case {
    const char* name;
    RegionCase rc;
    std::function<Vec3d(const Vec3d&)> normal;
  };
  const auto up = [](const Vec3d&) { return Vec3d(0, 0, 1); };
  const auto radial = [](const Vec3d& x) { return x.normalized(); };
  const std::vector<Case> cases = {{"hexagon", hexagon_case(4, 1.0, Vec3d(0.05, 0.02, 0)), up},
                                   {"elongated", hexagon_case(4, 1.0, Vec3d(0, 0, 0), 1.25), up},
                                   {"cap", cap_case(4, 0.1), radial}};
  for (const std::string& name : builtin_proxy_names()) {
    const PreparedProxy p = prepare_proxy(make_builtin_proxy(name), 1, kSafety);
    for (const Case& c : cases) {
      SCOPED_TRACE(name + " on " + c.name);
      Chain ch;
      try {
        ch = run_steps(c.rc, p);
      } catch (const RegionError& e) {
        ADD_FAILURE() << e.what();
        continue;
      }
      expect_scale(c.rc, p, ch, c.normal);
      // synthesize_region is exactly this chain, and times its steps.
      StepTimes times;
      const ScalePatch s = synthesize_region(c.rc.surface, c.rc.region, p, {}, &times);
      EXPECT_EQ(s.points, ch.patch.points);
      EXPECT_EQ(s.triangles, ch.patch.triangles);
      EXPECT_EQ(s.proxy_id, 1);
      EXPECT_GT(times[RegionStep::flatten], 0);
      EXPECT_GT(times[RegionStep::deform], 0);
      double sum = 0;
      for (RegionStep step : kRegionStepOrder) sum += times[step];
      EXPECT_NEAR(times.total(), sum, 1e-15);
    }
  }
}

TEST(Synthesis, FoldedProjectionGoesThroughTheFallback) {
  // Polar angle up to 2.2 rad: past the equator the projection folds.
  const RegionCase c = cap_case(11, 0.2);
  const PreparedProxy p = prepare_proxy(make_builtin_proxy("plate"), 0, kSafety);
  const Chain ch = run_steps(c, p);
  EXPECT_TRUE(ch.flat.used_fallback);
  int rejected = 0;
  const Topology t = compute_topology(to_trimesh(ch.patch.points, ch.patch.triangles, rejected));
  EXPECT_EQ(rejected, 0);
  EXPECT_TRUE(t.manifold);
  EXPECT_EQ(t.boundary_loops, 1);
  for (std::size_t i = 0; i < c.region.boundary.size(); ++i) {
    EXPECT_EQ(ch.patch.points[i], c.surface.point(VertexHandle(c.region.boundary[i])));
  }
}

TEST(Synthesis, ImpossibleFitFailsWithAClearReason) {
  // A rhombus 40 times longer than wide cannot enclose a round raised part
  // without leaving the proxy.
  const RegionCase c = diamond_case(0.05, 2.0, 8);
  const PreparedProxy p = prepare_proxy(make_builtin_proxy("plate"), 0, kSafety);
  StepTimes times;
  try {
    synthesize_region(c.surface, c.region, p, {}, &times);
    FAIL() << "a sliver region was synthesised";
  } catch (const RegionError& e) {
    EXPECT_EQ(e.stage(), "fit");
    EXPECT_EQ(e.region_id(), c.region.id);
    EXPECT_NE(e.reason().find("leaves the proxy's footprint"), std::string::npos) << e.reason();
    const RegionFailure f = e.to_failure();
    EXPECT_EQ(f.stage, "fit");
    EXPECT_EQ(f.reason, e.reason());
  }
  EXPECT_GT(times[RegionStep::flatten], 0);
  EXPECT_EQ(times[RegionStep::cut], 0);
}

// The whole chain on every region of a real squamation of a convex shape: the
// built-in unit sphere of configs/example_sphere.yaml (gamma 0.2, plate), its
// regions from the barrier stages, each region's scale assembled into one
// mesh. Issue 5: no self-intersection on convex shapes with `plate`.
TEST(Synthesis, SphereSquamationIsFreeOfSelfIntersections) {
  const Config config = load_config(source_path("configs/example_sphere.yaml"), {"max_failed_fraction=1"});
  RunOptions options;
  options.progress = false;
  const PipelineHooks hooks;
  RunState state(config, options, hooks);
  run_squamation(state);
  const Regions& regions = state.regions;
  const int n = static_cast<int>(regions.size());
  ASSERT_GT(n, 250);

  // The chain as the flow graph runs it (the config's fit and stitch figures).
  FitParams fit_params;
  fit_params.iterations = config.proxies.fit_iterations;
  StitchParams stitch_params;
  stitch_params.shrink = config.proxies.stitch_shrink;
  std::vector<std::optional<Chain>> chains(n);
  std::vector<std::string> failures(n);
  tbb::parallel_for(0, n, [&](int r) {
    const Region& region = regions[r];
    const PreparedProxy& proxy = state.proxies[static_cast<int>(region.proxy)];
    try {
      Chain ch;
      ch.flat = flatten(regions.surface, region);
      ch.fit = fit(proxy, ch.flat, fit_params);
      ch.cut = cut(proxy, ch.flat, ch.fit.similarity);
      ch.stitched = stitch(ch.cut, ch.flat, ch.fit.similarity, stitch_params);
      ch.patch = deform(ch.stitched, ch.flat, ch.fit.similarity, proxy);
      chains[r] = std::move(ch);
    } catch (const RegionError& e) {
      failures[r] = e.what();
    }
  });

  MeshAssembler assembler(regions);
  int failed = 0;
  for (int r = 0; r < n; ++r) {
    if (!chains[r]) {
      ++failed;
      assembler.add_failure(RegionFailure{r, "chain", failures[r]});
      continue;
    }
    SCOPED_TRACE("region " + std::to_string(r));
    const Chain& ch = *chains[r];
    const ScalePatch& s = ch.patch;
    // Per scale: a disk whose boundary is the region's loop id for id, ring 1
    // the surface vertices bit for bit, ring 2 on the surface.
    int rejected = 0;
    const Topology t = compute_topology(to_trimesh(s.points, s.triangles, rejected));
    EXPECT_EQ(rejected, 0);
    EXPECT_TRUE(t.manifold);
    EXPECT_EQ(t.boundary_loops, 1);
    EXPECT_EQ(t.euler, 1);
    const std::vector<int>& loop = regions[r].boundary;
    const std::vector<int> patch_loop = triangle_boundary_from(s.triangles, 0);
    ASSERT_EQ(patch_loop.size(), loop.size());
    for (std::size_t i = 0; i < loop.size(); ++i) {
      EXPECT_EQ(s.global_id[patch_loop[i]], loop[i]);
      EXPECT_EQ(s.points[i], regions.surface.point(VertexHandle(loop[i])));
    }
    double ring2_error = 0;
    for (int v : ch.stitched.ring2) {
      const Vec3d& q = ch.stitched.points[v];
      ring2_error = std::max(ring2_error, (s.points[v] - map_to_surface(ch.flat, ch.fit.similarity.invert(Vec2d(q[0], q[1])))).norm());
    }
    EXPECT_LT(ring2_error, 1e-9);
    // The stitch ring lies on the sphere and faces out of it; the skirt hugs
    // the sphere (within 1 % of the radius) and the raised part stands out of
    // it by at least half its scaled height.
    double top = 0, low = 0, height = 0;
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      top = std::max(top, s.points[i].norm() - 1);
      low = std::min(low, s.points[i].norm() - 1);
      height = std::max(height, ch.stitched.points[i][2] / ch.fit.similarity.scale);
    }
    EXPECT_GT(low, -0.01);
    EXPECT_GT(top, 0.5 * height);
    for (std::size_t f = 0; f < s.triangles.size(); ++f) {
      if (ch.stitched.source_face[f] >= 0) continue;
      const Tri& tri = s.triangles[f];
      const Vec3d& a = s.points[tri[0]];
      const Vec3d normal = (s.points[tri[1]] - a) % (s.points[tri[2]] - a);
      EXPECT_GT(normal | (a + s.points[tri[1]] + s.points[tri[2]]), 0) << "ring face " << f << " faces into the sphere";
    }
    assembler.add(s);
  }
  EXPECT_LE(failed, n / 100) << "regions that could not be synthesised";

  // The assembled sphere: closed, one 2-manifold component of Euler
  // characteristic 2, and no two faces intersect.
  const AssembledMesh out = assembler.assemble();
  EXPECT_EQ(out.scales_placed, n - failed);
  const MeshValidation v = validate_mesh(out.mesh);
  EXPECT_TRUE(v.closed);
  EXPECT_TRUE(v.manifold);
  EXPECT_EQ(v.components, 1);
  EXPECT_EQ(v.euler, 2);
  EXPECT_EQ(v.self_intersections, 0);
  // The run's flat-array validation of the same weld gives CGAL's figures.
  const WeldedMesh welded = assembler.weld();
  EXPECT_EQ(welded.mesh.points.size(), out.mesh.n_vertices());
  EXPECT_EQ(welded.mesh.triangles.size(), out.mesh.n_faces());
  const MeshValidation flat = validate_mesh_arrays(welded.mesh);
  EXPECT_EQ(flat.closed, v.closed);
  EXPECT_EQ(flat.manifold, v.manifold);
  EXPECT_EQ(flat.components, v.components);
  EXPECT_EQ(flat.euler, v.euler);
  EXPECT_EQ(flat.boundary_edges, v.boundary_edges);
  EXPECT_EQ(flat.self_intersections, v.self_intersections);
}
