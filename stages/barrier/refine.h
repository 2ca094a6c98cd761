#pragma once
//! Surface refinement before the restricted Voronoi diagram (paper 3): the
//! discrete diagram of [TT97] is only as fine as the mesh, and an input may
//! have fewer than four faces per scale (the fish at 3,300 scales). Longest-
//! edge bisection (Rivara) of the growth region and a one-face band around it
//! gives every region enough resolution for a clean boundary while keeping the
//! geometry exactly: new vertices are edge midpoints, i.e. they lie on the
//! input's edges or inside its faces, and no vertex moves.

#include "engine/core/mesh.h"

#include <vector>

namespace scales {

struct RefineResult {
  TriMesh mesh;                        //!< input vertices first (same ids), new ones appended
  std::vector<int> face_origin;        //!< per refined face: the input face it lies in
  std::vector<char> growth_faces;      //!< per refined face: the growth flag of its origin
  int splits = 0;                      //!< edges bisected
  double max_edge_in_region = 0;       //!< longest edge of a refined growth face afterwards
  //! Per refined vertex: the input's vertex_scale, linear along every split
  //! (a midpoint gets the mean of its edge's ends); empty without one.
  std::vector<double> vertex_scale;
};

//! Bisects, longest first, every edge longer than `max_edge_length` that
//! belongs to a face lying in (or sharing a vertex with) the growth region.
//! Splitting the globally longest eligible edge first splits each triangle's
//! longest edge, so angles stay bounded below (no slivers). Serial and
//! deterministic.
//! \pre growth_faces has one entry per input face.
//! \throw InvalidInput when sizes disagree or max_edge_length is not > 0.
RefineResult refine_surface(const TriMesh& input, const std::vector<char>& growth_faces,
                            double max_edge_length);

//! The same, graded (paper section 6): an edge is split while longer than
//! max_edge_length * min(scale(a), scale(b)) of its ends, where `vertex_scale`
//! (one value > 0 per input vertex, the sizing factor) is carried to the new
//! vertices linearly (RefineResult::vertex_scale). A null `vertex_scale` is
//! the uniform refinement above, bit for bit.
//! \throw InvalidInput also when vertex_scale has the wrong size or a value <= 0.
RefineResult refine_surface(const TriMesh& input, const std::vector<char>& growth_faces,
                            double max_edge_length, const std::vector<double>* vertex_scale);

}  // namespace scales
