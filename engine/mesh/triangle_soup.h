#pragma once
//! Points and triangles being generated (built-in shapes and proxies) before
//! they become a TriMesh.

#include "engine/core/mesh.h"

#include <array>
#include <string>
#include <vector>

namespace scales {

struct TriangleSoup {
  std::vector<Vec3d> points;
  std::vector<std::array<int, 3>> tris;
  //! Appends a point; returns its index.
  int add(const Vec3d& p) {
    points.push_back(p);
    return static_cast<int>(points.size()) - 1;
  }
};

//! The soup as a mesh, point i as vertex i, triangle f as face f.
//! \throw InternalError naming `what` and the triangle when one cannot be
//! added (non-manifold or flipped): a generator's bug, never the user's input.
TriMesh to_mesh(const TriangleSoup& soup, const std::string& what);

}  // namespace scales
