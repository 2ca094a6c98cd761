#include "engine/mesh/triangle_soup.h"

#include "engine/core/errors.h"

namespace scales {

TriMesh to_mesh(const TriangleSoup& soup, const std::string& what) {
  TriMesh mesh;
  mesh.reserve(soup.points.size(), soup.points.size() * 3, soup.tris.size());
  std::vector<VertexHandle> vh;
  vh.reserve(soup.points.size());
  for (const Vec3d& p : soup.points) vh.push_back(mesh.add_vertex(p));
  for (std::size_t f = 0; f < soup.tris.size(); ++f) {
    const std::array<int, 3>& t = soup.tris[f];
    if (!mesh.add_face(vh[t[0]], vh[t[1]], vh[t[2]]).is_valid()) {
      throw InternalError(what + ": triangle " + std::to_string(f) + " cannot be added (non-manifold or flipped)");
    }
  }
  return mesh;
}

}  // namespace scales
