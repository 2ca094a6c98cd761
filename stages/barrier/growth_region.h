#pragma once
//! The growth region (paper Fig. 2, left; section 5 "a user painted a region
//! of the model as a scale growth region"): the faces of the input mesh on
//! which scales grow, selected by one of the config's kinds.

#include "engine/config/config.h"
#include "engine/io/mesh_io.h"

#include <filesystem>
#include <vector>

namespace scales {

//! Per face of `data.mesh`: 1 if scales grow there, else 0.
//!
//! Kinds (GrowthRegionSpec::Kind):
//! - all: every face.
//! - vertex_color: vertices whose RGB (in [0,1]) is within `color_tolerance`
//!   (Euclidean) of `color` are painted; a face is in when the MAJORITY (at
//!   least 2 of 3) of its vertices are painted, which follows the painted
//!   outline more closely than "all three" and ignores isolated specks.
//! - vertex_mask: the PLY vertex property `property`; a vertex is in when its
//!   value >= `threshold`; faces by the same majority rule.
//! - face_list: a text file of 0-based face indices, separated by whitespace or
//!   newlines, `#` starts a comment.
//! - obj_group: the faces of the named OBJ groups.
//! - box / sphere / half_space: a face is in when its centroid is inside
//!   (half_space keeps the side `normal` points to, the plane included).
//! Then `invert` takes the complement.
//!
//! Colours, mask and groups come from `spec.file` when it is set (read with
//! read_mesh; it must be the same mesh: same vertex count and positions, and
//! for groups the same faces), else from `data` itself (read from `mesh_file`,
//! which is only used to name it in errors).
//! \throw MissingFile when a file named by the spec cannot be opened.
//! \throw InvalidInput naming the file: another mesh than the input, no vertex
//! colours, a face list entry that is not an index or out of range (with line).
//! \throw ConfigError naming the key: unknown groups (listing those present), a
//! missing mask property (listing those present), a degenerate shape, and
//! `growth_region: selects no faces` when the selection is empty.
std::vector<char> select_growth_faces(const MeshData& data, const GrowthRegionSpec& spec,
                                      const std::filesystem::path& mesh_file);

}  // namespace scales
