#pragma once
//! The files of a run split across farm nodes (README "Sharding a job"):
//!
//!   scales prepare CONFIG -o job.ckpt          the barrier stages, once
//!   scales grow job.ckpt --shard I/N -o part   the region phase of shard I (0 <= I < N)
//!   scales merge job.ckpt part... -o OUT       intersections, assembly, write
//!
//! A checkpoint holds what the region phase and the post stages read: the
//! config after --set (its text and overrides), every input file's bytes,
//! the input's topology, the prepared proxies, the regions with their frames
//! and the refined surface they lie on, and the barrier stages' report and
//! timings; with the program version and a content hash of the config, the
//! inputs and that version. A part holds the scales (or failures) of one
//! shard's regions and the checkpoint's hash. Both end with a checksum of
//! everything before it.

#include "engine/config/config.h"
#include "engine/core/scale_types.h"
#include "engine/core/squamation.h"
#include "engine/mesh/topology.h"
#include "graph/json.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace scales {

//! An input file of the job as prepare read it.
struct InputBytes {
  std::string role;   //!< "the input mesh", "a proxy" (graph/validate.cpp: run_inputs)
  std::string path;   //!< as the config resolved it
  std::string bytes;
};

struct Checkpoint {
  std::string program_version;       //!< SCALES_VERSION of the prepare
  std::string config_name;           //!< the config file, for messages and the report
  std::string config_base;           //!< the folder its relative paths resolve against
  std::string config_text;
  std::vector<std::string> overrides;  //!< the --set strings, in order
  std::vector<InputBytes> inputs;
  std::uint64_t content_hash = 0;    //!< job_hash of the above
  Topology input_topology;
  std::vector<PreparedProxy> proxies;
  Regions regions;
  Json report = Json::object();      //!< the barrier stages' figures
  Json timings = Json::object();     //!< their wall seconds
};

//! The content hash of a job: the program version, the config text, the
//! overrides and every input's role, path and bytes, in order.
std::uint64_t job_hash(const std::string& program_version, const std::string& config_text,
                       const std::vector<std::string>& overrides, const std::vector<InputBytes>& inputs);

//! A hash as 16 hex digits, for messages and the report.
std::string hash_hex(std::uint64_t hash);

std::string checkpoint_bytes(const Checkpoint& checkpoint);
//! \throw InvalidInput (65) naming `name` when the bytes are not a complete,
//! undamaged checkpoint; ConfigError (78) when its hash does not match its
//! config, inputs and this program's version (another version of scales
//! prepared it, or it was altered).
Checkpoint parse_checkpoint(const std::string& bytes, const std::string& name);

//! The config of a checkpoint, parsed as prepare parsed it (its input files
//! need not exist here: the checkpoint holds them). \throw ConfigError.
Config checkpoint_config(const Checkpoint& checkpoint);

//! The `count` shards of a job: shard I (0-based, like a Slurm array's task
//! ids) holds the regions at positions [I R/count, (I+1) R/count) of the
//! Morton order of their R sites (spatially compact: a shard's scales touch
//! few other shards'), ascending by id. They partition the regions and
//! differ in size by at most one. \throw UsageError unless count >= 1.
std::vector<std::vector<int>> shard_plan(const Regions& regions, int count);

//! Shard `index` of shard_plan(regions, count).
//! \throw UsageError unless 0 <= index < count.
std::vector<int> shard_regions(const Regions& regions, int index, int count);

//! The region phase's figures a part carries (graph/flow_graph.h's
//! RegionPhaseFigures without its wall time).
struct PartFigures {
  std::array<double, 5> step_seconds{};  //!< flatten, fit, cut, stitch, deform
  int fallback_flattenings = 0;
  double seconds = 0;                    //!< the shard's region-phase wall time
};

struct ShardPart {
  std::uint64_t checkpoint_hash = 0;
  int index = 0, count = 0;              //!< shard index (0-based) of count
  std::vector<int> region_ids;           //!< shard_regions(index, count)
  std::vector<ScalePatch> scales;        //!< the placed ones, ascending by region
  std::vector<RegionFailure> failures;   //!< the rest, ascending by region
  PartFigures figures;
};

std::string part_bytes(const ShardPart& part);
//! \throw InvalidInput (65) naming `name` when the bytes are not a complete,
//! undamaged part.
ShardPart parse_part(const std::string& bytes, const std::string& name);

}  // namespace scales
