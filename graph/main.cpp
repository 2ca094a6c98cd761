// The `scales` command line (CLI11): run, validate, info, proxy.
// Exit codes (README): 0 ok, 64 usage, 65 bad input data, 66 missing input,
// 70 internal error, 73 cannot write, 75 interrupted, 78 bad config.

#include "engine/config.h"
#include "engine/errors.h"
#include "engine/mesh_io.h"
#include "engine/proxy.h"
#include "engine/topology.h"
#include "graph/pipeline.h"

#include <CLI/CLI.hpp>
#include <spdlog/cfg/env.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <array>
#include <cstdio>
#include <malloc.h>
#include <iomanip>
#include <iostream>
#include <new>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct RunArgs {
  std::string config;
  std::vector<std::string> sets;
  std::string output, report, stop_after, dump_sites, dump_regions;
  int threads = -1;
  bool strict = false;
  bool no_progress = false;
};

struct InfoArgs {
  std::string mesh;
  bool json = false;
};

struct ProxyArgs {
  std::string name, output;
};

//! Logs go to stderr; SPDLOG_LEVEL first, then -v / -q on top.
void setup_logging(bool verbose, bool quiet) {
  spdlog::set_default_logger(spdlog::stderr_color_mt("scales"));
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  spdlog::cfg::load_env_levels();
  if (verbose) spdlog::set_level(spdlog::level::debug);
  if (quiet) spdlog::set_level(spdlog::level::warn);
}

std::string format_number(double v) {
  std::ostringstream s;
  s << std::setprecision(9) << v;
  return s.str();
}

std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

int cmd_run(const RunArgs& args) {
  const scales::Config config = scales::load_config(args.config, args.sets);
  scales::RunOptions options;
  if (!args.output.empty()) options.output = args.output;
  if (args.threads >= 0) options.threads = args.threads;
  if (!args.report.empty()) options.report = args.report;
  options.stop_after = args.stop_after;
  if (!args.dump_sites.empty()) options.dump_sites = args.dump_sites;
  if (!args.dump_regions.empty()) options.dump_regions = args.dump_regions;
  options.strict = args.strict;
  options.progress = !args.no_progress;
  scales::run_pipeline(config, options);
  return 0;
}

int cmd_validate(const RunArgs& args) {
  const scales::Config config = scales::load_config(args.config, args.sets);
  scales::validate_inputs(config);
  std::cout << "ok: " << args.config << " (mesh " << config.mesh.source << ", " << config.lateral_lines.size()
            << " lateral line" << (config.lateral_lines.size() == 1 ? "" : "s") << ", proxies "
            << config.proxies.lateral.source << " / " << config.proxies.other.source << ", gamma "
            << format_number(config.gamma) << ", output " << config.output.path.string() << ")\n";
  return 0;
}

int cmd_info(const InfoArgs& args) {
  const scales::MeshData data = scales::read_mesh(args.mesh);
  const scales::Topology t = scales::compute_topology(data.mesh);
  int boundary_edges = 0;
  for (const auto e : data.mesh.edges()) boundary_edges += data.mesh.is_boundary(e) ? 1 : 0;
  auto vec = [](const std::array<double, 3>& v, const char* sep) {
    return format_number(v[0]) + sep + format_number(v[1]) + sep + format_number(v[2]);
  };
  if (args.json) {
    std::cout << "{\"file\": " << json_string(args.mesh) << ", \"vertices\": " << t.vertices
              << ", \"faces\": " << t.faces << ", \"edges\": " << t.edges << ", \"boundary_edges\": " << boundary_edges
              << ", \"boundary_loops\": " << t.boundary_loops << ", \"components\": " << t.components
              << ", \"euler\": " << t.euler << ", \"genus\": " << t.genus << ", \"bbox_min\": ["
              << vec(t.bbox_min, ", ") << "], \"bbox_max\": [" << vec(t.bbox_max, ", ")
              << "], \"closed\": " << (t.closed ? "true" : "false")
              << ", \"manifold\": " << (t.manifold ? "true" : "false")
              << ", \"removed_degenerate_faces\": " << data.removed_degenerate_faces << "}\n";
    return 0;
  }
  std::cout << "file: " << args.mesh << "\n"
            << "vertices: " << t.vertices << "\n"
            << "faces: " << t.faces << "\n"
            << "edges: " << t.edges << "\n"
            << "boundary_edges: " << boundary_edges << "\n"
            << "boundary_loops: " << t.boundary_loops << "\n"
            << "components: " << t.components << "\n"
            << "euler: " << t.euler << "\n"
            << "genus: " << t.genus << "\n"
            << "bbox_min: " << vec(t.bbox_min, " ") << "\n"
            << "bbox_max: " << vec(t.bbox_max, " ") << "\n"
            << "closed: " << (t.closed ? "yes" : "no") << "\n"
            << "manifold: " << (t.manifold ? "yes" : "no") << "\n"
            << "removed_degenerate_faces: " << data.removed_degenerate_faces << "\n";
  return 0;
}

