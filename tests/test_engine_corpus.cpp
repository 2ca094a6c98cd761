// The whole pipeline in-process on the bundled real meshes: fish (the paper's
// Fig. 2 config at a larger gamma, a few hundred scales), spot, fertility
// (genus 4), alligator (open, boundary kept), the armadillo (thin limbs) and
// the fandisk (CAD creases, under tall spines). Each output is read back and
// checked with CGAL against the input: closed and manifold where the input
// is, same components, chi = chi_input - 2 * sum of scale genera, one scale id
// per placed region, the same boundary loops.

#include "engine/mesh/quality.h"
#include "engine_fixtures.h"

#include <gtest/gtest.h>

#include <map>
#include <ostream>
#include <set>
#include <string>
#include <tuple>

namespace scales {
namespace {

namespace fs = std::filesystem;
using test::EngineRun;
using test::TempDir;

struct CorpusCase {
  std::string name;
  Config config;
};

//! Every bare region counts against the budget, the ones the resolution of
//! intersections took back included: at these reduced sizes the detailed
//! meshes lose more than the default 5 % (fertility at gamma 16: 10 of 189).
const std::string kBudget = "max_failed_fraction: 0.1\n";

//! A config on one of configs/meshes with a lateral line through surface points.
Config mesh_config(const std::string& mesh, const std::string& polyline, double gamma) {
  return test::config_from_yaml("mesh: configs/meshes/" + mesh + "\nlateral_line:\n  polyline: " + polyline +
                                "\nscales: {gamma: " + std::to_string(gamma) + "}\n" + kBudget);
}

const CorpusCase& corpus_case(const std::string& name) {
  static const std::map<std::string, CorpusCase> cases = [] {
    std::map<std::string, CorpusCase> c;
    // configs/fish.yaml as shipped (growth region = the painted body) at gamma 4
    // instead of 1.14: ~300 scales instead of ~3,300.
    c["fish"] = {"fish", load_config(test::source_path("configs/fish.yaml"),
                                     {"scales.gamma=4", "max_failed_fraction=0.1"})};
    c["spot"] = {"spot", mesh_config("spot.obj",
                                     "[[0.348799, -0.334989, -0.0832331], [0.3, 0.0, -0.1], [0.209701, 0.569968, -0.0807895]]",
                                     0.16)};
    c["fertility"] = {"fertility",
                      mesh_config("fertility.obj",
                                  "[[5.47789, 31.182199, 10.7274], [-13.2531, 14.8319, 34.366699], [-36.720798, 8.31737, 24.5257]]",
                                  16)};
    c["alligator"] = {"alligator",
                      mesh_config("alligator.obj", "[[150, 89, 0], [400.96443, 89.069955, 0], [650, 100, 0]]", 20)};
    // The armadillo at about 300 scales: fingers, ears and claws a few gamma
    // thick, where the projection folds in 2 of 5 regions.
    c["armadillo"] = {"armadillo", mesh_config("armadillo.obj",
                                               "[[-0.016, -0.323, 0.421], [-0.016, -0.073, 0.421], [-0.016, 0.177, 0.421]]",
                                               0.0665)};
    return c;
  }();
  return cases.at(name);
}

struct CorpusRun {
  EngineRun run;
  MeshData input;
  Topology input_topology;
};

//! Each mesh runs once for the whole file (2 threads).
const CorpusRun& corpus_run(const std::string& name) {
  static TempDir dir;
  static std::map<std::string, CorpusRun> runs;
  auto it = runs.find(name);
  if (it == runs.end()) {
    const CorpusCase& c = corpus_case(name);
    CorpusRun r;
    r.input = read_mesh(c.config.mesh.path);
    r.input_topology = compute_topology(r.input.mesh);
    r.run = test::run_engine(c.config, dir, name);
    it = runs.emplace(name, std::move(r)).first;
  }
  return it->second;
}

class EngineCorpus : public ::testing::TestWithParam<std::string> {};

TEST_P(EngineCorpus, OutputIsSoundAgainstTheInput) {
  const CorpusRun& r = corpus_run(GetParam());
  test::expect_sound_output(r.run, r.input_topology);
  // The report's input figures are the file's.
  EXPECT_EQ(r.run.report["input"]["vertices"].integer(), r.input_topology.vertices);
  EXPECT_EQ(r.run.report["input"]["genus"].integer(), r.input_topology.genus);
  // A few hundred scales.
  const int regions = r.run.report["scales"]["regions"].integer();
  EXPECT_GE(regions, 100);
  EXPECT_LE(regions, 600);
}

TEST_P(EngineCorpus, FailureBudget) {
  const auto& scales = corpus_run(GetParam()).run.report["scales"];
  // One count of bare regions, whatever the stage: the report's summary, the
  // failure list and the budget agree.
  EXPECT_EQ(scales["bare"]["bare"].integer(), scales["failed"].integer());
  EXPECT_EQ(static_cast<int>(scales["failures"].array().size()), scales["failed"].integer());
  EXPECT_LE(scales["failed"].number(), 0.1 * scales["regions"].number());
  int by_stage = 0;
  for (const auto& [stage, count] : std::get<test::JsonValue::Object>(scales["bare"]["by_stage"].value))
    by_stage += count.integer();
  EXPECT_EQ(by_stage, scales["failed"].integer());
}

TEST_P(EngineCorpus, NoSliverTriangles) {
  // Issue 13's bounds on the file read back: the 1st percentile of the
  // triangles' smallest angles >= 10 degrees and none under 1 (measured:
  // 1.5-3.7 degrees at the least; the previous stitch left the fish at 0.83).
  // The armadillo at this size (about 300 regions) keeps one triangle of
  // 0.99 degrees (at 1,500 and 4,000 regions: 1.59 and 2.06,
  // bench_detailed_meshes).
  const AngleFigures a = angle_figures(read_mesh(corpus_run(GetParam()).run.output).mesh);
  EXPECT_GE(a.p1_min_degrees, 10.0);
  if (GetParam() == std::string("armadillo")) {
    EXPECT_LE(a.below_1_degree, 1);
    EXPECT_GE(a.min_degrees, 0.9);
  } else {
    EXPECT_GE(a.min_degrees, 1.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Meshes, EngineCorpus, ::testing::Values("fish", "spot", "fertility", "alligator", "armadillo"),
                         [](const auto& info) { return info.param; });

//! Issue 13's size for the angle bounds: a shipped config at about 1,500
//! scales (its own growth region, proxy and stroke).
struct At1500Case {
  const char* config;
  const char* gamma;
};
std::ostream& operator<<(std::ostream& out, const At1500Case& c) { return out << c.config << " at gamma " << c.gamma; }

class ShippedConfigAt1500 : public ::testing::TestWithParam<At1500Case> {};

TEST_P(ShippedConfigAt1500, NoSliverTriangles) {
  // Measured before the shell raised fallback regions along the surface's
  // normal and the smoothing let a ring-2 vertex of a tooth of the region
  // polygon move: the fish at 0.53 degrees (a side wall laid flat along a
  // fold), the alligator at 0.92 (the strip along a 23-degree tooth).
  const auto [config, gamma] = GetParam();
  TempDir dir;
  const EngineRun run = test::run_engine(
      load_config(test::source_path(std::string("configs/") + config + ".yaml"), {std::string("scales.gamma=") + gamma}),
      dir, config);
  const int regions = run.report["scales"]["regions"].integer();
  EXPECT_GE(regions, 1300);
  EXPECT_LE(regions, 1700);
  EXPECT_LE(run.report["scales"]["failed"].number(), 0.01 * regions);
  EXPECT_EQ(run.report["intersections"]["face_pairs_left"].integer(), 0);
  const AngleFigures a = angle_figures(read_mesh(run.output).mesh);
  EXPECT_GE(a.p1_min_degrees, 10.0);
  EXPECT_GE(a.min_degrees, 1.0);
}

INSTANTIATE_TEST_SUITE_P(Configs, ShippedConfigAt1500,
                         ::testing::Values(At1500Case{"fish", "1.75"}, At1500Case{"lizard", "5.3"}),
                         [](const auto& info) { return std::string(info.param.config); });

TEST(EngineCorpusTopology, TheArmadillosLimbsKeepTheirScales) {
  // Where the projection folds (the region wraps round a finger or an ear),
  // flatten's ARAP fallback keeps the scale's strip and shell unfolded:
  // measured 1 region of 314 bare (14 with LSCM's conformal map), none of
  // the rest intersecting by CGAL's whole-mesh test.
  const CorpusRun& r = corpus_run("armadillo");
  const auto& scales = r.run.report["scales"];
  EXPECT_GT(scales["fallback_flattenings"].integer(), 100);
  EXPECT_LE(scales["failed"].number(), 0.01 * scales["regions"].number());
  const MeshData out = read_mesh(r.run.output);
  const MeshValidation v = validate_mesh(out.mesh, true);
  EXPECT_TRUE(v.closed);
  EXPECT_EQ(v.euler, r.input_topology.euler);
  EXPECT_EQ(v.self_intersections, 0);
}

TEST(EngineCorpusTopology, FertilityKeepsGenusFour) {
  const CorpusRun& r = corpus_run("fertility");
  ASSERT_EQ(r.input_topology.genus, 4);
  const Topology out = compute_topology(read_mesh(r.run.output).mesh);
  EXPECT_EQ(out.genus, 4);
  EXPECT_EQ(out.euler, -6);
  EXPECT_TRUE(out.closed);
}

TEST(EngineCorpusTopology, FishScalesOnlyOnThePaintedBody) {
  // Faces outside the growth region (the fins) are kept as they are: no scale
  // id, and there are at least as many of them as fin faces in the input.
  const CorpusRun& r = corpus_run("fish");
  const MeshData out = read_mesh(r.run.output);
  const int body_faces = r.run.report["growth"]["input_faces"].integer();
  ASSERT_LT(body_faces, r.input_topology.faces);
  int bare = 0;
  for (const double id : out.face_properties.at("scale_id")) bare += id < 0;
  EXPECT_GE(bare, r.input_topology.faces - body_faces);
}

TEST(EngineCorpusTopology, TallSpinesOnACadMeshKeepTheirShape) {
  // The fandisk's creases bend the surface by 90 degrees within a region.
  // The shell keeps a lifted point below half the focal distance of the
  // surface under it; measured against the region's strongest curvature
  // instead, a spine beside a crease was squashed to a fraction of its
  // height and its side walls into slivers: at about 300 scales the 1st
  // percentile of the smallest angles was 9.49 (spine_long) and 8.28
  // degrees (spine_serrated), the smallest 0.89 and 0.25; now 11.94 and
  // 10.66, the smallest 1.30 and 1.31.
  for (const std::string proxy : {"spine_long", "spine_serrated"}) {
    SCOPED_TRACE(proxy);
    TempDir dir;
    const Config config = test::config_from_yaml(
        "mesh: configs/meshes/fandisk.obj\nlateral_line:\n  polyline: [[2.41395, 13.9166, 0.134013], "
        "[2.41395, 14.9, 0.134013], [2.41395, 15.8833, 0.134013], [2.41395, 16.5389, 0.134013]]\n"
        "scales: {gamma: 0.42}\nproxies: {lateral: builtin:" + proxy + ", other: builtin:" + proxy + "}\n");
    const EngineRun run = test::run_engine(config, dir, "fandisk_" + proxy);
    const auto& scales = run.report["scales"];
    const int regions = scales["regions"].integer();
    EXPECT_GE(regions, 250);
    EXPECT_LE(regions, 360);
    EXPECT_LE(scales["failed"].number(), 0.01 * regions);
    const MeshData out = read_mesh(run.output);
    const MeshValidation v = validate_mesh(out.mesh, true);
    EXPECT_TRUE(v.closed);
    EXPECT_TRUE(v.manifold);
    EXPECT_EQ(v.euler, 2);
    EXPECT_EQ(v.self_intersections, 0);
    const AngleFigures a = angle_figures(out.mesh);
    EXPECT_GE(a.p1_min_degrees, 10.0);
    EXPECT_GE(a.min_degrees, 1.0);
  }
}

//! Positions of the boundary vertices of a mesh.
std::set<std::tuple<double, double, double>> boundary_positions(const TriMesh& mesh) {
  std::set<std::tuple<double, double, double>> positions;
  for (const auto v : mesh.vertices())
    if (mesh.is_boundary(v)) {
      const Vec3d p = mesh.point(v);
      positions.emplace(p[0], p[1], p[2]);
    }
  return positions;
}

TEST(EngineCorpusTopology, AlligatorBoundaryIsKept) {
  const CorpusRun& r = corpus_run("alligator");
  ASSERT_FALSE(r.input_topology.closed);
  ASSERT_EQ(r.input_topology.boundary_loops, 1);
  const MeshData out = read_mesh(r.run.output);
  const Topology t = compute_topology(out.mesh);
  EXPECT_EQ(t.boundary_loops, 1);
  EXPECT_GE(t.boundary_edges, r.input_topology.boundary_edges);  // refinement may split boundary edges
  // Every input boundary vertex is still on the boundary, at the same place.
  const auto kept = boundary_positions(out.mesh);
  int missing = 0;
  for (const auto& p : boundary_positions(r.input.mesh)) missing += kept.count(p) == 0;
  EXPECT_EQ(missing, 0);
}

}  // namespace
}  // namespace scales
