// Flattening of a region to scale space (paper 4): projection, fold
// detection, the LSCM / mean-value fallback, and the disk checks.

#include "region_fixtures.h"

#include "engine/core/region_error.h"
#include "stages/region/flatten.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace scales;
using namespace scales::test;

namespace {

double signed_area(const FlatRegion& f) {
  double a = 0;
  for (std::size_t i = 0, n = f.boundary.size(); i < n; ++i) {
    const Vec2d& p = f.uv[f.boundary[i]];
    const Vec2d& q = f.uv[f.boundary[(i + 1) % n]];
    a += p[0] * q[1] - p[1] * q[0];
  }
  return 0.5 * a;
}

double min_triangle_area(const FlatRegion& f) {
  double m = 1e300;
  for (const Tri& t : f.triangles) {
    const Vec2d e1 = f.uv[t[1]] - f.uv[t[0]], e2 = f.uv[t[2]] - f.uv[t[0]];
    m = std::min(m, 0.5 * (e1[0] * e2[1] - e1[1] * e2[0]));
  }
  return m;
}

}  // namespace

TEST(Flatten, PlanarHexagonIsItsProjection) {
  const RegionCase c = hexagon_case(4, 1.0, Vec3d(0.1, -0.05, 0));
  const FlatRegion f = flatten(c.surface, c.region);
  // A hexagon of 4 lattice rings: 1 + 3*4*5 = 61 vertices, 6*16 = 96 triangles, 24 on the boundary.
  EXPECT_EQ(f.global_ids.size(), 61u);
  EXPECT_EQ(f.triangles.size(), 96u);
  ASSERT_EQ(f.boundary.size(), 24u);
  EXPECT_FALSE(f.used_fallback);
  EXPECT_EQ(f.region_id, c.region.id);
  EXPECT_TRUE(std::is_sorted(f.global_ids.begin(), f.global_ids.end()));
  for (std::size_t i = 0; i < f.boundary.size(); ++i) EXPECT_EQ(f.global_ids[f.boundary[i]], c.region.boundary[i]);
  for (std::size_t i = 0; i < f.uv.size(); ++i) {
    const Vec3d p = c.surface.point(VertexHandle(f.global_ids[i]));
    EXPECT_EQ(f.positions[i], p);
    EXPECT_DOUBLE_EQ(f.uv[i][0], p[0] - 0.1);
    EXPECT_DOUBLE_EQ(f.uv[i][1], p[1] + 0.05);
  }
  // Area of a regular hexagon of circumradius 1: 3 sqrt(3) / 2.
  EXPECT_NEAR(signed_area(f), 1.5 * std::sqrt(3.0), 1e-12);
  EXPECT_GT(min_triangle_area(f), 0);
  EXPECT_TRUE(is_embedding(f));
}

TEST(Flatten, DiamondAndMildCapKeepTheProjection) {
  const RegionCase d = diamond_case(0.6, 1.2, 8);
  const FlatRegion fd = flatten(d.surface, d.region);
  EXPECT_EQ(fd.global_ids.size(), 81u);
  EXPECT_EQ(fd.triangles.size(), 128u);
  EXPECT_EQ(fd.boundary.size(), 32u);
  EXPECT_FALSE(fd.used_fallback);
  EXPECT_NEAR(signed_area(fd), 2 * 0.6 * 1.2, 1e-12);  // rhombus: d1 * d2 / 2

  const RegionCase cap = cap_case(4, 0.1);  // 0.4 rad: mildly curved
  const FlatRegion fc = flatten(cap.surface, cap.region);
  EXPECT_FALSE(fc.used_fallback);
  EXPECT_EQ(fc.global_ids.size(), 1u + 4 * 24);
  EXPECT_EQ(fc.boundary.size(), 24u);
  EXPECT_GT(signed_area(fc), 0);
}

TEST(Flatten, FoldedCapGoesThroughTheFallback) {
  // Polar angle up to 2.2 rad: past the equator the projection along o_z folds.
  const RegionCase cap = cap_case(11, 0.2);
  const FlatRegion f = flatten(cap.surface, cap.region);
  EXPECT_TRUE(f.used_fallback);
  EXPECT_TRUE(is_embedding(f));
  EXPECT_GT(min_triangle_area(f), 0);
  EXPECT_GT(signed_area(f), 0);
  // Scaled to the region's 3D area (cap area 2 pi (1 - cos 2.2), less the polygonal deficit).
  double area3 = 0;
  for (const Tri& t : f.triangles) {
    area3 += 0.5 * ((f.positions[t[1]] - f.positions[t[0]]) % (f.positions[t[2]] - f.positions[t[0]])).norm();
  }
  double area_uv = 0;
  for (const Tri& t : f.triangles) {
    const Vec2d e1 = f.uv[t[1]] - f.uv[t[0]], e2 = f.uv[t[2]] - f.uv[t[0]];
    area_uv += 0.5 * (e1[0] * e2[1] - e1[1] * e2[0]);
  }
  EXPECT_NEAR(area_uv, area3, 1e-9 * area3);
  // Still in the site's frame: the vertex on the +x meridian lies along +u.
  const int px = static_cast<int>(std::find(f.global_ids.begin(), f.global_ids.end(), 1 + 5 * 24) - f.global_ids.begin());
  ASSERT_LT(px, static_cast<int>(f.global_ids.size()));
  EXPECT_NEAR(f.positions[px][1], 0, 1e-12);
  EXPECT_GT(f.uv[px][0], 0);
  EXPECT_LT(std::abs(f.uv[px][1]), 0.05 * f.uv[px][0]);
}