int cmd_proxy(const ProxyArgs& args) {
  const scales::Proxy proxy = scales::make_builtin_proxy(args.name);
  // The proxy's corner UVs go with it (PLY texcoord lists, OBJ vt).
  scales::FaceAttributes attributes;
  if (proxy.has_uv)
    for (auto f : proxy.mesh.faces()) {
      std::array<scales::Vec2d, 3> uv;
      int i = 0;
      for (auto h : proxy.mesh.fh_range(f)) uv[i++] = proxy.mesh.texcoord2D(h);
      attributes.face_uv.push_back(uv);
      attributes.has_uv.push_back(1);
    }
  scales::write_mesh(args.output, proxy.mesh, attributes);
  std::cout << "wrote " << args.output << ": proxy " << proxy.name << ", " << proxy.mesh.n_vertices()
            << " vertices, " << proxy.mesh.n_faces() << " faces\n";
  return 0;
}

void add_config_options(CLI::App& sub, RunArgs& args) {
  sub.add_option("config", args.config, "the YAML run configuration (configs/README.md)")->required();
  sub.add_option("--set", args.sets, "override a config key, e.g. --set scales.gamma=0.1 (value in YAML; repeatable)")
      ->allow_extra_args(false)
      ->type_name("KEY=VALUE");
}

}  // namespace

int main(int argc, char** argv) {
  // The region phase allocates and frees small per-region buffers thousands of
  // times; glibc would hand freed memory back to the kernel after each region
  // (about a third of a region's time in profiles). Keep it in the process.
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_TOP_PAD, 16 << 20);
  CLI::App app{"scales: scales and scale-like structures on triangle meshes\n"
               "(Landreneau & Schaefer, \"Scales and Scale-like Structures\")",
               "scales"};
  app.set_version_flag("--version", std::string("scales ") + SCALES_VERSION);
  bool verbose = false, quiet = false;
  auto* verbose_flag = app.add_flag("-v,--verbose", verbose, "debug logging");
  app.add_flag("-q,--quiet", quiet, "warnings and errors only")->excludes(verbose_flag);

  RunArgs run_args, validate_args;
  InfoArgs info_args;
  ProxyArgs proxy_args;

  auto* run = app.add_subcommand("run", "run the whole pipeline on a config");
  add_config_options(*run, run_args);
  run->add_option("-o,--output", run_args.output, "output mesh (.ply, .obj, .off); overrides output.path");
  run->add_option("--threads", run_args.threads, "worker threads, 0 = all cores; overrides threads")
      ->check(CLI::NonNegativeNumber);
  run->add_option("--report", run_args.report, "write a JSON run report here");
  std::vector<std::string> stages(std::begin(scales::kStageNames), std::end(scales::kStageNames));
  run->add_option("--stop-after", run_args.stop_after, "stop after this stage")->check(CLI::IsMember(stages));
  run->add_option("--dump-sites", run_args.dump_sites, "write the scale-sites as a PLY point set");
  run->add_option("--dump-regions", run_args.dump_regions, "write the regions as a PLY mesh with region ids");
  run->add_flag("--strict", run_args.strict, "fail on any defect the final validation finds");
  run->add_flag("--no-progress", run_args.no_progress, "no progress display on stderr");

  auto* validate = app.add_subcommand("validate", "check a config and its inputs without running");
  add_config_options(*validate, validate_args);

  auto* info = app.add_subcommand("info", "print the topology and size of a mesh");
  info->add_option("mesh", info_args.mesh, "mesh file (.obj, .ply, .off, .stl)")->required();
  info->add_flag("--json", info_args.json, "print one JSON object instead of key: value lines");

  auto* proxy = app.add_subcommand("proxy", "write a built-in proxy scale model");
  proxy->add_option("name", proxy_args.name, "built-in proxy name")
      ->required()
      ->check(CLI::IsMember(scales::builtin_proxy_names()));
  proxy->add_option("-o,--output", proxy_args.output, "output mesh (.ply, .obj, .off)")->required();

  for (auto* sub : {run, validate, info, proxy}) sub->fallthrough();  // -v / -q after the command too
  app.require_subcommand(0, 1);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "error: " << e.what() << "\nRun 'scales --help' for usage.\n";
    return static_cast<int>(scales::ExitCode::usage);
  }
  if (app.get_subcommands().empty()) {
    std::cerr << "error: no command given\n" << app.help();
    return static_cast<int>(scales::ExitCode::usage);
  }

  setup_logging(verbose, quiet);
  try {
    if (run->parsed()) return cmd_run(run_args);
    if (validate->parsed()) return cmd_validate(validate_args);
    if (info->parsed()) return cmd_info(info_args);
    return cmd_proxy(proxy_args);
  } catch (const scales::Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return e.exit_code();
  } catch (const std::bad_alloc&) {
    std::cerr << "internal error: out of memory\n";
    return static_cast<int>(scales::ExitCode::internal);
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    return static_cast<int>(scales::ExitCode::internal);
  }
}
