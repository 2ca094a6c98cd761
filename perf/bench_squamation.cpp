// Time of each global (barrier) stage of the squamation, paper section 3, on
// the fish config (issue 3, "Benchmark"): load, growth (refinement), sites
// (lateral line + hexagonal spawning), field (3.2), CVT (3.3), regions, at 1
// and 2 threads (the benchmark argument, through tbb::global_control).
//
//   build/perf/bench_squamation                       # fish, 1 and 2 threads
//   build/perf/bench_squamation --benchmark_filter=Field
//   SCALES_BENCH_CONFIG=path/to/other.yaml build/perf/bench_squamation
//
// BM_Squamation runs the graph's own barrier stages (graph/run_state.h) on a
// fresh RunState per iteration, so the wiring is the one `scales run` uses;
// each stage's seconds are a counter (mean over the iterations), the
// iteration time is the whole squamation. BM_FieldParts splits the field
// stage into its parts (colouring, site graph, level 1, held vertices,
// level 2, sampling the sites' frames) by calling the stages directly.

#include "engine/config/config.h"
#include "engine/mesh/site_coloring.h"
#include "graph/pipeline.h"
#include "graph/run_state.h"
#include "stages/barrier/direction_field.h"
#include "stages/barrier/lateral_line.h"
#include "stages/barrier/voronoi.h"

#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

namespace scales {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::filesystem::path config_path() {
  if (const char* env = std::getenv("SCALES_BENCH_CONFIG")) return env;
  return std::filesystem::path(SCALES_SOURCE_DIR) / "configs" / "fish.yaml";
}

const Config& bench_config() {
  static const Config config = load_config(config_path());
  return config;
}

//! A run state over the benchmark's config, with no dumps and no stop.
struct Run {
  RunOptions options;
  PipelineHooks hooks;
  std::unique_ptr<RunState> state;
  Run() { state = std::make_unique<RunState>(bench_config(), options, hooks); }
};

constexpr const char* kStages[] = {"load", "growth", "sites", "field", "cvt", "regions"};
const std::function<void(RunState&)> kStageBodies[] = {load_stage, growth_stage, sites_stage,
                                                       field_stage, cvt_stage, regions_stage};

void BM_Squamation(benchmark::State& bench) {
  spdlog::set_level(spdlog::level::warn);
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<size_t>(bench.range(0)));
  double stage_seconds[6] = {};
  size_t refined_vertices = 0, refined_faces = 0, sites = 0, regions = 0, region_faces = 0;
  for (auto _ : bench) {
    Run run;
    const auto start = Clock::now();
    for (int s = 0; s < 6; ++s) {
      const auto t = Clock::now();
      kStageBodies[s](*run.state);
      stage_seconds[s] += seconds_since(t);
    }
    bench.SetIterationTime(seconds_since(start));
    refined_vertices = run.state->surface.n_vertices();
    refined_faces = run.state->surface.n_faces();
    sites = run.state->sites.size();
    regions = run.state->regions.size();
    region_faces = run.state->regions.surface.n_faces();
    bench.PauseTiming();
    run.state.reset();  // freeing the meshes is not part of any stage
    bench.ResumeTiming();
  }
  const double n = static_cast<double>(bench.iterations());
  for (int s = 0; s < 6; ++s) bench.counters[std::string(kStages[s]) + "_s"] = stage_seconds[s] / n;
  bench.counters["squamation_s"] = (stage_seconds[1] + stage_seconds[2] + stage_seconds[3] +
                                    stage_seconds[4] + stage_seconds[5]) / n;
  bench.counters["refined_V"] = static_cast<double>(refined_vertices);
  bench.counters["refined_F"] = static_cast<double>(refined_faces);
  bench.counters["sites"] = static_cast<double>(sites);
  bench.counters["regions"] = static_cast<double>(regions);
  bench.counters["region_F"] = static_cast<double>(region_faces);
}
BENCHMARK(BM_Squamation)->Arg(1)->Arg(2)->ArgName("threads")->UseManualTime()->Unit(benchmark::kSecond)
    ->Iterations(2);

//! The field stage in parts, on a state prepared up to the sites (untimed).
void BM_FieldParts(benchmark::State& bench) {
  spdlog::set_level(spdlog::level::warn);
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<size_t>(bench.range(0)));
  Run run;
  RunState& state = *run.state;
  load_stage(state);
  growth_stage(state);
  sites_stage(state);
  const Config& config = state.config;
  const std::vector<Site> spawned = state.sites;

  double coloring_s = 0, graph_s = 0, level1_s = 0, held_s = 0, level2_s = 0;
  FieldResult level1;
  SurfaceField level2;
  for (auto _ : bench) {
    std::vector<Site> sites = spawned;
    auto t = Clock::now();
    const auto start = t;
    const VoronoiColoring coloring = color_vertices(state.surface, state.growth_faces, sites, config.alpha);
    coloring_s += seconds_since(t);
    t = Clock::now();
    const SiteGraph graph = site_graph(state.surface, coloring);
    graph_s += seconds_since(t);
    t = Clock::now();
    FieldParams site_params;
    site_params.iterations = config.field.site_iterations;
    site_params.tolerance = config.field.tolerance;
    level1 = smooth_site_directions(sites, graph, site_params);
    level1_s += seconds_since(t);
    t = Clock::now();
    const HeldVertices held = lateral_held_vertices(state);
    held_s += seconds_since(t);
    t = Clock::now();
    FieldParams surface_params = site_params;
    surface_params.iterations = config.field.surface_iterations;
    level2 = smooth_surface_field(state.surface, state.query->vertex_normals(), coloring.site, sites, held.vertices,
                                  surface_params, held.directions);
    level2_s += seconds_since(t);
    bench.SetIterationTime(seconds_since(start));
  }
  const double n = static_cast<double>(bench.iterations());
  bench.counters["coloring_s"] = coloring_s / n;
  bench.counters["site_graph_s"] = graph_s / n;
  bench.counters["level1_s"] = level1_s / n;
  bench.counters["held_s"] = held_s / n;
  bench.counters["level2_s"] = level2_s / n;
  bench.counters["level1_steps"] = level1.iterations;
  bench.counters["level1_conv"] = level1.converged;
  bench.counters["level2_steps"] = level2.iterations;
  bench.counters["level2_conv"] = level2.converged;
  bench.counters["level2_E_after"] = level2.energy_after;
  bench.counters["surface_V"] = static_cast<double>(state.surface.n_vertices());
}
BENCHMARK(BM_FieldParts)->Arg(1)->Arg(2)->ArgName("threads")->UseManualTime()->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
}  // namespace scales

BENCHMARK_MAIN();
