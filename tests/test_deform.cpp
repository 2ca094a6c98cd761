// Merging a stitched scale onto its region (paper 4.2): similarity, Laplacian
// deformation with two fixed rings, orientation, failures. The stitched
// scales here are built in code (rings of the fitted boundary shrunk towards
// the bump, with the bump's height), so this test does not depend on cut/stitch.

#include "region_fixtures.h"

#include "engine/core/region_error.h"
#include "stages/region/deform.h"
#include "stages/region/fit.h"
#include "stages/region/flatten.h"
#include "stages/region/prepare_proxy.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

using namespace scales;
using namespace scales::test;

namespace {

constexpr double kSafety = 0.05;
constexpr double kHeight = 0.3, kRadius = 0.45;

double bump_z(double x, double y) {
  const double d = std::hypot(x, y);
  return d < kRadius ? kHeight * std::pow(std::cos(M_PI * d / (2 * kRadius)), 2) : 0.0;
}

//! A stitched scale in proxy coordinates: ring 1 the fitted boundary at z = 0,
//! ring 2 shrunk by 0.97 towards the proxy centre, then `rings` more rings
//! down to 0.1 and a centre point, all at the bump's height.
ScaleMesh synthetic_stitch(const FlatRegion& f, const Similarity2& s, int rings = 8) {
  ScaleMesh m;
  const int nb = static_cast<int>(f.boundary.size());
  std::vector<double> factor = {1.0, 0.97};
  for (int k = 1; k <= rings; ++k) factor.push_back(0.97 - (0.97 - 0.1) * k / rings);
  for (std::size_t k = 0; k < factor.size(); ++k) {
    for (int i = 0; i < nb; ++i) {
      const Vec2d q = factor[k] * s.apply(f.uv[f.boundary[i]]);
      m.points.emplace_back(q[0], q[1], k <= 1 ? 0.0 : bump_z(q[0], q[1]));  // rings 1, 2 on the skirt
      if (k == 1) m.ring2.push_back(static_cast<int>(m.points.size()) - 1);
    }
  }
  m.points.emplace_back(0, 0, bump_z(0, 0));
  const int centre = static_cast<int>(m.points.size()) - 1;
  for (std::size_t k = 0; k + 1 < factor.size(); ++k) {
    for (int i = 0; i < nb; ++i) {
      const int o0 = static_cast<int>(k) * nb + i, o1 = static_cast<int>(k) * nb + (i + 1) % nb;
      const int i0 = o0 + nb, i1 = o1 + nb;
      m.triangles.push_back({o0, o1, i1});
      m.triangles.push_back({o0, i1, i0});
      m.source_face.push_back(k == 0 ? -1 : 0);
      m.source_face.push_back(k == 0 ? -1 : 0);
    }
  }
  const int last = static_cast<int>(factor.size() - 1) * nb;
  for (int i = 0; i < nb; ++i) {
    m.triangles.push_back({last + i, last + (i + 1) % nb, centre});
    m.source_face.push_back(0);
  }
  for (int i = 0; i < nb; ++i) m.boundary.push_back(i);
  m.boundary_region_index = m.boundary;
  return m;
}

struct Deformed {
  FlatRegion flat;
  FitResult fit;
  ScaleMesh stitched;
  ScalePatch patch;
};

Deformed run(const RegionCase& c, const PreparedProxy& p) {
  Deformed d;
  d.flat = flatten(c.surface, c.region);
  d.fit = fit(p, d.flat);
  d.stitched = synthetic_stitch(d.flat, d.fit.similarity);
  d.patch = deform(d.stitched, d.flat, d.fit.similarity, p);
  return d;
}

//! What issue 4 asks of every patch: an oriented 2-manifold disk (or the
//! proxy's genus) whose boundary loop is the region's loop id for id, ring 1
//! exactly the surface vertices, ring 2 within 1e-9 of its mapped points.
void expect_valid_patch(const Deformed& d, const Region& region, int genus) {
  const ScalePatch& p = d.patch;
  ASSERT_EQ(p.points.size(), d.stitched.points.size());
  ASSERT_EQ(p.global_id.size(), p.points.size());
  int rejected = 0;
  const TriMesh m = to_trimesh(p.points, p.triangles, rejected);
  EXPECT_EQ(rejected, 0);
  const Topology t = compute_topology(m);
  EXPECT_TRUE(t.manifold);
  EXPECT_EQ(t.boundary_loops, 1);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.euler, 1 - 2 * genus);
  EXPECT_EQ(p.genus, genus);
  const std::vector<int> loop = triangle_boundary_from(p.triangles, 0);
  ASSERT_EQ(loop.size(), region.boundary.size());
  for (std::size_t i = 0; i < loop.size(); ++i) EXPECT_EQ(p.global_id[loop[i]], region.boundary[i]);
  const std::size_t nb = region.boundary.size();
  for (std::size_t i = 0; i < p.points.size(); ++i) {
    if (i < nb) {
      EXPECT_EQ(p.points[i], d.flat.positions[d.flat.boundary[i]]);  // bit for bit
    } else {
      EXPECT_EQ(p.global_id[i], -1);
    }
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(std::isfinite(p.points[i][k]));
  }
  for (int v : d.stitched.ring2) {
    const Vec3d& q = d.stitched.points[v];
    const Vec3d target = map_to_surface(d.flat, d.fit.similarity.invert(Vec2d(q[0], q[1])));
    EXPECT_LT((p.points[v] - target).norm(), 1e-9);
  }
}

