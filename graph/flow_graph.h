#pragma once
//! The whole run as one oneTBB flow graph (see build_and_run_graph).

#include "graph/assembler.h"
#include "graph/run_state.h"

namespace scales {

struct RegionPhaseFigures {
  double seconds = 0;                 //!< wall time of the region phase
  std::vector<double> step_seconds;   //!< summed over regions: flatten, fit, cut, stitch, deform
  int fallback_flattenings = 0;       //!< regions flattened by the local parameterization
};

//! Where the graph starts: at `load` (a whole run), or at the region phase on
//! a state whose barrier stages have already run (the benchmark repeats it).
enum class GraphStart { load, regions };

//! Builds the graph and runs it to the end:
//!
//!   load -> growth -> sites -> field -> cvt -> regions      (barrier nodes, in order)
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
//! Progress goes to `state.progress`.
//! \throw whatever a barrier stage throws; Interrupted on SIGINT/SIGTERM.
RegionPhaseFigures build_and_run_graph(RunState& state, std::unique_ptr<MeshAssembler>& assembler,
                                       GraphStart start = GraphStart::load);

//! The same five region stages (same failure handling and timing) in a plain
//! serial loop over the regions, without the graph: the baseline against which
//! the benchmark measures the graph's overhead.
//! \pre the barrier stages have run on `state`; `assembler` is fresh, built on state.regions.
//! \throw Interrupted on SIGINT/SIGTERM.
RegionPhaseFigures run_region_phase_serial(const RunState& state, MeshAssembler& assembler);

}  // namespace scales
