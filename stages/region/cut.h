#pragma once
//! Cutting the proxy to a fitted region boundary (paper 4.1, Fig. 9 top right
//! and bottom left): each boundary vertex stellates the proxy triangle it lands
//! in, proxy edges are split where boundary edges cross them, and everything
//! outside the boundary is discarded.

#include "engine/core/scale_types.h"

namespace scales {

struct CutParams {
  //! Snapping distance, as a fraction of the proxy's xy bounding-box diagonal:
  //! a boundary vertex or an edge crossing this close to a proxy vertex reuses
  //! that vertex, and a boundary vertex this close to a proxy edge lands on the
  //! edge, so that the cut makes no sliver. With 0, points stay where exact
  //! predicates and double constructions put them, except that a crossing so
  //! close to a proxy vertex that splitting there would not leave positive
  //! triangles (exactly tested) reuses that vertex.
  double snap = 1e-9;
};

//! Cuts `proxy` to the polygon B = fit.apply(region.uv[region.boundary[i]]).
//! Boundary vertices are located among the proxy's cuttable faces (safe and
//! CCW in xy) with exact orientation predicates; B becomes a chain of mesh
//! edges and the part on its left (its inside) is kept, found by flooding the
//! proxy's adjacency, so that a raised part that is not a height field is kept
//! whole. Kept points have the proxy's z (interpolated on split faces) and the
//! triangles their source face and, when the proxy has UVs, interpolated UVs.
//! `boundary` is the cut loop, CCW; `boundary_region_index` names the region
//! boundary vertex each entry is (-1 for a vertex an edge crossing made or a
//! proxy vertex B passes through).
//! \pre region.boundary is a simple CCW polygon in uv; proxy triangles are CCW
//!      seen from +z where they are safe.
//! \throw RegionError (stage "cut") when B has fewer than 3 vertices or is not
//!        CCW, a boundary vertex is not on a safe face of the proxy, B crosses
//!        the raised part or leaves the proxy, B touches itself, or the raised
//!        part is not inside B.
ScaleMesh cut(const PreparedProxy& proxy, const FlatRegion& region, const Similarity2& fit,
              const CutParams& params = {});

}  // namespace scales
