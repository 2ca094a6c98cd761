// Users' own proxies at full size (the suite runs the same corpus reduced,
// tests/test_user_proxies.cpp): each proxy of tests/user_proxies.h, as both
// the lateral and the other proxy, on the bundled spot, fertility and
// armadillo at about 1,500 scales, with alpha 0, 0.75 gamma and 1.5 gamma.
// One row per run: regions, bare regions (all stages), the share bare, the
// skirt padding, the output checked by CGAL (closed, Euler characteristic,
// whole-mesh self-intersections) and the seconds.
//
//   build/perf/bench_user_proxies                       # the whole corpus, 2 threads
//   build/perf/bench_user_proxies --scales=600          # another size
//   build/perf/bench_user_proxies --only=armadillo      # meshes, proxies or alphas whose name contains this
//   build/perf/bench_user_proxies --write-proxies=DIR   # just writes the proxies as OBJ
//   build/perf/bench_user_proxies --reports=DIR         # keeps each run's config and report (MESH_PROXY_ALPHA.yaml/.json)

#include "../tests/user_proxies.h"
#include "bench_common.h"
#include "engine/config/config.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/mesh/validation.h"
#include "graph/pipeline.h"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace scales;

using bench::report_number;

}  // namespace

int main(int argc, char** argv) {
  int target = 1500, threads = 2;
  std::string only;
  fs::path write_dir, reports;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--scales=", 0) == 0) target = std::stoi(arg.substr(9));
    else if (arg.rfind("--threads=", 0) == 0) threads = std::stoi(arg.substr(10));
    else if (arg.rfind("--only=", 0) == 0) only = arg.substr(7);
    else if (arg.rfind("--write-proxies=", 0) == 0) write_dir = arg.substr(16);
    else if (arg.rfind("--reports=", 0) == 0) reports = arg.substr(10);
    else {
      std::fprintf(stderr, "usage: bench_user_proxies [--scales=N] [--threads=N] [--only=TEXT] [--write-proxies=DIR] [--reports=DIR]\n");
      return 64;
    }
  }
  const std::vector<Proxy> proxies = {test::small_skirt_dome(), test::roof_tile(), test::bent_horn()};
  if (!write_dir.empty()) {
    fs::create_directories(write_dir);
    for (const Proxy& p : proxies) {
      std::printf("%s: %lld self-intersecting face pairs\n", test::write_proxy(p, write_dir).c_str(),
                  static_cast<long long>(validate_mesh(p.mesh, true).self_intersections));
    }
    return 0;
  }
  spdlog::set_level(spdlog::level::err);
  const fs::path scratch = fs::temp_directory_path() / ("scales-bench-user-proxies-" + std::to_string(getpid()));
  fs::create_directories(scratch);
  std::vector<fs::path> files;
  for (const Proxy& p : proxies) files.push_back(test::write_proxy(p, scratch));

  std::printf("%-10s %-17s %-6s %7s %5s %6s %7s %7s %6s %4s %6s %7s\n", "mesh", "proxy", "alpha", "regions", "bare",
              "bare%", "pad_lat", "pad_oth", "closed", "chi", "pairs", "seconds");
  for (const std::string mesh_name : {"spot", "fertility", "armadillo"}) {
    const fs::path mesh_file = fs::path(SCALES_SOURCE_DIR) / "configs" / "meshes" / (mesh_name + ".obj");
    const MeshData input = read_mesh(mesh_file);
    const Topology input_topology = compute_topology(input.mesh);
    const double gamma = bench::gamma_for(input.mesh, target);
    for (std::size_t k = 0; k < proxies.size(); ++k) {
      for (const double alpha_factor : {0.0, 0.75, 1.5}) {
        char alpha_name[16];
        std::snprintf(alpha_name, sizeof alpha_name, "%.2fg", alpha_factor);
        const std::string key = mesh_name + " " + proxies[k].name + " " + alpha_name;
        if (!only.empty() && key.find(only) == std::string::npos) continue;
        std::ostringstream yaml;
        yaml << "mesh: " << mesh_file.string() << "\n" << bench::lateral_line_yaml(input.mesh);
        yaml << "scales: {gamma: " << gamma << ", alpha: " << alpha_factor * gamma << "}\n"
             << "proxies: {lateral: " << files[k].string() << ", other: " << files[k].string() << "}\n"
             << "validation: {self_intersections: full}\nmax_failed_fraction: 1\n";
        const Config config = parse_config(yaml.str(), scratch, {}, key);
        RunOptions options;
        options.output = scratch / "out.ply";
        options.report = scratch / "out.json";
        options.threads = threads;
        options.progress = false;
        const auto start = std::chrono::steady_clock::now();
        run_pipeline(config, options);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::ifstream in(*options.report);
        std::stringstream bytes;
        bytes << in.rdbuf();
        const std::string report = bytes.str();
        if (!reports.empty()) {
          fs::create_directories(reports);
          const std::string stem = mesh_name + "_" + proxies[k].name + "_" + alpha_name;
          std::ofstream(reports / (stem + ".json")) << report;
          std::ofstream(reports / (stem + ".yaml")) << yaml.str();
        }
        const double regions = report_number(report, "scales", "regions");
        const double bare = report_number(report, "scales", "failed");
        const MeshData out = read_mesh(*options.output);
        const MeshValidation v = validate_mesh(out.mesh, false);
        std::printf("%-10s %-17s %-6s %7.0f %5.0f %6.2f %7.2f %7.2f %6s %4d %6.0f %7.2f\n", mesh_name.c_str(),
                    proxies[k].name.c_str(), alpha_name, regions, bare, 100 * bare / regions,
                    report_number(report, "proxy_padding", "radius"),
                    report_number(report, "proxy_padding", "radius", 1),
                    v.closed == input_topology.closed ? "yes" : "NO", v.euler,
                    report_number(report, "validation", "self_intersections"), seconds);
        std::fflush(stdout);
      }
    }
  }
  fs::remove_all(scratch);
}
