// The `scales` command line (CLI11): run, validate, schema, info, proxy, render.
// Exit codes (README): 0 ok, 64 usage, 65 bad input data, 66 missing input,
// 70 internal error, 73 cannot write, 75 interrupted, 78 bad config.

#include "engine/config/config.h"
#include "engine/config/schema.h"
#include "engine/core/errors.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/proxies/proxy.h"
#include "engine/render/render.h"
#include "engine/system/interrupt.h"
#include "engine/system/memory.h"
#include "graph/pipeline.h"
#include "graph/resource_check.h"
#include "graph/stage_table.h"
#include "stages/barrier/proxy_choice.h"

#include <CLI/CLI.hpp>
#include <spdlog/cfg/env.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <map>
#include <new>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct RunArgs {
  std::string config;
  std::vector<std::string> sets;
  std::string output, report, stop_after, dump_sites, dump_regions, instances;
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
  std::vector<std::string> params;  //!< --param KEY=VALUE, the built-in's parameters
  bool raised_only = false;
};

//! prepare / grow / merge: the job files of a sharded run (graph/checkpoint.h).
struct ShardArgs {
  std::string checkpoint, shard, output, report, instances;
  std::vector<std::string> parts;
  int threads = -1;
  bool strict = false, no_progress = false;
};

struct RenderArgs {
  std::string mesh, output, color_by = "auto", shading = "smooth", view, up = "y", look_at, background;
  scales::RenderOptions options;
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
  if (!args.instances.empty()) options.instances = args.instances;
  options.strict = args.strict;
  options.progress = !args.no_progress;
  scales::run_pipeline(config, options);
  return 0;
}

int cmd_prepare(const RunArgs& args) {
  const scales::Config config = scales::load_config(args.config, args.sets);
  scales::RunOptions options;
  if (args.threads >= 0) options.threads = args.threads;
  if (!args.report.empty()) options.report = args.report;
  options.progress = !args.no_progress;
  scales::prepare_job(config, args.sets, options, args.output);
  return 0;
}

//! "I/N" with 0 <= I < N. \throw UsageError.
std::pair<int, int> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  auto number = [&](const std::string& part) {
    if (part.empty() || part.size() > 9 || !std::all_of(part.begin(), part.end(), [](unsigned char c) { return std::isdigit(c); }))
      throw scales::UsageError("--shard: expected I/N (e.g. 3/16), got '" + text + "'");
    return std::stoi(part);
  };
  if (slash == std::string::npos) throw scales::UsageError("--shard: expected I/N (e.g. 3/16), got '" + text + "'");
  const int index = number(text.substr(0, slash)), count = number(text.substr(slash + 1));
  if (count < 1 || index >= count)
    throw scales::UsageError("--shard " + text + ": expected I/N with 0 <= I < N");
  return {index, count};
}

int cmd_grow(const ShardArgs& args) {
  const auto [index, count] = parse_shard(args.shard);
  scales::RunOptions options;
  if (args.threads >= 0) options.threads = args.threads;
  if (!args.report.empty()) options.report = args.report;
  options.progress = !args.no_progress;
  scales::grow_shard(args.checkpoint, index, count, args.output, options);
  return 0;
}

int cmd_merge(const ShardArgs& args) {
  scales::RunOptions options;
  if (!args.output.empty()) options.output = args.output;
  if (args.threads >= 0) options.threads = args.threads;
  if (!args.report.empty()) options.report = args.report;
  if (!args.instances.empty()) options.instances = args.instances;
  options.strict = args.strict;
  options.progress = !args.no_progress;
  std::vector<std::filesystem::path> parts(args.parts.begin(), args.parts.end());
  scales::merge_shards(args.checkpoint, parts, options);
  return 0;
}

int cmd_validate(const RunArgs& args) {
  const scales::Config config = scales::load_config(args.config, args.sets);
  const scales::ResourceEstimate estimate = scales::validate_inputs(config);
  scales::throw_if_interrupted("validate");
  std::cout << "ok: " << args.config << " (mesh " << config.mesh.source << ", " << config.lateral_lines.size()
            << " lateral line" << (config.lateral_lines.size() == 1 ? "" : "s") << ", proxies "
            << describe_mix(config.proxies.lateral) << " / " << describe_mix(config.proxies.other) << ", gamma "
            << format_number(config.gamma) << ", output " << config.output.path.string() << ")\n"
            << "estimate: " << scales::estimate_line(estimate, scales::memory_limit(config)) << "\n";
  return 0;
}

