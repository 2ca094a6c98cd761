#pragma once
//! Stitching the cut proxy to the region's boundary (paper 4.1, Fig. 9 bottom
//! right): the cut proxy shrinks a little and a ring of triangles joins its
//! boundary to the region's boundary vertices, so that the scale's outer
//! boundary is exactly the region's loop, with no vertex added.

#include "engine/scale_types.h"

namespace scales {

struct StitchParams {
  double shrink = 0.97;  //!< factor, in (0, 1), by which the cut proxy shrinks in xy
};

//! Shrinks `cut` about the image of the scale-site, fit.apply((0, 0)), in xy by
//! params.shrink, then returns a mesh whose first n = region.boundary.size()
//! points are ring 1, the region boundary vertices at (fit.apply(uv), 0) in
//! loop order, followed by the shrunk cut points (cut vertex v becomes n + v).
//! Between two consecutive region vertices i and i + 1 the strip to their cut
//! copies is triangulated with the cut-boundary vertices in between (edge
//! splits) fanned to the closer of the two; every ring triangle is checked
//! CCW with exact orientation. `boundary` = 0..n-1, `boundary_region_index[i]`
//! = i, `ring2` = the shrunk cut boundary; ring faces have source_face -1 and,
//! when the cut has UVs, the UVs of the cut-boundary corners they join.
//! \pre cut comes from cut(proxy, region, fit, ...).
//! \throw RegionError (stage "stitch") when the cut boundary does not visit
//!        every region boundary vertex once, in order, when shrink is not in
//!        (0, 1), or when a ring triangle would fold (the boundary is not
//!        star-shaped about the site).
ScaleMesh stitch(const ScaleMesh& cut, const FlatRegion& region, const Similarity2& fit,
                 const StitchParams& params = {});

}  // namespace scales
