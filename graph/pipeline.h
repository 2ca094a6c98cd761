#pragma once
//! The end-to-end run: load, squamation (section 3), synthesis per region
//! (section 4), assembly, validation, write. `scales run` calls this.

#include "engine/config/config.h"
#include "stages/barrier/resource_estimate.h"

#include <filesystem>
#include <functional>
#include <optional>
#include <string>

namespace scales {

//! Options of one run that come from the command line rather than the config.
struct RunOptions {
  std::optional<std::filesystem::path> output;        //!< -o: overrides output.path
  std::optional<int> threads;                         //!< --threads: overrides threads
  std::optional<std::filesystem::path> report;        //!< --report run.json
  std::string stop_after;                             //!< --stop-after STAGE ("" = run all)
  std::optional<std::filesystem::path> dump_sites;    //!< --dump-sites FILE.ply
  std::optional<std::filesystem::path> dump_regions;  //!< --dump-regions FILE.ply
  bool strict = false;                                //!< --strict: any validation defect fails
  bool progress = true;                               //!< progress on stderr (bar or ALF_PROGRESS lines)
};

//! Checks the config's inputs without running anything heavy: the mesh can be
//! read, the proxies load and pass their checks, the lateral line can be read,
//! the output folder is writable and the output is not an input; then
//! estimates the run's resources (graph/resource_check.h) and returns them.
//! \throw Error with the documented exit code; ConfigError when the estimated
//! peak memory exceeds limits.max_memory.
ResourceEstimate validate_inputs(const Config& config);

//! Test seams, not user options: the engine's tests use them to force region
//! failures and observe the fallback.
struct PipelineHooks {
  //! Called before each region stage with (region id, stage name); a throw
  //! there fails that region as if the stage had.
  std::function<void(int, const char*)> before_region_stage;
};

//! Checks that the output can be written and is none of the inputs (cheap;
//! run before any heavy work). \throw CannotWrite, ConfigError.
void check_output_path(const Config& config);

//! Runs the whole pipeline. \throw Error with the documented exit code.
void run_pipeline(const Config& config, const RunOptions& options, const PipelineHooks& hooks = {});

}  // namespace scales
