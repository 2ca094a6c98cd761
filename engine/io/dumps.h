#pragma once
//! Inspection dumps of the squamation (`--dump-sites`, `--dump-regions`):
//! binary little-endian PLY files, written atomically (a temporary file in the
//! same folder, then a rename), like write_mesh.

#include "engine/core/squamation.h"
#include "engine/io/mesh_io.h"

#include <filesystem>
#include <vector>

namespace scales {

//! The sites as points: `float x y z`, the frame as `float ox_x ox_y ox_z oy_x
//! oy_y oy_z oz_x oz_y oz_z` and `uchar lateral` (1 on a lateral line).
//! \throw CannotWrite naming the file when it cannot be written.
void write_sites_ply(const std::filesystem::path& file, const std::vector<Site>& sites);

//! The refined surface with per-face `int region_id` (-1 outside the growth region).
//! \throw CannotWrite naming the file when it cannot be written.
void write_regions_ply(const std::filesystem::path& file, const Regions& regions);

//! The dumps staged, not yet in place (the run commits them with its output).
StagedFile stage_sites_ply(const std::filesystem::path& file, const std::vector<Site>& sites);
StagedFile stage_regions_ply(const std::filesystem::path& file, const Regions& regions);

}  // namespace scales
