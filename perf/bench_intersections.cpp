// Intersections between scales: the per-scale detection (every scale against
// itself, the scales whose boxes overlap it, the kept surface near it) against
// CGAL's self_intersections on the whole assembled mesh (validate_mesh), on
// the same scales, with 1 and 2 threads. Cases: configs/example_sphere.yaml
// (332 plates, 252 k faces), configs/saddle.yaml (124 spikes, 101 k faces,
// the paper's Fig. 12 protrusions), configs/fish.yaml (3,379 plates, 2.57 M faces;
// its squamation takes a few seconds to set up) and configs/snake.yaml (598
// imbricate keeled shingles, 0.89 M faces, whose overhangs lie over their own
// skirts and their neighbours). Counters: face pairs found, narrow-phase tests.
//   build/perf/bench_intersections --benchmark_filter=sphere

#include "engine/config/config.h"
#include "engine/mesh/validation.h"
#include "graph/flow_graph.h"
#include "graph/run_state.h"
#include "stages/region/intersections.h"

#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include <map>
#include <memory>

using namespace scales;

namespace {

//! A squamated config with its region phase run once.
struct Case {
  Config config;
  RunOptions options;
  PipelineHooks hooks;
  std::unique_ptr<RunState> state;
  std::unique_ptr<MeshAssembler> assembler;
  std::vector<const ScalePatch*> patches;
  TriMesh assembled;
};

Case& get_case(const std::string& config_file) {
  static std::map<std::string, std::unique_ptr<Case>> cases;
  auto& slot = cases[config_file];
  if (!slot) {
    spdlog::set_level(spdlog::level::err);
    slot = std::make_unique<Case>();
    slot->config = load_config(std::string(SCALES_SOURCE_DIR) + "/" + config_file);
    slot->options.progress = false;
    slot->state = std::make_unique<RunState>(slot->config, slot->options, slot->hooks);
    run_squamation(*slot->state);
    build_and_run_graph(*slot->state, slot->assembler, GraphStart::regions);
    for (int r = 0; r < static_cast<int>(slot->state->regions.size()); ++r)
      slot->patches.push_back(slot->assembler->patch(r));
    slot->assembled = slot->assembler->assemble().mesh;
  }
  return *slot;
}

void per_scale(benchmark::State& s, const std::string& file) {
  Case& c = get_case(file);
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(s.range(0)));
  IntersectionResult result;
  for (auto _ : s) {
    result = detect_intersections(c.state->regions, c.patches);
    benchmark::DoNotOptimize(result.records.data());
  }
  s.counters["face_pairs"] = static_cast<double>(result.face_pairs());
  s.counters["face_tests"] = static_cast<double>(result.face_tests);
  s.counters["faces"] = static_cast<double>(c.assembled.n_faces());
}

void whole_mesh(benchmark::State& s, const std::string& file) {
  Case& c = get_case(file);
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(s.range(0)));
  MeshValidation v;
  for (auto _ : s) {
    v = validate_mesh(c.assembled);
    benchmark::DoNotOptimize(v.self_intersections);
  }
  s.counters["face_pairs"] = static_cast<double>(v.self_intersections);
}

int register_all() {
  for (const auto& [name, file] : {std::pair<std::string, std::string>{"sphere", "configs/example_sphere.yaml"},
                                   {"saddle", "configs/saddle.yaml"},
                                   {"fish", "configs/fish.yaml"},
                                   {"snake", "configs/snake.yaml"}}) {
    const std::string f = file;
    benchmark::RegisterBenchmark(("intersections/per_scale/" + name).c_str(),
                                 [f](benchmark::State& s) { per_scale(s, f); })
        ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
    benchmark::RegisterBenchmark(("intersections/whole_mesh/" + name).c_str(),
                                 [f](benchmark::State& s) { whole_mesh(s, f); })
        ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
  }
  return 0;
}
const int registered = register_all();

}  // namespace

BENCHMARK_MAIN();
