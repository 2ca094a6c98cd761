#pragma once
//! Flattening of one region to scale space (paper 4): the projection
//! x = (v - p).o_x, y = (v - p).o_y, with a local parameterization (a few
//! rounds of ARAP [LZX*08] from its conformal start, LSCM; then LSCM alone,
//! then a fixed-border mean-value map) when the projection folds.

#include "engine/core/mesh.h"
#include "engine/core/scale_types.h"
#include "engine/core/squamation.h"

namespace scales {

struct FlattenParams {
  //! A triangle folds when its uv signed area is at most this fraction of
  //! the square of the region's uv bounding-box diagonal.
  double fold_area_epsilon = 1e-10;
  //! In [0, 1): the projection also gives way to the parameterization when
  //! it squashes a triangle to less than this fraction of its area (its
  //! normal more than acos(fraction) from o_z, where the surface turns away
  //! from the site's tangent plane). The stitch measures its strip on the
  //! surface, but a strip that thin in scale space leaves it no room: the
  //! projection's slivers become the output's. 0: only folds count.
  double squash_area_fraction = 0.1;
  //! Local/global rounds of the fallback's ARAP from LSCM's map; 0: LSCM
  //! first. Where the projection folds, the region wraps round a limb or
  //! a fold, and a conformal map's scale there varies by an order of
  //! magnitude: a strip narrow in scale space is then wide and folded in 3D,
  //! and the shell bends thin scales through themselves. A few rounds even
  //! the scale out; many leave more scales intersecting themselves, not
  //! fewer (measured on the armadillo), and cost more.
  int arap_iterations = 3;
  //! Testing only: skip the projection and go straight to the fallback.
  bool force_fallback = false;
};

//! Maps `region` of `surface` to scale space. Local vertex ids follow the
//! sorted global ids; triangles keep the surface's orientation (made CCW in
//! uv). When the projection folds (a triangle with signed area <= epsilon, or
//! a self-crossing boundary) or squashes a triangle (squash_area_fraction)
//! the region is parameterized instead and the
//! result rotated, scaled and translated onto the projection in the least
//! squares sense, so that x still points along o_x (used_fallback is set).
//! \pre region.faces are valid faces of surface; region.boundary is the
//!      region's boundary loop, CCW seen from outside (along the faces' order).
//! \throw RegionError (stage "flatten") when the region is not a disk bounded
//!        by region.boundary, or when every flattening folds.
FlatRegion flatten(const TriMesh& surface, const Region& region, const FlattenParams& params = {});

//! flatten() in `frame` instead of the site's frame: the projection is
//! x = (v - p).frame.ox, y = (v - p).frame.oy and FlatRegion::frame is
//! `frame`. The seeded variation turns the site's frame about o_z with it, so
//! that every later step sees the turned scale space.
//! \pre frame is orthonormal, right-handed, with frame.oz the site's normal.
FlatRegion flatten(const TriMesh& surface, const Region& region, const Frame& frame, const FlattenParams& params = {});

//! True when the uv map of `flat` has no triangle with signed area <= epsilon
//! (relative, as in FlattenParams) and its boundary polygon is simple.
bool is_embedding(const FlatRegion& flat, double fold_area_epsilon = 1e-10);

}  // namespace scales
