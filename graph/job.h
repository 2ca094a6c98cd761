#pragma once
//! What the commands that run stages of a job share (run, prepare, grow,
//! merge: graph/pipeline.cpp and graph/sharding.cpp).

#include "graph/assembler.h"
#include "graph/flow_graph.h"
#include "graph/json.h"
#include "graph/pipeline.h"
#include "graph/run_state.h"

#include <functional>

namespace scales {

//! What one command does within run_job: fills the state, stages its outputs.
using JobBody = std::function<void(RunState& state, Json& report)>;

//! The frame of every command that runs stages of a job: the threads, the run
//! state, the report (also of a failed run: status, stage, reason, so that the
//! farm sees where and why), the interrupt watchdog, and the commit of every
//! output together at the end, or of nothing. `outputs` are planned and
//! checked; `what` names the command in the log. `config_section`: the
//! report's `config` when not this config's own (a checkpoint's).
void run_job(const Config& config, const RunOptions& options, const PipelineHooks& hooks, OutputFiles outputs,
             const char* what, const JobBody& body, const Json* config_section = nullptr);

//! The config with the command line's -o and --threads.
Config with_options(Config config, const RunOptions& options);

//! The post stages on the scales in `assembler` (every region added or
//! failed): the intersection resolution, assembly, validation, subdivision
//! and write, each adding its figures to `report`; the output is staged.
void run_post_stages(RunState& state, MeshAssembler& assembler, const RegionPhaseFigures& figures, Json& report);

}  // namespace scales
