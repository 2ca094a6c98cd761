#pragma once
//! Loop subdivision [Loo87] of an assembled mesh (paper Fig. 1), with OpenMesh's
//! LoopT, carrying the per-face attributes to the child faces.

#include "engine/core/mesh.h"
#include "engine/io/mesh_io.h"

namespace scales {

//! Subdivides `mesh` `levels` times in place; `attributes` (may be empty)
//! follow: per-face values go to each face's four children, UVs and vertex
//! heights are interpolated linearly along the parent edges. Vertices of valence >= 50
//! are handled (LoopT's weight table is extended to the mesh's max valence).
void loop_subdivide(TriMesh& mesh, FaceAttributes& attributes, int levels);

}  // namespace scales
