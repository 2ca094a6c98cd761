// Users' own proxies (tests/user_proxies.h): the skirt padding, the ground
// layer under overhangs, the cut on it, proxies.rotate_deg, and whole runs of
// each proxy (as the lateral and the other proxy) on the bundled spot,
// fertility and armadillo at about 1,500 scales with alpha 0, 0.75 gamma and 1.5 gamma,
// each output read back and checked by CGAL (closed, Euler characteristic,
// whole-mesh self-intersections). perf/bench_user_proxies runs the same
// corpus at other sizes.

#include "engine_fixtures.h"
#include "user_proxies.h"

#include "engine/core/errors.h"
#include "engine/core/region_error.h"
#include "engine/mesh/topology.h"
#include "engine/mesh/validation.h"
#include "engine/proxies/proxy.h"
#include "stages/region/cut.h"
#include "stages/region/fit.h"
#include "stages/region/pad_proxy.h"
#include "stages/region/prepare_proxy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

namespace scales {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

constexpr double kSafety = 0.05;

//! The padded proxy as an OpenMesh mesh (for CGAL's and our topology checks).
TriMesh as_mesh(const PreparedProxy& p) {
  TriMesh mesh;
  std::vector<VertexHandle> vh;
  for (const Vec3d& q : p.points) vh.push_back(mesh.add_vertex(q));
  for (const Tri& t : p.triangles) EXPECT_TRUE(mesh.add_face(vh[t[0]], vh[t[1]], vh[t[2]]).is_valid());
  return mesh;
}

//! A region boundary in scale space: a polygon with `n` corners, `stretch` times longer along y.
FlatRegion polygon_region(int n, double radius, double stretch) {
  FlatRegion flat;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    flat.uv.emplace_back(radius * std::cos(a), stretch * radius * std::sin(a));
    flat.boundary.push_back(i);
  }
  return flat;
}

// ------------------------------------------------------------------ padding

TEST(PadProxy, TheSkirtHoldsTheNeededDiskAndMeetsTheProxyExactly) {
  const Proxy dome = test::small_skirt_dome();
  PreparedProxy p = prepare_proxy(dome, 1, kSafety);
  const PreparedProxy before = p;
  const double clearance = footprint_clearance(p);
  ASSERT_GT(clearance, 0);
  const PadResult pad = pad_proxy(p, 4 * clearance);
  ASSERT_TRUE(pad.padded);
  EXPECT_GE(footprint_clearance(p), 4 * clearance * (1 - 1e-9));
  EXPECT_EQ(pad.added_points, static_cast<int>(p.points.size() - before.points.size()));
  // The proxy's own points are untouched, and so are its triangles but the
  // boundary ones the refinement split (their pieces keep their first corner).
  for (std::size_t v = 0; v < before.points.size(); ++v) EXPECT_EQ(p.points[v], before.points[v]);
  int changed = 0;
  for (std::size_t f = 0; f < before.triangles.size(); ++f) changed += p.triangles[f] != before.triangles[f];
  EXPECT_LE(changed, static_cast<int>(before.outline.size()));
  // One disk, one boundary loop (the circle), manifold: conforming along the old rim.
  const TriMesh mesh = as_mesh(p);
  const Topology t = compute_topology(mesh);
  EXPECT_EQ(t.euler, 1);
  EXPECT_EQ(t.boundary_loops, 1);
  EXPECT_TRUE(t.manifold);
  EXPECT_EQ(t.components, 1);
  // Every new face is flat, counter-clockwise, safe and ground.
  for (std::size_t f = before.triangles.size(); f < p.triangles.size(); ++f) {
    const Tri& q = p.triangles[f];
    for (int k = 0; k < 3; ++k) EXPECT_EQ(p.points[q[k]][2], 0.0);
    const Vec3d e1 = p.points[q[1]] - p.points[q[0]], e2 = p.points[q[2]] - p.points[q[0]];
    EXPECT_GT(e1[0] * e2[1] - e1[1] * e2[0], 0);
    EXPECT_EQ(p.face_safe[f], 1);
    EXPECT_EQ(p.face_ground[f], 1);
  }
  EXPECT_EQ(p.face_neighbor.size(), p.triangles.size());
  EXPECT_EQ(p.face_safe.size(), p.triangles.size());
  EXPECT_EQ(p.point_over.size(), p.points.size());
}

