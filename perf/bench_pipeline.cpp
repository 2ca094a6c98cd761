// The whole fish run (configs/fish.yaml, paper Fig. 2): the region phase and
// the whole run in scales per second at each thread count, the parallel
// efficiency, and the overhead of the flow graph against a plain serial loop
// over the same regions (same five stage functions, same failure handling).
//
//   build/perf/bench_pipeline                      # threads 1 and 2
//   build/perf/bench_pipeline --threads=1,2,4      # like Taskflow's wavefront benchmark
//   build/perf/bench_pipeline --config=configs/example_sphere.yaml --set=scales.gamma=0.3
//
// The barrier stages run once; each region-phase iteration re-runs the graph
// from its region phase on that state (GraphStart::regions). A summary with
// the efficiency and the overhead is printed after the benchmark rows.

#include "engine/config/config.h"
#include "engine/system/memory.h"
#include "graph/flow_graph.h"
#include "graph/pipeline.h"
#include "graph/run_state.h"

#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace scales;
using Clock = std::chrono::steady_clock;

struct Settings {
  fs::path config = fs::path(SCALES_SOURCE_DIR) / "configs/fish.yaml";
  std::vector<std::string> overrides;
  std::vector<int> threads = {1, 2};
};

Settings& settings() {
  static Settings s;
  return s;
}

//! The barrier stages' results, computed once (at the largest thread count).
struct Prepared {
  Config config;
  RunOptions options;
  PipelineHooks hooks;
  std::unique_ptr<RunState> state;
  int regions = 0;
};

//! \note built in place: the RunState refers to the config, options and hooks beside it.
Prepared& prepared() {
  static Prepared p;
  if (!p.state) {
    std::vector<std::string> overrides = settings().overrides;
    overrides.push_back("max_failed_fraction=1");
    p.config = load_config(settings().config, overrides);
    p.options.progress = false;
    p.options.stop_after = "regions";  // the barriers only; the region phase is what is measured
    p.state = std::make_unique<RunState>(p.config, p.options, p.hooks);
    std::unique_ptr<MeshAssembler> unused;
    build_and_run_graph(*p.state, unused);
    p.state->stopped = false;
    p.regions = static_cast<int>(p.state->regions.size());
  }
  return p;
}

//! CPU seconds of the calling thread. At one thread the graph's tasks all run
//! on it (inside wait_for_all), so this compares graph and loop without the
//! time-sharing noise of a loaded machine.
double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

//! Mean seconds per row, for the summary.
std::map<std::string, double>& means() {
  static std::map<std::string, double> m;
  return m;
}

void set_counters(benchmark::State& state, const std::string& key, double seconds_sum, int regions) {
  const double mean = seconds_sum / static_cast<double>(state.iterations());
  means()[key] = mean;
  state.counters["regions"] = regions;
  state.counters["scales_per_s"] = regions / mean;
}

//! The graph's region phase at `threads` (manual time = the phase's wall time).
void BM_RegionPhaseGraph(benchmark::State& state) {
  Prepared& p = prepared();
  const int threads = static_cast<int>(state.range(0));
  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  double sum = 0;
  int failed = 0;
  for (auto _ : state) {
    std::unique_ptr<MeshAssembler> assembler;
    const RegionPhaseFigures figures = build_and_run_graph(*p.state, assembler, GraphStart::regions);
    state.SetIterationTime(figures.seconds);
    sum += figures.seconds;
    failed = static_cast<int>(assembler->failures().size());
  }
  set_counters(state, "graph/" + std::to_string(threads), sum, p.regions);
  state.counters["failed"] = failed;
}

//! The same region stages in a plain serial loop (1 thread).
void BM_RegionPhaseSerialLoop(benchmark::State& state) {
  Prepared& p = prepared();
  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, 1);
  double sum = 0;
  for (auto _ : state) {
    MeshAssembler assembler(p.state->regions);
    const RegionPhaseFigures figures = run_region_phase_serial(*p.state, assembler);
    state.SetIterationTime(figures.seconds);
    sum += figures.seconds;
  }
  set_counters(state, "serial", sum, p.regions);
}

//! Graph at 1 thread against the serial loop, alternating within each
//! iteration so that both see the same machine load.
void BM_GraphOverhead(benchmark::State& state) {
  Prepared& p = prepared();
  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, 1);
  double serial = 0, graph = 0, serial_cpu = 0, graph_cpu = 0;
  // Each run frees its scales before the next starts, and the order alternates,
  // so that neither pays for fresh pages the other left the allocator to get.
  auto run_serial = [&] {
    MeshAssembler plain(p.state->regions);
    const double c0 = thread_cpu_seconds();
    serial += run_region_phase_serial(*p.state, plain).seconds;
    serial_cpu += thread_cpu_seconds() - c0;
  };
  auto run_graph = [&] {
    std::unique_ptr<MeshAssembler> assembler;
    const double c0 = thread_cpu_seconds();
    graph += build_and_run_graph(*p.state, assembler, GraphStart::regions).seconds;
    graph_cpu += thread_cpu_seconds() - c0;
  };
  int round = 0;
  for (auto _ : state) {
    const double before = serial + graph;
    if (round++ % 2 == 0) {
      run_serial();
      run_graph();
    } else {
      run_graph();
      run_serial();
    }
    state.SetIterationTime(serial + graph - before);
  }
  const double n = static_cast<double>(state.iterations());
  means()["overhead/serial"] = serial / n;
  means()["overhead/graph"] = graph / n;
  means()["overhead/serial_cpu"] = serial_cpu / n;
  means()["overhead/graph_cpu"] = graph_cpu / n;
  state.counters["serial_s"] = serial / n;
  state.counters["graph_s"] = graph / n;
  state.counters["overhead_pct"] = 100.0 * (graph - serial) / serial;
  state.counters["serial_cpu_s"] = serial_cpu / n;
  state.counters["graph_cpu_s"] = graph_cpu / n;
  state.counters["overhead_cpu_pct"] = 100.0 * (graph_cpu - serial_cpu) / serial_cpu;
}

