#pragma once
//! The per-region chain of paper section 4, written once: flatten -> fit ->
//! cut -> stitch -> deform. The flow graph's region nodes, the serial
//! baseline, the proxy padding and the intersection resolution all run these
//! steps with the parameters synthesis_params() makes from the config.

#include "engine/config/config.h"
#include "engine/core/mesh.h"
#include "engine/core/scale_types.h"
#include "engine/core/squamation.h"
#include "stages/region/cut.h"
#include "stages/region/deform.h"
#include "stages/region/fit.h"
#include "stages/region/flatten.h"
#include "stages/region/stitch.h"

#include <array>
#include <cstdint>
#include <optional>

namespace scales {

//! The parameters of the five steps.
struct SynthesisParams {
  FlattenParams flatten;
  FitParams fit;
  CutParams cut;
  StitchParams stitch;
  DeformParams deform;
  //! The seeded per-scale variation and the seed its draws come from
  //! (proxies.variation, seed): run_region_step applies each region's draws
  //! (scale_variation) on top of the steps' parameters above.
  VariationSpec variation;
  std::uint64_t seed = 1;
};

//! One scale's draws of the seeded variation: a function of the spec, the
//! seed and the region id alone (engine/core/scale_random.h, one ScaleDraw
//! stream per variable), so any thread or shard count and any order of the
//! regions draw the same. A variable whose spec value is 0 draws nothing and
//! keeps its neutral value exactly (so all 0 gives the unvaried bytes).
struct ScaleVariation {
  double rotation_rad = 0;   //!< the frame's turn about o_z (counter-clockwise seen from +o_z), uniform in [-r, r]
  double size_factor = 1;    //!< FitParams::footprint_factor, uniform in [1 - size, 1]
  double height_factor = 1;  //!< multiplies DeformParams::height_scale, uniform in [1 - height, 1 + height]
  double tilt_rad = 0;       //!< DeformParams::tilt_rad, uniform in [-t, t]
};
ScaleVariation scale_variation(const VariationSpec& spec, std::uint64_t seed, int region);

//! `frame` turned by `angle` radians about its o_z (counter-clockwise seen
//! from +o_z): o_x' = cos o_x + sin o_y, o_y' = cos o_y - sin o_x.
Frame turned_frame(const Frame& frame, double angle);

//! The run's parameters of the steps: the config's `proxies` keys over the
//! stages' defaults. Every caller of the chain takes them from here.
SynthesisParams synthesis_params(const Config& config);

//! The steps, in chain order, and their names (reports, failures, hooks).
enum class RegionStep { flatten, fit, cut, stitch, deform };
inline constexpr int kRegionSteps = 5;
inline constexpr std::array<const char*, kRegionSteps> kRegionStepNames = {"flatten", "fit", "cut", "stitch", "deform"};
inline constexpr std::array<RegionStep, kRegionSteps> kRegionStepOrder = {
    RegionStep::flatten, RegionStep::fit, RegionStep::cut, RegionStep::stitch, RegionStep::deform};
inline const char* step_name(RegionStep step) { return kRegionStepNames[static_cast<int>(step)]; }

//! Seconds per step (wall time, summed over the regions it covers).
struct StepTimes {
  std::array<double, kRegionSteps> seconds{};
  double& operator[](RegionStep step) { return seconds[static_cast<int>(step)]; }
  double operator[](RegionStep step) const { return seconds[static_cast<int>(step)]; }
  double total() const;
  StepTimes& operator+=(const StepTimes& other);
};

//! One region on its way through the chain: each step fills its part.
struct RegionJob {
  int region_id = -1;
  FlatRegion flat;
  Similarity2 placement;                  //!< the fit: the proxy's similarity into the flat region
  ScaleMesh cut_proxy;
  ScaleMesh stitched;
  ScalePatch patch;
  std::optional<RegionFailure> failure;   //!< set by the first step that fails; later steps pass it on
};

//! What every step of one region reads: the refined surface, the region, its
//! proxy and the parameters. All of it outlives the step and is not modified.
struct RegionInputs {
  const TriMesh& surface;
  const Region& region;
  const PreparedProxy& proxy;
  const SynthesisParams& params;
};

//! Per point of `patch` (deform's output, indexed like `stitched`), the
//! height above the skin normalised over the scale: the stitched proxy z
//! over the highest, clamped to [0, 1]; 0 on the weld (global_id >= 0).
std::vector<float> normalised_heights(const ScaleMesh& stitched, const ScalePatch& patch);

//! The rigid placement of the uncut proxy that the fit made: the site's
//! frame and the similarity's inverse (see ScaleInstance).
ScaleInstance scale_instance(const FlatRegion& flat, const Similarity2& placement);

//! Runs one step of `job`. Stitch frees the cut (memory stays flat however
//! many regions are in flight); deform sets the patch's region and proxy ids.
//! The region's variation (scale_variation of in.region.id) enters as the
//! steps' explicit inputs: flatten runs in the turned frame, the fit's
//! footprint factor is the size factor, and the deform's height scale is
//! multiplied by the height factor (so a caller's own height scale, the
//! resolution's lowering, composes with it) and leans by the tilt; the
//! patch records the height factor and the tilt.
//! \pre the steps before `step` have run on `job`.
//! \throw RegionError (or another exception) from the stage that fails.
void run_region_step(RegionStep step, const RegionInputs& in, RegionJob& job);

//! The whole chain for one region. When `times` is given, every step that ran
//! adds its wall time (also the one that failed).
//! \throw RegionError from the step that failed (its stage() names it).
ScalePatch synthesize_region(const TriMesh& surface, const Region& region, const PreparedProxy& proxy,
                             const SynthesisParams& params = {}, StepTimes* times = nullptr);

}  // namespace scales