TEST(PadProxy, UvsAreContinuousAcrossTheOldRim) {
  const Proxy tile = test::roof_tile();  // built like the built-ins: planar UVs
  PreparedProxy p = prepare_proxy(tile, 1, kSafety);
  ASSERT_FALSE(p.face_uv.empty());
  const std::size_t old_faces = p.triangles.size();
  const std::vector<int> rim = p.outline_vertices;
  ASSERT_TRUE(pad_proxy(p, 3 * footprint_clearance(p)).padded);
  // At each old rim vertex, every corner (old faces and pad faces) has the same UV:
  // the skirt's UVs are planar, so the pad's affine extension reproduces them too.
  std::map<int, std::vector<Vec2d>> corners;
  const std::set<int> rim_set(rim.begin(), rim.end());
  for (std::size_t f = 0; f < p.triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (rim_set.count(p.triangles[f][k])) corners[p.triangles[f][k]].push_back(p.face_uv[f][k]);
    }
  }
  for (const auto& [v, uvs] : corners) {
    for (const Vec2d& uv : uvs) EXPECT_NEAR((uv - uvs.front()).norm(), 0, 1e-9) << "rim vertex " << v;
  }
  // New points continue the planar layout u = (x + 1) / 2.
  for (std::size_t f = old_faces; f < p.triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(p.face_uv[f][k][0], 0.5 * (p.points[p.triangles[f][k]][0] + 1), 1e-9);
      EXPECT_NEAR(p.face_uv[f][k][1], 0.5 * (p.points[p.triangles[f][k]][1] + 1), 1e-9);
    }
  }
}

TEST(PadProxy, NothingChangesWhenTheSkirtIsLargeEnough) {
  PreparedProxy p = prepare_proxy(make_builtin_proxy("plate"), 1, kSafety);
  const std::vector<Tri> triangles = p.triangles;
  const PadResult pad = pad_proxy(p, 0.5 * footprint_clearance(p));
  EXPECT_FALSE(pad.padded);
  EXPECT_EQ(p.triangles, triangles);
}

TEST(PadProxy, TheReachBoundHoldsTheFittedBoundary) {
  const PreparedProxy p = prepare_proxy(test::small_skirt_dome(), 1, kSafety);
  FitParams params;
  params.check_footprint = false;
  for (const auto& [n, stretch] : std::vector<std::pair<int, double>>{{6, 1.0}, {4, 3.0}, {8, 5.0}, {5, 2.0}}) {
    const FlatRegion flat = polygon_region(n, 1.0, stretch);
    const Similarity2 s = fit(p, flat, params).similarity;
    double reach = 0;
    for (const Vec2d& q : flat.uv) reach = std::max(reach, (s.apply(q) - p.safety_centroid).norm());
    EXPECT_LE(reach, fit_reach_bound(flat.uv) * safety_hull_radius(p)) << n << " corners, stretch " << stretch;
    // Without padding the elongated ones leave this skirt; the footprint check says so.
    if (reach > footprint_clearance(p)) {
      EXPECT_THROW(fit(p, flat), RegionError);
    }
  }
}

// ------------------------------------------------------ overhangs: layers

TEST(ProxyLayers, AHeightFieldHasNoOverhang) {
  const PreparedProxy p = prepare_proxy(test::small_skirt_dome(), 1, kSafety);
  EXPECT_FALSE(p.has_overhang);
  for (std::size_t f = 0; f < p.triangles.size(); ++f) EXPECT_EQ(p.face_ground[f], 1) << f;
}

TEST(ProxyLayers, TheRoofTilesUndersideAndWhatIsAboveItAreNotGround) {
  const PreparedProxy p = prepare_proxy(test::roof_tile(), 1, kSafety);
  ASSERT_TRUE(p.has_overhang);
  int skirt_under_tile = 0, over_points = 0;
  for (std::size_t f = 0; f < p.triangles.size(); ++f) {
    const Tri& t = p.triangles[f];
    const Vec3d &a = p.points[t[0]], &b = p.points[t[1]], &c = p.points[t[2]];
    const double up = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    const bool flat = a[2] == 0 && b[2] == 0 && c[2] == 0;
    if (up < 0) {
      EXPECT_EQ(p.face_ground[f], 0) << "face " << f << " faces down";
    }
    if (flat) {
      EXPECT_EQ(p.face_ground[f], 1) << "skirt face " << f;
      EXPECT_EQ(p.face_safe[f], 1) << "skirt face " << f;
      const Vec3d m = (a + b + c) / 3.0;
      skirt_under_tile += m[0] > -0.3 && m[0] < 0.3 && std::abs(m[1]) < 0.3;
    }
  }
  EXPECT_GT(skirt_under_tile, 0);  // the skirt continues under the tile and may be cut there
  for (std::size_t v = 0; v < p.points.size(); ++v) {
    if (p.points[v][2] > 0.1) {
      EXPECT_EQ(p.point_over[v], 1) << "tile point " << v;
    }
    over_points += p.point_over[v];
  }
  EXPECT_GT(over_points, 0);
}

