// Every shipped config of the paper's results (configs/*.yaml), run in this
// process at a reduced size (a larger gamma, through the same overrides as
// `--set`), and its output read back and checked independently of the code
// that made it: CGAL's validators on the whole mesh (closed, manifold,
// components, Euler characteristic from the proxies' genera, and the
// whole-mesh self-intersection test, which the default run replaces by the
// per-scale check), the scale count against the growth region's area, and
// what each figure of the paper must show. Full sizes: perf/bench_configs.

#include "engine/mesh/quality.h"
#include "engine/proxies/builtin_shapes.h"
#include "engine_fixtures.h"
#include "graph/run_state.h"
#include "stages/region/intersections.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace scales {
namespace {

namespace fs = std::filesystem;
using test::EngineRun;
using test::TempDir;

struct ConfigCase {
  std::string name;                    //!< configs/<name>.yaml
  std::vector<std::string> overrides;  //!< the reduction
  double gamma;                        //!< the reduced spacing, for the expected count
  bool uniform_size = true;            //!< hexagonal cells of spacing gamma (not graded)
};

const std::vector<ConfigCase>& config_cases() {
  static const std::vector<ConfigCase> cases = {
      {"bent_cylinder", {"scales.gamma=0.3"}, 0.3},
      {"sphere_ring", {"scales.gamma=0.4"}, 0.4},
      {"fish", {"scales.gamma=4"}, 4},
      {"lizard", {"scales.gamma=14"}, 14},
      {"forehead", {"scales.gamma=0.07"}, 0.07},
      {"two_strokes", {"scales.gamma=0.25"}, 0.25},
      {"snake", {"scales.gamma=0.3"}, 0.3},
      {"saddle", {}, 0.4},  // as shipped: 124 scales
      // Graded: its counts and areas are tested in test_sizing.
      {"graded_lizard", {"scales.gamma=22"}, 22, false},
  };
  return cases;
}

struct ConfigRun {
  Config config;
  EngineRun run;
  MeshData input;
  Topology input_topology;
  MeshData output;
};

double face_area(const TriMesh& mesh, FaceHandle f) {
  Vec3d p[3];
  int i = 0;
  for (auto v : mesh.fv_range(f)) p[i++] = mesh.point(v);
  return 0.5 * OpenMesh::cross(p[1] - p[0], p[2] - p[0]).norm();
}

void PrintTo(const ConfigCase& c, std::ostream* os) { *os << c.name; }

//! Each config runs once for the whole file (2 threads); `extra` overrides
//! make a second variant of it.
const ConfigRun& config_run(const std::string& name, const std::vector<std::string>& extra = {}) {
  static TempDir dir;
  static std::map<std::string, ConfigRun> runs;
  std::string key = name;
  for (const auto& e : extra) key += " " + e;
  auto it = runs.find(key);
  if (it != runs.end()) return it->second;
  const auto& cases = config_cases();
  const auto c = std::find_if(cases.begin(), cases.end(), [&](const ConfigCase& k) { return k.name == name; });
  if (c == cases.end()) throw std::runtime_error("no test case for config " + name);
  ConfigRun r;
  std::vector<std::string> overrides = c->overrides;
  overrides.insert(overrides.end(), extra.begin(), extra.end());
  r.config = load_config(test::source_path("configs/" + name + ".yaml"), overrides);
  if (r.config.mesh.is_builtin()) {
    r.input.mesh = make_builtin_shape(r.config.mesh.builtin, r.config.mesh.params);
  } else {
    r.input = read_mesh(r.config.mesh.path);
  }
  r.input_topology = compute_topology(r.input.mesh);
  r.run = test::run_engine(r.config, dir, name + std::to_string(runs.size()));
  r.output = read_mesh(r.run.output);
  return runs.emplace(key, std::move(r)).first->second;
}

class ShippedConfig : public ::testing::TestWithParam<ConfigCase> {};

TEST_P(ShippedConfig, RunsAndItsOutputIsSound) {
  const ConfigRun& r = config_run(GetParam().name);
  EXPECT_EQ(r.run.report["status"].string(), "ok");
  // Closed and manifold where the input is, same components, boundary loops
  // kept, chi = chi_input - 2 * sum of the placed scales' genera.
  test::expect_sound_output(r.run, r.input_topology);
  EXPECT_LE(r.run.report["scales"]["failed"].number(), 0.05 * r.run.report["scales"]["regions"].number());
}

TEST_P(ShippedConfig, ScaleCountFollowsTheGrowthArea) {
  // The growth region's area is the input's minus that of the surface the
  // output keeps bare (kept faces lie on the input surface, refined).
  if (!GetParam().uniform_size) GTEST_SKIP() << "graded sizes: see test_sizing";
  const ConfigRun& r = config_run(GetParam().name);
  double input_area = 0, bare_area = 0;
  for (auto f : r.input.mesh.faces()) input_area += face_area(r.input.mesh, f);
  const auto& ids = r.output.face_properties.at("scale_id");
  for (auto f : r.output.mesh.faces())
    if (ids[f.idx()] < 0) bare_area += face_area(r.output.mesh, f);
  const double gamma = GetParam().gamma;
  const double expected = (input_area - bare_area) / (std::sqrt(3.0) / 2.0 * gamma * gamma);  // hexagonal cells
  const int regions = r.run.report["scales"]["regions"].integer();
  EXPECT_GE(regions, 0.75 * expected) << "growth area " << input_area - bare_area;
  EXPECT_LE(regions, 1.25 * expected) << "growth area " << input_area - bare_area;
  EXPECT_GE(regions, 40);
}

TEST_P(ShippedConfig, NoIntersectingFacesAfterResolution) {
  // The per-scale check of the run, and CGAL's whole-mesh test on the file.
  // Loop subdivision (forehead) comes after the resolution and, being
  // approximating, pulls the thin overhanging scales into their neighbours:
  // the whole-mesh test runs on the same config without it.
  const ConfigRun& shipped = config_run(GetParam().name);
  const bool subdivided = shipped.config.output.subdivision_levels > 0;
  const ConfigRun& r = subdivided ? config_run(GetParam().name, {"output.subdivision_levels=0"}) : shipped;
  EXPECT_EQ(r.run.report["validation"]["self_intersections"].integer(), 0);
  EXPECT_EQ(r.run.report["intersections"]["face_pairs_left"].integer(), 0);
  EXPECT_EQ(validate_mesh(r.output.mesh, true).self_intersections, 0);
}

TEST_P(ShippedConfig, NoSliverTriangles) {
  // Issue 13's bounds on the output read back (the file's triangles, after
  // subdivision where the config asks for it): smallest angle >= 1 degree,
  // 1st percentile of the triangles' smallest angles >= 10. Before the stitch
  // measured its strip on the surface and the flattening gave way where the
  // projection squashes, the bent cylinder, fish and snake here had triangles
  // of 0.2-0.8 degrees.
  const ConfigRun& r = config_run(GetParam().name);
  const AngleFigures angles = angle_figures(r.output.mesh);
  EXPECT_GE(angles.min_degrees, 1.0);
  EXPECT_GE(angles.p1_min_degrees, 10.0);
  EXPECT_EQ(angles.below_1_degree, 0);
}

TEST_P(ShippedConfig, TheResourceEstimateIsWithinAFactorOfTwo) {
  // The estimate made before the refinement (graph/resource_check.h) beside
  // what the run made; the peak memory is checked per process in
  // test_resource_limits (here the process's peak is that of every run so far).
  const ConfigRun& r = config_run(GetParam().name);
  const auto& estimate = r.run.report["estimate"];
  for (const char* figure : {"sites", "refined_faces", "output_faces"}) {
    const double estimated = estimate[figure]["estimated"].number(), actual = estimate[figure]["actual"].number();
    EXPECT_GE(estimated, 0.5 * actual) << figure << ": estimated " << estimated << ", actual " << actual;
    EXPECT_LE(estimated, 2.0 * actual) << figure << ": estimated " << estimated << ", actual " << actual;
  }
}

INSTANTIATE_TEST_SUITE_P(Configs, ShippedConfig, ::testing::ValuesIn(config_cases()),
                         [](const auto& info) { return info.param.name; });

TEST(ShippedConfigFigures, SaddleIntersectionsAreFoundAndResolved) {
  // Fig. 12, the paper's failure case: the spikes lean into each other where
  // the saddle bends up; the per-scale check finds it and lowering resolves it
  // (the whole-mesh CGAL test on the output, above, agrees: none left).
  const ConfigRun& r = config_run("saddle");
  const test::JsonValue& found = r.run.report["intersections"]["found"];
  EXPECT_GT(found["face_pairs"].integer(), 50);
  EXPECT_GT(r.run.report["intersections"]["adjusted"].integer(), 0);
  EXPECT_EQ(r.run.report["intersections"]["face_pairs_left"].integer(), 0);
}

TEST(ShippedConfigFigures, SphereRingGenusEqualsTheNumberOfScales) {
  // Fig. 11: every ring adds a handle.
  const ConfigRun& r = config_run("sphere_ring");
  const int placed = r.run.report["scales"]["placed"].integer();
  ASSERT_GT(placed, 40);
  const Topology out = compute_topology(r.output.mesh);
  EXPECT_TRUE(out.closed);
  EXPECT_EQ(out.genus, placed);
  EXPECT_EQ(out.euler, 2 - 2 * placed);
}

TEST(ShippedConfigFigures, BentCylinderUsesTwoProxiesAndFollowsTheBend) {
  // Fig. 10: spikes on the short lateral line, plates elsewhere, and the
  // scales' o_x follows the tube's axis around the bend.
  const ConfigRun& r = config_run("bent_cylinder");
  std::map<int, int> faces_per_proxy;
  const auto& proxy = r.output.face_properties.at("proxy_id");
  const auto& ids = r.output.face_properties.at("scale_id");
  for (size_t f = 0; f < ids.size(); ++f)
    if (ids[f] >= 0) ++faces_per_proxy[static_cast<int>(proxy[f])];
  EXPECT_EQ(faces_per_proxy.size(), 2u);

  RunOptions options;
  PipelineHooks hooks;
  RunState state(r.config, options, hooks);
  run_squamation(state);
  const double radius = r.config.mesh.params.at("radius");
  const double bend = r.config.mesh.params.at("length") / (r.config.mesh.params.at("bend_angle_deg") * M_PI / 180);
  int wall = 0, along = 0;
  for (const Site& s : state.sites) {
    // The axis point nearest the site: angle phi around the bend's centre (bend, 0, 0).
    const double phi = std::atan2(s.position[2], bend - s.position[0]);
    if (phi < 0.1 || phi > M_PI / 2 - 0.1) continue;  // the caps and their rims
    const Vec3d axis_point(bend * (1 - std::cos(phi)), 0, bend * std::sin(phi));
    if (std::abs((s.position - axis_point).norm() - radius) > 0.05 * radius) continue;
    const Vec3d tangent(std::sin(phi), 0, std::cos(phi));
    ++wall;
    along += std::abs(OpenMesh::dot(s.frame.ox, tangent)) > 0.9;
  }
  ASSERT_GT(wall, 50);
  EXPECT_GE(along, 0.8 * wall) << along << " of " << wall << " wall sites within 26 degrees of the axis";
}

TEST(ShippedConfigFigures, LizardSpinesOnTheLineLongOnesSerratedElsewhere) {
  // Fig. 13: spine_long on the lateral line's sites, spine_serrated elsewhere;
  // the open boundary of the silhouette is kept.
  const ConfigRun& r = config_run("lizard");
  const test::JsonValue& sites = r.run.report["sites"];
  ASSERT_GT(sites["lateral"].integer(), 10);
  ASSERT_GT(sites["total"].integer(), sites["lateral"].integer());
  std::map<int, std::set<int>> scales_per_proxy;
  const auto& proxy = r.output.face_properties.at("proxy_id");
  const auto& ids = r.output.face_properties.at("scale_id");
  for (size_t f = 0; f < ids.size(); ++f)
    if (ids[f] >= 0) scales_per_proxy[static_cast<int>(proxy[f])].insert(static_cast<int>(ids[f]));
  ASSERT_EQ(scales_per_proxy.size(), 2u);
  const int placed = r.run.report["scales"]["placed"].integer();
  const int lateral_scales = static_cast<int>(scales_per_proxy.begin()->second.size());
  EXPECT_EQ(lateral_scales + static_cast<int>(scales_per_proxy.rbegin()->second.size()), placed);
  EXPECT_LE(std::abs(lateral_scales - sites["lateral"].integer()), r.run.report["scales"]["failed"].integer());
  EXPECT_FALSE(r.input_topology.closed);
}

TEST(ShippedConfigFigures, ForeheadIsSubdividedAndStillWatertight) {
  // Fig. 1: four-pronged scales on the painted forehead only, then Loop subdivision.
  const ConfigRun& r = config_run("forehead");
  EXPECT_EQ(r.run.report["subdivision"]["levels"].integer(), 1);
  EXPECT_TRUE(r.run.report["subdivision"]["closed"].boolean());
  const MeshValidation v = validate_mesh(r.output.mesh, true);
  EXPECT_TRUE(v.closed);
  EXPECT_TRUE(v.manifold);
  EXPECT_EQ(v.euler, 2);
  // The report counts the subdivided output's intersecting pairs as CGAL's
  // whole-mesh test on the file does. Loop pulls slivers and thin parts of
  // the scales into each other (394 pairs before the sliver-free cut and
  // stitch); now there are none.
  EXPECT_EQ(r.run.report["subdivision"]["self_intersections"].integer(), v.self_intersections);
  EXPECT_EQ(v.self_intersections, 0);
  EXPECT_GT(r.run.report["subdivision"]["angles"]["median_min_degrees"].number(), 30);
  // The painted part is small: most of the head and body stays bare.
  const auto& ids = r.output.face_properties.at("scale_id");
  int bare = 0;
  for (const double id : ids) bare += id < 0;
  EXPECT_GE(bare, 4 * (r.input_topology.faces - r.run.report["growth"]["input_faces"].integer()));
}

TEST(ShippedConfigFigures, SubdividedSphereHasNoIntersectingPairs) {
  // One and two levels of Loop on the sample sphere: closed, and CGAL's
  // whole-mesh test finds no pair in the file (1,293 and 2,569 with the
  // slivers the cut and stitch used to make).
  TempDir dir;
  for (const char* levels : {"output.subdivision_levels=1", "output.subdivision_levels=2"}) {
    SCOPED_TRACE(levels);
    const Config config = load_config(test::source_path("configs/example_sphere.yaml"), {levels});
    const test::EngineRun run = test::run_engine(config, dir, levels[sizeof("output.subdivision_levels=") - 1] == '1'
                                                                  ? "one_level" : "two_levels");
    const MeshValidation v = validate_mesh(read_mesh(run.output).mesh, true);
    EXPECT_TRUE(v.closed);
    EXPECT_EQ(v.self_intersections, 0);
    EXPECT_EQ(run.report["subdivision"]["self_intersections"].integer(), 0);
  }
}

TEST(ShippedConfigFigures, PairsThatLoopMakesAreFoundAndResolved) {
  // configs/lizard.yaml at gamma 14 with one Loop level: Loop pulls
  // scales' narrow strips, next to where their raised parts reach the region
  // boundary, into the scales themselves: 38 face pairs, none before Loop,
  // in 3 of its 207 scales. (Since the stitch measures its strip on the
  // surface, Loop leaves the bent cylinder, fish and spheres free of pairs at
  // every gamma tried; the lizard's spines are the thinnest proxy shipped.)
  // Without the resolution, the report's count is CGAL's whole-mesh test on
  // the file, and the per-scale detection on the file read back (split by
  // its scale ids) finds the same pairs. With it (the default), lowering
  // does not clear them, each such scale keeps its surface patch, and the
  // output is closed where the input is, has the input's Euler
  // characteristic and no pair, the same bytes for one and two threads.
  TempDir dir;
  const std::string path = test::source_path("configs/lizard.yaml");
  const test::EngineRun unresolved = test::run_engine(
      load_config(path, {"scales.gamma=14", "output.subdivision_levels=1", "resolve.enabled=false",
                         "validation.self_intersections=full"}),
      dir, "unresolved");
  const MeshData out = read_mesh(unresolved.output);
  const MeshValidation v = validate_mesh(out.mesh, true);
  EXPECT_GT(v.self_intersections, 0);
  EXPECT_EQ(unresolved.report["subdivision"]["self_intersections"].integer(), v.self_intersections);
  const auto& ids = out.face_properties.at("scale_id");
  std::vector<int> scale_id(ids.begin(), ids.end());
  const int regions = unresolved.report["scales"]["regions"].integer();
  EXPECT_EQ(detect_subdivided_intersections(out.mesh, scale_id, regions).face_pairs(), v.self_intersections);

  const Config config = load_config(path, {"scales.gamma=14", "output.subdivision_levels=1"});
  const test::EngineRun resolved = test::run_engine(config, dir, "resolved");
  const test::JsonValue& sub = resolved.report["subdivision"];
  EXPECT_EQ(sub["face_pairs_before_resolution"].integer(), v.self_intersections);
  EXPECT_EQ(sub["self_intersections"].integer(), 0);
  ASSERT_GE(sub["rounds"].array().size(), 1u);
  int taken_back = 0;
  for (const test::JsonValue& round : sub["rounds"].array()) taken_back += round["taken_back"].integer();
  EXPECT_GE(taken_back, 1);
  EXPECT_EQ(resolved.report["scales"]["bare"]["bare"].integer(), taken_back);
  EXPECT_LE(taken_back, 0.02 * regions);
  const MeshData final_out = read_mesh(resolved.output);
  const MeshValidation w = validate_mesh(final_out.mesh, true);
  EXPECT_EQ(w.closed, resolved.report["input"]["closed"].boolean());
  EXPECT_TRUE(w.manifold);
  EXPECT_EQ(w.euler, resolved.report["input"]["euler"].integer());
  EXPECT_EQ(w.self_intersections, 0);
  const test::EngineRun one_thread = test::run_engine(config, dir, "one_thread", 1);
  EXPECT_EQ(test::read_bytes(one_thread.output), test::read_bytes(resolved.output));
}

TEST(ShippedConfigFigures, TwoStrokesEachSeedAndOrientTheirOwnSide) {
  // Section 6: the front (z > 0) follows the equator line, o_x ~ +-e_x; the
  // back (z < 0) follows the meridian, o_x ~ +-e_y. Checked on the sites
  // nearest each line's middle.
  const ConfigRun& r = config_run("two_strokes");
  RunOptions options;
  PipelineHooks hooks;
  RunState state(r.config, options, hooks);
  run_squamation(state);
  int lateral_per_line[2] = {0, 0};
  int front = 0, front_along = 0, back = 0, back_along = 0;
  for (const Site& s : state.sites) {
    if (s.lateral && s.line >= 0 && s.line < 2) ++lateral_per_line[s.line];
    const Vec3d& p = s.position;
    if (p[2] > 0.8) {
      ++front;
      front_along += std::abs(s.frame.ox[0]) > 0.9;
    } else if (p[2] < -0.8) {
      ++back;
      back_along += std::abs(s.frame.ox[1]) > 0.9;
    }
  }
  EXPECT_GT(lateral_per_line[0], 3);
  EXPECT_GT(lateral_per_line[1], 3);
  ASSERT_GT(front, 5);
  ASSERT_GT(back, 5);
  EXPECT_GE(front_along, 0.8 * front);
  EXPECT_GE(back_along, 0.8 * back);
}

}  // namespace
}  // namespace scales