//! Skirt faces (every corner at most the safety height in the stitched scale)
//! must face the way the surface does: normal . surface normal > 0 at their
//! centroid. Returns how many were checked.
int expect_no_skirt_flip(const Deformed& d, const std::function<Vec3d(const Vec3d&)>& surface_normal) {
  int checked = 0;
  for (const Tri& t : d.patch.triangles) {
    bool skirt = true;
    for (int v : t) skirt = skirt && d.stitched.points[v][2] <= kSafety;
    if (!skirt) continue;
    const Vec3d& a = d.patch.points[t[0]];
    const Vec3d n = (d.patch.points[t[1]] - a) % (d.patch.points[t[2]] - a);
    EXPECT_GT(n | surface_normal((a + d.patch.points[t[1]] + d.patch.points[t[2]]) / 3), 0);
    ++checked;
  }
  return checked;
}

}  // namespace

TEST(Deform, PlanarRegionsReproduceTheMappedScale) {
  const PreparedProxy p = prepare_proxy(bump_proxy(), 2, kSafety);
  for (const RegionCase& c : {hexagon_case(4, 1.0, Vec3d(0.05, 0.02, 0)), diamond_case(0.6, 1.2, 8)}) {
    const Deformed d = run(c, p);
    expect_valid_patch(d, c.region, 0);
    EXPECT_EQ(d.patch.region_id, c.region.id);
    EXPECT_EQ(d.patch.proxy_id, 2);
    // On a plane the similarity is the identity in xy and the constraints agree
    // with it, so the Laplacian solve gives back the mapped scale:
    // (fit.invert(q.xy) + site, q.z / fit.scale).
    const Similarity2& s = d.fit.similarity;
    double err = 0, top = 0;
    for (std::size_t i = 0; i < d.patch.points.size(); ++i) {
      const Vec3d& q = d.stitched.points[i];
      const Vec2d uv = s.invert(Vec2d(q[0], q[1]));
      const Vec3d expect(uv[0] + c.region.site.position[0], uv[1] + c.region.site.position[1], q[2] / s.scale);
      err = std::max(err, (d.patch.points[i] - expect).norm());
      top = std::max(top, d.patch.points[i][2]);
    }
    EXPECT_LT(err, 1e-9);
    EXPECT_NEAR(top, kHeight / s.scale, 1e-9);
    for (int v : d.stitched.ring2) EXPECT_NEAR(d.patch.points[v][2], 0, 1e-12);
    EXPECT_GT(expect_no_skirt_flip(d, [](const Vec3d&) { return Vec3d(0, 0, 1); }), 0);
  }
}