//! The whole run as `scales run` does it: barriers, region phase, assembly,
//! validation (with the self-intersection test) and the write.
void BM_WholeRun(benchmark::State& state) {
  Prepared& p = prepared();
  const int threads = static_cast<int>(state.range(0));
  const fs::path dir = fs::temp_directory_path() / ("scales-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  RunOptions options;
  options.output = dir / "out.ply";
  options.threads = threads;
  options.progress = false;
  double sum = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    run_pipeline(p.config, options);
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    state.SetIterationTime(seconds);
    sum += seconds;
  }
  fs::remove_all(dir);
  set_counters(state, "whole/" + std::to_string(threads), sum, p.regions);
}

void register_benchmarks() {
  auto* graph = benchmark::RegisterBenchmark("RegionPhase/graph", BM_RegionPhaseGraph);
  auto* whole = benchmark::RegisterBenchmark("WholeRun", BM_WholeRun);
  for (const int t : settings().threads) {
    graph->Arg(t);
    whole->Arg(t);
  }
  graph->ArgName("threads")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
  benchmark::RegisterBenchmark("RegionPhase/serial_loop", BM_RegionPhaseSerialLoop)
      ->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
  benchmark::RegisterBenchmark("RegionPhase/graph_vs_serial_1thread", BM_GraphOverhead)
      ->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(4);
  whole->ArgName("threads")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1);
}

void print_summary() {
  const auto& m = means();
  std::printf("\n%s: %d regions\n", settings().config.filename().string().c_str(), prepared().regions);
  std::printf("%8s %14s %16s %11s %14s %16s\n", "threads", "region_phase_s", "region_scales/s", "efficiency",
              "whole_run_s", "whole_scales/s");
  const auto one = m.find("graph/1");
  for (const int t : settings().threads) {
    const auto g = m.find("graph/" + std::to_string(t));
    const auto w = m.find("whole/" + std::to_string(t));
    if (g == m.end()) continue;
    const double efficiency = one != m.end() ? one->second / (t * g->second) : 0.0;
    std::printf("%8d %14.3f %16.1f %11.3f %14.3f %16.1f\n", t, g->second, prepared().regions / g->second, efficiency,
                w != m.end() ? w->second : 0.0, w != m.end() ? prepared().regions / w->second : 0.0);
  }
  if (m.count("overhead/serial")) {
    const double s = m.at("overhead/serial"), g = m.at("overhead/graph");
    std::printf("flow graph vs serial loop at 1 thread: %.3f s vs %.3f s, overhead %+.2f%% (target < 5%%)\n", g, s,
                100.0 * (g - s) / s);
    const double sc = m.at("overhead/serial_cpu"), gc = m.at("overhead/graph_cpu");
    std::printf("  in thread CPU time:                   %.3f s vs %.3f s, overhead %+.2f%%\n", gc, sc,
                100.0 * (gc - sc) / sc);
  }
}

std::vector<int> parse_threads(const std::string& list) {
  std::vector<int> threads;
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');) threads.push_back(std::stoi(item));
  return threads;
}

}  // namespace

int main(int argc, char** argv) {
  // The allocator set-up of `scales run`, so that the figures are the binary's.
  configure_allocator(argv);
  // Our own flags first (--threads=1,2 --config=FILE --set=KEY=VALUE), then Google Benchmark's.
  std::vector<char*> rest{argv[0]};
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--threads=", 0) == 0) {
      settings().threads = parse_threads(arg.substr(10));
    } else if (arg.rfind("--config=", 0) == 0) {
      settings().config = arg.substr(9);
    } else if (arg.rfind("--set=", 0) == 0) {
      settings().overrides.push_back(arg.substr(6));
    } else {
      rest.push_back(argv[i]);
    }
  }
  int rest_argc = static_cast<int>(rest.size());
  spdlog::set_level(spdlog::level::err);  // per-region fallbacks are expected here; keep the rows readable
  benchmark::Initialize(&rest_argc, rest.data());
  if (benchmark::ReportUnrecognizedArguments(rest_argc, rest.data())) return 1;
  register_benchmarks();
  prepared();  // the barrier stages, once, at the default concurrency
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  print_summary();
  return 0;
}