TEST(ProxyLayers, TheCutLandsOnTheSkirtUnderTheHorn) {
  PreparedProxy p = prepare_proxy(test::bent_horn(), 1, kSafety);
  ASSERT_TRUE(p.has_overhang);
  pad_proxy(p, 6 * safety_hull_radius(p));
  for (const double stretch : {1.0, 2.5}) {
    FlatRegion flat = polygon_region(24, 1.0, stretch);
    flat.region_id = 7;
    const Similarity2 s = fit(p, flat).similarity;
    const ScaleMesh c = cut(p, flat, s);
    ASSERT_EQ(c.point_over.size(), c.points.size());
    // Every boundary point of the cut lies on the ground at z = 0, none on the horn.
    for (const int v : c.boundary) EXPECT_EQ(c.points[v][2], 0.0);
    // The whole horn is kept (the cut encloses everything that may not be cut).
    int kept_high = 0, proxy_high = 0;
    for (const Vec3d& q : c.points) kept_high += q[2] > 0.2;
    for (const Vec3d& q : p.points) proxy_high += q[2] > 0.2;
    EXPECT_EQ(kept_high, proxy_high);
  }
}

TEST(ProxyChecks, ASelfIntersectingProxyIsRefusedNamingIt) {
  // Two horns, each bent towards the other's base: they cross in the air.
  auto horn = [](double base_x, double direction) {
    RaisedPart part;
    part.inside = Vec2d(base_x, 0);
    part.surface = [=](double t, double q) {
      const double phi = 2.4 * t, k = 1.1 / 2.4, r = 0.2 * (1 - t);
      const Vec3d centre(base_x + direction * k * (1 - std::cos(phi)), 0, k * std::sin(phi));
      const Vec3d normal(direction * std::cos(phi), 0, -direction * std::sin(phi));
      const Vec3d side(0, direction, 0);  // keeps the base ring counter-clockwise
      Vec3d p = centre + r * (std::cos(q) * normal + std::sin(q) * side);
      if (t == 0.0) p[2] = 0.0;
      return p;
    };
    return part;
  };
  const Proxy p = make_lofted_proxy("crossed_horns", {horn(-0.45, 1), horn(0.45, -1)}, 1.2);
  ASSERT_GT(validate_mesh(p.mesh, true).self_intersections, 0);
  try {
    check_proxy(p, kSafety, "mine.obj");
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("mine.obj"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("intersects itself"), std::string::npos) << e.what();
  }
}

TEST(ProxyRotation, RotateDegTurnsTheProxyAboutZ) {
  Proxy p = test::bent_horn();
  const Proxy original = p;
  rotate_proxy(p, 90);
  for (auto v : p.mesh.vertices()) {
    const Vec3d a = original.mesh.point(v), b = p.mesh.point(v);
    EXPECT_NEAR(b[0], -a[1], 1e-12);
    EXPECT_NEAR(b[1], a[0], 1e-12);
    EXPECT_EQ(b[2], a[2]);
  }
  // The horn bent towards +x now bends towards +y: its tip's xy follows.
  const PreparedProxy turned = prepare_proxy(p, 1, kSafety);
  const PreparedProxy plain = prepare_proxy(original, 1, kSafety);
  EXPECT_NEAR(turned.safety_centroid[1], plain.safety_centroid[0], 1e-9);
}

// --------------------------------------------------------- whole runs

struct UserCase {
  std::string mesh;
  int proxy;  // index into proxies()
};

const std::vector<Proxy>& proxies() {
  static const std::vector<Proxy> all = {test::small_skirt_dome(), test::roof_tile(), test::bent_horn()};
  return all;
}