TEST(Deform, MildCapBendsTheScaleOntoTheSphere) {
  const PreparedProxy p = prepare_proxy(bump_proxy(), 0, kSafety);
  const RegionCase c = cap_case(4, 0.1);  // 0.4 rad of a unit sphere
  Deformed d = run(c, p);  // default: the shell
  expect_valid_patch(d, c.region, 0);
  {
    double top = 0;
    for (const Vec3d& x : d.patch.points) top = std::max(top, x.norm() - 1);
    EXPECT_GT(top, 0.6 * kHeight / d.fit.similarity.scale);
  }
  DeformParams ls;
  ls.method = DeformParams::Method::laplacian;
  ls.energy = DeformParams::Energy::least_squares;
  ls.rotation_rounds = 2;
  d.patch = deform(d.stitched, d.flat, d.fit.similarity, p, ls);
  expect_valid_patch(d, c.region, 0);
  const int checked = expect_no_skirt_flip(d, [](const Vec3d& x) { return x.normalized(); });
  EXPECT_GT(checked, 2 * static_cast<int>(c.region.boundary.size()));
  // Every face of the scale faces outwards here (the bump is gentle).
  for (const Tri& t : d.patch.triangles) {
    const Vec3d& a = d.patch.points[t[0]];
    const Vec3d n = (d.patch.points[t[1]] - a) % (d.patch.points[t[2]] - a);
    EXPECT_GT(n | (a + d.patch.points[t[1]] + d.patch.points[t[2]]), 0);
  }
  // The raised part stands out of the sphere by about its scaled height.
  double top = 0, low = 1e9;
  for (const Vec3d& x : d.patch.points) {
    top = std::max(top, x.norm() - 1);
    low = std::min(low, x.norm() - 1);
  }
  const double h = kHeight / d.fit.similarity.scale;
  EXPECT_NEAR(top, h, 0.05 * h);  // least squares, two rotation rounds; none: 21 % low
  EXPECT_GT(low, -0.02);  // the skirt hugs the (polygonal) sphere
}

TEST(Deform, PointOrderDoesNotChangeTheScale) {
  // The solver factors a banded system in its own order and a scattered one
  // with AMD's; either way the scale is the same up to rounding. Here the
  // synthetic scale's rings (banded) against the same scale with every point
  // after ring 1 in a scrambled order.
  const PreparedProxy p = prepare_proxy(bump_proxy(), 0, kSafety);
  const RegionCase c = cap_case(4, 0.1);
  const Deformed d = run(c, p);
  const int n = static_cast<int>(d.stitched.points.size());
  const int nb = static_cast<int>(c.region.boundary.size());
  std::vector<int> to(n);  // old point -> new point
  for (int i = 0; i < n; ++i) to[i] = i;
  for (int i = nb; i < n; ++i) std::swap(to[i], to[nb + (i * 7919) % (n - nb)]);
  ScaleMesh scrambled = d.stitched;
  for (int i = 0; i < n; ++i) scrambled.points[to[i]] = d.stitched.points[i];
  for (Tri& t : scrambled.triangles)
    for (int& v : t) v = to[v];
  for (int& v : scrambled.ring2) v = to[v];
  for (int& v : scrambled.boundary) v = to[v];
  for (DeformParams::Energy energy : {DeformParams::Energy::membrane, DeformParams::Energy::least_squares}) {
    DeformParams params;
    params.method = DeformParams::Method::laplacian;
    params.energy = energy;
    const ScalePatch a = deform(d.stitched, d.flat, d.fit.similarity, p, params);
    const ScalePatch b = deform(scrambled, d.flat, d.fit.similarity, p, params);
    double err = 0;
    for (int i = 0; i < n; ++i) err = std::max(err, (a.points[i] - b.points[to[i]]).norm());
    EXPECT_LT(err, 1e-9);
  }
}

