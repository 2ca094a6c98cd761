#pragma once
//! The surface vector field of paper 3.2, in two levels: cotan-weighted
//! Laplacian smoothing of the site directions on the Delaunay graph of the
//! sites, then on the surface triangulation starting from the sites' values.
//! Each step is reprojected into the tangent plane and renormalised; the
//! lateral line's directions are held fixed.

#include "engine/squamation.h"
#include "engine/surface_field.h"
#include "engine/surface_query.h"

#include <vector>

namespace scales {

struct FieldParams {
  int iterations = 500;      //!< step limit (config field.site_iterations / surface_iterations)
  double tolerance = 1e-6;   //!< converged when no direction turns more than this (radians) in a step
  //! Levenberg-Marquardt damping of the Gauss-Newton step, relative to the
  //! diagonal: keeps the step defined on parts with no held node (where
  //! rotating the whole field costs nothing) and short near singularities.
  double damping = 1e-6;
  //! Second level only: conjugate-gradient iterations per step at most, and
  //! the relative residual at which a step's linear solve stops.
  int cg_iterations = 50;
  double initial_damping = 0.1;
  double energy_tolerance = 1e-3;
  double cg_tolerance = 1e-3;
  //! Cotan weights below `min_weight` times the mean positive weight are raised
  //! to it: negative weights (obtuse triangles) make the averaging step
  //! non-convex, so it can overshoot and oscillate instead of smoothing.
  double min_weight = 1e-2;
};

struct FieldResult {
  int iterations = 0;
  bool converged = false;
  double energy_before = 0;  //!< sum over edges w_ij |o_i - o_j|^2, initial directions
  double energy_after = 0;   //!< the same after smoothing
  int fallback_edges = 0;    //!< graph edges with no triangle (uniform weight: the mean weight)
};

//! Level 1: smooths the sites' o_x on their Delaunay graph. Each iteration is
//! a Jacobi step (every site takes the cotan-weighted mean of its neighbours'
//! previous directions, in parallel, so the result does not depend on the
//! thread count), then reprojection into the tangent plane of o_z and
//! renormalisation; lateral sites are held fixed. Stops when the largest
//! change of a direction is below the tolerance or at the iteration limit,
//! then sets o_y = o_z x o_x. A site with no neighbours keeps its direction.
//! Cotan weights [PP93] come from the site positions of the triangles; edges
//! of no triangle get the mean weight.
//! \pre site ids in graph are in [0, sites.size()); o_z are unit normals.
//! \throw InvalidInput naming the triangle or edge when an id is out of range.
FieldResult smooth_site_directions(std::vector<Site>& sites, const SiteGraph& graph,
                                   const FieldParams& params);

//! Level 2: the field on the surface vertices. Each vertex v with
//! vertex_site[v] >= 0 starts from its site's o_x projected into its tangent
//! plane (angle-weighted vertex normal); vertices with -1 (outside the growth
//! region) take no part and get the zero vector. Cotan-weighted Jacobi
//! smoothing on the surface edges between taking-part vertices, reprojected
//! and renormalised each step. `held_vertices` are fixed: at
//! held_directions[i] projected into their tangent plane when given (one per
//! held vertex), else at their initial direction.
//! \pre vertex_site has one entry per vertex of `surface`, values < sites.size().
//! \throw InvalidInput when the sizes disagree or a held vertex is out of range.
SurfaceField smooth_surface_field(const TriMesh& surface, const std::vector<int>& vertex_site,
                                  const std::vector<Site>& sites,
                                  const std::vector<int>& held_vertices, const FieldParams& params,
                                  const std::vector<Vec3d>& held_directions = {});

}  // namespace scales
