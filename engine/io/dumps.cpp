#include "engine/io/dumps.h"

#include "engine/core/errors.h"
#include "engine/io/mesh_io.h"

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>

namespace scales {

namespace {

static_assert(std::endian::native == std::endian::little, "PLY dumps assume a little-endian host");

//! Appends the raw bytes of `v` (little-endian host, see the assertion above).
template <class T>
void put(std::string& buf, T v) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &v, sizeof(T));
  buf.append(bytes, sizeof(T));
}

}  // namespace

StagedFile stage_sites_ply(const std::filesystem::path& file, const std::vector<Site>& sites) {
  std::string buf =
      "ply\nformat binary_little_endian 1.0\ncomment scale-sites with their frames\n"
      "element vertex " + std::to_string(sites.size()) + "\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property float ox_x\nproperty float ox_y\nproperty float ox_z\n"
      "property float oy_x\nproperty float oy_y\nproperty float oy_z\n"
      "property float oz_x\nproperty float oz_y\nproperty float oz_z\n"
      "property uchar lateral\nend_header\n";
  buf.reserve(buf.size() + sites.size() * (12 * 4 + 1));
  for (const Site& s : sites) {
    for (const Vec3d* v : {&s.position, &s.frame.ox, &s.frame.oy, &s.frame.oz})
      for (int i = 0; i < 3; ++i) put(buf, static_cast<float>((*v)[i]));
    put(buf, static_cast<std::uint8_t>(s.lateral ? 1 : 0));
  }
  return stage_bytes(file, buf);
}

StagedFile stage_regions_ply(const std::filesystem::path& file, const Regions& regions) {
  const TriMesh& m = regions.surface;
  if (regions.face_region.size() != m.n_faces())
    throw InternalError("write_regions_ply: " + std::to_string(regions.face_region.size()) +
                        " region ids for " + std::to_string(m.n_faces()) + " faces");
  std::string buf =
      "ply\nformat binary_little_endian 1.0\ncomment refined surface with scale regions\n"
      "element vertex " + std::to_string(m.n_vertices()) + "\n"
      "property double x\nproperty double y\nproperty double z\n"
      "element face " + std::to_string(m.n_faces()) + "\n"
      "property list uchar int vertex_indices\nproperty int region_id\nend_header\n";
  buf.reserve(buf.size() + m.n_vertices() * 24 + m.n_faces() * 17);
  for (auto v : m.vertices())
    for (int i = 0; i < 3; ++i) put(buf, m.point(v)[i]);
  for (auto f : m.faces()) {
    put(buf, static_cast<std::uint8_t>(3));
    for (auto v : m.fv_range(f)) put(buf, static_cast<std::int32_t>(v.idx()));
    put(buf, static_cast<std::int32_t>(regions.face_region[f.idx()]));
  }
  return stage_bytes(file, buf);
}

void write_sites_ply(const std::filesystem::path& file, const std::vector<Site>& sites) {
  stage_sites_ply(file, sites).commit();
}

void write_regions_ply(const std::filesystem::path& file, const Regions& regions) {
  stage_regions_ply(file, regions).commit();
}

}  // namespace scales
