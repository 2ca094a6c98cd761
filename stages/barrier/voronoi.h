#pragma once
//! The discrete restricted Voronoi diagram of the scale-sites on a surface
//! (paper section 3, after Teichmann & Teller [TT97]): from the colouring of
//! every vertex by its nearest site (engine/mesh/site_coloring), read the
//! Delaunay graph of the sites (3.2), and subdivide the faces whose vertices
//! disagree so that every region boundary runs along mesh edges.

#include "engine/core/mesh.h"
#include "engine/core/squamation.h"

#include <vector>

namespace scales {

//! The Delaunay graph of the sites as the dual of the coloring: an edge between
//! two sites whose vertices share a mesh edge, a triangle for every face whose
//! three vertices have three different sites. Deduplicated; each edge and
//! triangle sorted ascending, the lists sorted lexicographically.
SiteGraph site_graph(const TriMesh& surface, const VoronoiColoring& coloring);

//! Splits each bicoloured edge (of a growth face) once, at the point where the
//! two sites' anisotropic distances are equal (bisection on the edge, clamped
//! to [0.1, 0.9] of it so that no slivers appear), gives every tricoloured face
//! a centre vertex, and triangulates each face's pieces with the input's
//! orientation (where a piece is a quad, along the diagonal that leaves the
//! larger smallest angle: the pieces are the surface patch of a region that
//! keeps its surface, and of the kept surface). Faces outside the growth region are copied, or split
//! conformingly where a neighbour's split edge runs along them (region -1).
//! The result is closed / manifold where the input is.
//! \pre coloring was computed on `surface` with the same region and sites.
//! \throw InvalidInput when sizes disagree; InternalError when a growth face
//! has an uncoloured vertex.
RestrictedVoronoi subdivide_by_coloring(const TriMesh& surface,
                                        const std::vector<char>& growth_faces,
                                        const VoronoiColoring& coloring,
                                        const std::vector<Site>& sites, double alpha);

}  // namespace scales