int cmd_info(const InfoArgs& args) {
  const scales::MeshData data = scales::read_mesh(args.mesh);
  const scales::Topology t = scales::compute_topology(data.mesh);
  scales::throw_if_interrupted("info");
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

//! --param KEY=VALUE options as numbers by key. \throw UsageError on a malformed one.
std::map<std::string, double> proxy_params(const std::vector<std::string>& given) {
  std::map<std::string, double> params;
  for (const std::string& item : given) {
    const auto eq = item.find('=');
    std::size_t used = 0;
    double value = 0;
    try {
      if (eq != std::string::npos) value = std::stod(item.substr(eq + 1), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (eq == std::string::npos || eq == 0 || used == 0 || used != item.size() - eq - 1)
      throw scales::UsageError("--param " + item + ": expected KEY=NUMBER");
    params[item.substr(0, eq)] = value;
  }
  return params;
}

int cmd_proxy(const ProxyArgs& args) {
  scales::Proxy proxy = scales::make_builtin_proxy(args.name, proxy_params(args.params));
  // For instancing previews (--instances): the skirt, flat at z = 0, is
  // what the cut trims off; instanced whole, the skirts of neighbours would
  // overlap and stand off a curved surface.
  if (args.raised_only) {
    scales::TriMesh& mesh = proxy.mesh;
    for (auto f : mesh.faces()) {
      bool raised = false;
      for (auto v : mesh.fv_range(f)) raised = raised || mesh.point(v)[2] > 0;
      if (!raised) mesh.delete_face(f, true);
    }
    mesh.garbage_collection();
  }
  // The proxy's corner UVs go with it (PLY texcoord lists, OBJ vt).
  scales::FaceAttributes attributes;
  if (proxy.has_uv)
    for (auto f : proxy.mesh.faces()) {
      scales::CornerUvs uv;
      int i = 0;
      for (auto h : proxy.mesh.fh_range(f)) {
        const scales::Vec2d t = proxy.mesh.texcoord2D(h);
        uv[i++] = scales::Vec2f(static_cast<float>(t[0]), static_cast<float>(t[1]));
      }
      attributes.face_uv.push_back(uv);
      attributes.has_uv.push_back(1);
    }
  scales::throw_if_interrupted("proxy");
  scales::write_mesh(args.output, proxy.mesh, attributes);
  std::cout << "wrote " << args.output << ": proxy " << proxy.name << ", " << proxy.mesh.n_vertices()
            << " vertices, " << proxy.mesh.n_faces() << " faces\n";
  return 0;
}

//! Comma-separated numbers, exactly `count` of them. \throw UsageError naming `option`.
std::vector<double> parse_numbers(const std::string& text, std::size_t count, const std::string& option) {
  std::vector<double> values;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(v))
      throw scales::UsageError(option + " " + text + ": '" + item + "' is not a number");
    values.push_back(v);
    start = comma + 1;
  }
  if (values.size() != count)
    throw scales::UsageError(option + " " + text + ": expected " + std::to_string(count) +
                             " comma-separated numbers, got " + std::to_string(values.size()));
  return values;
}

int cmd_render(RenderArgs& args) {
  scales::RenderOptions& o = args.options;
  std::string extension = fs::path(args.output).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension != ".png") throw scales::UsageError("render: the output " + args.output + " must end in .png");
  o.color_by = args.color_by == "scale"   ? scales::ColorBy::scale
               : args.color_by == "proxy" ? scales::ColorBy::proxy
               : args.color_by == "region" ? scales::ColorBy::region
               : args.color_by == "none"  ? scales::ColorBy::none
                                          : scales::ColorBy::automatic;
  o.shading = args.shading == "flat" ? scales::Shading::flat : scales::Shading::smooth;
  o.up_axis = args.up == "x" ? 0 : args.up == "y" ? 1 : 2;
  if (!args.view.empty()) {
    const auto v = parse_numbers(args.view, 2, "--view");
    o.azimuth_degrees = v[0];
    o.elevation_degrees = v[1];
  }
  if (!args.look_at.empty()) {
    const auto v = parse_numbers(args.look_at, 3, "--look-at");
    o.look_at = scales::Vec3d(v[0], v[1], v[2]);
  }
  if (!args.background.empty()) {
    std::string hex = args.background[0] == '#' ? args.background.substr(1) : args.background;
    char* end = nullptr;
    const unsigned long rgb = std::strtoul(hex.c_str(), &end, 16);
    if (hex.size() != 6 || end != hex.c_str() + hex.size())
      throw scales::UsageError("--background " + args.background + ": expected six hex digits RRGGBB");
    o.background = {static_cast<std::uint8_t>(rgb >> 16), static_cast<std::uint8_t>(rgb >> 8),
                    static_cast<std::uint8_t>(rgb)};
  }
  const scales::MeshData data = scales::read_mesh(args.mesh);
  const scales::Image image = scales::render_mesh(data, o, args.mesh);
  scales::throw_if_interrupted("render");
  scales::write_png(args.output, image);
  std::cout << "wrote " << args.output << ": " << image.width << "x" << image.height << ", "
            << data.mesh.n_faces() << " triangles\n";
  return 0;
}

