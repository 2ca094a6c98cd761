#pragma once
//! The post stage that removes intersections between scales (the limit of
//! paper section 5, Fig. 12: "we do not explicitly detect intersections
//! between scales"), between the region phase and the assembly.

#include "graph/assembler.h"
#include "graph/json.h"
#include "graph/run_state.h"

#include <cstdint>

namespace scales {

struct ResolveOutcome {
  bool detected = false;            //!< the detection ran (resolve enabled, or validation `neighbours`)
  std::int64_t face_pairs_found = 0;  //!< intersecting face pairs before resolution
  std::int64_t face_pairs_left = 0;   //!< after: the validation's `neighbours` count
  int lowered = 0;                  //!< scales kept with a lower height
  int flattened = 0;                //!< regions taken back to their surface patch by the resolution
  double seconds = 0;
  Json report = Json::object();     //!< the run report's "intersections" section
};

//! Detects the intersecting face pairs of the placed scales (see
//! detect_intersections: each scale against itself, the scales whose boxes
//! overlap its own, and the kept surface near it) and, when
//! config.resolve.enabled, resolves them in rounds:
//!
//!  1. every scale in an intersecting pair (scale-scale: both; scale-surface
//!     or within one scale: that scale) is synthesised again with its height
//!     multiplied by resolve.height_factor (DeformParams::height_scale;
//!     flatten, fit, cut and stitch do not depend on it, so the topology and
//!     the welds stay and the assembler's slot is replaced), in parallel;
//!  2. only the changed scales are detected again (against everything near
//!     them): the pairs of two unchanged scales cannot have changed;
//!  3. after resolve.max_rounds rounds, scales still in a pair keep their
//!     surface patch (MeshAssembler::fall_back, stage "resolve"): one that
//!     intersects itself or the kept surface, and of two intersecting scales
//!     the one in more face pairs; the scales near the newly kept surface
//!     are detected again, until no pair is left. Each such pass removes at
//!     least one scale: the loop ends.
//!
//! A scale whose re-synthesis throws also keeps its surface patch. The
//! regions taken back (`flattened`) are listed among the failures with stage
//! "resolve" but are a decision of this stage, not a failure of the
//! synthesis: the pipeline does not count them against max_failed_fraction.
//! Every step is a function of the previous state alone (parallel work goes
//! to per-scale slots, applied in region order): the same result for any
//! thread count.
//! \pre every region of state.regions was added to (or failed in) `assembler`.
ResolveOutcome resolve_intersections(const RunState& state, MeshAssembler& assembler);

}  // namespace scales
