#pragma once
//! Tangent-plane helpers shared by the stages that build frames (paper 3):
//! projecting a direction into the tangent plane of a unit normal.

#include "engine/core/mesh.h"

#include <algorithm>
#include <cmath>

namespace scales {

//! `v` projected into the plane orthogonal to the unit normal `n` and
//! normalised; the zero vector when `v` is (nearly) parallel to `n`.
inline Vec3d tangent_unit(const Vec3d& v, const Vec3d& n) {
  const Vec3d t = v - OpenMesh::dot(v, n) * n;
  const double len = t.norm();
  return len > 1e-12 * std::max(1.0, v.norm()) ? t / len : Vec3d(0, 0, 0);
}

//! A unit vector orthogonal to the unit normal `n`, chosen deterministically:
//! the coordinate axis least aligned with `n`, projected.
inline Vec3d any_tangent(const Vec3d& n) {
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(n[i]) < std::abs(n[k])) k = i;
  Vec3d e(0, 0, 0);
  e[k] = 1;
  return tangent_unit(e, n);
}

}  // namespace scales
