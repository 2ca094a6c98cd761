#pragma once
//! The whole per-region chain of paper section 4: flatten -> fit -> cut ->
//! stitch -> deform. One region in, one scale patch out; reads only its own
//! region and the const surface and proxy, so regions run in parallel.

#include "engine/mesh.h"
#include "engine/scale_types.h"
#include "engine/squamation.h"
#include "stages/region/cut.h"
#include "stages/region/deform.h"
#include "stages/region/fit.h"
#include "stages/region/flatten.h"
#include "stages/region/stitch.h"

namespace scales {

struct SynthesisParams {
  FlattenParams flatten;
  FitParams fit;
  CutParams cut;
  StitchParams stitch;
  DeformParams deform;
};

//! Wall time of each step of one region, in seconds (steady_clock).
struct StageTimes {
  double flatten = 0, fit = 0, cut = 0, stitch = 0, deform = 0;
  double total() const { return flatten + fit + cut + stitch + deform; }
  StageTimes& operator+=(const StageTimes& o) {
    flatten += o.flatten;
    fit += o.fit;
    cut += o.cut;
    stitch += o.stitch;
    deform += o.deform;
    return *this;
  }
};

//! Synthesises the scale of `region` on `surface` from `proxy`. When `times`
//! is given, the steps that ran get their wall times (also on failure).
//! \throw RegionError from the step that failed (its stage() names it).
ScalePatch synthesize_region(const TriMesh& surface, const Region& region, const PreparedProxy& proxy,
                             const SynthesisParams& params = {}, StageTimes* times = nullptr);

}  // namespace scales
