#pragma once
//! The message that flows through the per-region part of the graph: one
//! region's chain flatten -> fit -> cut -> stitch -> deform. Each node reads
//! only its own job and the immutable results of the barrier stages.

#include "engine/scale_types.h"
#include "engine/squamation.h"

#include <memory>
#include <optional>

namespace scales {

struct RegionJob {
  int region_id = -1;
  FlatRegion flat;
  Similarity2 fit;
  ScaleMesh cut;
  ScaleMesh stitched;
  ScalePatch patch;
  std::optional<RegionFailure> failure;   //!< set by the first stage that fails; later nodes pass it on
};

//! Jobs travel by pointer: the graph copies messages between nodes.
using RegionJobPtr = std::shared_ptr<RegionJob>;

}  // namespace scales
