#pragma once
//! The oneTBB flow graph of a run: the barrier stages and the region phase.
//! The post stages (intersections, assembly, validation, subdivision, write)
//! run after the graph, in order, in run_pipeline (pipeline.cpp).

#include "graph/assembler.h"
#include "graph/region_chain.h"
#include "graph/run_state.h"

#include <memory>

namespace scales {

struct RegionPhaseFigures {
  double seconds = 0;                 //!< wall time of the region phase
  StepTimes step_seconds;             //!< per step, summed over the regions
  int fallback_flattenings = 0;       //!< regions flattened by the local parameterization
};

//! Where the graph starts: at `load` (a whole run), or at the region phase on
//! a state whose barrier stages have already run (the benchmark repeats it).
enum class GraphStart { load, regions };

//! Builds the graph and runs it to the end:
//!
//!   load -> growth -> sites -> field -> cvt -> regions      (barrier nodes: kBarrierStages)
//!        regions --activates--> source -> limiter -> flatten -> fit -> cut -> stitch -> deform
//!                                            ^                                               |
//!                                            +------------- decrement <--- assemble <--------+
//!
//! The barriers run one after the other, each on the whole surface. Then one
//! message per region flows through the region nodes with unlimited
//! concurrency; the limiter bounds the regions in flight so memory stays
//! flat; the assemble node stores each scale (or its failure) in its
//! region's slot of `assembler`. Returns the region-phase figures (all zero
//! when the run stopped before the regions).
//! From GraphStart::load, what only the barriers read is released when the
//! region phase starts (release_barrier_data). With GraphStart::regions the
//! barrier nodes do not run: `state` must hold their results, and keeps them.
//! Only the regions in state.shard when it is not empty (grow); none when
//! state.barriers_only (prepare). Progress goes to `state.progress`.
//! \throw whatever a barrier stage throws; Interrupted on SIGINT/SIGTERM.
RegionPhaseFigures build_and_run_graph(RunState& state, std::unique_ptr<MeshAssembler>& assembler,
                                       GraphStart start = GraphStart::load);

//! The same region steps (same failure handling and timing) in a plain
//! serial loop over the regions, without the graph: the baseline against which
//! the benchmark measures the graph's overhead.
//! \pre the barrier stages have run on `state`; `assembler` is fresh, built on state.regions.
//! \throw Interrupted on SIGINT/SIGTERM.
RegionPhaseFigures run_region_phase_serial(const RunState& state, MeshAssembler& assembler);

}  // namespace scales
