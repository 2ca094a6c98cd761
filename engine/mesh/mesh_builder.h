#pragma once
//! Builds an OpenMesh triangle mesh from indexed triangles in one pass over
//! their half-edges, instead of one `add_face` per triangle. `add_face` looks
//! up and re-links the fan of every corner, which made it the serial
//! bottleneck of assembling millions of scale faces; here every half-edge is
//! paired with its opposite through a per-vertex table, and the connectivity
//! arrays are filled in parallel, each element by exactly one task.

#include "engine/core/mesh.h"
#include "engine/mesh/mesh_arrays.h"

#include <array>
#include <vector>

namespace scales {

//! Clears `mesh` and builds it from `points` and `triangles` (indices into
//! `points`, each face's corners in its orientation). Vertex i is points[i],
//! face f is triangles[f] with its vertices circulated in the given order, as
//! `add_face` would give them. Vertices no triangle uses stay isolated.
//!
//! Returns false (and leaves `mesh` empty) when the triangles are not an
//! oriented 2-manifold: a degenerate or out-of-range triangle, an edge used
//! twice in the same direction or by more than two faces, or a vertex whose
//! faces do not form a single fan. The caller then builds the mesh with
//! `add_face`, which names the defect. The result is the same for any thread
//! count.
bool build_trimesh(const std::vector<Vec3d>& points, const std::vector<std::array<int, 3>>& triangles,
                   TriMesh& mesh);

//! build_trimesh without the points: `n_vertices` vertices whose points are
//! left unset (OpenMesh does not initialise them), for a caller that writes
//! every one itself with `set_point` (the assembler does, straight from the
//! scales, so no second copy of a million points exists). Same checks and
//! connectivity otherwise.
bool build_trimesh_connectivity(std::size_t n_vertices, const std::vector<std::array<int, 3>>& triangles,
                                TriMesh& mesh);

//! `arrays` as a TriMesh (cleared first), for what needs OpenMesh's
//! connectivity: build_trimesh, or, where it declines, `add_face` face by
//! face, which also represents a vertex whose faces form several open fans.
//! Returns the index of the first face `add_face` could not add (a
//! non-manifold edge, a flipped face, two closed fans at a vertex), the faces
//! before it added; -1 when every face is in `mesh`.
int fill_trimesh(const MeshArrays& arrays, TriMesh& mesh);

}  // namespace scales
