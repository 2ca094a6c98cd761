//! The stitch of paper 4.1 (Fig. 9 bottom right): the scale's outer boundary
//! is exactly the region's loop, the ring is CCW everywhere and keeps the
//! Euler characteristic of the cut.

#include "engine/config/config.h"
#include "engine/core/geometry2d.h"
#include "engine/core/region_error.h"
#include "engine/proxies/proxy.h"
#include "graph/region_chain.h"
#include "graph/run_state.h"
#include "stages/region/cut.h"
#include "stages/region/fit.h"
#include "stages/region/flatten.h"
#include "stages/region/prepare_proxy.h"
#include "stages/region/stitch.h"

#include "cut_fixtures.h"
#include "helpers.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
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

//! Per cut point: its distance in edges from the cut boundary (-1: not connected to it).
std::vector<int> edge_depth(const ScaleMesh& c) {
  std::vector<std::vector<int>> adj(c.points.size());
  for (const Tri& t : c.triangles) {
    for (int k = 0; k < 3; ++k) adj[t[k]].push_back(t[(k + 1) % 3]), adj[t[(k + 1) % 3]].push_back(t[k]);
  }
  std::vector<int> depth(c.points.size(), -1), queue(c.boundary.begin(), c.boundary.end());
  for (const int v : c.boundary) depth[v] = 0;
  for (std::size_t q = 0; q < queue.size(); ++q) {
    for (const int u : adj[queue[q]]) {
      if (depth[u] < 0) depth[u] = depth[queue[q]] + 1, queue.push_back(u);
    }
  }
  return depth;
}

//! The distance of q from the polygon b.
double distance_to(const std::vector<Vec2d>& b, const Vec2d& q) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < b.size(); ++k) {
    const Vec2d a = b[k], e = b[(k + 1) % b.size()] - b[k];
    const double t = std::clamp(((q - a) | e) / e.sqrnorm(), 0.0, 1.0);
    d = std::min(d, (q - (a + t * e)).norm());
  }
  return d;
}