TEST(Deform, RotationRoundsKeepTheConstraints) {
  const PreparedProxy p = prepare_proxy(bump_proxy(), 0, kSafety);
  const RegionCase c = cap_case(6, 0.1);
  Deformed d;
  d.flat = flatten(c.surface, c.region);
  d.fit = fit(p, d.flat);
  d.stitched = synthetic_stitch(d.flat, d.fit.similarity);
  std::vector<double> tops;
  for (auto energy : {DeformParams::Energy::least_squares, DeformParams::Energy::membrane}) {
    for (int rounds : {0, 1, 2}) {
      DeformParams dp;
      dp.method = DeformParams::Method::laplacian;
      dp.rotation_rounds = rounds;
      dp.energy = energy;
      d.patch = deform(d.stitched, d.flat, d.fit.similarity, p, dp);
      expect_valid_patch(d, c.region, 0);
      tops.push_back(d.patch.points.back().norm() - 1);  // the centre point: the bump's top
    }
  }
  // The rounds raise the least-squares scale back towards its height; the
  // membrane (harmonic) solution stays flatter than the least-squares one.
  EXPECT_LT(tops[3], tops[0]);
  EXPECT_LT(tops[0], tops[1]);
  EXPECT_LT(tops[1], tops[2]);
}

TEST(Deform, FailsOnAnUnconstrainedPartOrBadRing) {
  const PreparedProxy p = prepare_proxy(bump_proxy(), 0, kSafety);
  const RegionCase c = hexagon_case(3);
  const FlatRegion f = flatten(c.surface, c.region);
  const FitResult r = fit(p, f);
  ScaleMesh m = synthetic_stitch(f, r.similarity);
  {
    ScaleMesh island = m;
    const int n = static_cast<int>(island.points.size());
    island.points.push_back(Vec3d(0, 0, 1));
    island.points.push_back(Vec3d(0.1, 0, 1));
    island.points.push_back(Vec3d(0, 0.1, 1));
    island.triangles.push_back({n, n + 1, n + 2});
    DeformParams laplacian;  // the shell places any point; the Laplacian needs each to reach a ring
    laplacian.method = DeformParams::Method::laplacian;
    EXPECT_NO_THROW(deform(island, f, r.similarity, p));
    try {
      deform(island, f, r.similarity, p, laplacian);
      FAIL() << "an unconstrained island was solved";
    } catch (const RegionError& e) {
      EXPECT_EQ(e.stage(), "deform");
      EXPECT_EQ(e.region_id(), c.region.id);
      EXPECT_NE(e.reason().find("3 points"), std::string::npos) << e.reason();
    }
  }
  {
    ScaleMesh bad = m;
    bad.ring2.push_back(0);  // a ring-1 vertex
    EXPECT_THROW(deform(bad, f, r.similarity, p), RegionError);
  }
}

namespace {

//! `c` moved rigidly: every surface point, the site and its frame turned by
//! `r` and shifted by `t`.
RegionCase moved(RegionCase c, const Eigen::Matrix3d& r, const Vec3d& t) {
  auto apply = [&](const Vec3d& p) {
    const Eigen::Vector3d q = r * Eigen::Vector3d(p[0], p[1], p[2]);
    return Vec3d(q.x(), q.y(), q.z());
  };
  for (auto v : c.surface.vertices()) c.surface.set_point(v, apply(c.surface.point(v)) + t);
  c.region.site.position = apply(c.region.site.position) + t;
  c.region.site.frame.ox = apply(c.region.site.frame.ox);
  c.region.site.frame.oy = apply(c.region.site.frame.oy);
  c.region.site.frame.oz = apply(c.region.site.frame.oz);
  return c;
}

}  // namespace

