#pragma once
//! Cutting the proxy to a fitted region boundary (paper 4.1, Fig. 9 top right
//! and bottom left): each boundary vertex stellates the proxy triangle it lands
//! in, proxy edges are split where boundary edges cross them, and everything
//! outside the boundary is discarded; then the skirt along the boundary is
//! re-meshed so that no sliver is left where the boundary passed close to a
//! proxy vertex or edge.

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
  //! > 0: after the walk, the band of the skirt along B is re-meshed in the
  //! xy-plane with this angle bound (see cut()); 0 keeps the walk's triangles.
  double band_angle_degrees = 20;
  //! The stitch's inset, 1 - StitchParams::shrink: its strip is this times R
  //! wide (R the mean distance of B from the site), and the band's sizes
  //! follow it, in strip widths: B's edges longer than 1.5 are split at their
  //! middle (the stitch's ring faces are then at their best, stitch.h), the
  //! refinement splits no piece of B shorter than 3, and proxy vertices and
  //! Steiner points keep 1.5 from B (the stitch moves B inward by one).
  double strip_inset = 0.03;
};

//! Cuts `proxy` to the polygon B = fit.apply(region.uv[region.boundary[i]]).
//! Boundary vertices are located among the proxy's cuttable faces (safe and
//! CCW in xy) with exact orientation predicates; B becomes a chain of mesh
//! edges and the part on its left (its inside) is kept, found by flooding the
//! proxy's adjacency, so that a raised part that is not a height field is kept
//! whole. Then (band_angle_degrees > 0) the band of the skirt along B is
//! re-meshed in the xy-plane, where the walk's crossings next to proxy
//! vertices and edges leave slivers: the crossings and the proxy vertices
//! closer than 1.5 strip widths to B go, B's long edges are split at their
//! middle, the band is flipped to the constrained Delaunay triangulation and
//! refined (off-centres) until no angle is below the bound where that can be
//! done without a point on an edge shared with a face that stays, on a piece
//! of B shorter than 1.5 strip widths or within 1.5 strip widths of B. The
//! faces that may not be cut (the raised part) and the region vertices stay
//! exactly as they are; every face stays CCW (exact predicates) and the area
//! is B's. Kept points have the proxy's z (interpolated on the faces they are
//! made on) and the triangles their source face (the proxy face they were
//! made from) and, when the proxy has UVs, UVs interpolated in the source
//! face (in xy). `boundary` is the cut loop, CCW, from region vertex 0;
//! `boundary_region_index` names the region boundary vertex each entry is
//! (-1 for a split of B, or without the band's re-meshing a vertex an edge
//! crossing made or a proxy vertex B passes through). Triangles come in the
//! order of their source faces, points in order of first use.
//! \pre region.boundary is a simple CCW polygon in uv; proxy triangles are CCW
//!      seen from +z where they are safe.
//! \throw RegionError (stage "cut") when B has fewer than 3 vertices or is not
//!        CCW, a boundary vertex is not on a safe face of the proxy, B crosses
//!        the raised part or leaves the proxy, B touches itself, or the raised
//!        part is not inside B.
ScaleMesh cut(const PreparedProxy& proxy, const FlatRegion& region, const Similarity2& fit,
              const CutParams& params = {});

}  // namespace scales
