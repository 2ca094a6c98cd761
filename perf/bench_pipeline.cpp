// The whole fish run (configs/fish.yaml, paper Fig. 2): the region phase and
// the whole run in scales per second at each thread count, the parallel
// efficiency, and the overhead of the flow graph against a plain serial loop
// over the same regions (same five stage functions, same failure handling).
//
//   build/perf/bench_pipeline                      # threads 1 and 2
//   build/perf/bench_pipeline --threads=1,2,4      # like Taskflow's wavefront benchmark
//   build/perf/bench_pipeline --config=configs/example_sphere.yaml --set=scales.gamma=0.3
//
//   build/perf/bench_pipeline --benchmark_filter=WholeJob --baseline=/tmp/old/scales   # paired runs
//
// The barrier stages run once; each region-phase iteration re-runs the graph
// from its region phase on that state (GraphStart::regions). WholeJob runs the
// built `scales` binary itself (and the --baseline binary alternately, same
// minutes), --job-runs=N times per thread count (default 5). A summary with
// the efficiency and the overhead, and a table of every stage's medians
// against the targets of the performance issue, follow the benchmark rows.

#include "engine/config/config.h"
#include "engine/system/memory.h"
#include "graph/flow_graph.h"
#include "graph/pipeline.h"
#include "graph/run_state.h"

#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <yaml-cpp/yaml.h>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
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
  fs::path baseline;  //!< --baseline=BINARY: the previous build's `scales`, run alternately
  int job_runs = 5;   //!< --job-runs=N: whole jobs per thread count (medians)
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

extern "C" char** environ;

//! One `scales run` of the config, as a farm node runs it: its wall time
//! (process start to exit) and the report's stage times and peak memory.
struct JobRun {
  double wall = 0;
  std::map<std::string, double> stages;  //!< stage_seconds, plus "region_phase"
  double peak_mb = 0;
  int placed = 0;
};