TEST(Deform, TiltedPlaneGivesTheSimilarityImageAtEveryHeightScale) {
  // On any plane the Umeyama similarity is the region's own frame, and the
  // constraints agree with the mapped scale, so the patch is the proxy point
  // q taken to site + uv_x o_x + uv_y o_y + (q_z height_scale / s) o_z.
  const PreparedProxy p = prepare_proxy(bump_proxy(), 0, kSafety);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const RegionCase c = moved(hexagon_case(4, 1.0, Vec3d(0.05, 0.02, 0)), r, Vec3d(0.3, -0.2, 1.1));
  const Frame& f = c.region.site.frame;
  for (double height : {1.0, 0.5, 0.0}) {
    SCOPED_TRACE(height);
    Deformed d;
    d.flat = flatten(c.surface, c.region);
    d.fit = fit(p, d.flat);
    d.stitched = synthetic_stitch(d.flat, d.fit.similarity);
    DeformParams dp;
    dp.height_scale = height;
    d.patch = deform(d.stitched, d.flat, d.fit.similarity, p, dp);
    expect_valid_patch(d, c.region, 0);
    const Similarity2& s = d.fit.similarity;
    double err = 0, top = 0;
    for (std::size_t i = 0; i < d.patch.points.size(); ++i) {
      const Vec3d& q = d.stitched.points[i];
      const Vec2d uv = s.invert(Vec2d(q[0], q[1]));
      const Vec3d expect = c.region.site.position + uv[0] * f.ox + uv[1] * f.oy + (q[2] * height / s.scale) * f.oz;
      err = std::max(err, (d.patch.points[i] - expect).norm());
      top = std::max(top, (d.patch.points[i] - c.region.site.position) | f.oz);
    }
    EXPECT_LT(err, 1e-9);
    EXPECT_NEAR(top, height * kHeight / s.scale, 1e-9);
  }
}

TEST(Deform, PinnedSkirtLiesOnTheSurface) {
  // The Laplacian with pin_skirt holds every flat skirt point (proxy z = 0)
  // at its image through the flattened region, like ring 2; without it the
  // membrane lifts them off the cap.
  const PreparedProxy p = prepare_proxy(bump_proxy(), 0, kSafety);
  const RegionCase c = cap_case(4, 0.1);
  Deformed d = run(c, p);
  const std::size_t nb = c.region.boundary.size();
  // The ring inside ring 2 flat too: a wider skirt.
  for (std::size_t i = 2 * nb; i < 3 * nb; ++i) d.stitched.points[i][2] = 0;
  DeformParams dp;
  dp.method = DeformParams::Method::laplacian;
  d.patch = deform(d.stitched, d.flat, d.fit.similarity, p, dp);
  auto off_surface = [&](std::size_t i) {
    const Vec3d& q = d.stitched.points[i];
    return (d.patch.points[i] - map_to_surface(d.flat, d.fit.similarity.invert(Vec2d(q[0], q[1])))).norm();
  };
  double free_off = 0;
  for (std::size_t i = 2 * nb; i < d.stitched.points.size(); ++i)
    if (d.stitched.points[i][2] == 0) free_off = std::max(free_off, off_surface(i));
  EXPECT_GT(free_off, 1e-6);
  dp.pin_skirt = true;
  d.patch = deform(d.stitched, d.flat, d.fit.similarity, p, dp);
  expect_valid_patch(d, c.region, 0);
  int pinned = 0;
  for (std::size_t i = 2 * nb; i < d.stitched.points.size(); ++i) {
    if (d.stitched.points[i][2] != 0) continue;
    EXPECT_LT(off_surface(i), 1e-9) << "skirt point " << i;
    ++pinned;
  }
  EXPECT_EQ(pinned, static_cast<int>(nb));
}

