#pragma once
//! Plane geometry shared by the stages that work in a region's flat domain or
//! in a proxy's xy plane: cross product and polygon area. (Exact predicates
//! come from CGAL, in the .cpp files that need them.)

#include "engine/core/mesh.h"

#include <vector>

namespace scales {

//! The z component of the cross product of a and b (twice the signed area of 0, a, b).
inline double cross2(const Vec2d& a, const Vec2d& b) { return a[0] * b[1] - a[1] * b[0]; }

//! The signed area of the closed polygon: positive when it runs counter-clockwise.
inline double signed_area(const std::vector<Vec2d>& polygon) {
  double area = 0;
  for (std::size_t i = 0, n = polygon.size(); i < n; ++i) area += cross2(polygon[i], polygon[(i + 1) % n]);
  return 0.5 * area;
}

}  // namespace scales
