#pragma once
//! The post stage that removes intersections between scales (the limit of
//! paper section 5, Fig. 12: "we do not explicitly detect intersections
//! between scales"), between the region phase and the assembly.

#include "graph/assembler.h"
#include "graph/run_state.h"
#include "stages/region/intersections.h"

#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace scales {

//! A set of intersecting pairs, summed up.
struct PairFigures {
  std::int64_t face_pairs = 0;
  int scales = 0;                          //!< scales in any pair
  int scale_pairs = 0;                     //!< pairs of two scales
  int scales_self_intersecting = 0;
  std::int64_t face_pairs_within_scales = 0;
  int scales_against_surface = 0;          //!< pairs of a scale and the kept surface
  std::int64_t face_pairs_with_surface = 0;
};

//! What a round of the resolution leaves, and what it cost.
struct RoundOutcome {
  std::int64_t face_pairs_left = 0;
  int scales_left = 0;
  double synthesize_seconds = 0, detect_seconds = 0;
};

//! One lifting round (every imbricate scale in a pair with another scale
//! synthesised again with its overhang higher).
struct LiftRound {
  int round = 0;
  double overhang_lift = 1;                //!< the largest DeformParams::overhang_lift of the round
  int lifted = 0, failed = 0;
  RoundOutcome outcome;
};

//! One lowering round (every scale in a pair synthesised again, lower).
struct LoweringRound {
  int round = 0;
  double height_factor = 1;                //!< resolve.height_factor ^ round
  int lowered = 0, failed = 0;
  RoundOutcome outcome;
};

//! One round with the skirt held on the surface (at full or at the lowered height).
struct SkirtPinRound {
  bool full_height = true;
  int pinned = 0;                          //!< scales kept with the skirt held
  RoundOutcome outcome;
};

//! The footprint factor of each shrink round on the last: a scale three
//! quarters the size, in the same cell.
inline constexpr double kShrinkFootprint = 0.75;

//! The smallest footprint factor the shrink rounds of `spec` may give a
//! scale (1 without them). It reaches 1 / that as far out on its proxy's
//! skirt, so the proxies' skirts are padded for it (graph/barrier_stages.cpp).
inline double smallest_shrink_footprint(const ResolveSpec& spec) {
  return spec.enabled ? std::pow(kShrinkFootprint, spec.shrink_rounds) : 1.0;
}

//! A round before the fallback: the scales still in a pair with a smaller footprint.
struct ShrinkRound {
  double footprint_factor = 1;             //!< FitParams::footprint_factor of the new scales
  int shrunk = 0;                          //!< scales kept with the smaller footprint
  RoundOutcome outcome;
};

//! The figures of the resolution (the report's "intersections" section).
struct ResolveOutcome {
  bool detected = false;            //!< the detection ran (resolve enabled, or validation `neighbours`)
  bool resolve = false;             //!< config resolve.enabled
  std::int64_t face_pairs_found = 0;  //!< intersecting face pairs before resolution
  std::int64_t face_pairs_left = 0;   //!< after: the validation's `neighbours` count
  int lowered = 0;                  //!< scales kept with a lower height
  int flattened = 0;                //!< regions taken back to their surface patch by the resolution
  double seconds = 0;
  PairFigures found;                //!< the pairs of the first detection
  std::vector<LiftRound> lift_rounds;
  int lifted = 0;                   //!< scales kept with their overhang lifted
  double max_overhang_lift = 1;     //!< over them
  std::vector<LoweringRound> rounds;
  double min_height_factor = 1;     //!< over the lowered scales kept
  std::vector<std::pair<double, int>> height_factors;  //!< (height factor, scales kept at it), ascending rounds
  std::vector<SkirtPinRound> pin_rounds;
  int skirt_pinned = 0;             //!< scales kept with their skirt held
  std::vector<ShrinkRound> shrink_rounds;
  int footprint_shrunk = 0;         //!< scales kept with a smaller footprint
  std::vector<int> shrunk_regions;  //!< their regions, ascending
  int fallback_passes = 0;
  std::vector<int> flattened_regions;
  std::vector<double> heights;      //!< per region: the height factor its scale was kept at (1: not lowered)
  std::vector<double> lifts;        //!< per region: the overhang lift its scale was kept at (1: none)
  std::vector<double> footprints;   //!< per region: the footprint factor its scale was kept at (1: full)
  std::int64_t face_tests = 0;      //!< narrow-phase face tests, all detections together
  int scales_certified_embedded = 0;   //!< at the first detection (see scale_embedding)
  int scales_certified_by_sheets = 0;
  int pairs_certified_embedded = 0;    //!< overlapping pairs of scales certified embedded together
  int pairs_certified_by_skins = 0;    //!< pairs tested only outside their parts embedded together (a skin sheet at least)
  double first_detect_seconds = 0, detect_seconds = 0, synthesize_seconds = 0;
};

