#pragma once
//! The anisotropic centroidal Voronoi tessellation of paper 3.3: Lloyd's
//! algorithm on the discrete restricted Voronoi diagram (the nearest-site
//! colouring of engine/mesh/site_coloring).
//!
//! Measure. The growth region's area is lumped to its vertices (a third of
//! each growth face's area to each corner), so a region's mass and centroid
//! are sums over the vertices of its colour. With this measure both Lloyd
//! steps lower the energy E = sum_v m_v d(x_v, site(v))^2 at alpha = 0: the
//! recolouring takes each vertex's nearest site, and the centroid c minimises
//! a region's energy over R^3, while its closest surface point q is no farther
//! from c than the old (surface) site, so E(q) = E(c) + M|c - q|^2 does not
//! exceed E(old). At alpha > 0 the new frame (o_y from the field at the new
//! point) can raise a region's energy; such a move is rejected (the site stays)
//! so that the energy never rises. Lateral sites never move.

#include "engine/core/mesh.h"
#include "engine/core/squamation.h"
#include "engine/mesh/surface_query.h"

#include <functional>
#include <vector>

namespace scales {

struct CvtParams {
  int max_iterations = 30;   //!< Lloyd steps at most (config cvt.iterations)
  //! Stop when |E_k - E_k-1| / E_k or |E_k - E_k-2| / E_k falls below this
  //! (config cvt.tolerance); the second ends a two-step cycle (see cvt.cpp).
  double tolerance = 1e-4;
  double alpha = 0;          //!< anisotropy: half-length of the site segments (config alpha)
  //! The sizing field (paper section 6), per vertex of the surface, or null
  //! (uniform). With it the CVT is weighted: each vertex's mass is multiplied
  //! by the density rho = f^-4, so that cells grade like f (a 2D CVT's cell
  //! diameter goes as rho^(-1/4)); a moved site's size becomes f at its new
  //! point, which scales its segment (alpha * size). The energy and the
  //! rejection of raising moves use the weighted masses, so the energy still
  //! never rises.
  const std::vector<double>* factor = nullptr;
};

struct CvtResult {
  std::vector<double> energy;   //!< energy[0]: initial sites; energy[k]: after step k
  int iterations = 0;           //!< Lloyd steps taken
  bool converged = false;       //!< stopped by the tolerance rather than the limit (CvtParams::tolerance)
  int rejected_moves = 0;       //!< moves undone because they raised their region's energy
  int empty_sites = 0;          //!< sites with no vertex at the end (left where they are)
  double last_max_move = 0;     //!< largest site displacement in the last step
  long projections = 0;         //!< sites projected onto the surface (others reused their last projection)
  long recolored_vertices = 0;  //!< vertices recoloured over all steps (coloured vertices x steps)
  long searched_vertices = 0;   //!< of those, the ones that needed a grid search (IncrementalColoring)
  VoronoiColoring coloring;     //!< the colouring of the final sites
};

//! Direction at a surface point (o_x of the field, paper 3.2), given the point
//! and the surface normal there. Must be thread-safe (called concurrently).
using DirectionAt = std::function<Vec3d(const SurfacePoint&, const Vec3d& normal)>;

//! Runs Lloyd's algorithm in place on `sites`. Each non-lateral site moves to
//! its region's centroid projected onto the surface (query.closest_point), gets
//! o_z = the surface normal there, o_x = direction_at(point, o_z) made tangent
//! and unit (the old o_x, made tangent, when that is degenerate), o_y = o_z x o_x.
//! Parallel over vertices and sites; sums run in a fixed order, so the result
//! is the same for any thread count. Work saved without changing the result:
//! the recolouring after a step is incremental (IncrementalColoring), and a
//! site whose region kept exactly its vertices reuses its last projection.
//! \pre `query` is built on `surface` (or on a surface with the same geometry).
//! \throw InvalidInput when sizes disagree, the region is empty or has no site.
CvtResult run_cvt(const TriMesh& surface, const std::vector<char>& growth_faces,
                  std::vector<Site>& sites, const SurfaceQuery& query,
                  const DirectionAt& direction_at, const CvtParams& params);

//! The energy E = sum_v m_v d(x_v, site(v))^2 of a colouring (vertex-lumped areas).
double cvt_energy(const TriMesh& surface, const std::vector<char>& growth_faces,
                  const VoronoiColoring& coloring);

}  // namespace scales
