#pragma once
//! A triangle mesh as two flat arrays: the form the assembler welds the
//! output into and the validation and the writers read. Without OpenMesh's
//! connectivity (half-edges, edges, status bits) it is a fifth of a TriMesh's
//! memory and fills in a fraction of the time; mesh_builder.h turns it into
//! a TriMesh for what needs one (Loop subdivision, glTF normals, CGAL).

#include "engine/core/mesh.h"

#include <array>
#include <vector>

namespace scales {

struct MeshArrays {
  std::vector<Vec3d> points;
  //! Indices into `points`, each face's corners in its orientation.
  std::vector<std::array<int, 3>> triangles;
};

}  // namespace scales
