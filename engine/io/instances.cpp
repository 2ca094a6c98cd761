// The instancing point set: a small binary PLY (a few dozen bytes per scale),
// built whole in memory and written atomically.

#include "engine/io/instances.h"

#include <Eigen/Geometry>

#include <bit>
#include <cstring>
#include <string>

namespace scales {
namespace {

//! Appends `value` little-endian.
template <class T>
void append_le(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(bytes, bytes + sizeof(T));
  out.append(bytes, sizeof(T));
}

}  // namespace

std::array<double, 4> frame_quaternion(const Frame& frame) {
  Eigen::Matrix3d rotation;
  rotation.col(0) = Eigen::Vector3d(frame.ox[0], frame.ox[1], frame.ox[2]);
  rotation.col(1) = Eigen::Vector3d(frame.oy[0], frame.oy[1], frame.oy[2]);
  rotation.col(2) = Eigen::Vector3d(frame.oz[0], frame.oz[1], frame.oz[2]);
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // q and -q are one rotation: one canonical sign
  return {q.x(), q.y(), q.z(), q.w()};
}

StagedFile stage_instances_ply(const std::filesystem::path& file, const std::vector<InstancePoint>& points) {
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\ncomment scales instancing point set: one vertex per placed scale\n"
      "comment proxy point p goes to (x, y, z) + pscale * rotate(orient, scale * p); orient = quaternion x y z w\n"
      "element vertex " +
      std::to_string(points.size()) +
      "\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property list uchar float orient\nproperty float pscale\nproperty list uchar float scale\n"
      "property int scale_id\nproperty uchar proxy_id\nproperty float scale_rand\nend_header\n";
  bytes.reserve(bytes.size() + points.size() * (12 + 12 + 17 + 4 + 13 + 4 + 1 + 4));
  for (const InstancePoint& point : points) {
    const ScaleInstance& instance = point.instance;
    for (int k = 0; k < 3; ++k) append_le<float>(bytes, static_cast<float>(instance.position[k]));
    for (int k = 0; k < 3; ++k) append_le<float>(bytes, static_cast<float>(instance.frame.oz[k]));
    append_le<std::uint8_t>(bytes, 4);
    for (const double c : frame_quaternion(instance.frame)) append_le<float>(bytes, static_cast<float>(c));
    append_le<float>(bytes, static_cast<float>(instance.pscale));
    append_le<std::uint8_t>(bytes, 3);
    for (const double s : {1.0, 1.0, point.height_factor}) append_le<float>(bytes, static_cast<float>(s));
    append_le<std::int32_t>(bytes, point.scale_id);
    append_le<std::uint8_t>(bytes, point.proxy_id);
    append_le<float>(bytes, point.scale_rand);
  }
  return stage_bytes(file, bytes);
}

}  // namespace scales