TEST(Deform, OverhangPointsStayOutOfTheGroundSolve) {
  // Points marked as over another part are left out of the Laplacian: the
  // ground layer does not depend on where they are, bit for bit, and on a
  // plane (no correction of the ground) they keep their similarity image.
  const PreparedProxy p = prepare_proxy(bump_proxy(), 0, kSafety);
  for (const RegionCase& c : {hexagon_case(4, 1.0, Vec3d(0.05, 0.02, 0)), cap_case(4, 0.1)}) {
    Deformed d;
    d.flat = flatten(c.surface, c.region);
    d.fit = fit(p, d.flat);
    d.stitched = synthetic_stitch(d.flat, d.fit.similarity);
    const int n = static_cast<int>(d.stitched.points.size());
    const int nb = static_cast<int>(c.region.boundary.size());
    d.stitched.point_over.assign(n, 0);
    for (int i = n - 1 - nb; i < n; ++i) d.stitched.point_over[i] = 1;  // the innermost ring and the centre
    d.patch = deform(d.stitched, d.flat, d.fit.similarity, p);
    expect_valid_patch(d, c.region, 0);
    ScaleMesh raised = d.stitched;
    for (int i = 0; i < n; ++i)
      if (raised.point_over[i]) raised.points[i][2] += 0.2;
    const ScalePatch r = deform(raised, d.flat, d.fit.similarity, p);
    for (int i = 0; i < n; ++i) {
      if (d.stitched.point_over[i]) {
        EXPECT_GT((r.points[i] - d.patch.points[i]).norm(), 0.1 / d.fit.similarity.scale);
      } else {
        EXPECT_EQ(r.points[i], d.patch.points[i]) << "ground point " << i;
      }
    }
  }
  {
    const RegionCase c = hexagon_case(4, 1.0, Vec3d(0.05, 0.02, 0));
    Deformed d;
    d.flat = flatten(c.surface, c.region);
    d.fit = fit(p, d.flat);
    d.stitched = synthetic_stitch(d.flat, d.fit.similarity);
    const int n = static_cast<int>(d.stitched.points.size());
    d.stitched.point_over.assign(n, 0);
    d.stitched.point_over[n - 1] = 1;
    d.patch = deform(d.stitched, d.flat, d.fit.similarity, p);
    const Similarity2& s = d.fit.similarity;
    const Vec3d& q = d.stitched.points[n - 1];
    const Vec2d uv = s.invert(Vec2d(q[0], q[1]));
    const Vec3d expect(uv[0] + c.region.site.position[0], uv[1] + c.region.site.position[1], q[2] / s.scale);
    EXPECT_LT((d.patch.points[n - 1] - expect).norm(), 1e-9);
  }
}

TEST(Deform, RejectsBadInputWithItsReason) {
  const PreparedProxy p = prepare_proxy(bump_proxy(), 0, kSafety);
  const RegionCase c = hexagon_case(3);
  const FlatRegion f = flatten(c.surface, c.region);
  const FitResult r = fit(p, f);
  const ScaleMesh m = synthetic_stitch(f, r.similarity);
  auto reason = [&](const ScaleMesh& s, const Similarity2& fit, const DeformParams& dp) -> std::string {
    try {
      deform(s, f, fit, p, dp);
    } catch (const RegionError& e) {
      EXPECT_EQ(e.stage(), "deform");
      EXPECT_EQ(e.region_id(), c.region.id);
      return e.reason();
    }
    return "";
  };
  auto expect_reason = [](const std::string& got, const std::string& part) {
    EXPECT_NE(got.find(part), std::string::npos) << got;
  };
  {
    ScaleMesh repeated = m;
    repeated.ring2.push_back(m.ring2.front());
    expect_reason(reason(repeated, r.similarity, {}), "repeated");
    ScaleMesh outside = m;
    outside.ring2.push_back(static_cast<int>(m.points.size()));
    expect_reason(reason(outside, r.similarity, {}), "out of range");
  }
  {
    ScaleMesh degenerate = m;
    degenerate.triangles.back()[2] = degenerate.triangles.back()[1];
    expect_reason(reason(degenerate, r.similarity, {}), "invalid triangle");
    ScaleMesh too_few = m;
    too_few.points.resize(f.boundary.size() - 1);
    expect_reason(reason(too_few, r.similarity, {}), "fewer points");
  }
  {
    Similarity2 flat = r.similarity;
    flat.scale = 0;
    expect_reason(reason(m, flat, {}), "scale");
    DeformParams dp;
    dp.height_scale = -1;
    expect_reason(reason(m, r.similarity, dp), "height scale");
    dp.height_scale = std::nan("");
    expect_reason(reason(m, r.similarity, dp), "height scale");
  }
}

namespace {

//! The lowest point of the patch above the unit sphere and how many of its
//! faces turn inwards (normal . centroid <= 0).
struct SphereFit {
  double low = 1e9, top = -1e9;
  int inward = 0;
};
SphereFit on_unit_sphere(const ScalePatch& patch) {
  SphereFit s;
  for (const Vec3d& x : patch.points) {
    s.low = std::min(s.low, x.norm() - 1);
    s.top = std::max(s.top, x.norm() - 1);
  }
  for (const Tri& t : patch.triangles) {
    const Vec3d& a = patch.points[t[0]];
    const Vec3d n = (patch.points[t[1]] - a) % (patch.points[t[2]] - a);
    s.inward += (n | (a + patch.points[t[1]] + patch.points[t[2]])) <= 0;
  }
  return s;
}

}  // namespace

