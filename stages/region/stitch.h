#pragma once
//! Stitching the cut proxy to the region's boundary (paper 4.1, Fig. 9 bottom
//! right): the cut proxy's boundary moves a little inward and a ring of
//! triangles joins it to the region's boundary vertices, so that the scale's
//! outer boundary is exactly the region's loop, with no vertex added.
//!
//! Against the paper's text. The paper scales "the cut proxy model to be
//! slightly smaller" and then connects each region boundary vertex to its own
//! copy. A uniform scaling about the site folds the ring wherever the boundary
//! is not star-shaped about the site, and restricted-Voronoi boundaries (a
//! zig-zag through a refined mesh) often are not: 15-20 % of the regions of a
//! run. Here only the cut's boundary (ring 2) and a thin band of cut
//! vertices next to it move: an inward offset of the region polygon, mitred at the region
//! vertices (each region vertex's copy moves along the inward angle bisector)
//! and linear along each region edge (the edge splits between two region
//! vertices stay on the segment joining their copies). The offset distance is
//! the paper's shrink read as a width, (1 - shrink) times the mean distance of
//! the boundary from the site, capped by a fraction of the local feature size,
//! so that it holds for every simple polygon. The strip between ring 1 and
//! ring 2 is then triangulated as in the paper.
//!
//! Wide strip first. Capping the inset by the cut's own triangles bounds it
//! by the slivers the cut leaves where the boundary crosses proxy edges next
//! to proxy vertices (down to 1e-7 R), and a strip that thin makes faces
//! intersect near the welded boundary after deform and subdivision. So ring 2
//! first goes to the full (1 - shrink) R inset, capped only by the polygon
//! (the cot cap below), the splits at their fraction of the region edge, and
//! the cut vertices within band_rings edges or band_width insets of the
//! boundary are relaxed with it (uniform Laplacian of displacement or
//! position, Gauss-Seidel); every moved cut face and ring face is checked
//! exactly and, where one folds, the inset is halved at the region vertices
//! involved only (up to 10 rounds). The feature-capped inset described next
//! is the fallback when that does not settle (a safety net).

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
};

//! Returns a mesh whose first n = region.boundary.size() points are ring 1,
//! the region boundary vertices at (fit.apply(uv), 0) in loop order, followed
//! by the cut points (cut vertex v becomes n + v): interior ones unchanged,
//! boundary ones (ring 2) moved inward in xy (z kept).
//!
//! Ring 2: with b_i the region vertices, theta_i the interior angle at b_i
//! and delta_i > 0 the offset there, the copy of b_i goes to the mitre point
//! b_i + delta_i / sin(theta_i / 2) along the inward bisector, and each cut
//! vertex between b_i and b_{i+1} to the point of the segment joining the two
//! copies that has its abscissa along b_i b_{i+1}. delta_i is the smallest of
//! (1 - shrink) R; f h sin(theta_i / 2) for the copy's feature size h;
//! f h over the cut vertices of the two edges at b_i; and, for each of those
//! edges with cot(theta) summed over its two ends positive, half its length
//! over that sum (f = feature_fraction). Then every cut vertex moves by at
//! most f of its feature size, both region vertices of an edge lie strictly
//! on the outer side of the inner chain, and every ring triangle is positive
//! whatever the split; the boundary triangles of the cut are checked too.
//!
//! Between two consecutive region vertices i and i + 1 the strip to their
//! copies is triangulated with the cut-boundary vertices in between (edge
//! splits) fanned to the closer of the two (another split if that would fold);
//! every ring triangle and every cut triangle at ring 2 is checked CCW with
//! exact orientation, and the inset is halved (up to 12 times) if any is not.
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
