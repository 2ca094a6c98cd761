#pragma once
//! The resource check of a run (issue 14): the estimate of
//! stages/barrier/resource_estimate.h from a loaded input and its growth
//! faces, the memory limit (limits.max_memory, or 75 % of the machine's
//! memory), and the refusal (ConfigError, exit 78) of a run whose estimated
//! peak memory exceeds it. The growth stage calls check_resources before it
//! refines the surface; `scales validate` calls it too and prints the line.

#include "engine/config/config.h"
#include "engine/io/mesh_io.h"
#include "graph/json.h"
#include "stages/barrier/resource_estimate.h"

#include <string>
#include <vector>

namespace scales {

//! The memory limit of a run and how it was set, for the messages.
struct MemoryLimit {
  double bytes = 0;  //!< 0 = none known (no limit is enforced)
  std::string how;   //!< "limits.max_memory" or "75% of the machine's 24 GiB (limits.max_memory unset)"
};
MemoryLimit memory_limit(const Config& config);

//! What the estimate reads, gathered from the config, the loaded `input` and
//! its growth faces: the growth faces' areas, the sizing factor at the input
//! vertices (evaluated as the growth stage does, with the lateral lines traced
//! on the input at a spacing that does not shrink with gamma), the proxies'
//! face counts and the lateral lines' length.
ResourceInputs resource_inputs(const Config& config, const MeshData& input, const std::vector<char>& growth_faces);

//! Estimates the run and refuses it when the estimated peak exceeds the limit.
//! \throw ConfigError giving the estimate, the limit and the keys to change.
ResourceEstimate check_resources(const Config& config, const MeshData& input, const std::vector<char>& growth_faces);

//! "~332 sites, ~27800 refined faces, ~284000 output faces, peak memory ~88 MiB (limit 18 GiB)".
std::string estimate_line(const ResourceEstimate& estimate, const MemoryLimit& limit);

//! The report's `estimate` section: estimate and actual side by side, the
//! actual figures read from `report` (sites.total, growth.refined_faces,
//! output.faces) and `peak_memory_kb`; an actual the run did not reach is null.
Json estimate_json(const ResourceEstimate& estimate, const MemoryLimit& limit, const Json& report,
                   long peak_memory_kb);

}  // namespace scales
