#pragma once
//! The end-to-end run: load, squamation (section 3), synthesis per region
//! (section 4), assembly, validation, write. `scales run` calls this.

#include "engine/config/config.h"
#include "engine/io/output_files.h"
#include "stages/barrier/resource_estimate.h"

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace scales {

//! Options of one run that come from the command line rather than the config.
struct RunOptions {
  std::optional<std::filesystem::path> output;        //!< -o: overrides output.path
  std::optional<int> threads;                         //!< --threads: overrides threads
  std::optional<std::filesystem::path> report;        //!< --report run.json
  std::string stop_after;                             //!< --stop-after STAGE ("" = run all)
  std::optional<std::filesystem::path> dump_sites;    //!< --dump-sites FILE.ply
  std::optional<std::filesystem::path> dump_regions;  //!< --dump-regions FILE.ply
  std::optional<std::filesystem::path> instances;     //!< --instances FILE.ply: overrides output.instances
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

//! The roles of the run's outputs in OutputFiles (engine/io/output_files.h).
inline constexpr const char* kOutputRole = "output.path";
inline constexpr const char* kReportRole = "--report";
inline constexpr const char* kDumpSitesRole = "--dump-sites";
inline constexpr const char* kDumpRegionsRole = "--dump-regions";
inline constexpr const char* kInstancesRole = "instances";

//! Every file the run will write, checked against its inputs (the config's
//! and `extra_inputs`) and each other (cheap; run before any heavy work).
//! \throw CannotWrite, ConfigError.
OutputFiles plan_outputs(const Config& config, const RunOptions& options, std::vector<NamedInput> extra_inputs = {});

//! Every file a run of `config` reads, named for messages: the config file,
//! the mesh, the growth-region, sizing and lateral-line files, every proxy file.
std::vector<NamedInput> run_inputs(const Config& config);

//! The output check `scales validate` makes: plan_outputs without options.
void check_output_path(const Config& config);

//! The command-line options that contradict each other or the stages
//! (--stop-after names no stage; a dump of what a stopped run never makes).
//! \throw UsageError.
void check_run_options(const RunOptions& options);

//! Runs the whole pipeline: prepare, one shard of all regions and merge, in
//! one process (the three functions below run the same stages, apart).
//! \throw Error with the documented exit code.
void run_pipeline(const Config& config, const RunOptions& options, const PipelineHooks& hooks = {});

//! `scales prepare`: the barrier stages of `config` (section 3), written to
//! `checkpoint` (graph/checkpoint.h). `config` is load_config(its file,
//! `overrides`): the checkpoint keeps the file's text and the overrides.
//! Reads options.threads and report. \throw UsageError for a config not
//! read from a file.
void prepare_job(const Config& config, const std::vector<std::string>& overrides, const RunOptions& options,
                 const std::filesystem::path& checkpoint);

//! `scales grow`: the region phase (section 4) of shard `index` (0-based) of
//! `count` of a checkpoint, written to `part`. Reads options.threads and
//! report.
//! \throw ConfigError (78) when the checkpoint's hash does not match its
//! config, inputs and this program; UsageError for a shard out of range.
void grow_shard(const std::filesystem::path& checkpoint, int index, int count, const std::filesystem::path& part,
                const RunOptions& options, const PipelineHooks& hooks = {});

//! `scales merge`: the post stages (intersections, assembly, validation,
//! subdivision, write) on the parts of every shard of a checkpoint; the
//! output is the same bytes as `scales run` of its config. Reads
//! options.output, threads, report, instances and strict.
//! \throw InvalidInput (65) naming the part when one is missing, given
//! twice, of another checkpoint or damaged.
void merge_shards(const std::filesystem::path& checkpoint, const std::vector<std::filesystem::path>& parts,
                  const RunOptions& options);

}  // namespace scales
