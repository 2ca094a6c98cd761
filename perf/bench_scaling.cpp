// How the cost per scale grows with the job (issue 17): the fish at several
// scale sizes, each stage's wall time per scale and its ratio to the first
// (smallest) job's, the peak memory per scale, and the same job as
// prepare + N grows + merge when --shards=N is given.
//
//   build/perf/bench_scaling                         # gamma 1.14 and 0.5: ~3.4k and ~18k scales
//   build/perf/bench_scaling --gammas=1.14,0.5,0.21  # and ~100k (minutes, ~10 GB)
//   build/perf/bench_scaling --shards=4 --threads=2
//
// Each job runs the built `scales` binary (so that its peak memory is its
// own), with --report into a temporary folder; a ratio of 1 means a stage's
// cost per scale does not grow with the job.

#include "bench_common.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const char* const kStages[] = {"load",       "growth",   "sites",    "field",  "cvt",  "regions",
                               "intersections", "assemble", "validate", "write", "total"};

struct Settings {
  fs::path config = fs::path(SCALES_SOURCE_DIR) / "configs/fish.yaml";
  std::vector<double> gammas = {1.14, 0.5};
  int threads = 2;
  int shards = 0;  //!< --shards=N: also prepare + N grows + merge
};

//! Runs `scales` with `args`, its output to /dev/null; false unless it exits 0.
bool run_scales(const std::vector<std::string>& args) {
  std::vector<std::string> all = {SCALES_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t quiet;
  posix_spawn_file_actions_init(&quiet);
  posix_spawn_file_actions_addopen(&quiet, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&quiet, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, argv[0], &quiet, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&quiet);
  if (spawned != 0) return false;
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string item; std::getline(s, item, ',');) out.push_back(item);
  return out;
}

struct Job {
  double gamma = 0;
  double regions = 0, peak_kb = 0;
  std::vector<double> stage_seconds;  // kStages
  double sharded_seconds = -1;        // prepare + grows + merge, wall
};

}  // namespace

int main(int argc, char** argv) {
  Settings settings;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](const char* name) { return arg.substr(std::string(name).size()); };
    if (arg.rfind("--config=", 0) == 0) settings.config = value("--config=");
    else if (arg.rfind("--gammas=", 0) == 0) {
      settings.gammas.clear();
      for (const auto& g : split(value("--gammas="))) settings.gammas.push_back(std::stod(g));
    } else if (arg.rfind("--threads=", 0) == 0) settings.threads = std::stoi(value("--threads="));
    else if (arg.rfind("--shards=", 0) == 0) settings.shards = std::stoi(value("--shards="));
    else {
      std::fprintf(stderr, "usage: bench_scaling [--config=FILE] [--gammas=G,...] [--threads=N] [--shards=N]\n");
      return 64;
    }
  }
  const fs::path dir = fs::temp_directory_path() / ("bench_scaling-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string threads = std::to_string(settings.threads);
  std::vector<Job> jobs;
  for (const double gamma : settings.gammas) {
    Job job;
    job.gamma = gamma;
    const std::string set = "scales.gamma=" + std::to_string(gamma);
    const fs::path report = dir / "run.json", out = dir / "run.ply";
    std::fprintf(stderr, "gamma %g: run...\n", gamma);
    if (!run_scales({"run", settings.config.string(), "--set", set, "--threads", threads, "-o", out.string(),
                     "--report", report.string(), "--no-progress"})) {
      std::fprintf(stderr, "bench_scaling: the run at gamma %g failed\n", gamma);
      return 1;
    }
    const std::string text = read_file(report);
    job.regions = scales::bench::report_number(text, "scales", "regions");
    const auto peak = text.find("\n  \"peak_memory_kb\": ");  // a top-level number
    job.peak_kb = peak == std::string::npos ? -1 : std::stod(text.substr(peak + 21));
    for (const char* stage : kStages) job.stage_seconds.push_back(scales::bench::report_number(text, "stage_seconds", stage));
    if (settings.shards > 0) {
      std::fprintf(stderr, "gamma %g: prepare + %d grows + merge...\n", gamma, settings.shards);
      const auto start = Clock::now();
      const fs::path ckpt = dir / "job.ckpt";
      bool ok = run_scales({"prepare", settings.config.string(), "--set", set, "--threads", threads, "-o",
                            ckpt.string(), "--no-progress"});
      std::vector<std::string> merge = {"merge", ckpt.string()};
      for (int i = 1; ok && i <= settings.shards; ++i) {
        const fs::path part = dir / ("part_" + std::to_string(i) + ".bin");
        ok = run_scales({"grow", ckpt.string(), "--shard", std::to_string(i) + "/" + std::to_string(settings.shards),
                         "--threads", threads, "-o", part.string(), "--no-progress"});
        merge.push_back(part.string());
      }
      merge.insert(merge.end(), {"-o", (dir / "merged.ply").string(), "--threads", threads, "--no-progress"});
      ok = ok && run_scales(merge);
      job.sharded_seconds = std::chrono::duration<double>(Clock::now() - start).count();
      if (!ok || read_file(dir / "merged.ply") != read_file(out)) {
        std::fprintf(stderr, "bench_scaling: the sharded job at gamma %g failed or differs from run\n", gamma);
        return 1;
      }
    }
    jobs.push_back(job);
  }
  fs::remove_all(dir);

  std::printf("\n%s, %d threads: ms per scale (ratio to gamma %g)\n", settings.config.filename().c_str(),
              settings.threads, jobs.front().gamma);
  std::printf("%-14s", "stage");
  for (const Job& job : jobs) std::printf("  gamma %-5g %6.0f sc.   ", job.gamma, job.regions);
  std::printf("\n");
  for (std::size_t s = 0; s < std::size(kStages); ++s) {
    std::printf("%-14s", kStages[s]);
    for (const Job& job : jobs) {
      const double per = 1e3 * job.stage_seconds[s] / job.regions;
      const double base = 1e3 * jobs.front().stage_seconds[s] / jobs.front().regions;
      std::printf("  %8.4f (%5.2fx)        ", per, base > 0 ? per / base : 0.0);
    }
    std::printf("\n");
  }
  std::printf("%-14s", "peak KB/scale");
  for (const Job& job : jobs) std::printf("  %8.1f                 ", job.peak_kb / job.regions);
  std::printf("\n");
  if (settings.shards > 0) {
    std::printf("%-14s", "sharded total");
    for (const Job& job : jobs)
      std::printf("  %8.4f (%5.2fx run)    ", 1e3 * job.sharded_seconds / job.regions,
                  job.sharded_seconds / job.stage_seconds.back());
    std::printf("\n(prepare + %d grows one after the other + merge, ms per scale; merged output byte-identical to run)\n",
                settings.shards);
  }
  return 0;
}