//! --threads N: a whole number >= 0, said in a short message (CLI11's
//! NonNegativeNumber prints its range, 308 digits); one beyond int becomes
//! INT_MAX, which the run clamps to the machine's cores like any too large N.
CLI::Validator threads_check() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const char* begin = text.c_str();
        const bool digits = !text.empty() && std::all_of(text.begin(), text.end(), [](unsigned char c) {
          return std::isdigit(c);
        });
        if (!digits) return "expected a whole number >= 0 (0 = all cores), got '" + text + "'";
        if (text.size() > 9 && std::strtoll(begin, nullptr, 10) > 2147483647LL) text = "2147483647";
        return "";
      },
      "N>=0");
}

void add_config_options(CLI::App& sub, RunArgs& args) {
  sub.add_option("config", args.config, "the YAML run configuration (configs/README.md)")->required();
  sub.add_option("--set", args.sets, "override a config key, e.g. --set scales.gamma=0.1 (value in YAML; repeatable)")
      ->allow_extra_args(false)
      ->type_name("KEY=VALUE");
}

//! `scales run` and its options.
CLI::App* add_run_command(CLI::App& app, RunArgs& run_args) {
  CLI::App* run = app.add_subcommand("run", "run the whole pipeline on a config");
  add_config_options(*run, run_args);
  run->add_option("-o,--output", run_args.output, "output mesh (.ply, .obj, .off); overrides output.path");
  run->add_option("--threads", run_args.threads,
                  "worker threads, 0 = all cores; more than the cores are clamped to them; overrides threads")
      ->transform(threads_check());
  run->add_option("--report", run_args.report, "write a JSON run report here");
  std::vector<std::string> stages;
  for (const scales::BarrierStage& stage : scales::kBarrierStages) stages.emplace_back(stage.name);
  run->add_option("--stop-after", run_args.stop_after, "stop after this stage")->check(CLI::IsMember(stages));
  run->add_option("--dump-sites", run_args.dump_sites, "write the scale-sites as a PLY point set");
  run->add_option("--dump-regions", run_args.dump_regions, "write the regions as a PLY mesh with region ids");
  run->add_option("--instances", run_args.instances,
                  "write the instancing point set (one PLY point per placed scale: position, normal, orient, "
                  "pscale, ids); overrides output.instances");
  run->add_flag("--strict", run_args.strict, "fail on any defect the final validation finds");
  run->add_flag("--no-progress", run_args.no_progress, "no progress display on stderr");
  return run;
}

// A job split across farm nodes (README "Sharding a job"): prepare once,
// grow each shard anywhere, merge once.

//! `scales prepare` and its options.
CLI::App* add_prepare_command(CLI::App& app, RunArgs& prepare_args) {
  CLI::App* prepare = app.add_subcommand("prepare", "run the global stages of a config once and write a checkpoint");
  add_config_options(*prepare, prepare_args);
  prepare->add_option("-o,--output", prepare_args.output, "the checkpoint to write (job.ckpt)")->required();
  prepare->add_option("--threads", prepare_args.threads, "worker threads, 0 = all cores; overrides threads")
      ->transform(threads_check());
  prepare->add_option("--report", prepare_args.report, "write a JSON report of the global stages here");
  prepare->add_flag("--no-progress", prepare_args.no_progress, "no progress display on stderr");
  return prepare;
}