void PrintTo(const UserCase& c, std::ostream* os) { *os << c.mesh << "_" << proxies()[c.proxy].name; }

class UserProxyRuns : public ::testing::TestWithParam<UserCase> {};

TEST_P(UserProxyRuns, AtMostOnePercentBareClosedAndFreeOfIntersections) {
  static TempDir dir;
  const UserCase& c = GetParam();
  const fs::path proxy_file = test::write_proxy(proxies()[c.proxy], dir.path());
  const fs::path mesh_file = test::source_path("configs/meshes/" + c.mesh + ".obj");
  const MeshData input = read_mesh(mesh_file);
  const Topology input_topology = compute_topology(input.mesh);
  double area = 0;
  Vec3d lo = input.mesh.point(VertexHandle(0)), hi = lo;
  for (auto f : input.mesh.faces()) {
    Vec3d q[3];
    int i = 0;
    for (auto v : input.mesh.fv_range(f)) q[i++] = input.mesh.point(v);
    area += 0.5 * ((q[1] - q[0]) % (q[2] - q[0])).norm();
  }
  for (auto v : input.mesh.vertices()) lo.minimize(input.mesh.point(v)), hi.maximize(input.mesh.point(v));
  const double gamma = std::sqrt(area / (1500 * std::sqrt(3.0) / 2));
  // The lateral line: along the longest bounding-box axis, above the top (snapped onto the surface).
  const Vec3d d = hi - lo;
  int axis = 0;
  for (int a = 1; a < 3; ++a) axis = d[a] > d[axis] ? a : axis;
  const int up = (axis + 1) % 3;
  std::ostringstream line;
  for (int s = 0; s <= 8; ++s) {
    Vec3d q = 0.5 * (lo + hi);
    q[axis] = lo[axis] + d[axis] * (0.25 + 0.5 * s / 8.0);
    q[up] = hi[up] + 0.05 * d[up];
    line << (s ? ", " : "") << "[" << q[0] << ", " << q[1] << ", " << q[2] << "]";
  }
  for (const double alpha : {0.0, 0.75, 1.5}) {
    SCOPED_TRACE("alpha " + std::to_string(alpha) + " gamma");
    const std::string yaml = "mesh: " + mesh_file.string() + "\nlateral_line:\n  polyline: [" + line.str() +
                             "]\nscales: {gamma: " + std::to_string(gamma) + ", alpha: " + std::to_string(alpha * gamma) +
                             "}\nproxies: {lateral: " + proxy_file.string() + ", other: " + proxy_file.string() +
                             "}\nmax_failed_fraction: 0.01\n";
    const test::EngineRun run =
        test::run_engine(test::config_from_yaml(yaml), dir, c.mesh + "_" + proxies()[c.proxy].name);
    const auto& scales = run.report["scales"];
    const int regions = scales["regions"].integer();
    EXPECT_GT(regions, 1000);
    EXPECT_LE(scales["bare"]["bare"].integer(), 0.01 * regions);
    EXPECT_EQ(scales["bare"]["bare"].integer(), scales["failed"].integer());
    // Independently of the run: read back, CGAL's validators on the whole mesh.
    const MeshData out = read_mesh(run.output);
    const MeshValidation v = validate_mesh(out.mesh, true);
    EXPECT_EQ(v.closed, input_topology.closed);
    EXPECT_TRUE(v.manifold);
    EXPECT_EQ(v.euler, input_topology.euler);
    EXPECT_EQ(v.self_intersections, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(SpotAndFertility, UserProxyRuns,
                         ::testing::Values(UserCase{"spot", 0}, UserCase{"spot", 1}, UserCase{"spot", 2},
                                           UserCase{"fertility", 0}, UserCase{"fertility", 1},
                                           UserCase{"fertility", 2}),
                         [](const auto& info) { return info.param.mesh + "_" + proxies()[info.param.proxy].name; });
// The armadillo's fingers, ears and claws bend strongly within one region:
// the thin roof tile there needs the smaller scales of resolve.shrink_rounds.
INSTANTIATE_TEST_SUITE_P(Armadillo, UserProxyRuns,
                         ::testing::Values(UserCase{"armadillo", 0}, UserCase{"armadillo", 1},
                                           UserCase{"armadillo", 2}),
                         [](const auto& info) { return info.param.mesh + "_" + proxies()[info.param.proxy].name; });

}  // namespace
}  // namespace scales
