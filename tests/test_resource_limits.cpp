// Issue 14, the resource estimate before allocation and the limits: the
// estimator as a pure function, the memory limit's parsing, the refusal
// (exit 78, the estimate in the message) of configs that would exhaust the
// machine, `scales validate` printing the estimate, the estimate beside the
// actual figures in the run report (within a factor of 2 on the small shipped
// configs), the bounded counts, --threads and the range messages.

#include "engine/config/config.h"
#include "engine/core/errors.h"
#include "engine/system/memory.h"
#include "engine_fixtures.h"
#include "stages/barrier/resource_estimate.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

namespace scales {
namespace {

namespace fs = std::filesystem;
using test::TempDir;
using test::CliResult;
using test::quoted;
using test::scales_cli;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }
std::string shipped(const std::string& name) { return quoted(test::source_path("configs/" + name + ".yaml")); }

// ---- the estimator, a pure function ------------------------------------------

ResourceInputs flat_square(double gamma) {
  ResourceInputs in;
  in.growth_face_area.assign(2, 0.5);  // the unit square in two triangles
  in.input_faces = 2;
  in.gamma = gamma;
  in.edge_length = 0.25;
  in.lateral_proxy_faces = in.other_proxy_faces = 100;
  return in;
}

TEST(ResourceEstimate, SitesGoAsTheAreaOverGammaSquared) {
  const ResourceEstimate coarse = estimate_resources(flat_square(0.1));
  const ResourceEstimate fine = estimate_resources(flat_square(0.01));
  EXPECT_TRUE(coarse.valid);
  EXPECT_NEAR(coarse.sites, 1 / (std::sqrt(3.0) / 2 * 0.01), 1);
  EXPECT_NEAR(fine.sites / coarse.sites, 100, 1e-6);
  EXPECT_NEAR(fine.refined_faces / coarse.refined_faces, 100, 1);
  EXPECT_GT(fine.peak_bytes, coarse.peak_bytes);
}

TEST(ResourceEstimate, EachSubdivisionLevelQuadruplesTheOutput) {
  ResourceInputs in = flat_square(0.1);
  const ResourceEstimate none = estimate_resources(in);
  in.subdivision_levels = 3;
  const ResourceEstimate three = estimate_resources(in);
  EXPECT_DOUBLE_EQ(three.output_faces, 64 * none.output_faces);
  EXPECT_DOUBLE_EQ(three.sites, none.sites);
  EXPECT_EQ(dominant_key(in, three), "output.subdivision_levels");
}

TEST(ResourceEstimate, ASmallerSizingFactorMeansMoreSites) {
  ResourceInputs in = flat_square(0.1);
  const ResourceEstimate uniform = estimate_resources(in);
  in.growth_face_inv_f2.assign(2, 4.0);  // f = 0.5 everywhere
  in.growth_face_min_f.assign(2, 0.5);
  const ResourceEstimate graded = estimate_resources(in);
  EXPECT_NEAR(graded.sites / uniform.sites, 4, 1e-9);
  EXPECT_NEAR(graded.refined_faces / uniform.refined_faces, 4, 0.01);
}

TEST(ResourceEstimate, AnAbsurdGammaOverflowsNothing) {
  const ResourceEstimate e = estimate_resources(flat_square(1e-150));
  EXPECT_GT(e.peak_bytes, 1e18);
}

TEST(ResourceEstimate, ByteSizes) {
  std::uint64_t bytes = 0;
  EXPECT_EQ(parse_byte_size("8G", bytes), "");
  EXPECT_EQ(bytes, 8ull << 30);
  EXPECT_EQ(parse_byte_size("512m", bytes), "");
  EXPECT_EQ(bytes, 512ull << 20);
  EXPECT_EQ(parse_byte_size("1.5GiB", bytes), "");
  EXPECT_EQ(bytes, 3ull << 29);
  EXPECT_EQ(parse_byte_size("2T", bytes), "");
  EXPECT_EQ(bytes, 2ull << 40);
  EXPECT_EQ(parse_byte_size("1000000", bytes), "");
  EXPECT_EQ(bytes, 1000000u);
  EXPECT_EQ(parse_byte_size("64 KB", bytes), "");
  EXPECT_EQ(bytes, 64u << 10);
  EXPECT_NE(parse_byte_size("lots", bytes), "");
  EXPECT_NE(parse_byte_size("8X", bytes), "");
  EXPECT_NE(parse_byte_size("0", bytes), "");
  EXPECT_NE(parse_byte_size("-1G", bytes), "");
  EXPECT_NE(parse_byte_size("1e30", bytes), "");
  EXPECT_EQ(format_bytes(800), "800 B");
  EXPECT_EQ(format_bytes(1.5 * (1 << 30)), "1.50 GiB");
  EXPECT_EQ(format_bytes(312.0 * (1 << 20)), "312 MiB");
}

TEST(ResourceEstimate, TheMachineMemoryIsKnown) {
  const std::uint64_t bytes = machine_memory_bytes();
  EXPECT_GT(bytes, 64ull << 20);
  EXPECT_LT(bytes, 1ull << 50);
}

// ---- the limits section and the bounded counts -------------------------------

const std::string kBody =
    "mesh: builtin:sphere\n"
    "lateral_line:\n"
    "  polyline: [[0, -1, 0], [1, 0, 0], [0, 1, 0]]\n";

std::string config_error(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_config(text, ".", overrides, "t.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ResourceLimitsConfig, MaxMemoryTakesASizeWithASuffix) {
  EXPECT_EQ(parse_config(kBody, ".").limits.max_memory, 0u);
  EXPECT_EQ(parse_config(kBody + "limits: {max_memory: 4G}\n", ".").limits.max_memory, 4ull << 30);
  EXPECT_EQ(parse_config(kBody, ".", {"limits.max_memory=100M"}).limits.max_memory, 100ull << 20);
  EXPECT_EQ(config_error(kBody + "limits: {max_memory: lots}\n"),
            "t.yaml:4:22: limits.max_memory: expected a size in bytes with an optional suffix K, M, G or T "
            "(e.g. 8G, 512M) (got lots)");
  EXPECT_EQ(config_error(kBody + "limits: {max_mem: 4G}\n").substr(0, 24), "t.yaml:4:10: limits.max_");
}

TEST(ResourceLimitsConfig, EveryCountHasAMaximum) {
  struct Case {
    std::string set, message;
  };
  const std::vector<Case> cases = {
      {"field.site_iterations=2147483647", "field.site_iterations: must be in 1..100000 (got 2147483647)"},
      {"field.surface_iterations=100001", "field.surface_iterations: must be in 1..100000 (got 100001)"},
      {"cvt.iterations=99999999999999999999", "cvt.iterations: must be in 1..10000 (got 99999999999999999999)"},
      {"proxies.fit_iterations=10001", "proxies.fit_iterations: must be in 1..10000 (got 10001)"},
      {"resolve.max_rounds=65", "resolve.max_rounds: must be in 0..64 (got 65)"},
      {"output.subdivision_levels=5", "output.subdivision_levels: must be in 0..4 (got 5)"},
      {"threads=5000", "threads: must be in 0..4096 (got 5000)"},
  };
  for (const Case& c : cases)
    EXPECT_EQ(config_error(kBody, {c.set}), "--set " + c.set + ": " + c.message) << c.set;
  EXPECT_EQ(parse_config(kBody, ".", {"field.site_iterations=100000"}).field.site_iterations, 100000);
}

TEST(ResourceLimitsConfig, AHugeRadiusSaysTheUpperBound) {
  EXPECT_EQ(config_error(kBody + "mesh_params: {radius: 1e300}\n"),
            "t.yaml:4:23: mesh_params.radius: must be > 0 and <= 1e+09 (got 1e300)");
  EXPECT_EQ(config_error(kBody + "mesh_params: {radius: 0}\n"), "t.yaml:4:23: mesh_params.radius: must be > 0 (got 0)");
}

// ---- the binary ----------------------------------------------------------------

TEST(ResourceLimitsCli, ATinyGammaIsRefusedQuicklyWithTheEstimate) {
  TempDir dir;
  for (const char* set : {"scales.gamma=1e-5", "scales.gamma=1e-3", "cvt.edge_length=1e-6"}) {
    const auto r = scales_cli("run " + shipped("example_sphere") + " --set " + set + " -o " +
                              quoted(dir / "out.ply") + " --no-progress");
    EXPECT_EQ(r.code, 78) << set << "\n" << r.output;
    EXPECT_TRUE(contains(r.output, "limits.max_memory: the run's estimated peak memory")) << r.output;
    EXPECT_TRUE(contains(r.output, "raise scales.gamma or cvt.edge_length")) << r.output;
    EXPECT_TRUE(contains(r.output, " sites, ~")) << r.output;
    EXPECT_LT(r.seconds, 20) << set;
    EXPECT_FALSE(fs::exists(dir / "out.ply"));
  }
  const auto edge = scales_cli("run " + shipped("example_sphere") + " --set cvt.edge_length=1e-6 -o " +
                               quoted(dir / "out.ply") + " --no-progress");
  EXPECT_TRUE(contains(edge.output, "(cvt.edge_length counts most here)")) << edge.output;
}

TEST(ResourceLimitsCli, ValidatePrintsTheEstimateAndRefusesBeyondTheLimit) {
  const auto ok = scales_cli("validate " + shipped("example_sphere"));
  EXPECT_EQ(ok.code, 0) << ok.output;
  EXPECT_TRUE(contains(ok.output, "\nestimate: ~")) << ok.output;
  EXPECT_TRUE(contains(ok.output, "peak memory ~")) << ok.output;
  EXPECT_TRUE(contains(ok.output, "75% of the machine's")) << ok.output;
  const auto tiny = scales_cli("validate " + shipped("example_sphere") + " --set scales.gamma=1e-5");
  EXPECT_EQ(tiny.code, 78) << tiny.output;
  EXPECT_TRUE(contains(tiny.output, "estimated peak memory")) << tiny.output;
  EXPECT_LT(tiny.seconds, 20);
  // A low explicit limit refuses the sample config, naming the key.
  const auto low = scales_cli("validate " + shipped("example_sphere") + " --set limits.max_memory=1M");
  EXPECT_EQ(low.code, 78) << low.output;
  EXPECT_TRUE(contains(low.output, "exceeds the limit 1.00 MiB (limits.max_memory)")) << low.output;
}

TEST(ResourceLimitsCli, DeepSubdivisionOfALargeOutputIsRefused) {
  const auto r = scales_cli("validate " + shipped("fish") + " --set output.subdivision_levels=4");
  EXPECT_EQ(r.code, 78) << r.output;
  EXPECT_TRUE(contains(r.output, "(output.subdivision_levels counts most here)")) << r.output;
  const auto beyond = scales_cli("validate " + shipped("fish") + " --set output.subdivision_levels=5");
  EXPECT_EQ(beyond.code, 78) << beyond.output;
  EXPECT_TRUE(contains(beyond.output, "output.subdivision_levels: must be in 0..4 (got 5)")) << beyond.output;
}

TEST(ResourceLimitsCli, ThreadsMessagesAndClamp) {
  for (const char* bad : {"abc", "-3", "1.5"}) {
    const auto r = scales_cli(std::string("run whatever.yaml --threads ") + bad);
    EXPECT_EQ(r.code, 64) << bad << "\n" << r.output;
    EXPECT_LT(r.output.size(), 300u) << r.output;  // not CLI11's 308-digit range
    if (std::string(bad) != "-3") {  // "-3" may read as an option
      EXPECT_TRUE(contains(r.output, "--threads: expected a whole number >= 0 (0 = all cores), got '" +
                                         std::string(bad) + "'"))
          << r.output;
    }
  }
  TempDir dir;
  const auto r = scales_cli("run " + shipped("example_sphere") + " --threads 2147483647 --stop-after load -o " +
                            quoted(dir / "out.ply") + " --no-progress");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "threads: 2147483647 is more than the")) << r.output;
  const auto huge = scales_cli("run " + shipped("example_sphere") + " --threads 99999999999999999999 --stop-after load -o " +
                               quoted(dir / "out.ply") + " --no-progress");
  EXPECT_EQ(huge.code, 0) << huge.output;
}

