#pragma once
//! Padding a proxy's flat skirt (paper 4.1): the fit scales each region until
//! it encloses the raised part, so an elongated region (alpha > 0, Figs. 5-6)
//! reaches far out on the skirt. A proxy modelled with a skirt only a little
//! wider than its raised part would make the cut fall off it. Before the
//! region phase each proxy's skirt is extended, once, by a graded ring of flat
//! triangles at z = 0 out to the radius that the run's most demanding region
//! needs.

#include "engine/core/scale_types.h"

namespace scales {

//! A bound on how far from the proxy's safety centroid a region's fitted
//! boundary can reach, in units of the safety hull's radius r (its largest
//! distance from the centroid): with a the fit's anchor (the boundary's area
//! centroid, or the site when that is outside), d the distance from a to the
//! boundary and D the boundary's diameter, a placement that encloses the hull
//! has scale at most r / d and lies within that scale times D of any hull
//! point, so the bound is D / d (1.15 D / d with the fit's margin and growth
//! steps). Returns infinity for a degenerate boundary (not counter-clockwise,
//! or enclosing neither its centroid nor the site).
//! \pre boundary_uv is the region boundary in scale space, CCW.
double fit_reach_bound(const std::vector<Vec2d>& boundary_uv);

//! The region's boundary projected onto its site's tangent plane
//! (x = (v - p).o_x, y = (v - p).o_y, as flatten does), before flatten runs.
std::vector<Vec2d> projected_boundary(const TriMesh& surface, const Region& region);

//! fit_reach_bound of the region's projected boundary; infinite when the
//! projection folds (some face turns over) or is degenerate, since flatten
//! then parameterises the region otherwise and the bound says nothing.
double fit_reach_bound(const TriMesh& surface, const Region& region);

//! The radius of the largest disk about the safety centroid inside the
//! proxy's footprint (0 when the centroid is not inside it).
double footprint_clearance(const PreparedProxy& proxy);

//! The safety hull's radius about the safety centroid (r above).
double safety_hull_radius(const PreparedProxy& proxy);

struct PadResult {
  bool padded = false;      //!< false: the skirt already held the needed disk
  double needed = 0;        //!< radius about the safety centroid the footprint must hold
  double radius = 0;        //!< the padded footprint's outer radius (0 when not padded)
  int added_triangles = 0;  //!< flat triangles added (including the splits of boundary triangles)
  int added_points = 0;
};

//! Extends the proxy's skirt so that its footprint holds the disk of radius
//! `needed` about the safety centroid: the region between the proxy's outer
//! boundary and a circle is meshed at z = 0 by CGAL's constrained Delaunay
//! refinement (smallest angle about 20.7 degrees), with edges as long as the
//! proxy's boundary edges next to it, growing outward. The proxy's boundary
//! vertices are kept (where the refinement splits a boundary edge, the proxy
//! triangle on it is split too, so the mesh stays conforming); new points get
//! the proxy's UVs extended by the affine map that best fits its boundary
//! corners, the boundary vertices keep their own. Pad faces are safe.
//! Nothing changes when the footprint already holds the disk.
//! \pre proxy comes from prepare_proxy.
//! \throw InvalidInput naming the proxy when its outline is not a simple polygon around the safety centroid.
PadResult pad_proxy(PreparedProxy& proxy, double needed);

}  // namespace scales
