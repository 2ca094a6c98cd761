// `scales validate` (validate_inputs), and the output check every run makes
// first (check_output_path). Nothing heavy runs: the output can be written and
// is not an input, the mesh reads, the growth region selects faces, the
// lateral-line files read, and both proxies load and pass their checks.

#include "graph/pipeline.h"
#include "graph/resource_check.h"
#include "stages/region/prepare_proxy.h"

#include "engine/core/errors.h"
#include "engine/io/mesh_io.h"
#include "engine/proxies/builtin_shapes.h"
#include "engine/proxies/proxy.h"
#include "stages/barrier/growth_region.h"
#include "stages/barrier/sizing.h"

#include <unistd.h>

#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace scales {
namespace {

namespace fs = std::filesystem;

//! True when `a` and `b` name the same file (through links and `..` too).
bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) {
    const bool same = fs::equivalent(a, b, ec);
    if (!ec) return same;
  }
  std::error_code ea, eb;
  const fs::path ca = fs::weakly_canonical(a, ea), cb = fs::weakly_canonical(b, eb);
  return !ea && !eb && ca == cb;
}

void check_proxy_spec(const ProxySpec& spec, double safety_height, const std::string& key) {
  if (spec.is_builtin()) {
    const Proxy proxy = make_builtin_proxy(spec.builtin);
    check_proxy(proxy, safety_height, key + " (" + spec.source + ")");
  } else {
    // Reads and checks it, then prepares it as the run will: the safe faces
    // are the ones facing up with nothing of the proxy below them.
    const Proxy proxy = load_proxy(spec.path, safety_height);
    try {
      prepare_proxy(proxy, 0, safety_height);
    } catch (const InvalidInput& e) {
      throw InvalidInput(spec.path.string() + ": " + e.what());
    }
  }
}

}  // namespace

void check_output_path(const Config& config) {
  const std::string where = config.file.empty() ? "" : config.file.string() + ": ";
  const fs::path& out = config.output.path;
  std::error_code ec;
  if (fs::is_directory(out, ec)) throw CannotWrite(where + "output.path: is a folder: " + out.string());
  const fs::path folder = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  if (!fs::is_directory(folder, ec))
    throw CannotWrite(where + "output.path: the folder " + folder.string() + " does not exist");
  if (::access(folder.c_str(), W_OK) != 0)
    throw CannotWrite(where + "output.path: the folder " + folder.string() + " is not writable");

  std::vector<std::pair<fs::path, std::string>> inputs;
  if (!config.file.empty()) inputs.emplace_back(config.file, "the config file");
  if (!config.mesh.is_builtin()) inputs.emplace_back(config.mesh.path, "the input mesh");
  if (!config.growth_region.file.empty()) inputs.emplace_back(config.growth_region.file, "the growth-region file");
  for (const auto& line : config.lateral_lines)
    if (line.kind == LateralLineSpec::Kind::obj_file) inputs.emplace_back(line.file, "the lateral-line file");
  if (!config.proxies.lateral.is_builtin()) inputs.emplace_back(config.proxies.lateral.path, "the lateral proxy");
  if (!config.proxies.other.is_builtin()) inputs.emplace_back(config.proxies.other.path, "the other proxy");
  for (const auto& [input, role] : inputs)
    if (same_file(out, input))
      throw ConfigError(where + "output.path: would overwrite " + role + " " + input.string());
}

ResourceEstimate validate_inputs(const Config& config) {
  check_output_path(config);

  MeshData data;
  if (config.mesh.is_builtin())
    data.mesh = make_builtin_shape(config.mesh.builtin, config.mesh.params);
  else
    data = read_mesh(config.mesh.path);
  // The growth region must select something on this mesh (throws otherwise).
  const std::vector<char> growth =
      select_growth_faces(data, config.growth_region, config.mesh.is_builtin() ? fs::path() : config.mesh.path);
  // A sizing attribute must be present, of the right length and > 0 (throws otherwise).
  if (config.sizing.kind == SizingSpec::Kind::vertex_attribute)
    read_sizing_attribute(data, config.sizing, config.mesh.is_builtin() ? fs::path() : config.mesh.path);

  for (const auto& line : config.lateral_lines)
    if (line.kind == LateralLineSpec::Kind::obj_file) read_obj_polylines(line.file);

  check_proxy_spec(config.proxies.lateral, config.proxies.safety_height, "proxies.lateral");
  if (config.proxies.other.source != config.proxies.lateral.source)
    check_proxy_spec(config.proxies.other, config.proxies.safety_height, "proxies.other");
  return check_resources(config, data, growth);  // ConfigError beyond limits.max_memory
}

}  // namespace scales
