#pragma once
//! The instancing point set (`--instances FILE.ply`, `output.instances`): one
//! PLY vertex per placed scale, named as Houdini's instancing expects, so a
//! renderer can instance the uncut proxy files on it for previews.

#include "engine/core/scale_types.h"
#include "engine/io/mesh_io.h"

#include <cstdint>
#include <filesystem>
#include <vector>

namespace scales {

//! One placed scale as an instance of its proxy.
struct InstancePoint {
  ScaleInstance instance;   //!< proxy origin, axes and size in model space
  int scale_id = -1;        //!< the region id, as the mesh's scale_id
  std::uint8_t proxy_id = 0;
  float scale_rand = 0;     //!< as the mesh's per-face scale_rand
  //! The seeded variation's height factor (proxies.variation.height): the
  //! instance's z is scaled by it (Houdini's `scale`, (1, 1, height_factor)).
  double height_factor = 1;
};

//! The unit quaternion (x, y, z, w; w >= 0) of the rotation that takes the
//! proxy's +x, +y, +z onto frame.ox, frame.oy, frame.oz (an orthonormal,
//! right-handed frame).
std::array<double, 4> frame_quaternion(const Frame& frame);

//! Binary little-endian PLY, one vertex per point, in the given order:
//! `float x y z` (position), `float nx ny nz` (frame.oz), `list uchar float
//! orient` (4: frame_quaternion), `float pscale`, `list uchar float scale`
//! (3: 1, 1, height_factor), `int scale_id`, `uchar proxy_id`,
//! `float scale_rand`. Atomic, like write_mesh.
//! \throw CannotWrite naming the file.
StagedFile stage_instances_ply(const std::filesystem::path& file, const std::vector<InstancePoint>& points);

}  // namespace scales