TEST(Deform, ShellBendsTheScaleWithAStronglyCurvedRegion) {
  // A cap of 1.2 rad (69 degrees) of the unit sphere under one scale: the
  // shell keeps every point over the sphere and every face facing out, the
  // bump at its height; the paper's Laplacian keeps the raised part rigid,
  // so it stands lower and its rim sinks towards the sphere.
  const PreparedProxy p = prepare_proxy(bump_proxy(), 0, kSafety);
  const RegionCase c = cap_case(4, 0.3);
  const Deformed d = run(c, p);
  expect_valid_patch(d, c.region, 0);
  const SphereFit shell = on_unit_sphere(d.patch);
  DeformParams laplacian;
  laplacian.method = DeformParams::Method::laplacian;
  const SphereFit paper = on_unit_sphere(deform(d.stitched, d.flat, d.fit.similarity, p, laplacian));
  const double h = kHeight / d.fit.similarity.scale;
  const double chord_sag = 1 - std::cos(0.15);  // the polygonal sphere's faces lie this far inside it
  EXPECT_GT(shell.low, -chord_sag);
  EXPECT_EQ(shell.inward, 0);
  EXPECT_NEAR(shell.top, h, 0.05 * h);  // measured: 3.6 % high (the similarity's scale on the cap)
  // Measured: the Laplacian's top 0.07 against h = 0.66, its lowest point 0.13 inside.
  EXPECT_LT(paper.top, 0.5 * h);
  EXPECT_LT(paper.low, -5 * chord_sag);
}

TEST(Deform, MeanValueSumsGiveThePlainLoopsBitsInEveryCopy) {
  // The AVX2 copy on this machine (the plain one elsewhere) against the
  // loop written out point by point: equal to the last bit, polygons of 3
  // to 200 points, at points inside, outside and next to them. An FMA or a
  // reordered sum would change the low bits and fail this.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int n : {3, 4, 7, 16, 33, 64, 101, 200}) {
    std::vector<double> px(n), py(n), rx(n), ry(n), rz(n);
    for (int i = 0; i < n; ++i) {
      const double angle = 2 * M_PI * (i + 0.3 * unit(rng)) / n, radius = 0.6 + 0.4 * unit(rng);
      px[i] = radius * std::cos(angle), py[i] = radius * std::sin(angle);
      rx[i] = unit(rng) - 0.5, ry[i] = unit(rng) - 0.5, rz[i] = 0.1 * unit(rng);
    }
    std::vector<double> scratch(4 * (n + 1));
    for (int trial = 0; trial < 50; ++trial) {
      const double u = 2.4 * unit(rng) - 1.2, v = 2.4 * unit(rng) - 1.2;
      double sums[4];
      mean_value_sums(n, px.data(), py.data(), rx.data(), ry.data(), rz.data(), u, v, scratch.data(), sums);
      double expected[4] = {0, 0, 0, 0};
      auto tangent = [&](int i) {  // 2 tan(alpha_i / 2) of edge (i, i + 1)
        const int j = (i + 1) % n;
        const double ax = px[i] - u, ay = py[i] - v, bx = px[j] - u, by = py[j] - v;
        const double ra = std::sqrt(ax * ax + ay * ay), rb = std::sqrt(bx * bx + by * by);
        return (ra * rb - (ax * bx + ay * by)) / (ax * by - ay * bx);
      };
      for (int i = 0; i < n; ++i) {
        const double sx = px[i] - u, sy = py[i] - v, r = std::sqrt(sx * sx + sy * sy);
        const double w = (tangent((i + n - 1) % n) + tangent(i)) / r;
        expected[0] += w * rx[i];
        expected[1] += w * ry[i];
        expected[2] += w * rz[i];
        expected[3] += w;
      }
      for (int k = 0; k < 4; ++k)
        ASSERT_EQ(std::memcmp(&sums[k], &expected[k], sizeof(double)), 0)
            << "n " << n << " at (" << u << ", " << v << "), sum " << k << ": " << sums[k] << " against " << expected[k];
    }
  }
}
