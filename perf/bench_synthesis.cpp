// Per-region synthesis (paper 4): time per region for each built-in proxy,
// split into flatten / fit / cut / stitch / deform, on one core. The region is
// a planar hexagon of 4 lattice rings (61 vertices, 96 triangles, 24 boundary
// vertices: a region of a surface refined to cvt.edge_length = 0.25 gamma)
// and a cap of 0.4 rad. Counters are microseconds per region and regions per
// second. Target: under 500 us per region for `plate`.

#include "tests/region_fixtures.h"

#include "engine/proxies/proxy.h"
#include "graph/region_chain.h"
#include "stages/region/prepare_proxy.h"

#include <benchmark/benchmark.h>

using namespace scales;

namespace {

void run(benchmark::State& state, const std::string& proxy_name, const test::RegionCase& c, DeformParams::Energy energy) {
  const PreparedProxy proxy = prepare_proxy(make_builtin_proxy(proxy_name), 0, 0.05);
  SynthesisParams params;
  params.deform.energy = energy;
  StepTimes sum;
  std::size_t points = 0;
  for (auto _ : state) {
    StepTimes t;
    ScalePatch p = synthesize_region(c.surface, c.region, proxy, params, &t);
    benchmark::DoNotOptimize(p.points.data());
    points = p.points.size();
    sum += t;
  }
  const double n = static_cast<double>(state.iterations());
  auto us = [&](double s) { return benchmark::Counter(1e6 * s / n); };
  for (RegionStep step : kRegionStepOrder) state.counters[std::string(step_name(step)) + "_us"] = us(sum[step]);
  state.counters["total_us"] = us(sum.total());
  state.counters["regions_per_s"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
  state.counters["scale_points"] = static_cast<double>(points);
}

const test::RegionCase& hexagon() {
  static const test::RegionCase c = test::hexagon_case(4);
  return c;
}
const test::RegionCase& cap() {
  static const test::RegionCase c = test::cap_case(4, 0.1);
  return c;
}

int register_all() {
  for (const std::string& name : builtin_proxy_names()) {
    benchmark::RegisterBenchmark(("synthesis/hexagon/" + name).c_str(), [name](benchmark::State& s) {
      run(s, name, hexagon(), DeformParams::Energy::membrane);
    })->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("synthesis/cap/" + name).c_str(), [name](benchmark::State& s) {
      run(s, name, cap(), DeformParams::Energy::membrane);
    })->Unit(benchmark::kMicrosecond);
  }
  benchmark::RegisterBenchmark("synthesis/hexagon/plate/least_squares", [](benchmark::State& s) {
    run(s, "plate", hexagon(), DeformParams::Energy::least_squares);
  })->Unit(benchmark::kMicrosecond);
  return 0;
}
const int registered = register_all();

}  // namespace

BENCHMARK_MAIN();