//! Runs `binary` on the bench's config at `threads` into `dir`.
//! \throw std::runtime_error when the run fails.
JobRun run_job(const fs::path& binary, int threads, const fs::path& dir) {
  const fs::path out = dir / "out.ply", report = dir / "report.json";
  std::vector<std::string> args = {binary.string(), "run", fs::absolute(settings().config).string(), "-o",
                                   out.string(), "--report", report.string(), "--threads", std::to_string(threads),
                                   "--set", "max_failed_fraction=1"};
  for (const std::string& o : settings().overrides) args.insert(args.end(), {"--set", o});
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t quiet;  // the run's log and progress would interleave with the rows
  posix_spawn_file_actions_init(&quiet);
  posix_spawn_file_actions_addopen(&quiet, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&quiet, 2, "/dev/null", O_WRONLY, 0);
  const auto start = Clock::now();
  pid_t pid = 0;
  int status = 0;
  const int spawned = posix_spawn(&pid, argv[0], &quiet, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&quiet);
  if (spawned != 0 || waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error(binary.string() + " run failed (status " + std::to_string(status) + ")");
  JobRun run;
  run.wall = std::chrono::duration<double>(Clock::now() - start).count();
  const YAML::Node r = YAML::LoadFile(report.string());  // JSON is YAML
  for (const auto& stage : r["stage_seconds"]) run.stages[stage.first.as<std::string>()] = stage.second.as<double>();
  run.stages["region_phase"] = r["scales"]["region_phase_seconds"].as<double>();
  run.placed = r["scales"]["placed"].as<int>();
  run.peak_mb = r["peak_memory_kb"].as<double>() / 1024;
  return run;
}

//! Every whole job, by binary label ("new", "baseline") and thread count.
std::map<std::string, std::map<int, std::vector<JobRun>>>& job_runs() {
  static std::map<std::string, std::map<int, std::vector<JobRun>>> runs;
  return runs;
}

//! The whole job as `scales run` does it, in its own process: barriers, region
//! phase, intersections, assembly, validation and the write. With
//! --baseline=BINARY each iteration also runs that binary, alternating which
//! goes first, so that both see the same machine load.
void BM_WholeJob(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const fs::path dir = fs::temp_directory_path() / ("scales-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  int round = 0;
  for (auto _ : state) {
    std::vector<std::pair<std::string, fs::path>> binaries = {{"new", SCALES_BINARY}};
    if (!settings().baseline.empty()) binaries.emplace_back("baseline", settings().baseline);
    if (round++ % 2 == 1) std::reverse(binaries.begin(), binaries.end());
    double wall = 0;
    for (const auto& [label, binary] : binaries) {
      JobRun run = run_job(binary, threads, dir);
      if (label == "new") wall = run.wall;
      job_runs()[label][threads].push_back(std::move(run));
    }
    state.SetIterationTime(wall);
  }
  fs::remove_all(dir);
  const JobRun& last = job_runs()["new"][threads].back();
  state.counters["placed"] = last.placed;
  state.counters["peak_MB"] = last.peak_mb;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

//! Median of one figure over a binary's runs at one thread count.
double median_of(const std::vector<JobRun>& runs, const std::function<double(const JobRun&)>& figure) {
  std::vector<double> v;
  for (const JobRun& r : runs) v.push_back(figure(r));
  return median(v);
}

//! The whole-job table: every stage's median seconds per binary and thread
//! count, the region phase per scale per core and its parallel efficiency,
//! and the targets beside them.
void print_job_table() {
  if (job_runs().empty()) return;
  const int regions = prepared().regions;
  static const char* const kStages[] = {"load", "growth", "sites", "field", "cvt", "regions", "region_phase",
                                        "intersections", "assemble", "validate", "write"};
  std::printf("\nwhole job (`scales run`, its own process; medians of %d runs)\n",
              static_cast<int>(job_runs().begin()->second.begin()->second.size()));
  std::printf("%-24s", "");
  for (const auto& [label, by_threads] : job_runs())
    for (const auto& [t, runs] : by_threads) std::printf(" %9s/%-2d", label.c_str(), t);
  std::printf("  target\n");
  auto row = [&](const std::string& name, const std::function<double(const JobRun&)>& figure, const char* target) {
    std::printf("%-24s", name.c_str());
    for (const auto& [label, by_threads] : job_runs())
      for (const auto& [t, runs] : by_threads) std::printf(" %12.3f", median_of(runs, figure));
    std::printf("  %s\n", target);
  };
  row("wall s (process)", [](const JobRun& r) { return r.wall; }, "<= 2.0 at 2 threads");
  row("report total s", [](const JobRun& r) { return r.stages.count("total") ? r.stages.at("total") : 0.0; }, "");
  for (const char* stage : kStages) {
    const std::string s = stage;
    const bool post = s == "intersections" || s == "assemble" || s == "validate" || s == "write";
    row("  " + s, [s](const JobRun& r) { return r.stages.count(s) ? r.stages.at(s) : 0.0; },
        post ? "<= 0.25 at 2 threads" : "");
  }
  std::printf("%-24s", "region ms/scale/core");
  for (const auto& [label, by_threads] : job_runs())
    for (const auto& [t, runs] : by_threads)
      std::printf(" %12.3f",
                  1000.0 * t * median_of(runs, [](const JobRun& r) { return r.stages.at("region_phase"); }) / regions);
  std::printf("  <= 0.25\n%-24s", "region efficiency");
  for (const auto& [label, by_threads] : job_runs()) {
    const auto one = by_threads.find(1);
    for (const auto& [t, runs] : by_threads) {
      auto phase = [](const JobRun& r) { return r.stages.at("region_phase"); };
      const double e = one == by_threads.end() ? 0.0 : median_of(one->second, phase) / (t * median_of(runs, phase));
      std::printf(" %12.3f", e);
    }
  }
  std::printf("  >= 0.9 at 2 threads\n");
  row("peak MB", [](const JobRun& r) { return r.peak_mb; }, "<= 400");
  row("placed", [](const JobRun& r) { return static_cast<double>(r.placed); }, "");
}

void register_benchmarks() {
  auto* graph = benchmark::RegisterBenchmark("RegionPhase/graph", BM_RegionPhaseGraph);
  auto* whole = benchmark::RegisterBenchmark("WholeJob", BM_WholeJob);
  for (const int t : settings().threads) {
    graph->Arg(t);
    whole->Arg(t);
  }
  graph->ArgName("threads")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
  benchmark::RegisterBenchmark("RegionPhase/serial_loop", BM_RegionPhaseSerialLoop)
      ->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
  benchmark::RegisterBenchmark("RegionPhase/graph_vs_serial_1thread", BM_GraphOverhead)
      ->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(4);
  whole->ArgName("threads")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(settings().job_runs);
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
    } else if (arg.rfind("--baseline=", 0) == 0) {
      settings().baseline = arg.substr(11);
    } else if (arg.rfind("--job-runs=", 0) == 0) {
      settings().job_runs = std::stoi(arg.substr(11));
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
  print_job_table();
  return 0;
}
