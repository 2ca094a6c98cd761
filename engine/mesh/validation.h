#pragma once
//! Independent checks of an assembled mesh with CGAL (closed, manifold,
//! components, Euler characteristic, self-intersections), for the run report,
//! `--strict`, and the tests.

#include "engine/core/mesh.h"

#include <cstdint>

namespace scales {

struct MeshValidation {
  bool closed = false;                //!< CGAL::is_closed
  bool manifold = false;              //!< no non-manifold vertex (PMP::non_manifold_vertices)
  int components = 0;                 //!< PMP::connected_components
  int euler = 0;                      //!< V - E + F
  int boundary_edges = 0;
  std::int64_t self_intersections = 0;  //!< intersecting face pairs (PMP, parallel); -1 = not checked
};

//! Validates `mesh`. The self-intersection test (the costly part, run in
//! parallel) is skipped when `self_intersections` is false.
MeshValidation validate_mesh(const TriMesh& mesh, bool self_intersections = true);

}  // namespace scales
