// The fit of a flattened region to the proxy's safety region (paper 4.1):
// proxy preparation, enclosure of the raised part, tightness, the
// scale-and-move iteration, and the failures.

#include "region_fixtures.h"

#include "engine/core/region_error.h"
#include "stages/region/fit.h"
#include "stages/region/flatten.h"
#include "stages/region/prepare_proxy.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace scales;
using namespace scales::test;

namespace {

constexpr double kSafety = 0.05;

std::vector<Vec2d> fitted_boundary(const FlatRegion& f, const Similarity2& s) {
  std::vector<Vec2d> q;
  for (int v : f.boundary) q.push_back(s.apply(f.uv[v]));
  return q;
}

//! Even-odd point in polygon, independent of the stage's CGAL test.
bool inside(const std::vector<Vec2d>& poly, const Vec2d& p) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    if ((poly[i][1] > p[1]) != (poly[j][1] > p[1]) &&
        p[0] < (poly[j][0] - poly[i][0]) * (p[1] - poly[i][1]) / (poly[j][1] - poly[i][1]) + poly[i][0]) {
      in = !in;
    }
  }
  return in;
}

//! Every vertex of every unsafe proxy face lies inside the polygon.
bool encloses_unsafe(const PreparedProxy& p, const std::vector<Vec2d>& poly) {
  for (std::size_t f = 0; f < p.triangles.size(); ++f) {
    if (p.face_safe[f]) continue;
    for (int v : p.triangles[f]) {
      if (!inside(poly, Vec2d(p.points[v][0], p.points[v][1]))) return false;
    }
  }
  return true;
}

std::vector<Vec2d> scaled_about(const std::vector<Vec2d>& q, double factor) {
  Vec2d c(0, 0);
  for (const Vec2d& p : q) c += p;
  c /= static_cast<double>(q.size());
  std::vector<Vec2d> r;
  for (const Vec2d& p : q) r.push_back(c + factor * (p - c));
  return r;
}

}  // namespace

TEST(PrepareProxy, SafetyRegionHullFootprintAndUvs) {
  const Proxy proxy = bump_proxy({{Vec2d(0, 0), 0.45, 0.3}}, 24, 1.0, /*uv=*/true);
  const PreparedProxy p = prepare_proxy(proxy, 3, kSafety);
  EXPECT_EQ(p.id, 3);
  EXPECT_EQ(p.points.size(), 25u * 25u);
  EXPECT_EQ(p.triangles.size(), 2u * 24 * 24);
  ASSERT_EQ(p.face_uv.size(), p.triangles.size());
  for (std::size_t f = 0; f < p.triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const Vec3d& q = p.points[p.triangles[f][k]];
      EXPECT_NEAR(p.face_uv[f][k][0], q[0] / 2 + 0.5, 1e-15);
      EXPECT_NEAR(p.face_uv[f][k][1], q[1] / 2 + 0.5, 1e-15);
    }
    int above = 0;
    for (int v : p.triangles[f]) above += p.points[v][2] > kSafety;
    EXPECT_EQ(p.face_safe[f], above == 0 ? 1 : 0);
  }
  EXPECT_NEAR(p.safety_centroid[0], 0, 1e-12);
  EXPECT_NEAR(p.safety_centroid[1], 0, 1e-12);
  EXPECT_FALSE(p.safety_boundary.empty());
  ASSERT_GE(p.safety_hull.size(), 3u);
  EXPECT_TRUE(encloses_unsafe(p, scaled_about(p.safety_hull, 1 + 1e-9)));
  // The footprint is the square skirt's boundary: 4 * 24 vertices, area 4, CCW.
  ASSERT_EQ(p.outline.size(), 96u);
  double area = 0;
  for (std::size_t i = 0; i < p.outline.size(); ++i) {
    const Vec2d& a = p.outline[i];
    const Vec2d& b = p.outline[(i + 1) % p.outline.size()];
    area += 0.5 * (a[0] * b[1] - a[1] * b[0]);
  }
  EXPECT_NEAR(area, 4.0, 1e-12);
  EXPECT_EQ(p.bbox_min, Vec2d(-1, -1));
  EXPECT_EQ(p.bbox_max, Vec2d(1, 1));
  EXPECT_EQ(p.face_neighbor.size(), p.triangles.size());
}

TEST(PrepareProxy, NoSafeFaceIsInvalidInput) {
  const Proxy proxy = bump_proxy();
  EXPECT_THROW(prepare_proxy(proxy, 0, -0.01), InvalidInput);  // every face is above
  try {
    prepare_proxy(proxy, 0, -0.01);
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("proxy 'bump'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no safe face"), std::string::npos) << e.what();
  }
}

