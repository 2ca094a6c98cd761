// Every shipped config of the paper's results at full size (the test suite
// runs them reduced, tests/test_configs.cpp): the whole run in seconds, the
// scales placed per second, and the figures of the run report that say what
// the result is (scales placed and fallen back, intersecting face pairs found
// and scales adjusted, output faces), and the resource estimate over the
// actual figure (the report's `estimate` section; est_* near 1, the issue 14
// target is within 0.5 .. 2; peak memory is per process, see
// tests/test_resource_limits.cpp, so it is not compared here).
//
//   build/perf/bench_configs                          # every config, 2 threads
//   build/perf/bench_configs --threads=1,2            # also one thread
//   build/perf/bench_configs --benchmark_filter=lizard

#include "engine/config/config.h"
#include "graph/pipeline.h"

#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace scales;

const std::vector<std::string> kConfigs = {"fish",   "bent_cylinder", "sphere_ring", "lizard",      "forehead",
                                           "saddle", "graded_lizard", "two_strokes", "example_sphere",
                                           "snake"};

std::vector<int>& thread_counts() {
  static std::vector<int> threads = {2};
  return threads;
}

//! A number from the run report: the first `"key": value` after `"section"`.
double report_number(const std::string& report, const std::string& section, const std::string& key) {
  const std::size_t at = report.find("\"" + section + "\"");
  if (at == std::string::npos) return -1;
  std::smatch match;
  const std::string rest = report.substr(at);
  if (!std::regex_search(rest, match, std::regex("\"" + key + "\": *(-?[0-9.eE+-]+)"))) return -1;
  return std::stod(match[1]);
}

//! estimated / actual of `figure` in the report's `estimate` section, or -1.
double estimate_ratio(const std::string& report, const std::string& figure) {
  const std::size_t section = report.find("\"estimate\"");
  if (section == std::string::npos) return -1;
  const std::size_t at = report.find("\"" + figure + "\"", section);
  if (at == std::string::npos) return -1;
  const std::string rest = report.substr(at);
  std::smatch estimated, actual;
  if (!std::regex_search(rest, estimated, std::regex("\"estimated\": *(-?[0-9.eE+-]+)")) ||
      !std::regex_search(rest, actual, std::regex("\"actual\": *(-?[0-9.eE+-]+)")))
    return -1;
  const double a = std::stod(actual[1]);
  return a > 0 ? std::stod(estimated[1]) / a : -1;
}

void run_config(benchmark::State& state, const std::string& name) {
  const int threads = static_cast<int>(state.range(0));
  const fs::path scratch = fs::temp_directory_path() / ("scales-bench-configs-" + std::to_string(getpid()));
  fs::create_directories(scratch);
  const Config config = load_config(fs::path(SCALES_SOURCE_DIR) / "configs" / (name + ".yaml"));
  RunOptions options;
  options.output = scratch / (name + ".ply");
  options.report = scratch / (name + ".json");
  options.threads = threads;
  options.progress = false;
  std::string report;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    run_pipeline(config, options);
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    std::ifstream in(*options.report);
    std::stringstream bytes;
    bytes << in.rdbuf();
    report = bytes.str();
  }
  const double placed = report_number(report, "scales", "placed");
  state.counters["scales"] = placed;
  state.counters["fell_back"] = report_number(report, "scales", "failed");
  state.counters["scales_per_s"] =
      benchmark::Counter(placed * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["pairs_found"] = report_number(report, "found", "face_pairs");
  state.counters["lowered"] = report_number(report, "intersections", "adjusted");
  state.counters["flattened"] = report_number(report, "intersections", "flattened");
  state.counters["pairs_left"] = report_number(report, "validation", "self_intersections");
  state.counters["out_faces"] = report_number(report, "output", "faces");
  state.counters["est_sites"] = estimate_ratio(report, "sites");
  state.counters["est_refined"] = estimate_ratio(report, "refined_faces");
  state.counters["est_out"] = estimate_ratio(report, "output_faces");
  fs::remove_all(scratch);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--threads=", 0) == 0) {
      thread_counts().clear();
      std::stringstream list(arg.substr(10));
      for (std::string item; std::getline(list, item, ',');) thread_counts().push_back(std::stoi(item));
    } else {
      rest.push_back(argv[i]);
    }
  }
  int rest_count = static_cast<int>(rest.size());
  spdlog::set_level(spdlog::level::err);
  for (const std::string& name : kConfigs) {
    auto* bench = benchmark::RegisterBenchmark(name.c_str(), [name](benchmark::State& s) { run_config(s, name); });
    for (int t : thread_counts()) bench->Arg(t);
    bench->ArgName("threads")->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond);
  }
  benchmark::Initialize(&rest_count, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