//! `scales grow` and its options.
CLI::App* add_grow_command(CLI::App& app, ShardArgs& grow_args) {
  CLI::App* grow = app.add_subcommand("grow", "synthesise the scales of one shard of a checkpoint");
  grow->add_option("checkpoint", grow_args.checkpoint, "the checkpoint (from scales prepare)")->required();
  grow->add_option("--shard", grow_args.shard, "which shard: I/N, 0 <= I < N (e.g. $SLURM_ARRAY_TASK_ID/16)")
      ->required()
      ->type_name("I/N");
  grow->add_option("-o,--output", grow_args.output, "the part to write (part_I.bin)")->required();
  grow->add_option("--report", grow_args.report, "write a JSON report of the shard here");
  grow->add_option("--threads", grow_args.threads, "worker threads, 0 = all cores; overrides threads")
      ->transform(threads_check());
  grow->add_flag("--no-progress", grow_args.no_progress, "no progress display on stderr");
  return grow;
}

//! `scales merge` and its options.
CLI::App* add_merge_command(CLI::App& app, ShardArgs& merge_args) {
  CLI::App* merge = app.add_subcommand("merge", "resolve, assemble, validate and write the parts of every shard");
  merge->add_option("checkpoint", merge_args.checkpoint, "the checkpoint (from scales prepare)")->required();
  merge->add_option("parts", merge_args.parts, "one part per shard (from scales grow), in any order")->required();
  merge->add_option("-o,--output", merge_args.output, "output mesh (.ply, .obj, .off, .glb, .gltf); overrides output.path");
  merge->add_option("--threads", merge_args.threads, "worker threads, 0 = all cores; overrides threads")
      ->transform(threads_check());
  merge->add_option("--report", merge_args.report, "write a JSON run report here");
  merge->add_option("--instances", merge_args.instances, "write the instancing point set; overrides output.instances");
  merge->add_flag("--strict", merge_args.strict, "fail on any defect the final validation finds");
  merge->add_flag("--no-progress", merge_args.no_progress, "no progress display on stderr");
  return merge;
}

}  // namespace