TEST(Fit, EnclosesTheRaisedPartTightlyOnEveryRegionShape) {
  const PreparedProxy p = prepare_proxy(bump_proxy(), 0, kSafety);
  const std::vector<RegionCase> cases = {hexagon_case(4), diamond_case(0.6, 1.2, 8), cap_case(4, 0.1)};
  for (const RegionCase& c : cases) {
    const FlatRegion f = flatten(c.surface, c.region);
    const FitResult r = fit(p, f);
    const auto q = fitted_boundary(f, r.similarity);
    EXPECT_TRUE(encloses_unsafe(p, q));
    EXPECT_TRUE(std::isfinite(r.similarity.scale));
    EXPECT_GT(r.clearance, 0);
    EXPECT_GE(r.iterations, 1);
    // Tight: shrunk by twice the margin, the boundary no longer encloses it.
    EXPECT_FALSE(encloses_unsafe(p, scaled_about(q, 1 - 0.02)));
    for (const Vec2d& v : q) {
      EXPECT_LT(std::abs(v[0]), 1.0);
      EXPECT_LT(std::abs(v[1]), 1.0);
    }
  }
}

TEST(Fit, SymmetricHexagonMatchesTheClosedForm) {
  // The hull of a round bump is (nearly) a circle of radius rh about 0; the
  // smallest enclosing hexagon has inradius rh: scale = rh / (sqrt(3)/2) * (1 + margin).
  const PreparedProxy p = prepare_proxy(bump_proxy(), 0, kSafety);
  double rh = 0;
  for (const Vec2d& v : p.safety_hull) rh = std::max(rh, v.norm());
  const RegionCase c = hexagon_case(4);
  const FlatRegion f = flatten(c.surface, c.region);
  const FitResult r = fit(p, f);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.similarity.scale, rh / (std::sqrt(3.0) / 2) * 1.01, 0.03 * rh);
  EXPECT_NEAR(r.similarity.translation[0], 0, 1e-6);
  EXPECT_NEAR(r.similarity.translation[1], 0, 1e-6);
}

TEST(Fit, IsIndependentOfWhereTheSiteSitsInTheRegion) {
  const PreparedProxy p = prepare_proxy(bump_proxy(), 0, kSafety);
  const RegionCase c = diamond_case();
  const FlatRegion f = flatten(c.surface, c.region);
  FlatRegion g = f;
  for (Vec2d& uv : g.uv) uv += Vec2d(0.21, -0.13);
  const auto qf = fitted_boundary(f, fit(p, f).similarity);
  const auto qg = fitted_boundary(g, fit(p, g).similarity);
  for (std::size_t i = 0; i < qf.size(); ++i) EXPECT_LT((qf[i] - qg[i]).norm(), 1e-9);
}

TEST(Fit, MovesImproveOnTheCentroidPlacement) {
  // Two bumps of different size: the area centroid sits near the big one, so
  // the centroid-only fit is lopsided; the rho/2 moves re-centre and shrink it.
  const PreparedProxy p =
      prepare_proxy(bump_proxy({{Vec2d(-0.3, 0), 0.3, 0.3}, {Vec2d(0.35, 0.0), 0.18, 0.3}}), 0, kSafety);
  const RegionCase c = hexagon_case(4);
  const FlatRegion f = flatten(c.surface, c.region);
  FitParams none;
  none.iterations = 0;
  const FitResult r0 = fit(p, f, none);
  const FitResult r = fit(p, f);
  EXPECT_EQ(r0.iterations, 0);
  EXPECT_TRUE(encloses_unsafe(p, fitted_boundary(f, r0.similarity)));
  EXPECT_TRUE(encloses_unsafe(p, fitted_boundary(f, r.similarity)));
  EXPECT_LT(r.similarity.scale, 0.97 * r0.similarity.scale);
  EXPECT_GT(r.iterations, 1);
}

TEST(Fit, ImpossibleFitsFailWithAReason) {
  const PreparedProxy p = prepare_proxy(bump_proxy(), 0, kSafety);
  // A sliver region 40 times longer than wide: enclosing the round bump makes it
  // longer than the proxy.
  FlatRegion thin;
  thin.region_id = 11;
  thin.uv = {Vec2d(-2, -0.05), Vec2d(2, -0.05), Vec2d(2, 0.05), Vec2d(-2, 0.05)};
  thin.boundary = {0, 1, 2, 3};
  try {
    fit(p, thin);
    FAIL() << "a sliver was fitted";
  } catch (const RegionError& e) {
    EXPECT_EQ(e.region_id(), 11);
    EXPECT_EQ(e.stage(), "fit");
    EXPECT_NE(e.reason().find("footprint"), std::string::npos) << e.reason();
  }
  FlatRegion flat_line = thin;
  flat_line.uv = {Vec2d(0, 0), Vec2d(1, 0), Vec2d(2, 0), Vec2d(1, 0)};
  try {
    fit(p, flat_line);
    FAIL() << "a zero-area boundary was fitted";
  } catch (const RegionError& e) {
    EXPECT_NE(e.reason().find("degenerate"), std::string::npos) << e.reason();
  }
  FlatRegion clockwise = thin;
  std::reverse(clockwise.boundary.begin(), clockwise.boundary.end());
  EXPECT_THROW(fit(p, clockwise), RegionError);
}
