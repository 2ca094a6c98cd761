#pragma once
//! Stitching the cut proxy to the region's boundary (paper section 4.1,
//! Fig. 9 bottom right): the cut's boundary (ring 2) moves inward and a ring
//! of triangles joins it to the region's boundary vertices (ring 1), so that
//! the scale's outer boundary is exactly the region's loop, with no vertex
//! added. Where the paper scales the cut about the site (which folds the ring
//! where the boundary is not star-shaped about it), ring 2 here is an inward
//! offset of the region polygon, and the cut vertices next to it follow.

#include "engine/core/scale_types.h"

namespace scales {

struct StitchParams {
  //! The paper's shrink factor, in (0, 1): ring 2 lies (1 - shrink) R inside
  //! the region boundary where there is room, R the boundary's mean distance
  //! from the scale-site (config proxies.stitch_shrink).
  double shrink = 0.97;
  //! In (0, 0.5): how far ring 2 may move, as a fraction of the local feature
  //! size of each cut-boundary vertex (its smallest height over the cut
  //! triangles around it, which also bounds its distance to the rest of the
  //! boundary).
  double feature_fraction = 0.25;
  //! >= 0: the cut vertices within this many edges of the cut boundary are
  //! relaxed (uniform Laplacian in xy) after ring 2 moves to the full inset,
  //! so that boundary slivers do not bound the strip's width.
  int band_rings = 3;
  //! >= 0: and those closer to the boundary than band_width times the inset
  //! (1 - shrink) R, so that a fine proxy's band is wider than the inset.
  double band_width = 3;
  //! >= 0: Gauss-Seidel sweeps of that relaxation.
  int band_sweeps = 5;
  //! In [0, 60): after the strip is triangulated, the vertices of every
  //! strip or moved face whose smallest angle (on the surface) is below this bound
  //! move, where they may, when that raises the smallest angle around them
  //! (see stitch()); 0 leaves the strip as triangulated.
  double smooth_below_degrees = 15;
  //! >= 0: passes of that smoothing over the faces below the bound.
  int smooth_sweeps = 4;
};

//! Returns a mesh whose first n = region.boundary.size() points are ring 1,
//! the region boundary vertices at (fit.apply(uv), 0) in loop order, followed
//! by the cut points (cut vertex v becomes n + v): ring 2 (the cut boundary)
//! and the band of cut vertices next to it (band_rings, band_width) moved
//! inward in xy (z kept), the others unchanged.
//!
//! Ring 2: with b_i the region vertices, theta_i the interior angle at b_i
//! and delta_i > 0 the offset there, the copy of b_i goes to the mitre point
//! b_i + delta_i / sin(theta_i / 2) along the inward bisector, and each cut
//! vertex between b_i and b_{i+1} onto the segment joining the two copies, at
//! its fraction of the region edge. delta_i is (1 - shrink) R, capped by half
//! the length of each edge at b_i over cot(theta / 2) summed over its two
//! ends where that sum is positive, and halved locally where a moved face or
//! the strip folds: at the end of the region edge nearer the fold, or both
//! ends when the fold lies in the edge's middle fifth. (A band vertex of a
//! folding face is first held at its cut position, up to 4 times, since a
//! fold next to a vertex the band does not move is the band's doing, not
//! the strip's.) Should that not settle, the band stays in place, delta_i
//! is also capped by f h sin(theta_i / 2) for the copy's feature size h and
//! by f h over the cut vertices of the two edges at b_i (f =
//! feature_fraction), the cut vertices keep their abscissa along the edge,
//! and the whole inset is halved (up to 12 times) until nothing folds.
//!
//! Between two consecutive region vertices i and i + 1 the strip to their
//! copies is triangulated with the cut-boundary vertices in between (edge
//! splits) fanned to b_i up to a split entry and to b_{i+1} after it, the
//! ring-1 edge joined to the split entry: of the splits that leave every
//! face CCW, the one whose smallest angle is the largest (the paper fans
//! each to the closer of the two, which leaves slivers where ring 2 is dense
//! or the region edge long).
//!
//! The angles are measured on the surface, where the deform puts the faces:
//! ring 1 at its region vertices, every other point at the image of its xy
//! through the flattened triangles (ring 2's exact place; the band's shell
//! base passes close by). The projection squashes the triangles where the
//! surface turns away from the site's tangent plane, and a face well shaped
//! in xy is a sliver there. Folds are still decided in xy.
//!
//! Last, the strip's faces and the moved cut faces whose smallest angle is
//! below smooth_below_degrees are smoothed: each of their vertices that may
//! move (ring 2 and the band; never ring 1, the raised part beyond the band
//! or a point under an overhang) moves in xy, z kept, towards the mean of its
//! neighbours or the apex of the equilateral triangle on its worst face's
//! opposite edge, when that keeps its faces CCW (exact) and raises the sine
//! of their smallest angle by 5 %. A strip narrowed to
//! a sliver's width next to a tight spot gets its width back, a ring face on
//! a long region edge gets a little more of it, and a band vertex that the
//! relaxation pressed against its neighbour's edge moves off it.
//! The cut faces come first, as they are (vertices shifted by n), then the
//! n + m ring faces (m = cut.boundary.size()); every ring face, and every cut
//! face that was CCW and has a moved vertex, is CCW (exact orientation).
//! `boundary` = 0..n-1, `boundary_region_index[i]` = i, `ring2` = the moved
//! cut boundary; ring faces have source_face -1 and, when the cut has UVs,
//! the UVs of the cut-boundary corners they join.
//! \pre cut comes from cut(proxy, region, fit, ...).
//! \throw RegionError (stage "stitch") when the cut boundary does not visit
//!        every region boundary vertex once, in order, when shrink is not in
//!        (0, 1) or feature_fraction not in (0, 0.5), when two consecutive
//!        region vertices coincide or the boundary turns back on itself, when
//!        a cut-boundary vertex is on no counter-clockwise cut triangle or
//!        one there has no area, or when the ring still folds at the
//!        smallest inset.
ScaleMesh stitch(const ScaleMesh& cut, const FlatRegion& region, const Similarity2& fit,
                 const StitchParams& params = {});

}  // namespace scales