int main(int argc, char** argv) {
  scales::configure_allocator(argv);  // huge pages for the heap, freed memory kept (engine/system/memory.h)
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
  RenderArgs render_args;

  CLI::App* run = add_run_command(app, run_args);
  RunArgs prepare_args;
  ShardArgs grow_args, merge_args;
  CLI::App* prepare = add_prepare_command(app, prepare_args);
  CLI::App* grow = add_grow_command(app, grow_args);
  CLI::App* merge = add_merge_command(app, merge_args);

  auto* validate = app.add_subcommand("validate", "check a config and its inputs without running");
  add_config_options(*validate, validate_args);

  auto* schema = app.add_subcommand(
      "schema", "print the config's JSON Schema (draft 2020-12), for editors (configs/README.md)");

  auto* info = app.add_subcommand("info", "print the topology and size of a mesh");
  info->add_option("mesh", info_args.mesh, "mesh file (.obj, .ply, .off, .stl)")->required();
  info->add_flag("--json", info_args.json, "print one JSON object instead of key: value lines");

  auto* proxy = app.add_subcommand("proxy", "write a built-in proxy scale model");
  proxy->add_option("name", proxy_args.name, "built-in proxy name")
      ->required()
      ->check(CLI::IsMember(scales::builtin_proxy_names()));
  proxy->add_option("-o,--output", proxy_args.output, "output mesh (.ply, .obj, .off)")->required();
  proxy->add_option("--param", proxy_args.params,
                    "KEY=VALUE: a parameter of the built-in (shingle, keeled_shingle: configs/README.md)");
  proxy->add_flag("--raised-only", proxy_args.raised_only,
                  "leave out the flat skirt (faces at z = 0): the raised part alone, to instance on the "
                  "point set of run --instances");

  auto* render = app.add_subcommand(
      "render", "draw a mesh to a PNG (OSMesa software OpenGL), coloured by scale, proxy or uniformly");
  {
    RenderArgs& r = render_args;
    render->add_option("mesh", r.mesh, "mesh file (.obj, .ply, .off, .stl)")->required();
    render->add_option("-o,--output", r.output, "output picture (.png; replaced only on success)")->required();
    render->add_option("--width", r.options.width, "picture width in pixels")->capture_default_str()->check(CLI::Range(1, 16384));
    render->add_option("--height", r.options.height, "picture height in pixels")->capture_default_str()->check(CLI::Range(1, 16384));
    render->add_option("--supersample", r.options.supersample, "render at N times the size and box-filter down (smooth edges)")
        ->capture_default_str()
        ->check(CLI::Range(1, 8));
    render->add_option("--color-by", r.color_by,
                       "auto (scale if the mesh has scale ids, region if it has region ids, else none), scale "
                       "(pastel colour per scale_id, kept surface skin-coloured), proxy (colour per proxy_id), "
                       "region (colour per region_id of a --dump-regions PLY), none (uniform)")
        ->capture_default_str()
        ->check(CLI::IsMember({"auto", "scale", "proxy", "region", "none"}));
    render->add_option("--shading", r.shading, "smooth (normals averaged within the crease angle) or flat")
        ->capture_default_str()
        ->check(CLI::IsMember({"smooth", "flat"}));
    render->add_option("--crease", r.options.crease_degrees, "smooth shading keeps edges sharper than this (degrees)")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 180.0));
    render->add_flag("--wireframe", r.options.wireframe, "thin dark lines on the triangle edges");
    render->add_option("--view", r.view,
                       "azimuth around the up axis and elevation, degrees (default 30,20; azimuth 0 looks from +z "
                       "for up y, +x for up z, +y for up x)")
        ->type_name("AZ,EL");
    render->add_option("--up", r.up, "the axis that points up in the picture")->capture_default_str()->check(CLI::IsMember({"x", "y", "z"}));
    render->add_option("--zoom", r.options.zoom, "magnification about the picture centre (> 1 closer)")
        ->capture_default_str()
        ->check(CLI::Range(0.001, 1000.0));
    render->add_option("--fov", r.options.fov_degrees, "vertical field of view at zoom 1, degrees")
        ->capture_default_str()
        ->check(CLI::Range(1.0, 150.0));
    render->add_option("--look-at", r.look_at, "point at the picture centre (default: the mesh is centred)")
        ->type_name("X,Y,Z");
    render->add_option("--background", r.background, "background colour (default ffffff)")->type_name("RRGGBB");
  }

  for (auto* sub : {run, prepare, grow, merge, validate, schema, info, proxy, render}) sub->fallthrough();  // -v / -q after the command too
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
  // Every command stops on SIGINT / SIGTERM with 75; whatever fails while a
  // signal is pending (a read cut short, a stage that polled it) is the
  // interruption, not a bad input.
  scales::install_interrupt_handlers();
  auto interrupted_exit = [](const std::string& what) {
    std::cerr << "error: interrupted by " << scales::interrupt_signal_name() << " (" << what
              << "); no output written\n";
    return static_cast<int>(scales::ExitCode::interrupted);
  };
  try {
    if (run->parsed()) return cmd_run(run_args);
    if (prepare->parsed()) return cmd_prepare(prepare_args);
    if (grow->parsed()) return cmd_grow(grow_args);
    if (merge->parsed()) return cmd_merge(merge_args);
    if (validate->parsed()) return cmd_validate(validate_args);
    if (schema->parsed()) {
      std::cout << scales::config_json_schema();
      return 0;
    }
    if (info->parsed()) return cmd_info(info_args);
    if (render->parsed()) return cmd_render(render_args);
    return cmd_proxy(proxy_args);
  } catch (const scales::Error& e) {
    if (scales::interrupted() && e.code() != scales::ExitCode::interrupted) return interrupted_exit(e.what());
    // A config with several errors has one per line (engine/config/config.h).
    std::istringstream lines(e.what());
    for (std::string line; std::getline(lines, line);) std::cerr << "error: " << line << "\n";
    return e.exit_code();
  } catch (const std::bad_alloc&) {
    if (scales::interrupted()) return interrupted_exit("out of memory");
    std::cerr << "internal error: out of memory\n";
    return static_cast<int>(scales::ExitCode::internal);
  } catch (const std::exception& e) {
    if (scales::interrupted()) return interrupted_exit(e.what());
    std::cerr << "internal error: " << e.what() << "\n";
    return static_cast<int>(scales::ExitCode::internal);
  }
}
