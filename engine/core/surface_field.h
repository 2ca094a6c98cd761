#pragma once
//! The per-vertex direction field of paper 3.2 (second level, on the surface
//! triangulation) and its sampling at a surface point. A plain type in engine/
//! so that every stage that needs o_x from the field (the CVT of 3.3, the
//! pipeline) can read it without depending on the stage that computes it.

#include "engine/core/mesh.h"
#include "engine/mesh/surface_query.h"

#include <vector>

namespace scales {

//! A unit tangent direction per surface vertex; the zero vector at vertices
//! that take no part (outside the growth region).
struct SurfaceField {
  std::vector<Vec3d> directions;   //!< per vertex of the surface it was computed on
  int iterations = 0;              //!< smoothing steps taken
  bool converged = false;          //!< max change per step fell below the tolerance
  double energy_before = 0;        //!< Dirichlet energy sum_e w_e |d_i - d_j|^2 of the initial field
  double energy_after = 0;         //!< the same after smoothing
};

//! The field at a surface point: the barycentric blend of its face's corner
//! directions, projected into the tangent plane of `normal` and normalised.
//! When the corners disagree so strongly that the blend nearly cancels (its
//! length below 1/4 of the blended lengths), or corners are missing, the
//! largest-weight corner with a direction is used instead.
//! \pre `at.face` is a face of `surface`; field.directions has one entry per vertex.
//! \return a unit tangent vector, or the zero vector when no corner of the face
//! has a direction (the point lies outside the field).
Vec3d sample_field(const TriMesh& surface, const SurfaceField& field, const SurfacePoint& at,
                   const Vec3d& normal);

}  // namespace scales
