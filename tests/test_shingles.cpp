// Imbricate scales (paper Figs. 2 and 6): the built-in shingle and
// keeled_shingle, their parameters in the config and on the command line,
// Proxy::reach_above (what of the raised part may reach past the cell), and
// whole runs in which each scale's free rear lies over its neighbour,
// measured independently of the engine by casting rays with CGAL's AABB tree.

#include "engine_fixtures.h"
#include "region_fixtures.h"

#include "engine/config/config.h"
#include "engine/core/errors.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/validation.h"
#include "engine/proxies/proxy.h"
#include "graph/region_chain.h"
#include "stages/barrier/proxy_choice.h"
#include "stages/region/pad_proxy.h"
#include "stages/region/prepare_proxy.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <map>
#include <vector>

namespace scales {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

constexpr double kSafety = 0.05;

double max_height(const Proxy& p) {
  double z = 0;
  for (auto v : p.mesh.vertices()) z = std::max(z, p.mesh.point(v)[2]);
  return z;
}

//! xy extent of the raised part (vertices above z = 0).
std::pair<Vec2d, Vec2d> raised_box(const Proxy& p) {
  Vec2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (auto v : p.mesh.vertices()) {
    const Vec3d q = p.mesh.point(v);
    if (q[2] <= 0) continue;
    lo.minimize(Vec2d(q[0], q[1]));
    hi.maximize(Vec2d(q[0], q[1]));
  }
  return {lo, hi};
}

TEST(Shingles, DefaultsAreTheParametersLeftOut) {
  for (const std::string name : {"shingle", "keeled_shingle"}) {
    SCOPED_TRACE(name);
    const auto& decl = builtin_proxy_params(name);
    ASSERT_EQ(decl.size(), 9u);
    std::map<std::string, double> defaults;
    for (const ShapeParam& p : decl) defaults[p.name] = p.default_value;
    const Proxy plain = make_builtin_proxy(name), given = make_builtin_proxy(name, defaults);
    ASSERT_EQ(plain.mesh.n_vertices(), given.mesh.n_vertices());
    for (auto v : plain.mesh.vertices()) EXPECT_EQ(plain.mesh.point(v), given.mesh.point(v));
    EXPECT_EQ(plain.reach_above, given.reach_above);
  }
  // The others take none, and keep every raised point within the cell.
  EXPECT_TRUE(builtin_proxy_params("plate").empty());
  EXPECT_TRUE(std::isinf(make_builtin_proxy("plate").reach_above));
}

TEST(Shingles, ThePlateRisesAlongXAtTheLiftAngleAndReachesPastItsCell) {
  const Proxy s = make_builtin_proxy("shingle");
  const auto [lo, hi] = raised_box(s);
  // Length along x (o_x, the flow), the default 1.6 minus the slot's half width.
  EXPECT_NEAR(hi[0] - lo[0], 1.6, 0.08);
  EXPECT_NEAR(hi[1] - lo[1], 2 * 0.62, 0.02);
  // The chord from the anchor to the tip rises at lift_deg (14).
  EXPECT_NEAR(max_height(s), 1.6 * std::tan(14 * M_PI / 180), 0.05);
  // Steeper lift, higher tip; a longer overhang, a lower reach height.
  const Proxy steep = make_builtin_proxy("shingle", {{"lift_deg", 25}});
  EXPECT_NEAR(max_height(steep), 1.6 * std::tan(25 * M_PI / 180), 0.06);
  const Proxy longer = make_builtin_proxy("shingle", {{"overhang", 0.5}});
  EXPECT_LT(longer.reach_above, s.reach_above);
  EXPECT_GT(s.reach_above, kSafety);
  EXPECT_LT(s.reach_above, max_height(s));
  // The keel: the keeled scale's top centre line stands above its flanks.
  const Proxy keeled = make_builtin_proxy("keeled_shingle"),
              flat = make_builtin_proxy("keeled_shingle", {{"keel", 0}});
  EXPECT_GT(max_height(keeled), max_height(flat) + 0.02);
}

TEST(Shingles, AreSoundProxiesForAnyParameters) {
  const std::vector<std::map<std::string, double>> cases = {
      {}, {{"lift_deg", 2}}, {{"lift_deg", 40}}, {{"thickness", 0.3}}, {{"rim", 0.1}}, {{"point", 1.5}},
      {{"overhang", 0}}, {{"overhang", 0.7}, {"length", 4}}, {{"width", 0.1}}, {{"keel", 0.3}}};
  for (const std::string name : {"shingle", "keeled_shingle"}) {
    for (const auto& params : cases) {
      SCOPED_TRACE(name + " " + (params.empty() ? "defaults" : params.begin()->first));
      const Proxy p = make_builtin_proxy(name, params);
      EXPECT_NO_THROW(check_proxy(p, kSafety, name));
      const MeshValidation v = validate_mesh(p.mesh, true);
      EXPECT_TRUE(v.manifold);
      EXPECT_EQ(v.euler, 1);  // a disk
      EXPECT_EQ(v.self_intersections, 0);
    }
  }
}

TEST(Shingles, BadParametersNameTheKeyAndTheRange) {
  try {
    make_builtin_proxy("shingle", {{"lift", 10}});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("params.lift: unknown parameter of built-in proxy 'shingle'"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("lift_deg"), std::string::npos);
  }
  try {
    make_builtin_proxy("keeled_shingle", {{"lift_deg", 60}});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("params.lift_deg = 60 is out of range: must be >= 2 and <= 40"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(make_builtin_proxy("plate", {{"length", 1}}), ConfigError);
}

TEST(Shingles, TheHullTheFitEnclosesLeavesTheOverhangOut) {
  const Proxy s = make_builtin_proxy("shingle");
  const PreparedProxy p = prepare_proxy(s, 0, kSafety);
  double hull_max_x = -1e9;
  for (const Vec2d& q : p.safety_hull) hull_max_x = std::max(hull_max_x, q[0]);
  const auto [lo, hi] = raised_box(s);
  // The overhang, 30 % of the length, lies past the hull (within a row of
  // the loft's vertices where the plate crosses reach_above).
  EXPECT_NEAR(hi[0] - hull_max_x, 0.3 * 1.6, 0.12);
  // With the overhang held within the cell, the hull is the raised part's.
  Proxy held = s;
  held.reach_above = std::numeric_limits<double>::infinity();
  const PreparedProxy q = prepare_proxy(held, 0, kSafety);
  double held_max_x = -1e9;
  for (const Vec2d& r : q.safety_hull) held_max_x = std::max(held_max_x, r[0]);
  EXPECT_NEAR(held_max_x, hi[0], 1e-9);
  // The centroid the fit starts from moves forward with the hull.
  EXPECT_LT(p.safety_centroid[0], q.safety_centroid[0] - 0.05);
}

// ------------------------------------------------------------------ config

TEST(ShingleConfig, ABuiltinWithParamsAndAFileWithReachAbove) {
  TempDir dir;
  const fs::path file = dir / "tile.obj";
  write_mesh(file, make_builtin_proxy("shingle").mesh);
  const std::string yaml = "mesh: builtin:flat_patch\nlateral_line: {polyline: [[-0.8, 0, 0], [0.8, 0, 0]]}\n"
                           "proxies:\n  lateral: {builtin: shingle, params: {lift_deg: 20, overhang: 0.4}}\n"
                           "  other: {file: " + file.string() + ", reach_above: 0.2}\n";
  const Config c = test::config_from_yaml(yaml);
  const ProxySpec& lateral = c.proxies.lateral.first();
  EXPECT_EQ(lateral.builtin, "shingle");
  EXPECT_EQ(lateral.params, (std::map<std::string, double>{{"lift_deg", 20}, {"overhang", 0.4}}));
  EXPECT_EQ(lateral.source, "builtin:shingle(lift_deg=20, overhang=0.4)");
  const Proxy built = make_spec_proxy(lateral, kSafety);
  EXPECT_DOUBLE_EQ(built.reach_above, make_builtin_proxy("shingle", lateral.params).reach_above);
  const ProxySpec& other = c.proxies.other.first();
  EXPECT_FALSE(other.is_builtin());
  ASSERT_TRUE(other.reach_above.has_value());
  // A user's file: its own reach is +inf unless the config gives one.
  const Proxy loaded = make_spec_proxy(other, kSafety);
  EXPECT_EQ(loaded.reach_above, 0.2);
  EXPECT_EQ(loaded.mesh.n_faces(), make_builtin_proxy("shingle").mesh.n_faces());
}

TEST(ShingleConfig, MistakesNameTheKeyLineAndColumn) {
  const std::string head = "mesh: builtin:flat_patch\nlateral_line: {polyline: [[-0.8, 0, 0], [0.8, 0, 0]]}\nproxies:\n";
  auto error = [&](const std::string& other) {
    try {
      test::config_from_yaml(head + "  other: " + other + "\n");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("{builtin: shingle, params: {lift_dg: 10}}")
                .find("<test config>:4:38: proxies.other.params.lift_dg: unknown parameter of built-in proxy "
                      "shingle (did you mean 'lift_deg'?)"),
            std::string::npos)
      << error("{builtin: shingle, params: {lift_dg: 10}}");
  EXPECT_NE(error("{builtin: shingle, params: {lift_deg: 90}}").find("proxies.other.params.lift_deg: must be >= 2 and <= 40"),
            std::string::npos)
      << error("{builtin: shingle, params: {lift_deg: 90}}");
  EXPECT_NE(error("{builtin: plate, params: {length: 1}}").find("unknown parameter of built-in proxy plate (it has none)"),
            std::string::npos);
  EXPECT_NE(error("{builtin: shingel}").find("unknown built-in proxy 'shingel' (did you mean 'shingle'?)"),
            std::string::npos)
      << error("{builtin: shingel}");
  EXPECT_NE(error("{params: {lift_deg: 10}}").find("give one of 'builtin'"), std::string::npos);
  EXPECT_NE(error("{builtin: shingle, reach_above: 0}").find("proxies.other.reach_above: must be > 0"),
            std::string::npos);
  EXPECT_NE(error("{builtin: shingle, size: 2}").find("proxies.other.size"), std::string::npos)
      << error("{builtin: shingle, size: 2}");
}

TEST(ShingleConfig, TheCommandLineTakesParams) {
  TempDir dir;
  const auto ok = test::run_scales({"proxy", "keeled_shingle", "--param", "lift_deg=20", "--param", "keel=0.1", "-o",
                                    (dir / "k.ply").string()},
                                   dir);
  EXPECT_EQ(ok.exit_code, 0) << ok.stderr_text;
  const MeshData written = read_mesh(dir / "k.ply");
  EXPECT_EQ(written.mesh.n_faces(), make_builtin_proxy("keeled_shingle", {{"lift_deg", 20}, {"keel", 0.1}}).mesh.n_faces());
  const auto malformed = test::run_scales({"proxy", "shingle", "--param", "lift_deg", "-o", (dir / "x.ply").string()}, dir);
  EXPECT_EQ(malformed.exit_code, 64);
  EXPECT_NE(malformed.stderr_text.find("--param lift_deg: expected KEY=NUMBER"), std::string::npos) << malformed.stderr_text;
  const auto unknown = test::run_scales({"proxy", "shingle", "--param", "tilt=3", "-o", (dir / "y.ply").string()}, dir);
  EXPECT_EQ(unknown.exit_code, 78);
  EXPECT_NE(unknown.stderr_text.find("params.tilt: unknown parameter"), std::string::npos) << unknown.stderr_text;
  EXPECT_FALSE(fs::exists(dir / "x.ply"));
  EXPECT_FALSE(fs::exists(dir / "y.ply"));
}

TEST(Shingles, TheOverhangLiftRaisesOnlyWhatLiesAboveReachAbove) {
  // DeformParams::overhang_lift, on a planar region (where the deformation
  // is exactly the mapped scale): z -> H + f (z - H) above H = reach_above,
  // in proxy units; below H every point stays where it was, the weld bit
  // for bit; the topology is the same.
  PreparedProxy p = prepare_proxy(make_builtin_proxy("shingle"), 0, kSafety);
  pad_proxy(p, 3.2 * safety_hull_radius(p));
  ASSERT_TRUE(std::isfinite(p.reach_above));
  const test::RegionCase c = test::hexagon_case(6, 1.0);
  auto chain = [&](double lift) {
    SynthesisParams params = synthesis_params(Config{});
    params.deform.overhang_lift = lift;
    const RegionInputs in{c.surface, c.region, p, params};
    RegionJob job;
    job.region_id = c.region.id;
    for (RegionStep step : kRegionStepOrder) run_region_step(step, in, job);
    return job;
  };
  const RegionJob plain = chain(1.0), lifted = chain(2.0);
  ASSERT_EQ(plain.patch.points.size(), lifted.patch.points.size());
  EXPECT_EQ(plain.patch.triangles, lifted.patch.triangles);
  EXPECT_EQ(plain.stitched.points, lifted.stitched.points);  // the cut and stitch do not depend on it
  // The placed height over the proxy height (one factor on a planar region), from the points below H.
  double world_per_proxy = 0;
  for (std::size_t i = 0; i < plain.patch.points.size(); ++i) {
    const double z = plain.stitched.points[i][2];
    if (z > 0.5 * p.reach_above && z <= p.reach_above) world_per_proxy = plain.patch.points[i][2] / z;
  }
  ASSERT_GT(world_per_proxy, 0);
  int above = 0, below = 0;
  for (std::size_t i = 0; i < plain.patch.points.size(); ++i) {
    const double z = plain.stitched.points[i][2];
    const Vec3d &a = plain.patch.points[i], &b = lifted.patch.points[i];
    if (plain.patch.global_id[i] >= 0) {
      EXPECT_EQ(a, b) << "ring-1 point " << i;
    }
    if (z <= p.reach_above) {
      ++below;
      EXPECT_NEAR((a - b).norm(), 0, 1e-12) << "point " << i << " at proxy height " << z;
    } else {
      ++above;
      // xy stays, the height above H doubles.
      EXPECT_NEAR(b[0], a[0], 1e-9);
      EXPECT_NEAR(b[1], a[1], 1e-9);
      EXPECT_NEAR(b[2] - a[2], world_per_proxy * (z - p.reach_above), 1e-9) << "point " << i;
    }
  }
  EXPECT_GT(above, 50);
  EXPECT_GT(below, 200);
}

// ------------------------------------------------------------- whole runs

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Triangles = std::vector<K::Triangle_3>;
using Primitive = CGAL::AABB_triangle_primitive<K, Triangles::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

//! The fraction of the scales' area that lies under another scale: a ray
//! from each scale face's centroid along its scale's mean normal that meets
//! a face of another scale (the figure, independent of the engine).
//! `scales_covered`: the fraction of scales with at least 5 % of their area
//! covered so.
double covered_fraction(const MeshData& out, double& scales_covered) {
  const TriMesh& mesh = out.mesh;
  const std::vector<double>& id = out.face_properties.at("scale_id");
  Triangles triangles;
  std::vector<int> scale_of;
  std::map<int, Vec3d> mean_normal;
  for (auto f : mesh.faces()) {
    Vec3d p[3];
    int k = 0;
    for (auto v : mesh.fv_range(f)) p[k++] = mesh.point(v);
    triangles.emplace_back(K::Point_3(p[0][0], p[0][1], p[0][2]), K::Point_3(p[1][0], p[1][1], p[1][2]),
                           K::Point_3(p[2][0], p[2][1], p[2][2]));
    scale_of.push_back(static_cast<int>(id[f.idx()]));
    if (id[f.idx()] < 0) continue;
    // OpenMesh's vectors start uninitialised: the map's new entries are set.
    const auto [it, added] = mean_normal.try_emplace(scale_of.back(), Vec3d(0, 0, 0));
    it->second += 0.5 * ((p[1] - p[0]) % (p[2] - p[0]));
  }
  Tree tree(triangles.begin(), triangles.end());
  std::map<int, std::pair<double, double>> area;  // per scale: covered, total
  double covered = 0, total = 0;
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    const int s = scale_of[f];
    if (s < 0) continue;
    const K::Triangle_3& t = triangles[f];
    const double a = std::sqrt(t.squared_area());
    const Vec3d n = mean_normal[s].normalized();
    const K::Point_3 c = CGAL::centroid(t);
    std::vector<Tree::Primitive_id> hits;
    tree.all_intersected_primitives(K::Ray_3(c, K::Vector_3(n[0], n[1], n[2])), std::back_inserter(hits));
    bool under = false;
    for (const auto& h : hits) {
      const int other = scale_of[static_cast<std::size_t>(h - triangles.begin())];
      under = under || (other >= 0 && other != s);
    }
    area[s].second += a;
    total += a;
    if (under) area[s].first += a, covered += a;
  }
  int many = 0;
  for (const auto& [s, ct] : area) many += ct.first >= 0.05 * ct.second;
  scales_covered = static_cast<double>(many) / static_cast<double>(area.size());
  return covered / total;
}

TEST(ShingleRuns, OnAFlatPatchEachRearLiesOverItsNeighbourWithoutTouchingIt) {
  static TempDir dir;
  const std::string base = "mesh: builtin:flat_patch\nmesh_params: {size: 4.0, resolution: 64}\n"
                           "lateral_line: {polyline: [[-1.8, 0, 0], [1.8, 0, 0]]}\nscales: {gamma: 0.5, alpha: 0.0}\n"
                           "max_failed_fraction: 0\nvalidation: {self_intersections: full}\n";
  std::map<std::string, double> coverage, covered_scales;
  for (const std::string proxy : {"shingle", "keeled_shingle", "plate"}) {
    SCOPED_TRACE(proxy);
    const Config c = test::config_from_yaml(base + "proxies: {lateral: builtin:" + proxy + ", other: builtin:" + proxy + "}\n");
    const test::EngineRun run = test::run_engine(c, dir, proxy);
    const auto& scales = run.report["scales"];
    EXPECT_EQ(scales["failed"].integer(), 0);
    EXPECT_GT(scales["placed"].integer(), 60);
    EXPECT_EQ(run.report["validation"]["self_intersections"].integer(), 0);
    // Independently: CGAL's whole-mesh test on the file, and the rays.
    const MeshData out = read_mesh(run.output);
    const MeshValidation v = validate_mesh(out.mesh, true);
    EXPECT_TRUE(v.manifold);
    EXPECT_EQ(v.euler, 1);  // the flat patch is a disk
    EXPECT_EQ(v.self_intersections, 0);
    double scales_covered = 0;
    coverage[proxy] = covered_fraction(out, scales_covered);
    covered_scales[proxy] = scales_covered;

    std::cout << proxy << ": " << 100 * coverage[proxy] << " % of the scaled area under another scale, "
              << 100 * scales_covered << " % of the scales at least 5 % covered\n";
  }
  // On a flat skin the plate stays within its cell; the shingles' rears lie
  // over their neighbours' fronts: most scales are partly covered (measured:
  // shingle 5.7 % of the area and 64 % of the scales, keeled 8.3 % and 88 %;
  // the area counts the undersides, which nothing covers).
  EXPECT_LT(coverage["plate"], 0.005);
  for (const std::string proxy : {"shingle", "keeled_shingle"}) {
    EXPECT_GT(coverage[proxy], 0.04) << proxy;
    EXPECT_GT(covered_scales[proxy], 0.5) << proxy;
  }
}

//! A run of configs/snake.yaml, with `overrides`, checked as a user would:
//! CGAL's whole-mesh tests on the file and the rays of covered_fraction.
struct SnakeRun {
  test::EngineRun run;
  MeshValidation validation;
  double covered_area = 0, covered_scales = 0;
};

SnakeRun run_snake(const TempDir& dir, const std::string& name, const std::vector<std::string>& overrides = {}) {
  SnakeRun s;
  s.run = test::run_engine(load_config(test::source_path("configs/snake.yaml"), overrides), dir, name);
  const MeshData out = read_mesh(s.run.output);
  s.validation = validate_mesh(out.mesh, true);
  s.covered_area = covered_fraction(out, s.covered_scales);
  std::cout << name << ": " << 100 * s.covered_area << " % of the scaled area under another scale, "
            << 100 * s.covered_scales << " % of the scales at least 5 % covered, "
            << s.run.report["scales"]["bare"]["bare"].integer() << " of " << s.run.report["scales"]["regions"].integer()
            << " regions bare\n";
  return s;
}

//! configs/snake.yaml as shipped, run once for the tests below.
const SnakeRun& shipped_snake() {
  static TempDir dir;
  static const SnakeRun s = run_snake(dir, "snake");
  return s;
}

TEST(ShingleRuns, TheSnakeIsImbricateClosedAndFreeOfIntersections) {
  // configs/snake.yaml at full size (598 regions, about 3 s): keeled
  // shingles along the bent cylinder, each rear over the next scale's front
  // (measured: 28 % of the area, 98 % of the scales; none bare, 14 without
  // the resolution's smaller scales, resolve.shrink_rounds).
  const SnakeRun& s = shipped_snake();
  const auto& report = s.run.report;
  EXPECT_EQ(report["status"].string(), "ok");
  EXPECT_LE(report["scales"]["bare"]["fraction"].number(), 0.01);
  EXPECT_GT(report["scales"]["regions"].integer(), 500);
  EXPECT_TRUE(s.validation.closed);
  EXPECT_TRUE(s.validation.manifold);
  EXPECT_EQ(s.validation.euler, 2);  // the capped tube is a sphere, and so is the output
  EXPECT_EQ(s.validation.self_intersections, 0);
  EXPECT_GE(s.covered_area, 0.25);
  EXPECT_GE(s.covered_scales, 0.70);
  // The overlapping pairs were resolved by lifting the overhangs first.
  const auto& found = report["intersections"];
  EXPECT_GT(found["found"]["scale_pairs"].integer(), 20);
  EXPECT_GT(found["lift_rounds"].array().size(), 0u);
  EXPECT_GT(found["lifted"].integer(), 20);
  EXPECT_LE(found["max_overhang_lift"].number(), 3.0);
  EXPECT_EQ(found["face_pairs_left"].integer(), 0);
  // Most neighbours' skins were certified embedded together, and their
  // tests spared (each pair of the 598 scales counted once).
  EXPECT_GT(found["pairs_certified_by_skins"].integer(), 2 * report["scales"]["regions"].integer());
  // The scales that the lift left in a pair were kept
  // smaller instead of bare.
  EXPECT_EQ(report["scales"]["bare"]["bare"].integer(), 0);
  EXPECT_GT(found["footprint_shrunk"].integer(), 0);
  // The lifts are synthesised in parallel and applied in region order: one
  // thread gives the same bytes.
  TempDir dir;
  const test::EngineRun one = test::run_engine(load_config(test::source_path("configs/snake.yaml")), dir, "one", 1);
  EXPECT_EQ(test::read_bytes(one.output), test::read_bytes(s.run.output));
}

TEST(ShingleRuns, LiftingTheOverhangsLeavesFewerScalesBareThanNoLift) {
  // The same snake with resolve.max_lift = 1 (no lifting; imbricate scales
  // are not lowered either, see resolve_intersections), both without the
  // smaller scales that would clear what either leaves
  // (resolve.shrink_rounds = 0): measured 22 bare against 14.
  TempDir dir;
  const SnakeRun lifted = run_snake(dir, "lifted", {"resolve.shrink_rounds=0", "max_failed_fraction=1"});
  const SnakeRun lowered =
      run_snake(dir, "lowered", {"resolve.max_lift=1", "resolve.shrink_rounds=0", "max_failed_fraction=1"});
  // What the lift leaves bare, its causes say, the lifted overhang among
  // them (measured 7 of 14; the other 7 intersect themselves).
  int by_cause = 0, lifted_overhang = 0;
  for (const auto& cause : lifted.run.report["scales"]["bare"]["causes"].array()) {
    by_cause += cause["regions"].integer();
    if (cause["cause"].string() == "the lifted overhang still meets the scale under it or the skin")
      lifted_overhang = cause["regions"].integer();
  }
  EXPECT_EQ(by_cause, lifted.run.report["scales"]["bare"]["bare"].integer());
  EXPECT_GT(lifted_overhang, 0);
  // Each reason says what was tried: no imbricate scale was lowered, and no
  // smaller footprint was tried (resolve.shrink_rounds = 0).
  int lifted_reasons = 0;
  for (const auto& failure : lifted.run.report["scales"]["failures"].array()) {
    const std::string reason = failure["reason"].string();
    EXPECT_NE(reason.find(" at full height"), std::string::npos) << reason;
    EXPECT_EQ(reason.find("smaller-footprint"), std::string::npos) << reason;
    lifted_reasons += reason.find("after its overhang was lifted") != std::string::npos;
  }
  EXPECT_GE(lifted_reasons, lifted_overhang);
  EXPECT_EQ(lowered.run.report["intersections"]["lift_rounds"].array().size(), 0u);
  EXPECT_EQ(lowered.run.report["intersections"]["lifted"].integer(), 0);
  EXPECT_EQ(lowered.validation.self_intersections, 0);
  EXPECT_LT(lifted.run.report["scales"]["bare"]["bare"].integer(),
            lowered.run.report["scales"]["bare"]["bare"].integer());
}

}  // namespace
}  // namespace scales