//! Every estimate within a factor of 2 of the actual, peak memory included
//! (each run its own process), on the shipped configs that run in seconds
//! and on the fish, whose peak is the output's (the estimate was 2.2x its
//! actual peak, and so refused jobs of 100k scales that fit the machine).
TEST(ResourceLimitsCli, TheEstimateIsWithinAFactorOfTwoOnTheSmallConfigs) {
  TempDir dir;
  for (const char* name : {"example_sphere", "sphere_ring", "saddle", "bent_cylinder", "two_strokes", "fish"}) {
    const fs::path report = dir / (std::string(name) + ".json");
    const auto r = scales_cli("run " + shipped(name) + " -o " + quoted(dir / (std::string(name) + ".ply")) +
                              " --report " + quoted(report) + " --no-progress -q");
    ASSERT_EQ(r.code, 0) << name << "\n" << r.output;
    const test::JsonValue json = test::parse_json(test::read_bytes(report));
    ASSERT_TRUE(json.has("estimate")) << name;
    for (const char* figure : {"sites", "refined_faces", "output_faces", "peak_memory_kb"}) {
      const double estimated = json["estimate"][figure]["estimated"].number();
      const double actual = json["estimate"][figure]["actual"].number();
      EXPECT_GE(estimated, 0.5 * actual) << name << " " << figure << ": estimated " << estimated << ", actual " << actual;
      EXPECT_LE(estimated, 2.0 * actual) << name << " " << figure << ": estimated " << estimated << ", actual " << actual;
    }
  }
}

}  // namespace
}  // namespace scales