//! The strip's width at region vertex i: the distance of its copy on ring 2
//! from the region polygon B (from its nearest edge, not only its own two).
double strip_width_at(const ScaleMesh& c, const ScaleMesh& s, const std::vector<Vec2d>& b, int i) {
  const int n = static_cast<int>(b.size());
  int copy = -1;
  for (std::size_t j = 0; j < c.boundary.size(); ++j) {
    if (c.boundary_region_index[j] == i) copy = c.boundary[j] + n;
  }
  return distance_to(b, xy_of(s.points[copy]));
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
  // The cut follows: ring 2, its boundary, moved inward, and the band of cut
  // vertices within band_rings edges of it relaxed; all in xy only and
  // strictly into B; the points beyond the band as they are.
  ASSERT_EQ(s.points.size(), c.points.size() + n);
  ASSERT_EQ(s.ring2.size(), c.boundary.size());
  for (int j = 0; j < m; ++j) EXPECT_EQ(s.ring2[j], c.boundary[j] + n);
  const std::vector<Vec2d> b = test::fitted_polygon(region, fit);
  const std::vector<int> depth = edge_depth(c);
  double radius = 0;
  for (const Vec2d& q : b) radius += (q - fit.apply(Vec2d(0, 0))).norm();
  const double reach = params.band_width * (1 - params.shrink) * radius / static_cast<double>(b.size());
  for (std::size_t v = 0; v < c.points.size(); ++v) {
    const Vec3d& p = c.points[v];
    const Vec3d& q = s.points[n + v];
    EXPECT_EQ(q[2], p[2]);
    if (depth[v] < 0 || (depth[v] > params.band_rings && distance_to(b, xy_of(p)) >= reach)) {
      EXPECT_EQ(q, p) << "cut point " << v << " beyond the band moved";
      continue;
    }
    if (depth[v] == 0) {
      EXPECT_GT((xy_of(q) - xy_of(p)).norm(), 0) << "cut-boundary point " << v;
    }
    EXPECT_TRUE(test::strictly_inside(b, xy_of(q))) << "cut point " << v;
  }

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

//! The smallest angle (degrees, xy) of triangle (a, b, c), or -1 when it is
//! not CCW (exact).
double strip_face_angle(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  ScaleMesh m;
  m.points = {a, b, c};
  if (!exactly_ccw(m, Tri{0, 1, 2})) return -1;
  return test::smallest_angle_xy(m, Tri{0, 1, 2});
}

TEST(Stitch, EachRegionEdgesStripTakesItsBestSplit) {
  // Between region vertices i and i + 1 the strip fans the cut-boundary
  // entries before a split to b_i and those after it to b_{i+1}, and joins
  // the ring-1 edge to the split: of the splits whose faces are all CCW, the
  // one with the largest smallest angle (the paper's "closer region vertex"
  // leaves slivers where ring 2 is dense). Checked by trying every split, on
  // cuts with the walk's dense boundaries (no band re-meshing) and without,
  // before the smoothing moves ring 2.
  StitchParams unsmoothed;
  unsmoothed.smooth_below_degrees = 0;
  CutParams walk_only;
  walk_only.band_angle_degrees = 0;
  const std::vector<Vec2d> hook = {{-1.5, -1.5}, {1.5, -1.5}, {1.5, 1.0}, {0.8, 1.0},
                                   {1.0, 0.7},   {0.7, 0.7},  {0.6, 1.5}, {-1.5, 1.5}};
  const PreparedProxy proxy = test::grid_proxy();
  for (const CutParams& cp : {walk_only, CutParams{}}) {
    for (const std::vector<Vec2d>& uv : {regular_polygon(6, 1.0), regular_polygon(17, 1.4, 0.05), hook}) {
      SCOPED_TRACE(std::to_string(uv.size()) + " vertices, band " + std::to_string(cp.band_angle_degrees));
      const FlatRegion region = test::polygon_region(uv);
      const ScaleMesh c = cut(proxy, region, Similarity2{}, cp);
      const ScaleMesh s = stitch(c, region, Similarity2{}, unsmoothed);
      const int n = static_cast<int>(uv.size()), m = static_cast<int>(c.boundary.size());
      int j0 = 0;
      while (c.boundary_region_index[j0] != 0) ++j0;
      std::size_t f = c.triangles.size();  // the ring faces, region edge by region edge
      for (int i = 0; i < n; ++i) {
        int j1 = j0 + 1;
        while (c.boundary_region_index[j1 % m] < 0) ++j1;
        auto inner = [&](int j) { return s.points[c.boundary[j % m] + n]; };
        const Vec3d &bi = s.points[i], &bi1 = s.points[(i + 1) % n];
        double best = -1;
        for (int split = j0; split <= j1; ++split) {
          double worst = strip_face_angle(bi, bi1, inner(split));
          for (int j = j0; j < j1 && worst >= 0; ++j) {
            const double a = strip_face_angle(inner(j + 1), inner(j), j < split ? bi : bi1);
            worst = a < 0 ? -1 : std::min(worst, a);
          }
          best = std::max(best, worst);
        }
        double got = 180;
        for (int k = 0; k <= j1 - j0; ++k, ++f) {
          const Tri& t = s.triangles[f];
          got = std::min(got, strip_face_angle(s.points[t[0]], s.points[t[1]], s.points[t[2]]));
        }
        EXPECT_NEAR(got, best, 1e-9) << "region edge " << i;
        j0 = j1;
      }
      EXPECT_EQ(f, s.triangles.size());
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

TEST(Stitch, HookShapedBoundaryThatIsNotStarShaped) {
  // The hook edge (0.8, 1) -> (1, 0.7) faces away from the site at the origin:
  // scaling the cut about the site folds the ring there; the inset does not.
  const std::vector<Vec2d> hook = {{-1.5, -1.5}, {1.5, -1.5}, {1.5, 1.0}, {0.8, 1.0},
                                   {1.0, 0.7},   {0.7, 0.7},  {0.6, 1.5}, {-1.5, 1.5}};
  EXPECT_LT(test::cross2(hook[4] - hook[3], Vec2d(0, 0) - hook[3]), 0) << "the site is behind edge 3";
  stitch_and_check(hook, Similarity2{});
  stitch_and_check(hook, Similarity2{1.1, Vec2d(0.01, -0.02)});
}

TEST(Stitch, NarrowZigZagBoundary) {
  // A comb above the proxy's raised part (which ends at 0.5): 5 teeth 0.1 wide
  // at the top, slots 0.15 wide at the bottom, convex and reflex corners next
  // to each other, far from star-shaped about the site.
  std::vector<Vec2d> comb = {{-1.0, -1.0}, {1.0, -1.0}};
  for (int k = 4; k >= 0; --k) {
    const double x = -1.0 + 0.4 * k + 0.1;
    comb.push_back({x + 0.25, 1.4});
    comb.push_back({x + 0.15, 1.4});
    comb.push_back({x + 0.15, 0.6});
    comb.push_back({x, 0.6});
  }
  comb.pop_back();
  comb.pop_back();
  comb.push_back({-1.0, 1.4});
  stitch_and_check(comb, Similarity2{1.0, Vec2d(0.013, 0.007)});
}

TEST(Stitch, Failures) {
  const PreparedProxy proxy = test::grid_proxy();
  const FlatRegion hex = test::polygon_region(regular_polygon(6, 1.2));
  const ScaleMesh good = cut(proxy, hex, Similarity2{}, {});
  StitchParams bad_shrink;
  bad_shrink.shrink = 1.0;
  expect_stitch_failure(good, hex, Similarity2{}, "shrink", bad_shrink);
  StitchParams bad_fraction;
  bad_fraction.feature_fraction = 0.5;
  expect_stitch_failure(good, hex, Similarity2{}, "feature fraction", bad_fraction);

  // A cut that is no flat skirt at its boundary (every triangle clockwise): nothing to move inward.
  ScaleMesh flipped = good;
  for (Tri& t : flipped.triangles) std::swap(t[1], t[2]);
  expect_stitch_failure(flipped, hex, Similarity2{}, "is on no counter-clockwise cut triangle");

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

TEST(Stitch, InputFailures) {
  // The cut of a hexagon stitched to regions or boundary maps it does not fit.
  const PreparedProxy proxy = test::grid_proxy();
  const std::vector<Vec2d> hex_uv = regular_polygon(6, 1.2);
  const FlatRegion hex = test::polygon_region(hex_uv);
  const ScaleMesh good = cut(proxy, hex, Similarity2{}, {});
  StitchParams zero_shrink;
  zero_shrink.shrink = 0.0;
  expect_stitch_failure(good, hex, Similarity2{}, "shrink", zero_shrink);

  ScaleMesh short_map = good;  // one boundary_region_index entry short
  short_map.boundary_region_index.pop_back();
  expect_stitch_failure(short_map, hex, Similarity2{}, "does not match the region's boundary");
  expect_stitch_failure(good, test::polygon_region({{0, 0}, {1, 0}}), Similarity2{},
                        "does not match the region's boundary");

  ScaleMesh out_of_range = good, twice = good;
  for (std::size_t j = 0; j < good.boundary_region_index.size(); ++j) {
    if (good.boundary_region_index[j] == 2) out_of_range.boundary_region_index[j] = 6;
    if (good.boundary_region_index[j] == 3) twice.boundary_region_index[j] = 1;
  }
  expect_stitch_failure(out_of_range, hex, Similarity2{}, "twice or out of range");
  expect_stitch_failure(twice, hex, Similarity2{}, "twice or out of range");

  // Ring 1 from another polygon with as many vertices: two of them coincide;
  // one turns back along its edge (exactly antiparallel edges at vertex 4).
  std::vector<Vec2d> coincide = hex_uv;
  coincide[2] = coincide[1];
  expect_stitch_failure(good, test::polygon_region(coincide), Similarity2{},
                        "region boundary vertices 1 and 2 coincide");
  const std::vector<Vec2d> spike = {{1, 0}, {0.5, 1}, {-0.5, 1}, {-1, 0}, {0.5, 0}, {0, 0}};
  expect_stitch_failure(good, test::polygon_region(spike), Similarity2{},
                        "folds back on itself at boundary vertex 4");
}

//! The copy of region vertex i on ring 2 (an index into s.points).
int copy_of(const ScaleMesh& c, int n, int i) {
  for (std::size_t j = 0; j < c.boundary.size(); ++j) {
    if (c.boundary_region_index[j] == i) return c.boundary[j] + n;
  }
  return -1;
}

TEST(Stitch, TheInsetIsTheFullWidthWhereThereIsRoom) {
  // Convex polygons far wider than the inset: every copy lies (1 - shrink) R
  // from the lines of both region edges at its vertex (the mitre point), and
  // every split between two copies on the segment joining them, at its
  // fraction of the region edge: ring 2 as placed, before the smoothing
  // widens the strip along the long edges, whose ring faces are thin.
  const PreparedProxy proxy = test::grid_proxy();
  const std::vector<std::pair<std::vector<Vec2d>, Similarity2>> cases = {
      {regular_polygon(6, 1.0), Similarity2{1.3, Vec2d(0.03, -0.02)}},
      {regular_polygon(17, 1.4, 0.05), Similarity2{}},
      {{{-0.75, -0.75}, {0.75, -0.75}, {0.75, 0.75}, {-0.75, 0.75}}, Similarity2{}}};
  for (StitchParams params : {StitchParams{}, StitchParams{0.9}}) {
    params.smooth_below_degrees = 0;
    for (std::size_t k = 0; k < cases.size(); ++k) {
      SCOPED_TRACE("case " + std::to_string(k) + ", shrink " + std::to_string(params.shrink));
      const FlatRegion region = test::polygon_region(cases[k].first);
      const Similarity2& sim = cases[k].second;
      const ScaleMesh c = cut(proxy, region, sim, {});
      const ScaleMesh s = stitch(c, region, sim, params);
      const std::vector<Vec2d> b = test::fitted_polygon(region, sim);
      const int n = static_cast<int>(b.size()), m = static_cast<int>(c.boundary.size());
      double radius = 0;
      for (const Vec2d& q : b) radius += (q - sim.apply(Vec2d(0, 0))).norm();
      radius /= n;
      const double inset = (1 - params.shrink) * radius;
      // Signed distance of q from the line of region edge i, positive inside.
      auto height = [&](int i, const Vec2d& q) {
        const Vec2d e = b[(i + 1) % n] - b[i];
        return cross2(e, q - b[i]) / e.norm();
      };
      for (int i = 0; i < n; ++i) {
        const Vec2d w = xy_of(s.points[copy_of(c, n, i)]);
        EXPECT_NEAR(height((i + n - 1) % n, w), inset, 1e-12 * radius) << "copy of region vertex " << i;
        EXPECT_NEAR(height(i, w), inset, 1e-12 * radius) << "copy of region vertex " << i;
      }
      for (int j = 0, i = -1; j < m; ++j) {
        const int r = c.boundary_region_index[j];
        if (r >= 0) i = r;
        if (r >= 0 || i < 0) continue;  // a copy, or a split before the first copy (none: entry 0 is one)
        const Vec2d e = b[(i + 1) % n] - b[i];
        const double u = ((xy_of(c.points[c.boundary[j]]) - b[i]) | (e / e.norm())) / e.norm();
        const Vec2d w0 = xy_of(s.points[copy_of(c, n, i)]), w1 = xy_of(s.points[copy_of(c, n, (i + 1) % n)]);
        const Vec2d expected = w0 + u * (w1 - w0);
        EXPECT_NEAR((xy_of(s.points[c.boundary[j] + n]) - expected).norm(), 0, 1e-12 * radius) << "split " << j;
      }
    }
  }
}

TEST(Stitch, EveryRingEdgeHasOneRingFace) {
  // The strip: one ring face on each ring-1 edge (i, i + 1) and one on each
  // ring-2 edge, reversed; each joins its edge to a vertex of the other ring.
  const PreparedProxy proxy = test::grid_proxy();
  const std::vector<Vec2d> hook = {{-1.5, -1.5}, {1.5, -1.5}, {1.5, 1.0}, {0.8, 1.0},
                                   {1.0, 0.7},   {0.7, 0.7},  {0.6, 1.5}, {-1.5, 1.5}};
  for (const std::vector<Vec2d>& uv : {regular_polygon(6, 1.0), hook}) {
    const FlatRegion region = test::polygon_region(uv);
    const ScaleMesh c = cut(proxy, region, Similarity2{}, {});
    const ScaleMesh s = stitch(c, region, Similarity2{}, {});
    const int n = static_cast<int>(uv.size()), m = static_cast<int>(c.boundary.size());
    ASSERT_EQ(s.triangles.size(), c.triangles.size() + n + m);
    std::map<std::pair<int, int>, int> ring_edges;  // directed edge of a ring face -> its third vertex
    for (std::size_t f = c.triangles.size(); f < s.triangles.size(); ++f) {
      const Tri& t = s.triangles[f];
      for (int k = 0; k < 3; ++k) ring_edges[{t[k], t[(k + 1) % 3]}] = t[(k + 2) % 3];
    }
    for (int i = 0; i < n; ++i) {
      const auto it = ring_edges.find({i, (i + 1) % n});
      ASSERT_NE(it, ring_edges.end()) << "ring-1 edge " << i;
      EXPECT_GE(it->second, n) << "ring-1 edge " << i;
    }
    for (int j = 0; j < m; ++j) {
      const int a = c.boundary[j] + n, b = c.boundary[(j + 1) % m] + n;
      const auto it = ring_edges.find({b, a});
      ASSERT_NE(it, ring_edges.end()) << "ring-2 edge " << j;
      EXPECT_LT(it->second, n) << "ring-2 edge " << j;
    }
  }
}

TEST(Stitch, RingFacesCarryTheUVsOfTheCutBoundary) {
  // A ring-2 corner has the UV of its cut vertex in the first cut face that
  // holds it; a ring-1 corner that of its own copy.
  const PreparedProxy proxy = test::grid_proxy();
  const FlatRegion region = test::polygon_region(regular_polygon(17, 1.0, 0.05));
  const Similarity2 sim{1.2, Vec2d(0.02, 0.01)};
  const ScaleMesh c = cut(proxy, region, sim, {});
  const ScaleMesh s = stitch(c, region, sim, {});
  const int n = 17;
  std::map<int, Vec2d> first_uv;  // cut vertex -> its UV in the first cut face that holds it
  for (std::size_t f = 0; f < c.triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) first_uv.emplace(c.triangles[f][k], c.face_uv[f][k]);
  }
  ASSERT_EQ(s.face_uv.size(), s.triangles.size());
  for (std::size_t f = c.triangles.size(); f < s.triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int v = s.triangles[f][k];
      const int cut_vertex = v >= n ? v - n : copy_of(c, n, v) - n;
      EXPECT_EQ(s.face_uv[f][k], first_uv.at(cut_vertex)) << "ring face " << f << ", corner " << k;
    }
  }
}

TEST(Stitch, WithoutABandOnlyRingTwoMoves) {
  // band_rings = band_width = 0: no cut vertex but ring 2 moves (stitch_and_check
  // holds every other one where it was), and the ring is still CCW.
  StitchParams no_band;
  no_band.band_rings = 0;
  no_band.band_width = 0;
  stitch_and_check(regular_polygon(6, 1.0), Similarity2{1.3, Vec2d(0.03, -0.02)}, false, no_band);
  StitchParams no_sweeps;
  no_sweeps.band_sweeps = 0;
  stitch_and_check(regular_polygon(6, 1.0), Similarity2{1.3, Vec2d(0.03, -0.02)}, false, no_sweeps);
}

TEST(Stitch, TheSmoothingRaisesTheSmallestAngleAndMovesOnlyTheStrip) {
  // The same cuts stitched with and without the smoothing: the same
  // triangles, ring 1 and the proxy's raised part exactly where they were,
  // every point at its height, every triangle CCW (exact), and no smallest
  // angle lower (each move raises the smallest angle around the vertex it
  // moves), and on the polygons with room a higher one.
  const PreparedProxy proxy = test::grid_proxy();
  const std::vector<Vec2d> hook = {{-1.5, -1.5}, {1.5, -1.5}, {1.5, 1.0}, {0.8, 1.0},
                                   {1.0, 0.7},   {0.7, 0.7},  {0.6, 1.5}, {-1.5, 1.5}};
  const std::vector<std::pair<std::vector<Vec2d>, Similarity2>> cases = {
      {regular_polygon(6, 1.0), Similarity2{1.3, Vec2d(0.03, -0.02)}},
      {{{-0.75, -0.75}, {0.75, -0.75}, {0.75, 0.75}, {-0.75, 0.75}}, Similarity2{}},
      {regular_polygon(17, 1.4, 0.05), Similarity2{}},
      {hook, Similarity2{}}};
  StitchParams unsmoothed;
  unsmoothed.smooth_below_degrees = 0;
  const StitchParams smoothed;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    SCOPED_TRACE("case " + std::to_string(k));
    const FlatRegion region = test::polygon_region(cases[k].first);
    const Similarity2& sim = cases[k].second;
    const ScaleMesh c = cut(proxy, region, sim, {});
    const ScaleMesh before = stitch(c, region, sim, unsmoothed);
    const ScaleMesh after = stitch(c, region, sim, smoothed);
    ASSERT_EQ(after.triangles, before.triangles);
    ASSERT_EQ(after.source_face, before.source_face);
    ASSERT_EQ(after.boundary, before.boundary);
    ASSERT_EQ(after.ring2, before.ring2);
    ASSERT_EQ(after.points.size(), before.points.size());
    const int n = static_cast<int>(region.boundary.size());
    for (int i = 0; i < n; ++i) EXPECT_EQ(after.points[i], before.points[i]) << "ring 1, vertex " << i;
    for (std::size_t v = 0; v < after.points.size(); ++v) EXPECT_EQ(after.points[v][2], before.points[v][2]);
    double low_before = 180, low_after = 180;
    for (std::size_t f = 0; f < after.triangles.size(); ++f) {
      const Tri& t = after.triangles[f];
      EXPECT_TRUE(exactly_ccw(after, t)) << "triangle " << f;
      const int sf = after.source_face[f];
      if (sf >= 0 && !proxy.face_safe[sf]) {
        for (const int v : t) EXPECT_EQ(after.points[v], before.points[v]) << "raised part, point " << v;
      }
      low_before = std::min(low_before, test::smallest_angle_xy(before, t));
      low_after = std::min(low_after, test::smallest_angle_xy(after, t));
    }
    std::printf("[ smooth   ] case %zu: smallest angle %.2f -> %.2f degrees\n", k, low_before, low_after);
    EXPECT_GE(low_after, low_before);
    if (k < 3) {
      EXPECT_GT(low_after, low_before + 0.01);
    }
  }
}

TEST(Stitch, OneStitchLeavesNothingForTheNext) {
  // The workspace reused from one call to the next carries no state: a
  // region stitched after a larger one gives the same mesh as before it.
  const PreparedProxy proxy = test::grid_proxy();
  const FlatRegion small = test::polygon_region(regular_polygon(6, 1.0));
  std::vector<Vec2d> star;
  for (int i = 0; i < 12; ++i) {
    const double a = 2 * std::numbers::pi * i / 12, r = i % 2 ? 0.95 : 1.6;
    star.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  const FlatRegion large = test::polygon_region(star);
  const Similarity2 sim{1.1, Vec2d(0.01, -0.02)};
  const ScaleMesh cs = cut(proxy, small, sim, {}), cl = cut(proxy, large, sim, {});
  const ScaleMesh first = stitch(cs, small, sim, {});
  (void)stitch(cl, large, sim, {});
  const ScaleMesh again = stitch(cs, small, sim, {});
  EXPECT_EQ(again.points, first.points);
  EXPECT_EQ(again.triangles, first.triangles);
  EXPECT_EQ(again.face_uv, first.face_uv);
  EXPECT_EQ(again.source_face, first.source_face);
  EXPECT_EQ(again.point_over, first.point_over);
  EXPECT_EQ(again.boundary, first.boundary);
  EXPECT_EQ(again.ring2, first.ring2);
}

//! The regions of a real run: the barrier stages of `config_file` (section 3).
struct RealRun {
  Config config;
  RunOptions options;
  PipelineHooks hooks;
  std::unique_ptr<RunState> state;
  explicit RealRun(const std::string& config_file) : config(load_config(test::source_path(config_file))) {
    options.progress = false;
    state = std::make_unique<RunState>(config, options, hooks);
    run_squamation(*state);
  }
};

//! configs/example_sphere.yaml's barrier stages, run once for the tests below.
const RealRun& sphere_run() {
  static const RealRun run("configs/example_sphere.yaml");
  return run;
}

TEST(StitchRealRegions, EverySphereRegionStitchesIntoAnOrientedDisk) {
  // configs/example_sphere.yaml: builtin:sphere, gamma 0.2, the plate proxy.
  // Its restricted-Voronoi boundaries zig-zag and are often not star-shaped
  // about the site; every region must still flatten, fit, cut and stitch.
  const RealRun& run = sphere_run();
  const Regions& regions = run.state->regions;
  ASSERT_GT(regions.size(), 300u);
  FitParams fit_params;
  fit_params.iterations = run.config.proxies.fit_iterations;
  StitchParams stitch_params;
  stitch_params.shrink = run.config.proxies.stitch_shrink;

  std::map<std::string, int> failures;  // stage: count
  std::vector<double> stitch_seconds;
  int checked = 0;
  for (const Region& r : regions) {
    const PreparedProxy& proxy = run.state->proxies[static_cast<int>(r.proxy)];
    ASSERT_EQ(proxy.name, "plate");
    ScaleMesh c, s;
    FlatRegion flat;
    Similarity2 sim;
    try {
      flat = flatten(regions.surface, r);
      sim = fit(proxy, flat, fit_params).similarity;
      c = cut(proxy, flat, sim, {});
      const auto start = std::chrono::steady_clock::now();
      s = stitch(c, flat, sim, stitch_params);
      stitch_seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    } catch (const RegionError& e) {
      if (failures[e.stage()]++ < 3) ADD_FAILURE() << e.what();
      continue;
    }
    SCOPED_TRACE("region " + std::to_string(r.id));
    // Ring 1 is the region's loop, global id for global id, in order.
    const int n = static_cast<int>(r.boundary.size());
    ASSERT_EQ(s.boundary.size(), static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      ASSERT_EQ(s.boundary[i], i);
      ASSERT_EQ(flat.global_ids[flat.boundary[i]], r.boundary[i]);
      const Vec2d q = sim.apply(flat.uv[flat.boundary[i]]);
      ASSERT_EQ(s.points[i], Vec3d(q[0], q[1], 0));
    }
    // An oriented manifold disk whose only boundary loop is ring 1, every triangle CCW.
    const test::Figures fs = test::check_oriented_disk_like(s);
    EXPECT_EQ(fs.euler, 1);
    int cw = 0;
    for (const Tri& t : s.triangles) cw += exactly_ccw(s, t) ? 0 : 1;
    EXPECT_EQ(cw, 0) << "triangles not CCW";
    ++checked;
  }
  EXPECT_TRUE(failures.empty());
  EXPECT_EQ(checked, static_cast<int>(regions.size()));
  if (!stitch_seconds.empty()) {
    std::sort(stitch_seconds.begin(), stitch_seconds.end());
    double sum = 0;
    for (const double t : stitch_seconds) sum += t;
    std::printf("[ stitch   ] %zu regions: median %.2f us, mean %.2f us, max %.2f us per region\n",
                stitch_seconds.size(), 1e6 * stitch_seconds[stitch_seconds.size() / 2],
                1e6 * sum / stitch_seconds.size(), 1e6 * stitch_seconds.back());
  }
}

//! Smallest-angle figures (in xy) of the stitched skirt and strip of every
//! region of `run` through the chain's own parameters with `stitch_params`:
//! the raised part (the proxy's own triangles) left out.
struct SliverFigures {
  long faces = 0, below10 = 0, below1 = 0, strip_below10 = 0;
  double smallest = 180;
};

SliverFigures stitched_slivers(const RealRun& run, const StitchParams& stitch_params) {
  const Regions& regions = run.state->regions;
  const SynthesisParams params = synthesis_params(run.config);
  SliverFigures out;
  for (const Region& r : regions) {
    const PreparedProxy& proxy = run.state->proxies[static_cast<int>(r.proxy)];
    const FlatRegion flat = flatten(regions.surface, r);
    const Similarity2 sim = fit(proxy, flat, params.fit).similarity;
    const ScaleMesh s = stitch(cut(proxy, flat, sim, params.cut), flat, sim, stitch_params);
    for (std::size_t f = 0; f < s.triangles.size(); ++f) {
      const int sf = s.source_face[f];
      if (sf >= 0 && !proxy.face_safe[sf]) continue;
      const double a = test::smallest_angle_xy(s, s.triangles[f]);
      ++out.faces;
      out.below10 += a < 10 ? 1 : 0;
      out.below1 += a < 1 ? 1 : 0;
      out.strip_below10 += a < 10 && sf < 0 ? 1 : 0;
      out.smallest = std::min(out.smallest, a);
    }
  }
  return out;
}

void print_slivers(const char* name, const SliverFigures& f) {
  std::printf("[ slivers  ] %s: %ld skirt and strip faces: %ld below 10 degrees (%ld in the strip), %ld below 1, "
              "smallest %.3f\n", name, f.faces, f.below10, f.strip_below10, f.below1, f.smallest);
}

TEST(StitchRealRegions, TheCutBandAndTheStripHaveNoSlivers) {
  // configs/example_sphere.yaml's regions through the chain's own parameters
  // (synthesis_params: the fit's room for the strip, the cut's band): the
  // stitched scales in scale space, skirt and strip, have fewer than 1 % of
  // their triangles below 10 degrees and none below 1 degree (the walk's cut
  // and the paper's fan left 14 % below 10 and 1.5 % below 1 degree).
  const RealRun& run = sphere_run();
  const SliverFigures f = stitched_slivers(run, synthesis_params(run.config).stitch);
  print_slivers("sphere", f);
  EXPECT_LT(f.below10, f.faces / 100);
  EXPECT_EQ(f.below1, 0);
}

TEST(StitchRealRegions, TheSmoothingWidensTheStripWhereItNarrowedToASliver) {
  // configs/saddle.yaml (paper Fig. 12): on the saddle's strongly curved
  // regions the wide strip narrows to a sliver's width next to the tight
  // spots, and its ring faces on the long region edges are thin. Without
  // the smoothing 35 faces are below 1 degree and 4.9 % below 10; with it
  // none below 1 and 0.5 % below 10 (a ninth).
  static const RealRun run("configs/saddle.yaml");
  StitchParams params = synthesis_params(run.config).stitch;
  const SliverFigures smoothed = stitched_slivers(run, params);
  params.smooth_below_degrees = 0;
  const SliverFigures unsmoothed = stitched_slivers(run, params);
  print_slivers("saddle, smoothed", smoothed);
  print_slivers("saddle, as triangulated", unsmoothed);
  EXPECT_EQ(smoothed.faces, unsmoothed.faces);
  EXPECT_GT(unsmoothed.below1, 10);
  EXPECT_EQ(smoothed.below1, 0);
  EXPECT_LT(smoothed.below10, smoothed.faces / 100);
  EXPECT_LT(smoothed.below10, unsmoothed.below10 / 5);
  EXPECT_GT(smoothed.smallest, unsmoothed.smallest);
}

TEST(StitchRealRegions, TheStripIsWideAtEveryCorner) {
  // The strip between ring 1 and ring 2 is the paper's (1 - shrink) R wide,
  // not the height of the slivers the cut leaves at its boundary (crossings
  // next to proxy vertices): at every region vertex of every sphere region,
  // its copy lies at least kFloor of w = (1 - shrink) R from the region
  // polygon (R the mean distance of ring 1 from the site), and at 97 % of
  // them at least w / 4 (where the strip folds at the full width it is
  // halved locally; short zig-zag edges cap it too). The inset used to be
  // capped by the slivers: down to 3e-6 w, w / 4 reached at few corners.
  constexpr double kFloor = 1e-3, kQuarter = 0.25, kShare = 0.97;
  const RealRun& run = sphere_run();
  const Regions& regions = run.state->regions;
  FitParams fit_params;
  fit_params.iterations = run.config.proxies.fit_iterations;
  StitchParams stitch_params;
  stitch_params.shrink = run.config.proxies.stitch_shrink;
  std::vector<double> smallest;  // per region: min over corners of width / w
  int corners = 0, narrow = 0, below_floor = 0;
  for (const Region& r : regions) {
    const PreparedProxy& proxy = run.state->proxies[static_cast<int>(r.proxy)];
    const FlatRegion flat = flatten(regions.surface, r);
    const Similarity2 sim = fit(proxy, flat, fit_params).similarity;
    const ScaleMesh c = cut(proxy, flat, sim, {});
    const ScaleMesh s = stitch(c, flat, sim, stitch_params);
    const std::vector<Vec2d> b = test::fitted_polygon(flat, sim);
    const Vec2d site = sim.apply(Vec2d(0, 0));
    double radius = 0;
    for (const Vec2d& q : b) radius += (q - site).norm();
    radius /= static_cast<double>(b.size());
    const double target = (1 - stitch_params.shrink) * radius;
    double low = std::numeric_limits<double>::infinity();
    for (int i = 0; i < static_cast<int>(b.size()); ++i) {
      const double w = strip_width_at(c, s, b, i) / target;
      low = std::min(low, w);
      ++corners;
      narrow += w < kQuarter * (1 - 1e-9) ? 1 : 0;
      if (w < kFloor && below_floor++ < 5) {
        ADD_FAILURE() << "region " << r.id << ", corner " << i << ": strip " << w << " of (1 - shrink) R";
      }
    }
    smallest.push_back(low);
  }
  ASSERT_FALSE(smallest.empty());
  std::sort(smallest.begin(), smallest.end());
  std::printf("[ strip    ] %zu regions: smallest width per region min %.3g, median %.3g of (1 - shrink) R; "
              "%d of %d corners below %.2f\n",
              smallest.size(), smallest.front(), smallest[smallest.size() / 2], narrow, corners, kQuarter);
  EXPECT_EQ(below_floor, 0);
  EXPECT_LE(narrow, (1 - kShare) * corners);
}

}  // namespace
}  // namespace scales
