// Detailed meshes with the built-in proxies (issue 13's corpus): the bundled
// armadillo at about 300, 600, 1,500 and 4,000 scales, fertility and woody at about
// 300 and 1,500. One row per run: regions, bare regions (all stages, and
// those the resolution of intersections took back), the output's smallest
// triangle angles (1st percentile and minimum, degrees), the output checked by
// CGAL (closed as the input, whole-mesh self-intersecting face pairs, after
// subdivision when --subdivide is given), the region phase and the whole run.
//
//   build/perf/bench_detailed_meshes                  # the whole corpus, 2 threads
//   build/perf/bench_detailed_meshes --only=armadillo # rows whose "mesh scales" contains this
//   build/perf/bench_detailed_meshes --subdivide=1    # one Loop level on every output
//   build/perf/bench_detailed_meshes --reports=DIR    # keeps each run's config and report

#include "bench_common.h"
#include "engine/config/config.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/quality.h"
#include "engine/mesh/topology.h"
#include "engine/mesh/validation.h"
#include "graph/pipeline.h"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace scales;
using bench::report_number;

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 2, subdivide = 0;
  std::string only;
  fs::path reports;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--threads=", 0) == 0) threads = std::stoi(arg.substr(10));
    else if (arg.rfind("--only=", 0) == 0) only = arg.substr(7);
    else if (arg.rfind("--subdivide=", 0) == 0) subdivide = std::stoi(arg.substr(12));
    else if (arg.rfind("--reports=", 0) == 0) reports = arg.substr(10);
    else {
      std::fprintf(stderr, "usage: bench_detailed_meshes [--threads=N] [--only=TEXT] [--subdivide=N] [--reports=DIR]\n");
      return 64;
    }
  }
  spdlog::set_level(spdlog::level::err);
  const fs::path scratch = fs::temp_directory_path() / ("scales-bench-detailed-" + std::to_string(getpid()));
  fs::create_directories(scratch);
  const std::vector<std::pair<std::string, std::vector<int>>> corpus = {
      {"armadillo", {300, 600, 1500, 4000}}, {"fertility", {300, 1500}}, {"woody", {300, 1500}}};

  std::printf("%-10s %6s %7s %5s %6s %7s %6s %6s %6s %6s %7s %7s\n", "mesh", "target", "regions", "bare", "bare%",
              "resolve", "p1_deg", "mindeg", "closed", "pairs", "region_s", "seconds");
  for (const auto& [mesh_name, targets] : corpus) {
    const fs::path mesh_file = fs::path(SCALES_SOURCE_DIR) / "configs" / "meshes" / (mesh_name + ".obj");
    const MeshData input = read_mesh(mesh_file);
    const Topology input_topology = compute_topology(input.mesh);
    for (const int target : targets) {
      const std::string key = mesh_name + " " + std::to_string(target);
      if (!only.empty() && key.find(only) == std::string::npos) continue;
      auto yaml_for = [&](double gamma) {
        std::ostringstream yaml;
        yaml << "mesh: " << mesh_file.string() << "\n" << bench::lateral_line_yaml(input.mesh)
             << "scales: {gamma: " << gamma << "}\n"
             << "output: {subdivision_levels: " << subdivide << "}\n"
             << "validation: {self_intersections: full}\nmax_failed_fraction: 1\n";
        return yaml.str();
      };
      RunOptions options;
      options.output = scratch / "out.ply";
      options.report = scratch / "out.json";
      options.threads = threads;
      options.progress = false;
      // The hexagon estimate misses by up to a third where the surface is
      // detailed: one run up to the sites corrects gamma to the target.
      double gamma = bench::gamma_for(input.mesh, target);
      options.stop_after = "sites";
      run_pipeline(parse_config(yaml_for(gamma), scratch, {}, key), options);
      gamma *= std::sqrt(report_number(read_text(*options.report), "sites", "total") / target);
      options.stop_after.clear();
      const std::string yaml = yaml_for(gamma);
      const Config config = parse_config(yaml, scratch, {}, key);
      const auto start = std::chrono::steady_clock::now();
      run_pipeline(config, options);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const std::string report = read_text(*options.report);
      if (!reports.empty()) {
        fs::create_directories(reports);
        const std::string stem = mesh_name + "_" + std::to_string(target);
        std::ofstream(reports / (stem + ".json")) << report;
        std::ofstream(reports / (stem + ".yaml")) << yaml;
      }
      const double regions = report_number(report, "scales", "regions");
      const double bare = report_number(report, "scales", "failed");
      const MeshData out = read_mesh(*options.output);
      const MeshValidation v = validate_mesh(out.mesh, true);
      const AngleFigures angles = angle_figures(out.mesh);
      std::printf("%-10s %6d %7.0f %5.0f %6.2f %7.0f %6.2f %6.2f %6s %6lld %7.2f %7.2f\n", mesh_name.c_str(), target,
                  regions, bare, 100 * bare / regions, report_number(report, "scales", "failed_by_resolve"),
                  angles.p1_min_degrees, angles.min_degrees, v.closed == input_topology.closed ? "yes" : "NO",
                  static_cast<long long>(v.self_intersections), report_number(report, "scales", "region_phase_seconds"),
                  seconds);
      std::fflush(stdout);
    }
  }
  fs::remove_all(scratch);
}
