#pragma once
//! Merging a stitched scale onto its region of the surface (paper 4.2): the
//! best similarity from the flattened region to the surface, then a Laplacian
//! deformation with implicit optimisation [SCOL*04] whose hard constraints are
//! the outer two rings of the scale.

#include "engine/core/scale_types.h"

namespace scales {

struct DeformParams {
  //! Rounds of the implicit optimisation: the Laplacian coordinates are
  //! rotated by the per-vertex rotation (normal to normal) estimated from the
  //! previous solve and re-solved with the same factorisation. 0 (default):
  //! plain Laplacian editing of the similarity-mapped scale (the paper's
  //! similarity keeps its rotations small). A round does not pay: the uniform
  //! Laplacian coordinates of the proxy's irregular skirt are mostly
  //! tangential, and where ring 2 is pinned through the foot of the raised
  //! part the first solve tilts the faces there, so the rotated coordinates
  //! push the skirt out of the surface by about |delta| sin(tilt), into the
  //! ring strips of its own and the neighbouring scales. With one round the
  //! assembled sphere of configs/example_sphere.yaml has 31 self-intersecting
  //! face pairs (gamma 0.15 to 0.3: 40 to 69), the built-in cylinder (gamma
  //! 0.25) 24 and the torus (0.3) 230; with none, 0 on all of them. It gains
  //! 1 % of height there and costs a second solve.
  int rotation_rounds = 0;
  //! membrane (default): L_ff x_f = delta_f - L_fc x_c on the free vertices.
  //! Its correction to the mapped scale is discrete-harmonic, so it obeys the
  //! maximum principle: where ring 2 is cut through the foot of the raised
  //! part (z up to the safety height) and pinned to the surface, the mismatch
  //! spreads without overshoot and no skirt face flips. On a curved region the
  //! skirt's interior stays nearly flat (a cap of 0.4 rad: the scale stands
  //! 27 % lower than its height).
  //! least_squares: SCOL*04's min over all vertices of |L x - delta|^2, i.e.
  //! L^T L on the free vertices, a bi-Laplacian that carries the surface's
  //! curvature across the two rings (with two rotation rounds the height on
  //! that cap is within 2 %) but overshoots a ring-2 mismatch (faces flip on
  //! the built-in plate and four_prong), and costs about 3 times more.
  enum class Energy { membrane, least_squares };
  Energy energy = Energy::membrane;
  //! Factor on the stitched scale's height (its proxy z) before the mapping:
  //! 1 keeps the proxy's proportions. The resolution of intersections between
  //! scales (graph/resolve_intersections.h) lowers a scale that intersects its
  //! neighbours by re-synthesising it with a smaller factor; the two fixed
  //! rings do not move, so the topology and the welds stay the same.
  double height_scale = 1.0;
  //! true: every flat skirt point (proxy z = 0, not under an overhang) is
  //! held on the surface at its image through the flattened region, like
  //! ring 2, and only the raised part is solved. The skirt then cannot fold
  //! where the surface bends strongly within the region (a region whose
  //! projection folds); the resolution of intersections uses it for the
  //! scales that still intersect themselves after lowering.
  bool pin_skirt = false;
};

//! Deforms `stitched` (proxy coordinates, from stitch) onto the surface region
//! `region` was flattened from.
//!
//! The stitched mesh is first mapped back to scale space (xy by fit.invert, z
//! divided by fit.scale, so the scale keeps its proportions relative to the
//! region) and through the Umeyama similarity of (uv, 0) onto the region's
//! positions. Then the uniform (graph) Laplacian L = D - A of the stitched mesh
//! is solved (see DeformParams::energy) with ring 1 (the first region.boundary.size() points) fixed at the
//! region's surface vertices and ring 2 (stitched.ring2) fixed at their
//! barycentric images in the flattened triangles. Uniform weights keep L
//! symmetric positive definite on the free vertices whatever slivers the cut
//! leaves (cotan weights turn negative on obtuse triangles); with the
//! Laplacian coordinates taken from the mapped mesh itself they reproduce it
//! exactly where the constraints agree. One SimplicialLDLT factorisation, the
//! three coordinates as right-hand sides, reused by every rotation round.
//!
//! Ring-1 points equal the surface positions bit for bit and carry their
//! global ids; every other point has global_id -1. Triangles keep the stitched
//! order, which is oriented like the surface.
//! \pre stitched's first region.boundary.size() points are the region's
//!      boundary vertices in loop order; ring2 lists distinct other points.
//! \throw RegionError (stage "deform") on an inconsistent stitched mesh, a
//!        degenerate region, a failed factorisation or non-finite results.
ScalePatch deform(const ScaleMesh& stitched, const FlatRegion& region, const Similarity2& fit,
                  const PreparedProxy& proxy, const DeformParams& params = {});

//! The surface point of scale-space point `uv`: barycentric interpolation of
//! region.positions in the flattened triangle containing it (the nearest
//! triangle when it lies in none). Linear in the triangle count: for tests;
//! deform uses a grid.
Vec3d map_to_surface(const FlatRegion& region, const Vec2d& uv);

}  // namespace scales