TEST(Flatten, SquashedCapGoesThroughTheFallback) {
  // Polar angle up to 1.55 rad: the projection does not fold (the rings'
  // radii sin(theta) still grow), but it squashes the outer ring to about
  // cos(1.525) = 0.05 of its area, under squash_area_fraction = 0.1.
  const RegionCase cap = cap_case(31, 0.05);
  auto smallest_area_ratio = [](const FlatRegion& f) {
    double worst = 1e300;
    for (const Tri& t : f.triangles) {
      const Vec2d e1 = f.uv[t[1]] - f.uv[t[0]], e2 = f.uv[t[2]] - f.uv[t[0]];
      const double a3 = ((f.positions[t[1]] - f.positions[t[0]]) % (f.positions[t[2]] - f.positions[t[0]])).norm();
      worst = std::min(worst, (e1[0] * e2[1] - e1[1] * e2[0]) / a3);
    }
    return worst;
  };
  FlattenParams folds_only;
  folds_only.squash_area_fraction = 0;
  const FlatRegion projected = flatten(cap.surface, cap.region, folds_only);
  EXPECT_FALSE(projected.used_fallback);
  EXPECT_TRUE(is_embedding(projected));
  EXPECT_LT(smallest_area_ratio(projected), 0.06);

  const FlatRegion f = flatten(cap.surface, cap.region);
  EXPECT_TRUE(f.used_fallback);
  EXPECT_TRUE(is_embedding(f));
  // The parameterization scales the cap to its 3D area: no triangle is
  // squashed by an order of magnitude.
  EXPECT_GT(smallest_area_ratio(f), 0.3);
}

TEST(Flatten, FallbackOnAPlanarRegionReproducesTheProjection) {
  const RegionCase c = hexagon_case(4);
  const FlatRegion proj = flatten(c.surface, c.region);
  // LSCM of a planar disk is a similarity of it, and so is ARAP's optimum,
  // an isometry; the default few ARAP rounds from LSCM's map are on their
  // way to it (measured: 0.27 % of the region's radius).
  auto error_of = [&](int arap_iterations) {
    FlattenParams p;
    p.force_fallback = true;
    p.arap_iterations = arap_iterations;
    const FlatRegion f = flatten(c.surface, c.region, p);
    EXPECT_TRUE(f.used_fallback);
    EXPECT_EQ(f.uv.size(), proj.uv.size());
    double err = 0, radius = 0;
    for (std::size_t i = 0; i < f.uv.size() && i < proj.uv.size(); ++i) {
      err = std::max(err, (f.uv[i] - proj.uv[i]).norm());
      radius = std::max(radius, proj.uv[i].norm());
    }
    return err / radius;
  };
  EXPECT_LT(error_of(0), 1e-6);   // LSCM alone
  EXPECT_LT(error_of(50), 1e-6);  // ARAP converged
  EXPECT_LT(error_of(FlattenParams{}.arap_iterations), 0.01);
  EXPECT_GT(error_of(1), error_of(3));  // each round nearer
}

TEST(Flatten, RejectsWhatIsNotADiskBoundedByTheLoop) {
  const RegionCase c = hexagon_case(3);
  {
    Region r = c.region;
    std::reverse(r.boundary.begin(), r.boundary.end());
    try {
      flatten(c.surface, r);
      FAIL() << "a reversed loop was accepted";
    } catch (const RegionError& e) {
      EXPECT_EQ(e.stage(), "flatten");
      EXPECT_EQ(e.region_id(), r.id);
      EXPECT_NE(e.reason().find("boundary edge"), std::string::npos) << e.reason();
      EXPECT_EQ(e.to_failure().region_id, r.id);
    }
  }
  {
    // An annulus: drop the six faces round the centre vertex.
    Region r = c.region;
    int centre = -1;
    for (auto v : c.surface.vertices()) {
      if (c.surface.point(v).norm() < 1e-12) centre = v.idx();
    }
    ASSERT_GE(centre, 0);
    r.faces.erase(std::remove_if(r.faces.begin(), r.faces.end(),
                                 [&](int f) {
                                   for (auto v : c.surface.fv_range(FaceHandle(f))) {
                                     if (v.idx() == centre) return true;
                                   }
                                   return false;
                                 }),
                  r.faces.end());
    ASSERT_EQ(r.faces.size(), c.region.faces.size() - 6);
    EXPECT_THROW(flatten(c.surface, r), RegionError);
  }
  {
    Region r = c.region;
    r.boundary.resize(2);
    EXPECT_THROW(flatten(c.surface, r), RegionError);
  }
}
