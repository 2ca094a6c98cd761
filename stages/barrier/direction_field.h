#pragma once
//! The surface vector field of paper 3.2, in two levels: cotan-weighted
//! Laplacian smoothing of the site directions on the Delaunay graph of the
//! sites, then on the surface triangulation starting from the sites' values.
//! Each step is reprojected into the tangent plane and renormalised; the
//! lateral line's directions are held fixed.

#include "engine/core/squamation.h"
#include "engine/core/surface_field.h"
#include "engine/mesh/surface_query.h"

#include <vector>

namespace scales {

struct FieldParams {
  int iterations = 500;      //!< step limit (config field.site_iterations / surface_iterations)
  double tolerance = 1e-6;   //!< converged when no direction turns more than this (radians) in a step
  //! Levenberg-Marquardt damping of the Newton step, relative to the diagonal:
  //! keeps the step defined on parts with no held node (where turning the
  //! whole field costs nothing).
  double damping = 1e-6;
  //! Second level only. Its first steps are damped more (initial_damping,
  //! divided by 4 per accepted step down to `damping`): the piecewise-constant
  //! start has jumps at every region boundary, and a damped step is a well-
  //! conditioned, local smoothing that CG solves in a few iterations.
  double initial_damping = 0.1;
  //! Second level only: conjugate-gradient iterations per step at most, and
  //! the relative residual at which a step's linear solve stops (an inexact
  //! Newton step: still a descent direction, checked by the energy). With the
  //! two-level preconditioner, 5 iterations take the fish as few steps as 40.
  int cg_iterations = 5;
  //! Second level only: the coarse correction of the preconditioner (false:
  //! Jacobi alone, whose steps grow with the mesh; for comparison).
  bool coarse_correction = true;
  double cg_tolerance = 1e-3;
  //! Second level only: also converged when a step lowers the energy by less
  //! than this fraction of it. The surface problem has ~50x the unknowns of
  //! the first and a condition number ~(diameter in edges)^2, so driving every
  //! rotation below `tolerance` costs ~10x the steps for ~1 % less energy.
  double energy_tolerance = 1e-3;
  //! Cotan weights below `min_weight` times the mean positive weight are raised
  //! to it: negative weights (obtuse triangles) make the averaging step
  //! non-convex, so it can overshoot and oscillate instead of smoothing.
  double min_weight = 1e-2;
  //! First level only: a site graph with more unknowns than this is first
  //! solved on a coarser graph (its sites aggregated, each with its
  //! neighbours), recursively, and starts from that solution (see
  //! smooth_site_directions). 0: never.
  int coarsest_sites = 250;
};

struct FieldResult {
  int iterations = 0;        //!< steps on the graph itself (the finest level)
  bool converged = false;
  int coarse_levels = 0;     //!< first level: the coarser graphs solved first
  int coarse_iterations = 0; //!< their steps, all levels together
  double energy_before = 0;  //!< sum over edges w_ij |o_i - o_j|^2, initial directions
  double energy_after = 0;   //!< the same after smoothing
  int fallback_edges = 0;    //!< graph edges with no triangle (uniform weight: the mean weight)
};

//! Level 1: smooths the sites' o_x on their Delaunay graph to the limit of
//! paper 3.2's iteration (every free site takes the cotan-weighted mean of its
//! neighbours' directions, reprojected into the tangent plane of o_z and
//! renormalised; lateral sites held fixed). That limit is a critical point of
//! the Dirichlet energy over unit tangent fields; it is reached by Newton steps
//! on the sites' rotation angles (sparse Cholesky, Levenberg-Marquardt damping
//! where the Hessian is not positive definite, energy-decreasing line search) instead of Jacobi
//! steps, which need thousands of steps on the fish's ~3,300 sites. Stops when
//! the largest rotation of a step is below the tolerance or at the step
//! limit, then sets o_y = o_z x o_x. A site with no neighbours keeps its
//! direction. The result does not depend on the thread count.
//! A graph of more than params.coarsest_sites unknowns is solved coarse to
//! fine: its sites are aggregated (each aggregate a site and its neighbours,
//! ~7 sites), the aggregates' graph sums the weights between them (the
//! Dirichlet energy of a field constant on each aggregate), and its solution,
//! projected into each site's tangent plane, is where the Newton steps start.
//! The paper's two levels for the same reason one level down: Newton steps
//! from the spawned directions spend most of their steps (178 on 104k sites)
//! letting distant singularities meet, which the coarse graph does cheaply.
//! Cotan weights [PP93] come from the site positions of the triangles; edges
//! of no triangle get the mean weight.
//! \pre site ids in graph are in [0, sites.size()); o_z are unit normals.
//! \throw InvalidInput naming the triangle or edge when an id is out of range.
FieldResult smooth_site_directions(std::vector<Site>& sites, const SiteGraph& graph,
                                   const FieldParams& params);

//! Level 2: the field on the surface vertices. Each vertex v with
//! vertex_site[v] >= 0 starts from its site's o_x projected into its tangent
//! plane (vertex_normals[v]: the surface's unit angle-weighted normals, as
//! SurfaceQuery::vertex_normals gives them; +z where one is zero, a vertex
//! without a face of any area); vertices with -1 (outside the growth
//! region) take no part and get the zero vector. The same constrained cotan
//! smoothing as level 1 on the surface edges between taking-part vertices,
//! by damped Newton steps whose linear systems are solved by conjugate
//! gradients, preconditioned by Jacobi plus a coarse correction on the
//! sites' Voronoi regions (the paper's "similar to a multi-grid method": the
//! steps do not grow with the mesh); parallel, deterministic reductions: the
//! same result for any thread count. Converged by the rotation tolerance or
//! by `energy_tolerance`. `held_vertices` are fixed: at held_directions[i]
//! projected into their tangent plane when given (one per held vertex), else
//! at their initial direction.
//! \pre vertex_site and vertex_normals have one entry per vertex of
//! `surface`, vertex_site's values < sites.size().
//! \throw InvalidInput when the sizes disagree or a held vertex is out of range.
SurfaceField smooth_surface_field(const TriMesh& surface, const std::vector<Vec3d>& vertex_normals,
                                  const std::vector<int>& vertex_site, const std::vector<Site>& sites,
                                  const std::vector<int>& held_vertices, const FieldParams& params,
                                  const std::vector<Vec3d>& held_directions = {});

}  // namespace scales