//! Detects the intersecting face pairs of the placed scales (see
//! detect_intersections: each scale against itself, the scales whose boxes
//! overlap its own, and the kept surface near it) and, when
//! config.resolve.enabled, resolves them in rounds:
//!
//!  0. imbricate scales first (a proxy with reach_above): of every pair of
//!     two scales, the one that lies over the other is synthesised again
//!     with its overhang lifted (DeformParams::overhang_lift, times
//!     resolve.lift_factor a round, up to resolve.max_lift), until no
//!     lift grows or after resolve.max_rounds rounds; a lift that makes the scale intersect itself is undone
//!     and not tried again;
//!  1. every scale in an intersecting pair that is not imbricate (an
//!     imbricate one only against the kept surface: lowering presses the
//!     covering one's rear into the other, the covered one's front up under
//!     the same overhang, and a thin plate onto itself; the shrink rounds
//!     take them at full height) is synthesised again with its height
//!     multiplied by resolve.height_factor (DeformParams::height_scale;
//!     flatten, fit, cut and stitch do not depend on it, so the topology and
//!     the welds stay and the assembler's slot is replaced), in parallel;
//!  2. only the changed scales are detected again (against everything near
//!     them): the pairs of two unchanged scales cannot have changed; the
//!     lowering stops early after a round that leaves as many scales in
//!     pairs and as many face pairs as it found (it made nothing better);
//!  3. then the scales still in a pair are synthesised again at full height
//!     with the skirt held (pin_round; under the shell only the lowered
//!     ones, which alone would change), and in up to resolve.shrink_rounds
//!     rounds with a smaller footprint, each kept where it clears them;
//!  4. the scales still in a pair keep their
//!     surface patch (MeshAssembler::fall_back, stage "resolve"): one that
//!     intersects itself or the kept surface, and of two intersecting scales
//!     the one in more face pairs; the scales near the newly kept surface
//!     are detected again, until no pair is left. Each such pass removes at
//!     least one scale: the loop ends.
//!
//! A scale whose re-synthesis throws also keeps its surface patch. The
//! regions taken back (`flattened`) are listed among the failures with stage
//! "resolve" and count as bare against max_failed_fraction.
//! Every step is a function of the previous state alone (parallel work goes
//! to per-scale slots, applied in region order): the same result for any
//! thread count.
//! \pre every region of state.regions was added to (or failed in) `assembler`.
ResolveOutcome resolve_intersections(const RunState& state, MeshAssembler& assembler);

//! One step of the resolution of the pairs that Loop subdivision makes
//! (`records`, found on the subdivided output; see
//! detect_subdivided_intersections), for the assembler's scales before
//! subdivision: every scale in a record is synthesised again with its
//! height factor (outcome.heights) times resolve.height_factor, its
//! footprint and overhang lift as the resolution left them; or, with `take_back`, the scales
//! that a fallback pass of resolve_intersections would choose keep their
//! surface patch (stage "resolve"), as does a scale whose synthesis fails.
//! `outcome` is resolve_intersections' and is updated (heights, flattened).
//! Returns how many scales changed. The caller welds and subdivides again.
int resolve_after_subdivision(const RunState& state, MeshAssembler& assembler,
                              const std::vector<IntersectionRecord>& records, bool take_back,
                              ResolveOutcome& outcome);

}  // namespace scales
