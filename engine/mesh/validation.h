#pragma once
//! Checks of an assembled mesh (closed, manifold, components, Euler
//! characteristic, self-intersections), for the run report, `--strict`, and
//! the tests. `validate_mesh` runs CGAL's validators on a TriMesh: the
//! independent check the tests use. `validate_mesh_arrays` gives the same
//! figures from flat arrays, without building a mesh, for the run.

#include "engine/core/mesh.h"
#include "engine/mesh/mesh_arrays.h"

#include <cstdint>

namespace scales {

struct MeshValidation {
  bool closed = false;                //!< CGAL::is_closed: no edge of a single face
  //! No non-manifold vertex (PMP::non_manifold_vertices), and for arrays no
  //! non-manifold edge and no invalid face either.
  bool manifold = false;
  int components = 0;                 //!< PMP::connected_components: faces joined by edges
  int euler = 0;                      //!< V - E + F
  int boundary_edges = 0;
  //! Arrays only (a TriMesh cannot hold them): edges of more than two faces
  //! or used twice in one direction (a flipped face), and faces with a
  //! corner out of range or repeated (left out of every other figure).
  int non_manifold_edges = 0;
  int invalid_faces = 0;
  int non_manifold_vertices = 0;      //!< vertices whose faces form more than one fan
  std::int64_t self_intersections = 0;  //!< intersecting face pairs (PMP, parallel); -1 = not checked
};

//! Validates `mesh`. The self-intersection test (the costly part, run in
//! parallel) is skipped when `self_intersections` is false.
MeshValidation validate_mesh(const TriMesh& mesh, bool self_intersections = true);

//! validate_mesh's figures from flat arrays: each vertex's corners gathered
//! by a counting sort, then every edge and fan checked around its vertex in
//! parallel; V counts every point. The self-intersection test (CGAL's, on a
//! TriMesh built for it only then) is skipped when `self_intersections` is
//! false, or left at -1 when the arrays do not make a TriMesh.
MeshValidation validate_mesh_arrays(const MeshArrays& mesh, bool self_intersections = true);

}  // namespace scales
