// `scales validate` (validate_inputs), and the checks every run makes first
// (plan_outputs, check_run_options). Nothing heavy runs: the outputs can be
// written and are none of the inputs nor each other, the mesh reads and is
// usable (stages/barrier/input_mesh.h), the growth region selects faces, the
// lateral-line files read, both proxies load and pass their checks, and the
// resource estimate is within limits.max_memory.

#include "graph/pipeline.h"
#include "graph/resource_check.h"
#include "graph/stage_table.h"
#include "stages/region/prepare_proxy.h"

#include "engine/core/errors.h"
#include "engine/io/mesh_io.h"
#include "engine/io/output_files.h"
#include "engine/proxies/builtin_shapes.h"
#include "engine/proxies/proxy.h"
#include "stages/barrier/growth_region.h"
#include "stages/barrier/input_mesh.h"
#include "stages/barrier/proxy_choice.h"
#include "stages/barrier/sizing.h"

#include <algorithm>
#include <cctype>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace scales {
namespace {

namespace fs = std::filesystem;

void check_proxy_spec(const ProxySpec& spec, double safety_height, const std::string& key) {
  if (spec.is_builtin()) {
    const Proxy proxy = make_spec_proxy(spec, safety_height);
    check_proxy(proxy, safety_height, key + " (" + spec.source + ")");
  } else {
    // Reads and checks it, then prepares it as the run will: the safe faces
    // are the ones facing up with nothing of the proxy below them.
    const Proxy proxy = make_spec_proxy(spec, safety_height);
    try {
      prepare_proxy(proxy, 0, safety_height);
    } catch (const InvalidInput& e) {
      throw InvalidInput(spec.path.string() + ": " + e.what());
    }
  }
}

}  // namespace

std::vector<NamedInput> run_inputs(const Config& config) {
  std::vector<NamedInput> inputs;
  if (!config.file.empty()) inputs.push_back({config.file, "the config file"});
  if (!config.mesh.is_builtin()) inputs.push_back({config.mesh.path, "the input mesh"});
  if (!config.growth_region.file.empty()) inputs.push_back({config.growth_region.file, "the growth-region file"});
  if (config.sizing.kind == SizingSpec::Kind::vertex_attribute && !config.sizing.file.empty())
    inputs.push_back({config.sizing.file, "the sizing file"});
  for (const auto& line : config.lateral_lines)
    if (line.kind == LateralLineSpec::Kind::obj_file) inputs.push_back({line.file, "the lateral-line file"});
  for (const ProxySpec* proxy : run_proxy_specs(config.proxies))
    if (!proxy->is_builtin()) inputs.push_back({proxy->path, "a proxy"});
  return inputs;
}

OutputFiles plan_outputs(const Config& config, const RunOptions& options, std::vector<NamedInput> extra_inputs) {
  const std::string where = config.file.empty() ? "" : config.file.string() + ": ";
  std::string extension = config.output.path.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension != ".ply" && extension != ".obj" && extension != ".off" && extension != ".glb" &&
      extension != ".gltf")
    throw ConfigError(where + "output.path: " + config.output.path.string() + ": unsupported output format " +
                      (extension.empty() ? std::string("(no extension)") : "'" + extension + "'") +
                      " (supported: .ply, .obj, .off, .glb, .gltf)");
  OutputFiles outputs(where);
  outputs.add(kOutputRole, config.output.path);
  if (options.report) outputs.add(kReportRole, *options.report);
  if (options.dump_sites) outputs.add(kDumpSitesRole, *options.dump_sites);
  if (options.dump_regions) outputs.add(kDumpRegionsRole, *options.dump_regions);
  if (const auto instances = options.instances ? *options.instances : config.output.instances; !instances.empty()) {
    std::string ext = instances.extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".ply")
      throw ConfigError(where + (options.instances ? "--instances" : "output.instances") + std::string(": ") +
                        instances.string() + ": the instancing point set is a PLY file");
    outputs.add(kInstancesRole, instances);
  }
  std::vector<NamedInput> inputs = run_inputs(config);
  inputs.insert(inputs.end(), extra_inputs.begin(), extra_inputs.end());
  outputs.check(inputs);
  return outputs;
}

void check_output_path(const Config& config) { plan_outputs(config, RunOptions{}); }

void check_run_options(const RunOptions& options) {
  std::string stages;
  int stop_index = static_cast<int>(kBarrierStages.size());
  for (std::size_t i = 0; i < kBarrierStages.size(); ++i) {
    stages += std::string(stages.empty() ? "" : ", ") + kBarrierStages[i].name;
    if (options.stop_after == kBarrierStages[i].name) stop_index = static_cast<int>(i);
  }
  if (!options.stop_after.empty() && !is_barrier_stage(options.stop_after))
    throw UsageError("--stop-after: '" + options.stop_after + "' is not a stage (" + stages + ")");
  auto stage_index = [&](std::string_view name) {
    for (std::size_t i = 0; i < kBarrierStages.size(); ++i)
      if (name == kBarrierStages[i].name) return static_cast<int>(i);
    return -1;
  };
  if (options.dump_sites && stop_index < stage_index("sites"))
    throw UsageError("--dump-sites: a run stopped after '" + options.stop_after + "' has no sites yet (stop after "
                     "sites or later)");
  if (options.instances && !options.stop_after.empty())
    throw UsageError("--instances: a run stopped after '" + options.stop_after + "' places no scales (leave "
                     "--stop-after out)");
  if (options.dump_regions && stop_index < stage_index("regions"))
    throw UsageError("--dump-regions: a run stopped after '" + options.stop_after + "' has no regions yet (stop "
                     "after regions, or leave --stop-after out)");
}

ResourceEstimate validate_inputs(const Config& config) {
  check_output_path(config);

  MeshData data;
  if (config.mesh.is_builtin())
    data.mesh = make_builtin_shape(config.mesh.builtin, config.mesh.params);
  else
    data = read_mesh(config.mesh.path);
  check_input_mesh(data, config.repair, config.mesh.is_builtin() ? config.mesh.source : config.mesh.path.string());
  // The growth region must select something on this mesh (throws otherwise).
  const std::vector<char> growth =
      select_growth_faces(data, config.growth_region, config.mesh.is_builtin() ? fs::path() : config.mesh.path);
  // A sizing attribute must be present, of the right length and > 0 (throws otherwise).
  if (config.sizing.kind == SizingSpec::Kind::vertex_attribute)
    read_sizing_attribute(data, config.sizing, config.mesh.is_builtin() ? fs::path() : config.mesh.path);

  for (const auto& line : config.lateral_lines)
    if (line.kind == LateralLineSpec::Kind::obj_file) read_obj_polylines(line.file);

  std::vector<std::string> checked;
  for (const auto& [mix, key] : {std::pair{&config.proxies.lateral, "proxies.lateral"}, {&config.proxies.other, "proxies.other"}}) {
    for (std::size_t i = 0; i < mix->choices.size(); ++i) {
      const ProxySpec& proxy = mix->choices[i].proxy;
      if (std::find(checked.begin(), checked.end(), proxy.source) != checked.end()) continue;
      checked.push_back(proxy.source);
      check_proxy_spec(proxy, config.proxies.safety_height,
                       mix->kind == ProxyMix::Kind::single ? std::string(key) : proxy_entry_key(*mix, key, i));
    }
    if (mix->kind == ProxyMix::Kind::by_attribute)
      mix_attribute_values(data, *mix, key, config.mesh.is_builtin() ? config.mesh.source : config.mesh.path.string());
  }
  return check_resources(config, data, growth);  // ConfigError beyond limits.max_memory
}

}  // namespace scales
