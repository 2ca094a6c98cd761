//! The stitch of paper 4.1 (Fig. 9 bottom right): the scale's outer boundary
//! is exactly the region's loop, the ring is CCW everywhere and keeps the
//! Euler characteristic of the cut.

#include "engine/proxy.h"
#include "stages/region/cut.h"
#include "stages/region/fit.h"
#include "stages/region/prepare_proxy.h"
#include "stages/region/region_error.h"
#include "stages/region/stitch.h"

#include "cut_fixtures.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

namespace scales {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using test::xy_of;

bool exactly_ccw(const ScaleMesh& m, const Tri& t) {
  auto p = [&](int v) { return K::Point_2(m.points[v][0], m.points[v][1]); };
  return CGAL::orientation(p(t[0]), p(t[1]), p(t[2])) == CGAL::LEFT_TURN;
}

std::vector<Vec2d> regular_polygon(int n, double radius, double phase = 0) {
  std::vector<Vec2d> p;
  for (int i = 0; i < n; ++i) {
    const double a = phase + 2 * std::numbers::pi * i / n;
    p.emplace_back(radius * std::cos(a), radius * std::sin(a));
  }
  return p;
}

//! Cuts, stitches and checks everything the stitched scale must be.
void stitch_and_check(const std::vector<Vec2d>& uv, const Similarity2& fit, bool handle = false,
                      const StitchParams& params = {}) {
  const PreparedProxy proxy = test::grid_proxy(handle);
  const FlatRegion region = test::polygon_region(uv);
  const ScaleMesh c = cut(proxy, region, fit, {});
  const ScaleMesh s = stitch(c, region, fit, params);
  const int n = static_cast<int>(region.boundary.size());
  const int m = static_cast<int>(c.boundary.size());

  // Ring 1 is the region's loop, id for id, at the fitted positions.
  ASSERT_EQ(s.boundary.size(), static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(s.boundary[i], i);
    EXPECT_EQ(s.boundary_region_index[i], i);
    const Vec2d q = fit.apply(region.uv[region.boundary[i]]);
    EXPECT_EQ(s.points[i], Vec3d(q[0], q[1], 0));
  }
  // The cut follows, shrunk about the site's image in xy only; ring 2 is its boundary.
  ASSERT_EQ(s.points.size(), c.points.size() + n);
  const Vec2d centre = fit.apply(Vec2d(0, 0));
  for (std::size_t v = 0; v < c.points.size(); ++v) {
    const Vec3d& p = c.points[v];
    const Vec3d& q = s.points[n + v];
    EXPECT_DOUBLE_EQ(q[0], centre[0] + params.shrink * (p[0] - centre[0]));
    EXPECT_DOUBLE_EQ(q[1], centre[1] + params.shrink * (p[1] - centre[1]));
    EXPECT_EQ(q[2], p[2]);
  }
  ASSERT_EQ(s.ring2.size(), c.boundary.size());
  for (int j = 0; j < m; ++j) EXPECT_EQ(s.ring2[j], c.boundary[j] + n);

  // One ring face per ring-1 and per ring-2 edge; cut faces unchanged.
  ASSERT_EQ(s.triangles.size(), c.triangles.size() + n + m);
  ASSERT_EQ(s.face_uv.size(), s.triangles.size());
  for (std::size_t f = 0; f < s.triangles.size(); ++f) {
    if (f < c.triangles.size()) {
      EXPECT_EQ(s.source_face[f], c.source_face[f]);
      EXPECT_EQ(s.triangles[f], (Tri{c.triangles[f][0] + n, c.triangles[f][1] + n, c.triangles[f][2] + n}));
    } else {
      EXPECT_EQ(s.source_face[f], -1);
    }
  }
  // Every ring triangle CCW with positive area (exact), and the cut's too on a height field.
  for (std::size_t f = handle ? c.triangles.size() : 0; f < s.triangles.size(); ++f) {
    EXPECT_TRUE(exactly_ccw(s, s.triangles[f])) << "face " << f;
  }
  // Each ring-1 vertex is joined to its own copy on ring 2.
  for (std::size_t j = 0; j < c.boundary.size(); ++j) {
    const int i = c.boundary_region_index[j];
    if (i < 0) continue;
    const int copy = c.boundary[j] + n;
    bool joined = false;
    for (std::size_t f = c.triangles.size(); f < s.triangles.size() && !joined; ++f) {
      const Tri& t = s.triangles[f];
      joined = (t[0] == i || t[1] == i || t[2] == i) && (t[0] == copy || t[1] == copy || t[2] == copy);
    }
    EXPECT_TRUE(joined) << "region vertex " << i << " is not joined to its cut copy";
  }

  const test::Figures fc = test::check_oriented_disk_like(c);
  const test::Figures fs = test::check_oriented_disk_like(s);
  EXPECT_EQ(fs.euler, fc.euler);
  EXPECT_EQ(fs.euler, handle ? -1 : 1);
  test::expect_no_duplicate_points(s);
}

TEST(Stitch, Hexagon) { stitch_and_check(regular_polygon(6, 1.0), Similarity2{1.3, Vec2d(0.03, -0.02)}); }

TEST(Stitch, DiamondAlphaPositive) {
  stitch_and_check({{0, -1.8}, {1.0, 0}, {0, 1.8}, {-1.0, 0}}, Similarity2{0.95, Vec2d(0.01, 0.015)});
}

TEST(Stitch, NonConvexStarAndOtherShrink) {
  std::vector<Vec2d> uv;
  for (int i = 0; i < 12; ++i) {
    const double a = 2 * std::numbers::pi * i / 12, r = i % 2 ? 0.95 : 1.6;
    uv.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  stitch_and_check(uv, Similarity2{1.0, Vec2d(0.0123, -0.0071)});
  StitchParams tight;
  tight.shrink = 0.999;
  stitch_and_check(uv, Similarity2{1.0, Vec2d(0.0123, -0.0071)}, false, tight);
}

TEST(Stitch, DegeneratePlacements) {
  // On proxy vertices and along proxy edges; on proxy edges; nearly parallel crossings.
  stitch_and_check({{-1, -0.5}, {-0.5, -1}, {0.5, -1}, {1, -0.5}, {1, 0.5}, {0.5, 1}, {-0.5, 1}, {-1, 0.5}},
                   Similarity2{});
  stitch_and_check({{-1.125, 0}, {-0.5, -1.125}, {0.625, -0.875}, {1.125, 0.125}, {0.5, 1.125}, {-0.875, 0.875}},
                   Similarity2{});
  stitch_and_check({{-1.3, -1 - 0.7e-12}, {1.1, -1 + 1.7e-12}, {1.3, 1.2}, {-1.2, 1.3}}, Similarity2{});
  stitch_and_check({{0.5, -1 + 1e-12}, {1.75, 0.25 - 1e-12}, {0.2, 1.5}, {-1.4, 0.6}, {-1.2, -1.1}},
                   Similarity2{});
}

TEST(Stitch, GenusOneProxyKeepsItsHandle) {
  stitch_and_check(regular_polygon(6, 1.0), Similarity2{1.3, Vec2d(0.03, -0.02)}, true);
}

TEST(Stitch, SplitVerticesGoToTheCloserRegionVertex) {
  // A square along grid lines: each side is split at 5 proxy vertices, the
  // first half fanned to its start, the second to its end.
  const std::vector<Vec2d> uv = {{-0.75, -0.75}, {0.75, -0.75}, {0.75, 0.75}, {-0.75, 0.75}};
  const PreparedProxy proxy = test::grid_proxy();
  const FlatRegion region = test::polygon_region(uv);
  const ScaleMesh c = cut(proxy, region, Similarity2{}, {});
  ASSERT_EQ(c.boundary.size(), 4u * 6);
  const ScaleMesh s = stitch(c, region, Similarity2{}, {});
  const int n = 4;
  for (std::size_t f = c.triangles.size(); f < s.triangles.size(); ++f) {
    const Tri& t = s.triangles[f];
    int outer = -1, inner_count = 0;
    for (const int v : t) {
      if (v < n) outer = v; else ++inner_count;
    }
    if (inner_count != 2) continue;  // the triangle on a ring-1 edge
    for (const int v : t) {
      if (v < n) continue;
      const Vec2d p = xy_of(s.points[v]);
      // Closer (or as close) to its own outer vertex than to any other region vertex.
      for (int i = 0; i < n; ++i) {
        EXPECT_LE((p - xy_of(s.points[outer])).norm(), (p - xy_of(s.points[i])).norm() + 1e-12) << "face " << f;
      }
    }
  }
}

TEST(Stitch, BuiltinProxies) {
  // Every built-in proxy through prepare_proxy, fit, cut and stitch: the outer
  // boundary is the region's loop, the ring is CCW, chi is the cut's (1 - 2 genus).
  const std::vector<std::vector<Vec2d>> shapes = {regular_polygon(6, 1.0), regular_polygon(17, 1.0, 0.05)};
  for (const std::string& name : builtin_proxy_names()) {
    const PreparedProxy proxy = prepare_proxy(make_builtin_proxy(name), 0, 0.05);
    for (std::size_t k = 0; k < shapes.size(); ++k) {
      SCOPED_TRACE(name + ", shape " + std::to_string(k));
      const FlatRegion region = test::polygon_region(shapes[k]);
      const Similarity2 sim = fit(proxy, region).similarity;
      const ScaleMesh c = cut(proxy, region, sim, {});
      const ScaleMesh s = stitch(c, region, sim, {});
      const int n = static_cast<int>(shapes[k].size());
      ASSERT_EQ(s.boundary.size(), static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i) EXPECT_EQ(s.boundary[i], i);
      for (std::size_t f = c.triangles.size(); f < s.triangles.size(); ++f) {
        EXPECT_TRUE(exactly_ccw(s, s.triangles[f])) << "ring face " << f;
      }
      const test::Figures fs = test::check_oriented_disk_like(s);
      EXPECT_EQ(fs.euler, 1 - 2 * proxy.genus);
      ASSERT_EQ(s.face_uv.size(), s.triangles.size());
    }
  }
}

void expect_stitch_failure(const ScaleMesh& c, const FlatRegion& region, const Similarity2& fit,
                           const std::string& reason_part, const StitchParams& params = {}) {
  try {
    (void)stitch(c, region, fit, params);
    ADD_FAILURE() << "expected a RegionError mentioning '" << reason_part << "'";
  } catch (const RegionError& e) {
    EXPECT_EQ(e.stage(), "stitch");
    EXPECT_EQ(e.region_id(), region.region_id);
    EXPECT_NE(e.reason().find(reason_part), std::string::npos) << e.reason();
  }
}

TEST(Stitch, Failures) {
  const PreparedProxy proxy = test::grid_proxy();
  // Not star-shaped about the site: the hook edge (0.8, 1) -> (1, 0.7) faces away from it.
  const FlatRegion hook = test::polygon_region(
      {{-1.5, -1.5}, {1.5, -1.5}, {1.5, 1.0}, {0.8, 1.0}, {1.0, 0.7}, {0.7, 0.7}, {0.6, 1.5}, {-1.5, 1.5}});
  const ScaleMesh hook_cut = cut(proxy, hook, Similarity2{}, {});
  expect_stitch_failure(hook_cut, hook, Similarity2{}, "folds");

  const FlatRegion hex = test::polygon_region(regular_polygon(6, 1.2));
  const ScaleMesh good = cut(proxy, hex, Similarity2{}, {});
  StitchParams bad_shrink;
  bad_shrink.shrink = 1.0;
  expect_stitch_failure(good, hex, Similarity2{}, "shrink", bad_shrink);

  ScaleMesh swapped = good;  // two region vertices out of order
  int a = -1, b = -1;
  for (std::size_t j = 0; j < swapped.boundary_region_index.size(); ++j) {
    if (swapped.boundary_region_index[j] == 1) a = static_cast<int>(j);
    if (swapped.boundary_region_index[j] == 2) b = static_cast<int>(j);
  }
  ASSERT_TRUE(a >= 0 && b >= 0);
  std::swap(swapped.boundary_region_index[a], swapped.boundary_region_index[b]);
  expect_stitch_failure(swapped, hex, Similarity2{}, "out of order");

  ScaleMesh missing = good;
  for (int& i : missing.boundary_region_index) {
    if (i == 3) i = -1;
  }
  expect_stitch_failure(missing, hex, Similarity2{}, "region boundary vertex 3 is not on the cut boundary");
}

}  // namespace
}  // namespace scales
