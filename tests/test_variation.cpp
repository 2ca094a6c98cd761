// The seeded per-scale variation (proxies.variation, issue 18 item 4): the
// draws are a function of (seed, region) alone; each variable does what it
// says, measured on patches of planar regions built in code (where the
// deformation is exactly the mapped scale); the engine's output with
// variation is closed, manifold, free of self-intersections and the same for
// 1 and 2 threads; two seeds differ; all zeros are the unvaried bytes.

#include "region_fixtures.h"

#include "engine/core/region_error.h"
#include "engine/core/scale_random.h"
#include "engine/proxies/builtin_shapes.h"
#include "engine/proxies/proxy.h"
#include "engine_fixtures.h"
#include "graph/failure_summary.h"
#include "graph/region_chain.h"
#include "stages/region/prepare_proxy.h"

#include <tbb/parallel_for.h>

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace scales {
namespace {

using test::RegionCase;

constexpr std::uint64_t kSeed = 20261220;
constexpr double kSafety = 0.05;

//! The engine's parameters of the steps for a default config (the fit's
//! room for the stitch strip), without variation.
SynthesisParams plain_params() { return synthesis_params(Config{}); }

//! plain_params() with `spec` drawn from `seed`.
SynthesisParams varied(const VariationSpec& spec, std::uint64_t seed = kSeed) {
  SynthesisParams params = plain_params();
  params.variation = spec;
  params.seed = seed;
  return params;
}

//! The whole chain through run_region_step, keeping every step's result.
RegionJob run_chain(const RegionCase& c, const PreparedProxy& proxy, const SynthesisParams& params) {
  const RegionInputs in{c.surface, c.region, proxy, params};
  RegionJob job;
  job.region_id = c.region.id;
  for (RegionStep step : kRegionStepOrder) run_region_step(step, in, job);
  return job;
}

//! The first region id whose draw `what` has |value| in [lo, hi]
//! (scale_symmetric), or value in [lo, hi] (scale_uniform, `uniform`).
int region_with_draw(ScaleDraw what, double lo, double hi, bool uniform = false) {
  for (int r = 0;; ++r) {
    const double v = uniform ? scale_uniform(kSeed, r, what) : std::abs(scale_symmetric(kSeed, r, what));
    if (v >= lo && v <= hi) return r;
  }
}

double max_z(const ScalePatch& patch) {
  double z = 0;
  for (const Vec3d& p : patch.points) z = std::max(z, p[2]);
  return z;
}

//! The turn (radians) from the stitched scale (proxy coordinates) to the
//! patch, in the xy-plane: the mean over its raised points (z above the
//! safety height) of the angle from (q_i - q_0) to (p_i - p_0). The patch
//! keeps the stitched point order.
double turn_from_proxy(const RegionJob& job, double* spread) {
  const ScaleMesh& s = job.stitched;
  const ScalePatch& p = job.patch;
  int first = -1, n = 0;
  double sum = 0, lo = 10, hi = -10;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    if (!(s.points[i][2] > kSafety)) continue;
    if (first < 0) {
      first = static_cast<int>(i);
      continue;
    }
    const Vec3d dq = s.points[i] - s.points[first], dp = p.points[i] - p.points[first];
    if (std::hypot(dq[0], dq[1]) < 0.05) continue;
    const double a = std::remainder(std::atan2(dp[1], dp[0]) - std::atan2(dq[1], dq[0]), 2 * M_PI);
    sum += a, ++n, lo = std::min(lo, a), hi = std::max(hi, a);
  }
  *spread = hi - lo;
  return n > 0 ? sum / n : NAN;
}

//! The xy area on the surface of the triangles with a corner above the
//! safety height (proxy z): faces of the raised part, which the cut never reaches.
double raised_area(const RegionJob& job) {
  const ScalePatch& patch = job.patch;
  const auto raised = [&](int v) { return job.stitched.points[v][2] > kSafety; };
  double area = 0;
  for (const Tri& t : patch.triangles) {
    const Vec3d &a = patch.points[t[0]], &b = patch.points[t[1]], &c = patch.points[t[2]];
    if (!(raised(t[0]) || raised(t[1]) || raised(t[2]))) continue;
    area += 0.5 * std::abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
  }
  return area;
}

//! One round bump in the middle of a square skirt of half-width `half`.
PreparedProxy bump(double half = 1.0, int n = 24, double radius = 0.45) {
  return prepare_proxy(test::bump_proxy({{Vec2d(0, 0), radius, 0.3}}, n, half), 0, kSafety);
}

// ------------------------------------------------------------------ draws

TEST(VariationDraws, AreAFunctionOfSeedAndRegionWithinTheirRanges) {
  VariationSpec spec;
  spec.height = 0.4;
  spec.size = 0.5;
  spec.rotation_deg = 30;
  spec.tilt_deg = 20;
  const double r = 30 * M_PI / 180, t = 20 * M_PI / 180;
  ScaleVariation lo{r, 1, 2, t}, hi{-r, 0, 0, -t};  // the extremes seen
  int differ_by_seed = 0;
  for (int region = 0; region < 2000; ++region) {
    const ScaleVariation v = scale_variation(spec, kSeed, region);
    const ScaleVariation again = scale_variation(spec, kSeed, region);
    ASSERT_EQ(v.rotation_rad, again.rotation_rad);
    ASSERT_EQ(v.size_factor, again.size_factor);
    ASSERT_EQ(v.height_factor, again.height_factor);
    ASSERT_EQ(v.tilt_rad, again.tilt_rad);
    // Each variable is its own ScaleDraw stream.
    EXPECT_EQ(v.height_factor, 1 + 0.4 * scale_symmetric(kSeed, region, ScaleDraw::height));
    EXPECT_EQ(v.size_factor, 1 - 0.5 * scale_uniform(kSeed, region, ScaleDraw::size));
    EXPECT_EQ(v.rotation_rad, r * scale_symmetric(kSeed, region, ScaleDraw::rotation));
    EXPECT_EQ(v.tilt_rad, t * scale_symmetric(kSeed, region, ScaleDraw::tilt));
    lo = {std::min(lo.rotation_rad, v.rotation_rad), std::min(lo.size_factor, v.size_factor),
          std::min(lo.height_factor, v.height_factor), std::min(lo.tilt_rad, v.tilt_rad)};
    hi = {std::max(hi.rotation_rad, v.rotation_rad), std::max(hi.size_factor, v.size_factor),
          std::max(hi.height_factor, v.height_factor), std::max(hi.tilt_rad, v.tilt_rad)};
    if (scale_variation(spec, kSeed + 1, region).height_factor != v.height_factor) ++differ_by_seed;
  }
  // Within the documented ranges, and spread over them.
  EXPECT_GE(lo.rotation_rad, -r);
  EXPECT_LT(lo.rotation_rad, -0.98 * r);
  EXPECT_LE(hi.rotation_rad, r);
  EXPECT_GT(hi.rotation_rad, 0.98 * r);
  EXPECT_GT(lo.size_factor, 0.5);
  EXPECT_LT(lo.size_factor, 0.51);
  EXPECT_LE(hi.size_factor, 1.0);
  EXPECT_GT(hi.size_factor, 0.99);
  EXPECT_GE(lo.height_factor, 0.6);
  EXPECT_LT(lo.height_factor, 0.62);
  EXPECT_LE(hi.height_factor, 1.4);
  EXPECT_GT(hi.height_factor, 1.38);
  EXPECT_GE(lo.tilt_rad, -t);
  EXPECT_LE(hi.tilt_rad, t);
  EXPECT_EQ(differ_by_seed, 2000);
}

TEST(VariationDraws, ZeroSpecIsExactlyNeutral) {
  for (int region = 0; region < 100; ++region) {
    const ScaleVariation v = scale_variation(VariationSpec{}, kSeed, region);
    EXPECT_EQ(v.rotation_rad, 0.0);
    EXPECT_EQ(v.size_factor, 1.0);
    EXPECT_EQ(v.height_factor, 1.0);
    EXPECT_EQ(v.tilt_rad, 0.0);
  }
}

TEST(VariationDraws, TurnedFrameStaysOrthonormalAboutTheSameNormal) {
  Frame f;
  f.ox = Vec3d(0, 0.6, 0.8);
  f.oy = Vec3d(1, 0, 0);
  f.oz = f.ox % f.oy;
  const Frame g = turned_frame(f, 0.7);
  EXPECT_NEAR(g.ox | g.oy, 0, 1e-15);
  EXPECT_NEAR(g.ox.norm(), 1, 1e-15);
  EXPECT_NEAR(g.oy.norm(), 1, 1e-15);
  EXPECT_EQ(g.oz, f.oz);
  EXPECT_NEAR((g.ox | f.ox), std::cos(0.7), 1e-15);
  EXPECT_NEAR((g.ox | f.oy), std::sin(0.7), 1e-15);  // counter-clockwise seen from +o_z
  EXPECT_NEAR(((g.ox % g.oy) - f.oz).norm(), 0, 1e-15);
}

// ------------------------------------------------------------ per variable

TEST(Variation, RotationTurnsTheFrameAndTheScaleAboutTheNormal) {
  RegionCase c = test::hexagon_case(6, 1.0);
  // Two bumps along the proxy's x: the raised part's long axis is its +x.
  const PreparedProxy p =
      prepare_proxy(test::bump_proxy({{Vec2d(-0.35, 0), 0.3, 0.25}, {Vec2d(0.35, 0), 0.3, 0.25}}, 36, 1.5), 0, kSafety);
  VariationSpec spec;
  spec.rotation_deg = 90;
  c.region.id = region_with_draw(ScaleDraw::rotation, 0.3, 0.9);
  const double angle = M_PI / 2 * scale_symmetric(kSeed, c.region.id, ScaleDraw::rotation);
  const RegionJob plain = run_chain(c, p, plain_params());
  const RegionJob job = run_chain(c, p, varied(spec));
  // The frame every step sees is the site's turned about o_z = +z.
  EXPECT_NEAR(job.flat.frame.ox[0], std::cos(angle), 1e-12);
  EXPECT_NEAR(job.flat.frame.ox[1], std::sin(angle), 1e-12);
  EXPECT_NEAR(job.flat.frame.oy[0], -std::sin(angle), 1e-12);
  EXPECT_NEAR(job.flat.frame.oy[1], std::cos(angle), 1e-12);
  EXPECT_EQ(job.flat.frame.oz, c.region.site.frame.oz);
  // And the scale with it: its long axis along the turned o_x, not the site's.
  double spread = 0;
  EXPECT_NEAR(turn_from_proxy(plain, &spread), 0, 1e-6);
  EXPECT_LT(spread, 1e-6);
  EXPECT_NEAR(turn_from_proxy(job, &spread), angle, 1e-6);
  EXPECT_LT(spread, 1e-6);
  EXPECT_GT(std::abs(angle), 0.4);
  // The weld is the same: ring 1 is the region's boundary, bit for bit.
  for (std::size_t i = 0; i < c.region.boundary.size(); ++i) {
    EXPECT_EQ(job.patch.points[i], plain.patch.points[i]);
    EXPECT_EQ(job.patch.global_id[i], plain.patch.global_id[i]);
  }
}

TEST(Variation, HeightMultipliesTheScaleHeightAndComposesWithTheLowering) {
  RegionCase c = test::hexagon_case(6, 1.0);
  const PreparedProxy p = bump();
  VariationSpec spec;
  spec.height = 0.5;
  c.region.id = region_with_draw(ScaleDraw::height, 0.3, 0.9);
  const double factor = 1 + 0.5 * scale_symmetric(kSeed, c.region.id, ScaleDraw::height);
  const RegionJob plain = run_chain(c, p, plain_params());
  const RegionJob job = run_chain(c, p, varied(spec));
  EXPECT_EQ(plain.patch.height_factor, 1.0);
  EXPECT_EQ(job.patch.height_factor, factor);
  EXPECT_GT(std::abs(factor - 1), 0.15);
  ASSERT_GT(max_z(plain.patch), 0.05);
  EXPECT_NEAR(max_z(job.patch), factor * max_z(plain.patch), 1e-9);
  // The resolution's lowering (DeformParams::height_scale) multiplies the
  // varied height; the patch still records the variation's factor alone.
  SynthesisParams lowered = varied(spec);
  lowered.deform.height_scale = 0.5;
  const RegionJob low = run_chain(c, p, lowered);
  EXPECT_NEAR(max_z(low.patch), 0.5 * factor * max_z(plain.patch), 1e-9);
  EXPECT_EQ(low.patch.height_factor, factor);
  // The placement is the unvaried one.
  EXPECT_EQ(job.placement.scale, plain.placement.scale);
}

TEST(Variation, SizeShrinksTheRaisedFootprintAboutItsCentre) {
  RegionCase c = test::hexagon_case(6, 1.0);
  const PreparedProxy p = bump(3.0, 60, 0.3);  // a wide skirt: the boundary may reach 2x farther
  VariationSpec spec;
  spec.size = 0.6;
  c.region.id = region_with_draw(ScaleDraw::size, 0.3, 0.9, true);
  const double f = 1 - 0.6 * scale_uniform(kSeed, c.region.id, ScaleDraw::size);
  ASSERT_LT(f, 0.85);
  const RegionJob plain = run_chain(c, p, plain_params());
  const RegionJob job = run_chain(c, p, varied(spec));
  // The placement's scale divided by f, the raised part's centre where it was.
  EXPECT_NEAR(job.placement.scale, plain.placement.scale / f, 1e-12 * plain.placement.scale);
  const Vec2d centre = plain.placement.invert(p.safety_centroid), moved = job.placement.invert(p.safety_centroid);
  EXPECT_NEAR((centre - moved).norm(), 0, 1e-12);
  // The raised part's area on the surface times f^2, its height times f: a
  // similar, smaller scale. Not exactly: the unvaried fit leaves only the
  // stitch strip between the raised part and the boundary, and the strip's
  // ring 2 pulls the raised part a little (under 1 %).
  ASSERT_GT(raised_area(plain), 0.05);
  EXPECT_NEAR(raised_area(job) / (f * f * raised_area(plain)), 1, 0.03);
  EXPECT_NEAR(max_z(job.patch) / (f * max_z(plain.patch)), 1, 0.01);
}

TEST(Variation, SizeBeyondTheSkirtFailsAtTheFit) {
  RegionCase c = test::hexagon_case(6, 1.0);
  const PreparedProxy p = bump();  // a skirt only a little wider than the raised part, not padded
  VariationSpec spec;
  spec.size = 0.9;
  c.region.id = region_with_draw(ScaleDraw::size, 0.8, 1.0, true);  // factor below 0.3
  EXPECT_NO_THROW(run_chain(c, p, plain_params()));
  try {
    run_chain(c, p, varied(spec));
    FAIL() << "a footprint factor below 0.3 should leave the unpadded skirt";
  } catch (const RegionError& e) {
    EXPECT_EQ(e.stage(), "fit");
    EXPECT_NE(e.reason().find("footprint factor"), std::string::npos) << e.reason();
    // The report's likely fix names the variation.
    const FailureCause cause = classify_failure(RegionFailure{e.region_id(), e.stage(), e.reason()});
    EXPECT_NE(cause.fix.find("proxies.variation.size"), std::string::npos) << cause.fix;
  }
}

TEST(Variation, TiltLeansTheTopAlongOxAndKeepsTheSkirtAndRings) {
  RegionCase c = test::hexagon_case(6, 1.0);
  const PreparedProxy p = bump();
  VariationSpec spec;
  spec.tilt_deg = 40;
  c.region.id = region_with_draw(ScaleDraw::tilt, 0.5, 0.95);
  const double angle = 40 * M_PI / 180 * scale_symmetric(kSeed, c.region.id, ScaleDraw::tilt);
  const RegionJob plain = run_chain(c, p, plain_params());
  const RegionJob job = run_chain(c, p, varied(spec));
  EXPECT_EQ(job.patch.tilt_rad, angle);
  EXPECT_EQ(plain.patch.tilt_rad, 0.0);
  ASSERT_EQ(job.patch.points.size(), plain.patch.points.size());
  EXPECT_EQ(job.patch.triangles, plain.patch.triangles);
  int top = 0, flat = 0;
  for (std::size_t i = 0; i < plain.patch.points.size(); ++i) {
    const Vec3d &a = plain.patch.points[i], &b = job.patch.points[i];
    if (a[2] > plain.patch.points[top][2]) top = static_cast<int>(i);
    if (plain.patch.global_id[i] >= 0) {
      EXPECT_EQ(a, b) << "ring-1 point " << i;  // the weld, bit for bit
    } else if (a[2] == 0) {
      ++flat;
      EXPECT_NEAR((a - b).norm(), 0, 1e-9) << "skirt point " << i;
    }
  }
  EXPECT_GT(flat, 10);
  // The top moved along o_x (+x) by its height times tan(angle).
  const Vec3d &a = plain.patch.points[top], &b = job.patch.points[top];
  EXPECT_NEAR(b[0] - a[0], a[2] * std::tan(angle), 1e-9);
  EXPECT_NEAR(b[1] - a[1], 0, 1e-9);
  EXPECT_NEAR(b[2] - a[2], 0, 1e-9);
  EXPECT_GT(std::abs(a[2] * std::tan(angle)), 0.05);
}

TEST(Variation, PatchesDoNotDependOnOrderOrThreads) {
  const RegionCase base = test::hexagon_case(6, 1.0);
  const PreparedProxy p = bump(3.0, 60, 0.3);
  VariationSpec spec{0.3, 0.4, 45, 20};
  const SynthesisParams params = varied(spec);
  constexpr int n = 12;
  std::vector<RegionCase> cases(n, base);
  for (int r = 0; r < n; ++r) cases[r].region.id = 100 + r;
  std::vector<ScalePatch> forward(n), backward(n);
  for (int r = 0; r < n; ++r) forward[r] = run_chain(cases[r], p, params).patch;
  tbb::parallel_for(0, n, [&](int i) { backward[n - 1 - i] = run_chain(cases[n - 1 - i], p, params).patch; });
  for (int r = 0; r < n; ++r) {
    EXPECT_EQ(forward[r].points, backward[r].points) << "region " << 100 + r;
    EXPECT_EQ(forward[r].height_factor, backward[r].height_factor);
  }
  // The region id alone tells two copies of the same region apart.
  EXPECT_NE(forward[0].points, forward[1].points);
}

// ---------------------------------------------------------------- engine

//! The unit sphere with a lateral line, plates; `proxies_extra` is added to the proxies map.
std::string sphere_yaml(const std::string& proxies_extra, const std::string& extra = "") {
  return "mesh: builtin:sphere\n"
         "mesh_params: {radius: 1.0, subdivisions: 4}\n"
         "lateral_line:\n"
         "  polyline: [[0, -1, 0], [0.7071, -0.7071, 0], [1, 0, 0], [0.7071, 0.7071, 0], [0, 1, 0]]\n"
         "scales: {gamma: 0.3}\n"
         "proxies: {lateral: builtin:plate, other: builtin:plate" + proxies_extra + "}\n" + extra;
}

const std::string kVaried = ", variation: {height: 0.3, size: 0.4, rotation_deg: 30, tilt_deg: 15}";

class VariationRuns : public ::testing::Test {
protected:
  struct Cached {
    Config config;
    test::EngineRun run;
    std::string bytes;
  };
  static const Cached& cached(const std::string& name, const std::string& yaml, int threads = 2) {
    static std::mutex mutex;
    static std::map<std::string, Cached> runs;
    static test::TempDir dir;
    std::lock_guard<std::mutex> lock(mutex);
    auto it = runs.find(name);
    if (it == runs.end()) {
      Cached c;
      c.config = test::config_from_yaml(yaml);
      c.run = test::run_engine(c.config, dir, name, threads);
      c.bytes = test::read_bytes(c.run.output);
      it = runs.emplace(name, std::move(c)).first;
    }
    return it->second;
  }
  static Topology sphere_topology(const Config& config) {
    return compute_topology(make_builtin_shape(config.mesh.builtin, config.mesh.params));
  }
};

TEST_F(VariationRuns, AllZerosGiveTheUnvariedBytes) {
  const Cached& plain = cached("plain", sphere_yaml(""));
  const Cached& zeros = cached("zeros", sphere_yaml(", variation: {height: 0, size: 0, rotation_deg: 0, tilt_deg: 0}"));
  ASSERT_GT(plain.bytes.size(), 1000u);
  EXPECT_TRUE(plain.bytes == zeros.bytes);
  const test::JsonValue& v = zeros.run.report["scales"]["variation"];
  EXPECT_EQ(v["height"].number(), 0);
  EXPECT_EQ(v["tilt_deg"].number(), 0);
}

TEST_F(VariationRuns, VariedOutputIsSoundAndTheSameForOneAndTwoThreads) {
  const Cached& two = cached("varied", sphere_yaml(kVaried));
  const Cached& one = cached("varied1", sphere_yaml(kVaried), 1);
  const Cached& plain = cached("plain", sphere_yaml(""));
  test::expect_sound_output(two.run, sphere_topology(two.config));
  EXPECT_EQ(two.run.report["validation"]["self_intersections"].integer(), 0);
  EXPECT_TRUE(two.run.report["validation"]["closed"].boolean());
  EXPECT_LE(two.run.report["scales"]["bare"]["fraction"].number(), two.config.max_failed_fraction);
  EXPECT_TRUE(one.bytes == two.bytes) << "1 and 2 threads differ";
  EXPECT_FALSE(plain.bytes == two.bytes);
  // The report says what was drawn from, so the run can be repeated.
  const test::JsonValue& v = two.run.report["scales"]["variation"];
  EXPECT_EQ(v["height"].number(), 0.3);
  EXPECT_EQ(v["size"].number(), 0.4);
  EXPECT_EQ(v["rotation_deg"].number(), 30);
  EXPECT_EQ(v["tilt_deg"].number(), 15);
  EXPECT_EQ(v["seed"].string(), std::to_string(two.config.seed));
}

TEST_F(VariationRuns, TwoSeedsGiveDifferentSoundOutputs) {
  const Cached& a = cached("varied", sphere_yaml(kVaried));
  const Cached& b = cached("seed2", sphere_yaml(kVaried, "seed: 2\n"));
  ASSERT_NE(a.config.seed, b.config.seed);
  EXPECT_FALSE(a.bytes == b.bytes);
  test::expect_sound_output(b.run, sphere_topology(b.config));
  EXPECT_EQ(b.run.report["validation"]["self_intersections"].integer(), 0);
  EXPECT_LE(b.run.report["scales"]["bare"]["fraction"].number(), b.config.max_failed_fraction);
}

TEST_F(VariationRuns, SizePadsTheSkirtForTheVariedFits) {
  // Factors down to 0.1: fits reach up to 10 times farther out on the skirt
  // than the plate's own skirt holds; the padding measures the varied fits.
  const Cached& c = cached("size", sphere_yaml(", variation: {size: 0.9}", "max_failed_fraction: 1\n"));
  test::expect_sound_output(c.run, sphere_topology(c.config));
  EXPECT_FALSE(c.run.report["scales"]["bare"]["by_stage"].has("fit"));
  bool padded = false;
  for (const test::JsonValue& p : c.run.report["proxy_padding"].array()) padded = padded || p["padded"].boolean();
  EXPECT_TRUE(padded);
  EXPECT_LE(c.run.report["scales"]["bare"]["fraction"].number(), 0.05);
}

}  // namespace
}  // namespace scales
