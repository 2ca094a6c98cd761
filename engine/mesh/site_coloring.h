#pragma once
//! Colouring the vertices of a surface by their nearest scale-site under the
//! anisotropic distance of paper 3.3: the query the CVT (3.3) and the
//! restricted Voronoi diagram (3, [TT97]) share.
//!
//! Distance. A site with position p and frame (o_x, o_y, o_z) is the segment
//! p - alpha o_y .. p + alpha o_y (3.3), alpha scaled by the site's sizing
//! factor (Site::size, section 6); alpha = 0 gives the ordinary Voronoi
//! diagram. The distance itself is not divided by the local spacing: the
//! weighted CVT grades the cells through its density (cvt.h), and a
//! multiplicatively weighted diagram would give curved, disconnected cells. Distances are Euclidean in
//! 3D, the standard discrete approximation of the surface distance (TT97). On thin parts (fins, a thin tail) a vertex
//! may be closer in 3D to a site on the far side than to any site on its own
//! side, so sites whose normal opposes the vertex normal
//! (n_v . o_z < kOpposingNormal) are ignored for that vertex; when every
//! site is ignored (e.g. a site set that only covers one side) the nearest
//! site regardless of normals is taken. Ties go to the lower site id.

#include "engine/core/mesh.h"
#include "engine/core/squamation.h"

#include <vector>

namespace scales {

//! Sites whose o_z makes a dot product below this with the vertex normal are
//! on the other side of a thin part and are ignored for that vertex. -0.2
//! (~100 degrees) tolerates the normal variation within one scale region on
//! strongly curved parts while rejecting the opposite side of a sheet.
inline constexpr double kOpposingNormal = -0.2;

//! The anisotropic distance of 3.3: from `x` to the segment
//! site.position -/+ alpha * site.size * site.frame.oy.
double site_distance(const Vec3d& x, const Site& site, double alpha);

//! Colours every vertex of `surface` that touches a growth face by its nearest
//! site (see the file comment for the distance and the normal guard). Uses a
//! uniform grid over the sites' segments; parallel over vertices, the result
//! is the same for any thread count.
//! \pre growth_faces has one entry per face; sites is not empty when any face
//! is in the region; alpha >= 0. \throw InvalidInput when the sizes disagree
//! or sites is empty while the region is not.
VoronoiColoring color_vertices(const TriMesh& surface, const std::vector<char>& growth_faces,
                               const std::vector<Site>& sites, double alpha);

//! The colouring of a site set that moves step by step (Lloyd's algorithm,
//! 3.3), equal to color_vertices after every step, vertex for vertex and bit
//! for bit, but without a grid search where none can change the answer.
//!
//! Bound. Each vertex keeps a lower bound on its distance to every site other
//! than its own (guarded or not), from its last grid search. A site whose
//! segment moved by at most delta (the larger endpoint displacement) changed
//! its distance to any point by at most delta, so after a step the bound drops
//! by the largest delta among the sites listed in the grid cells around the
//! vertex (sites farther than one cell are at least a cell away). A vertex
//! keeps its site without a search when its new distance to it is below that
//! bound (minus a rounding margin) and below a cell, and its site still passes
//! the normal guard; every other vertex is searched as in color_vertices. A
//! kept site is then the unique nearest, so the result is the full colouring's.
class IncrementalColoring {
public:
  //! \pre growth_faces has one entry per face; alpha >= 0; `surface` and
  //! `growth_faces` outlive this object and do not change.
  //! \throw InvalidInput when the sizes disagree.
  IncrementalColoring(const TriMesh& surface, const std::vector<char>& growth_faces, double alpha);

  //! Colours for `sites`: a full search the first time or when the number of
  //! sites changed, else incrementally from the previous call's sites.
  //! \throw InvalidInput when sites is empty while the region is not.
  const VoronoiColoring& update(const std::vector<Site>& sites);

  const VoronoiColoring& coloring() const { return coloring_; }
  //! Vertices that needed a grid search in the last update.
  long searched_vertices() const { return searched_; }

private:
  const TriMesh& surface_;
  const std::vector<char>& growth_faces_;
  double alpha_;
  double area_ = 0;                  //!< growth region area (sets the grid cell)
  std::vector<Vec3d> normal_;        //!< unit area-weighted vertex normals
  std::vector<char> guard_;          //!< the normal is defined: apply the normal guard
  std::vector<char> touches_;        //!< vertex touches a growth face
  std::vector<double> lower_;        //!< lower bound on the distance to any other site
  std::vector<char> fallback_;       //!< every site opposed the normal (searched every time)
  std::vector<Site> previous_;       //!< the sites of the last update
  VoronoiColoring coloring_;
  long searched_ = 0;
};

//! \throw InvalidInput naming `what` when growth_faces does not have one
//! entry per face of `surface`.
void check_face_flags(const TriMesh& surface, const std::vector<char>& growth_faces,
                      const char* what);

}  // namespace scales
