// The whole pipeline in-process (run_pipeline) on built-in shapes: the written
// mesh read back and validated with CGAL, genus accounting with a genus-1
// proxy, zero self-intersections with `plate` on convex shapes, identical bytes
// for 1 and 2 threads, forced region failures falling back to their surface
// patch, the max_failed_fraction limit, Loop subdivision, and the report.

#include "engine/core/errors.h"
#include "engine/proxies/builtin_shapes.h"
#include "engine_fixtures.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <numeric>
#include <regex>
#include <set>
#include <string>

namespace scales {
namespace {

namespace fs = std::filesystem;
using test::EngineRun;
using test::TempDir;


//! The unit sphere (convex, genus 0) with a lateral line along a quarter of the equator.
std::string sphere_yaml(double gamma, const std::string& proxies = "{lateral: builtin:plate, other: builtin:plate}") {
  return "mesh: builtin:sphere\n"
         "mesh_params: {radius: 1.0, subdivisions: 4}\n"
         "lateral_line:\n"
         "  polyline: [[0, -1, 0], [0.7071, -0.7071, 0], [1, 0, 0], [0.7071, 0.7071, 0], [0, 1, 0]]\n"
         "scales: {gamma: " + std::to_string(gamma) + "}\n"
         "proxies: " + proxies + "\n";
}

//! The closed cylinder (convex), lateral line along its side.
std::string cylinder_yaml() {
  return "mesh: builtin:cylinder\n"
         "lateral_line:\n"
         "  polyline: [[0.5, 0, -0.8], [0.5, 0, 0], [0.5, 0, 0.8]]\n"
         "scales: {gamma: 0.25}\n";
}

//! The torus (genus 1), lateral line along a quarter of its outer equator.
std::string torus_yaml() {
  return "mesh: builtin:torus\n"
         "lateral_line:\n"
         "  polyline: [[1.35, 0, 0], [0.9546, 0.9546, 0], [0, 1.35, 0]]\n"
         "scales: {gamma: 0.3}\n";
}

//! The bent cylinder (paper Fig. 10), lateral line along the top of the bend.
std::string bent_cylinder_yaml() {
  return "mesh: builtin:bent_cylinder\n"
         "lateral_line:\n"
         "  polyline: [[0.0508, 0.5, 0.5059], [0.4448, 0.5, 1.4379], [1.1706, 0.5, 2.1428], [2.1137, 0.5, 2.5094]]\n"
         "scales: {gamma: 0.3}\n";
}

Topology input_topology(const Config& config) {
  return compute_topology(make_builtin_shape(config.mesh.builtin, config.mesh.params));
}

//! Runs of the shared configs, each computed once for the whole file (2 threads).
class EngineRuns : public ::testing::Test {
protected:
  struct Cached {
    Config config;
    EngineRun run;
    Topology input;
  };
  static const Cached& cached(const std::string& name, const std::string& yaml) {
    static std::mutex mutex;
    static std::map<std::string, Cached> runs;
    std::lock_guard<std::mutex> lock(mutex);
    auto it = runs.find(name);
    if (it == runs.end()) {
      Cached c;
      c.config = test::config_from_yaml(yaml);
      c.input = input_topology(c.config);
      c.run = test::run_engine(c.config, dir(), name);
      it = runs.emplace(name, std::move(c)).first;
    }
    return it->second;
  }
  static const Cached& sphere() { return cached("sphere", sphere_yaml(0.25)); }
  static const TempDir& dir() {
    static TempDir d;
    return d;
  }
};

// ------------------------------------------------------------ built-in shapes

TEST_F(EngineRuns, SphereIsClosedManifoldWithOneScalePerPlacedRegion) {
  const Cached& c = sphere();
  ASSERT_TRUE(c.input.closed);
  test::expect_sound_output(c.run, c.input);
  EXPECT_EQ(c.run.report["validation"]["euler"].integer(), 2);
  EXPECT_GT(c.run.report["scales"]["regions"].integer(), 100);
}

TEST_F(EngineRuns, TorusKeepsGenusOne) {
  const Cached& c = cached("torus", torus_yaml());
  ASSERT_EQ(c.input.genus, 1);
  test::expect_sound_output(c.run, c.input);
  EXPECT_EQ(c.run.report["validation"]["euler"].integer(), 0);
}

TEST_F(EngineRuns, BentCylinder) {
  const Cached& c = cached("bent_cylinder", bent_cylinder_yaml());
  test::expect_sound_output(c.run, c.input);
}

TEST_F(EngineRuns, RingProxiesAddOneHandleEach) {
  // `ring` has genus 1: chi drops by 2 for every placed ring scale.
  const Cached& c = cached("ring", sphere_yaml(0.35, "{lateral: builtin:plate, other: builtin:ring}"));
  test::expect_sound_output(c.run, c.input);
  const MeshData data = read_mesh(c.run.output);
  // Which scales are rings: the PLY's proxy_id (1 = `other`).
  std::set<int> ring_scales;
  const auto& sid = data.face_properties.at("scale_id");
  const auto& pid = data.face_properties.at("proxy_id");
  for (size_t f = 0; f < sid.size(); ++f)
    if (sid[f] >= 0 && pid[f] == 1) ring_scales.insert(static_cast<int>(sid[f]));
  ASSERT_GT(ring_scales.size(), 10u);
  EXPECT_EQ(c.run.report["scales"]["genus_added"].integer(), static_cast<int>(ring_scales.size()));
  EXPECT_EQ(compute_topology(data.mesh).euler, 2 - 2 * static_cast<int>(ring_scales.size()));
}

TEST_F(EngineRuns, NoSelfIntersectionsWithPlateOnConvexShapes) {
  for (const Cached* c : {&sphere(), &cached("cylinder", cylinder_yaml())}) {
    SCOPED_TRACE(c->config.mesh.builtin);
    test::expect_sound_output(c->run, c->input);
    EXPECT_EQ(c->run.report["validation"]["self_intersections"].integer(), 0);
    EXPECT_TRUE(c->run.report["validation"]["defects"].array().empty());
  }
}

TEST_F(EngineRuns, DefaultFailureBudget) {
  // The default max_failed_fraction (0.05) must hold on the built-in shapes.
  for (const Cached* c : {&sphere(), &cached("torus", torus_yaml()), &cached("bent_cylinder", bent_cylinder_yaml())}) {
    SCOPED_TRACE(c->config.mesh.builtin);
    const auto& scales = c->run.report["scales"];
    EXPECT_LE(scales["failed"].number(), 0.05 * scales["regions"].number());
  }
}

// ------------------------------------------------------------ determinism

TEST_F(EngineRuns, OneAndTwoThreadsGiveIdenticalBytes) {
  const Cached& two = sphere();
  TempDir dir;
  const EngineRun one = test::run_engine(two.config, dir, "one_thread", 1);
  EXPECT_EQ(one.report["threads"].integer(), 1);
  EXPECT_EQ(two.run.report["threads"].integer(), 2);
  const std::string a = test::read_bytes(one.output), b = test::read_bytes(two.run.output);
  ASSERT_GT(a.size(), 1000u);
  EXPECT_EQ(a.size(), b.size());
  EXPECT_TRUE(a == b) << "the 1- and 2-thread outputs differ";
}

//! output.precision: float writes the same mesh with each coordinate the
//! float nearest the default run's double, under a float PLY header.
TEST_F(EngineRuns, FloatPrecisionWritesTheNearestFloats) {
  const Cached& base = sphere();
  TempDir dir;
  Config config = base.config;
  config.output.precision = OutputSpec::Precision::single;
  const EngineRun single = test::run_engine(config, dir, "float");
  EXPECT_EQ(single.report["config"]["effective"]["output"]["precision"].string(), "float");
  const std::string bytes = test::read_bytes(single.output);
  const std::string header = bytes.substr(0, bytes.find("end_header"));
  EXPECT_NE(header.find("property float x\nproperty float y\nproperty float z\n"), std::string::npos) << header;
  const MeshData a = read_mesh(base.run.output), b = read_mesh(single.output);
  ASSERT_EQ(a.mesh.n_vertices(), b.mesh.n_vertices());
  ASSERT_EQ(a.mesh.n_faces(), b.mesh.n_faces());
  for (const VertexHandle v : a.mesh.vertices())
    for (int k = 0; k < 3; ++k)
      ASSERT_EQ(b.mesh.point(v)[k], static_cast<double>(static_cast<float>(a.mesh.point(v)[k]))) << v.idx();
  EXPECT_EQ(a.face_properties.at("scale_id"), b.face_properties.at("scale_id"));
}

// ------------------------------------------------------------ failure isolation

//! Faces of the refined surface per region id, from a --dump-regions file.
std::map<int, int> faces_per_region(const fs::path& dump) {
  const MeshData data = read_mesh(dump);
  std::map<int, int> count;
  for (const double id : data.face_properties.at("region_id")) ++count[static_cast<int>(id)];
  return count;
}

TEST(EngineFailures, ForcedFailuresFallBackToTheirSurfacePatch) {
  const std::set<int> forced = {1, 5, 9, 40};
  PipelineHooks hooks;
  hooks.before_region_stage = [&forced](int region, const char* stage) {
    if (forced.count(region) && std::string(stage) == "cut")
      throw std::runtime_error("test: forced failure of region " + std::to_string(region));
  };
  TempDir dir;
  // Some may be on the lateral line: the lateral budget is tested below.
  const Config config = test::config_from_yaml(sphere_yaml(0.3) + "max_failed_fraction: 1\n");
  RunOptions options;
  options.dump_regions = dir / "regions.ply";
  const EngineRun run = test::run_engine(config, dir, "forced", 2, hooks, options);
  const Topology input = input_topology(config);
  test::expect_sound_output(run, input);

  // Each forced region is counted and named with its stage and reason.
  const std::set<int> failed = test::failed_regions(run.report);
  for (const int id : forced) EXPECT_EQ(failed.count(id), 1u) << "region " << id;
  int named = 0;
  for (const auto& f : run.report["scales"]["failures"].array()) {
    if (!forced.count(f["region"].integer())) continue;
    ++named;
    EXPECT_EQ(f["stage"].string(), "cut");
    EXPECT_NE(f["reason"].string().find("forced failure of region " + std::to_string(f["region"].integer())),
              std::string::npos)
        << f["reason"].string();
  }
  EXPECT_EQ(named, static_cast<int>(forced.size()));
  EXPECT_EQ(run.report["scales"]["failed"].integer(), static_cast<int>(failed.size()));

  // The faces without a scale are exactly the failed regions' surface patches.
  const std::map<int, int> patch_faces = faces_per_region(*options.dump_regions);
  int expected_bare = patch_faces.count(-1) ? patch_faces.at(-1) : 0;
  for (const int id : failed) expected_bare += patch_faces.at(id);
  const MeshData out = read_mesh(run.output);
  const auto& sid = out.face_properties.at("scale_id");
  EXPECT_EQ(std::count(sid.begin(), sid.end(), -1.0), expected_bare);
}

TEST(EngineFailures, EveryRegionFailedGivesTheRefinedSurface) {
  PipelineHooks hooks;
  hooks.before_region_stage = [](int, const char*) { throw std::runtime_error("test: forced failure"); };
  TempDir dir;
  // Every region fails here, so the failure budget must allow it.
  const Config config = test::config_from_yaml(sphere_yaml(0.3) + "max_failed_fraction: 1\n");
  const EngineRun run = test::run_engine(config, dir, "all_failed", 2, hooks);
  const auto& scales = run.report["scales"];
  EXPECT_EQ(scales["placed"].integer(), 0);
  EXPECT_EQ(scales["failed"].integer(), scales["regions"].integer());
  for (const auto& f : scales["failures"].array()) EXPECT_EQ(f["stage"].string(), "flatten");
  const MeshData out = read_mesh(run.output);
  EXPECT_EQ(static_cast<int>(out.mesh.n_faces()), run.report["regions"]["surface_faces"].integer());
  EXPECT_EQ(static_cast<int>(out.mesh.n_vertices()), run.report["regions"]["surface_vertices"].integer());
  const MeshValidation v = validate_mesh(out.mesh);
  EXPECT_TRUE(v.closed);
  EXPECT_TRUE(v.manifold);
  EXPECT_EQ(v.euler, 2);
  EXPECT_EQ(v.self_intersections, 0);
  EXPECT_TRUE(test::scale_ids(out).empty());
}

TEST(EngineFailures, MoreFailuresThanTheFractionIsAnInternalError) {
  PipelineHooks hooks;
  hooks.before_region_stage = [](int region, const char*) {
    if (region % 2 == 0) throw std::runtime_error("test: forced failure");
  };
  TempDir dir;
  const Config config = test::config_from_yaml(sphere_yaml(0.3) + "max_failed_fraction: 0.4\n");
  RunOptions options;
  options.output = dir / "out.ply";
  options.progress = false;
  options.threads = 2;
  try {
    run_pipeline(config, options, hooks);
    FAIL() << "expected InternalError";
  } catch (const InternalError& e) {
    EXPECT_EQ(e.exit_code(), 70);
    EXPECT_NE(std::string(e.what()).find("max_failed_fraction"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(*options.output));
  EXPECT_TRUE(test::files_containing(dir.path(), ".tmp").empty());
}

TEST(EngineFailures, StrictWithADefectLeavesTheTargetAsItWas) {
  // The saddle's spikes intersect their neighbours (configs/saddle.yaml); with
  // the resolution off they stay, and --strict turns that defect into a
  // failure. The output was already being written while it was validated:
  // the target keeps its old bytes and no temporary is left.
  TempDir dir;
  const Config config = test::config_from_yaml(
      "mesh: builtin:saddle\n"
      "mesh_params: {size: 2.0, curvature: 3.0, resolution: 48}\n"
      "lateral_line:\n"
      "  polyline: [[-0.9, 0, 2.43], [-0.45, 0, 0.6075], [0, 0, 0], [0.45, 0, 0.6075], [0.9, 0, 2.43]]\n"
      "scales: {gamma: 0.4, alpha: 0.0}\n"
      "proxies: {lateral: builtin:spike, other: builtin:spike}\n"
      "resolve: {enabled: false}\n");
  RunOptions options;
  options.output = dir.write("out.ply", "old bytes");
  options.report = dir / "report.json";
  options.progress = false;
  options.threads = 2;
  options.strict = true;
  try {
    run_pipeline(config, options, {});
    FAIL() << "expected InternalError";
  } catch (const InternalError& e) {
    EXPECT_EQ(e.exit_code(), 70);
    EXPECT_NE(std::string(e.what()).find("self-intersecting face pairs"), std::string::npos) << e.what();
  }
  EXPECT_EQ(test::read_bytes(*options.output), "old bytes");
  EXPECT_TRUE(test::files_containing(dir.path(), ".tmp").empty());
  // Without --strict the same run puts its output in place.
  options.strict = false;
  run_pipeline(config, options, {});
  EXPECT_GT(read_mesh(*options.output).mesh.n_faces(), 0u);
  EXPECT_TRUE(test::files_containing(dir.path(), ".tmp").empty());
}

//! Runs sphere_yaml(0.3) with the regions in `forced` failing at the fit.
std::string run_with_forced_failures(const std::set<int>& forced, const std::string& extra, bool strict,
                                     TempDir& dir, RunOptions& options) {
  PipelineHooks hooks;
  hooks.before_region_stage = [forced](int region, const char* stage) {
    if (forced.count(region) && std::string(stage) == "fit") throw std::runtime_error("test: forced");
  };
  const Config config = test::config_from_yaml(sphere_yaml(0.3) + extra);
  options.output = dir / "out.ply";
  options.report = dir / "report.json";
  options.progress = false;
  options.threads = 2;
  options.strict = strict;
  try {
    run_pipeline(config, options, hooks);
  } catch (const InternalError& e) {
    EXPECT_EQ(e.exit_code(), 70);
    return e.what();
  }
  return {};
}

TEST(EngineFailures, StrictFailsOnOneBareRegionAndTheFiguresAgree) {
  TempDir dir;
  RunOptions options;
  // Without --strict one bare region (not on the lateral line) is within the budget.
  EXPECT_EQ(run_with_forced_failures({60}, "", false, dir, options), "");
  const auto report = test::parse_json(test::read_bytes(*options.report));
  const auto& bare = report["scales"]["bare"];
  EXPECT_EQ(bare["bare"].integer(), 1);
  EXPECT_EQ(report["scales"]["failed"].integer(), 1);
  EXPECT_EQ(bare["by_stage"]["fit"].integer(), 1);
  EXPECT_EQ(bare["causes"].array().size(), 1u);
  EXPECT_EQ(bare["causes"].array()[0]["regions"].integer(), 1);
  EXPECT_FALSE(bare["causes"].array()[0]["fix"].string().empty());
  EXPECT_FALSE(report["scales"]["failures"].array()[0]["fix"].string().empty());
  // With --strict the same run fails, writes no output and says why in the report.
  TempDir strict_dir;
  RunOptions strict_options;
  const std::string error = run_with_forced_failures({60}, "", true, strict_dir, strict_options);
  EXPECT_NE(error.find("--strict: 1 of"), std::string::npos) << error;
  EXPECT_NE(error.find("fit: 1 region"), std::string::npos) << error;
  EXPECT_FALSE(fs::exists(*strict_options.output));
  const auto failed = test::parse_json(test::read_bytes(*strict_options.report));
  EXPECT_EQ(failed["status"].string(), "failed");
}

TEST(EngineFailures, ALateralProxyThatDoesNotFitFailsTheRun) {
  TempDir dir;
  // The lateral line's regions: the scales with proxy id 0 (the lateral proxy).
  const EngineRun plain = test::run_engine(test::config_from_yaml(sphere_yaml(0.3)), dir, "plain");
  const MeshData out = read_mesh(plain.output);
  const auto& scale_id = out.face_properties.at("scale_id");
  const auto& proxy_id = out.face_properties.at("proxy_id");
  std::set<int> lateral;
  for (std::size_t f = 0; f < scale_id.size(); ++f) {
    if (scale_id[f] >= 0 && proxy_id[f] == 0) lateral.insert(static_cast<int>(scale_id[f]));
  }
  const int regions = plain.report["scales"]["regions"].integer();
  ASSERT_GE(lateral.size(), 3u);
  ASSERT_LT(static_cast<double>(lateral.size()), 0.1 * regions);  // within the run's own budget
  RunOptions options;
  const std::string error = run_with_forced_failures(lateral, "max_failed_fraction: 0.1\n", false, dir, options);
  EXPECT_NE(error.find("the lateral proxy left"), std::string::npos) << error;
  EXPECT_FALSE(fs::exists(*options.output));
}

// ------------------------------------------------------------ Loop subdivision

TEST(EngineSubdivision, OneLevelStaysWatertightWithFourTimesTheFaces) {
  TempDir dir;
  const std::string yaml = sphere_yaml(0.4);
  const EngineRun base = test::run_engine(test::config_from_yaml(yaml), dir, "base");
  const EngineRun sub = test::run_engine(test::config_from_yaml(yaml + "output: {subdivision_levels: 1}\n"), dir, "sub");
  const MeshData a = read_mesh(base.output), b = read_mesh(sub.output);
  const Topology ta = compute_topology(a.mesh);
  ASSERT_GT(ta.faces, 1000);
  EXPECT_EQ(static_cast<int>(b.mesh.n_faces()), 4 * ta.faces);
  EXPECT_EQ(static_cast<int>(b.mesh.n_vertices()), ta.vertices + ta.edges);
  const MeshValidation v = validate_mesh(b.mesh, false);
  EXPECT_TRUE(v.closed);
  EXPECT_TRUE(v.manifold);
  EXPECT_EQ(v.components, 1);
  EXPECT_EQ(v.euler, ta.euler);
  EXPECT_EQ(sub.report["subdivision"]["levels"].integer(), 1);
  EXPECT_TRUE(sub.report["subdivision"]["closed"].boolean());
  // Every child face keeps its parent's scale id.
  EXPECT_EQ(test::scale_ids(b), test::scale_ids(a));
}

// ------------------------------------------------------------ the report

TEST_F(EngineRuns, ReportHasTheDocumentedFields) {
  const Cached& c = sphere();
  const auto& r = c.run.report;
  EXPECT_EQ(r["program"]["name"].string(), "scales");
  EXPECT_EQ(r["program"]["version"].string(), SCALES_VERSION);
  EXPECT_TRUE(std::regex_match(r["config"]["hash"].string(), std::regex("[0-9a-f]{16}"))) << r["config"]["hash"].string();
  EXPECT_EQ(r["threads"].integer(), 2);
  // Input figures: those of the built-in sphere.
  EXPECT_EQ(r["input"]["vertices"].integer(), c.input.vertices);
  EXPECT_EQ(r["input"]["faces"].integer(), c.input.faces);
  EXPECT_EQ(r["input"]["euler"].integer(), 2);
  EXPECT_TRUE(r["input"]["closed"].boolean());
  // Per-stage wall time: every stage, non-negative, adding up to at most the
  // total (validate and write run side by side: the longer of the two counts).
  double sum = 0;
  for (const char* stage : {"load", "growth", "sites", "field", "cvt", "regions", "assemble", "validate", "write"}) {
    ASSERT_TRUE(r["stage_seconds"].has(stage)) << stage;
    EXPECT_GE(r["stage_seconds"][stage].number(), 0.0) << stage;
    sum += r["stage_seconds"][stage].number();
  }
  sum -= std::min(r["stage_seconds"]["validate"].number(), r["stage_seconds"]["write"].number());
  EXPECT_LE(sum, r["stage_seconds"]["total"].number() + 1e-6);
  // Scales placed / failed and the region phase.
  const auto& scales = r["scales"];
  EXPECT_EQ(scales["placed"].integer() + scales["failed"].integer(), scales["regions"].integer());
  EXPECT_EQ(static_cast<int>(scales["failures"].array().size()), scales["failed"].integer());
  EXPECT_GT(scales["region_phase_seconds"].number(), 0.0);
  EXPECT_NEAR(scales["scales_per_second"].number(),
              scales["regions"].number() / scales["region_phase_seconds"].number(), 1e-6 * scales["scales_per_second"].number());
  for (const char* step : {"flatten", "fit", "cut", "stitch", "deform"})
    EXPECT_GE(scales["step_cpu_seconds"][step].number(), 0.0) << step;
  // Output figures and validation.
  EXPECT_EQ(r["output"]["path"].string(), c.run.output.string());
  for (const char* key : {"closed", "manifold", "components", "euler", "boundary_edges", "self_intersections", "defects"})
    EXPECT_TRUE(r["validation"].has(key)) << key;
  EXPECT_TRUE(r["validation"]["closed"].boolean());
  EXPECT_EQ(r["validation"]["boundary_edges"].integer(), 0);
  // Peak memory in KiB: at least the output mesh's coordinates.
  EXPECT_GT(r["peak_memory_kb"].number(), r["output"]["vertices"].number() * 24 / 1024);
}

}  // namespace
}  // namespace scales
