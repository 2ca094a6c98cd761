#pragma once
//! The input mesh as the run may use it (the load stage and `scales
//! validate`): what the readers found but could not decide alone becomes an
//! error naming the file and the elements, or a documented repair
//! (config `repair`, configs/README.md), never a silent change.

#include "engine/config/config.h"
#include "engine/io/mesh_io.h"

#include <string>

namespace scales {

//! What check_input_mesh changed.
struct InputMeshRepairs {
  int removed_degenerate_faces = 0;  //!< removed by the reader, allowed by repair.degenerate_faces: remove
  bool flipped = false;              //!< the closed mesh was inside out and every face was turned around
  double signed_volume = 0;          //!< before any flip; 0 for an open mesh
};

//! Checks `data` (read from `name`) and repairs it as `repair` allows:
//! - degenerate faces the reader removed: InvalidInput listing them, unless
//!   repair.degenerate_faces is remove (then a warning);
//! - a triangle soup, more than one face and no edge shared by two of them:
//!   InvalidInput (nothing could be welded into one surface);
//! - a closed mesh with negative signed volume (its normals point inwards,
//!   the scales would grow into it): flipped with a warning, or InvalidInput
//!   with repair.inside_out: error. The volume is the whole mesh's, so a
//!   shell with an inner cavity (whose inner sheet alone is "inside out")
//!   is left as it is; an open mesh has no inside and is not judged.
//! \throw InvalidInput naming `name`.
InputMeshRepairs check_input_mesh(MeshData& data, const RepairSpec& repair, const std::string& name);

//! The signed volume that a closed `mesh` encloses: positive when its faces
//! wind counter-clockwise seen from outside (normals outwards).
double signed_volume(const TriMesh& mesh);

}  // namespace scales
