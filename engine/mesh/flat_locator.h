#pragma once
//! Point location in a flattened region (scale space): which flattened
//! triangle holds a point, and the surface point it stands for (the
//! piecewise-linear inverse of the flattening). The deform places ring 2
//! there; the stitch measures its strip's triangles there, on the surface,
//! rather than in scale space, where the projection may squash them.

#include "engine/core/geometry2d.h"
#include "engine/core/scale_types.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace scales {

//! Barycentric coordinates of p in (a, b, c); false for a degenerate triangle.
inline bool barycentric(const Vec2d& p, const Vec2d& a, const Vec2d& b, const Vec2d& c, Vec3d& l) {
  const double d = cross2(b - a, c - a);
  if (d == 0 || !std::isfinite(d)) return false;
  const double l1 = cross2(p - a, c - a) / d;
  const double l2 = cross2(b - a, p - a) / d;
  l = Vec3d(1 - l1 - l2, l1, l2);
  return true;
}

//! Barycentric coordinates of the point of triangle (a, b, c) closest to p,
//! and its squared distance.
double closest_barycentric(const Vec2d& p, const Vec2d& a, const Vec2d& b, const Vec2d& c, Vec3d& l);

//! The surface point with barycentric coordinates l in region triangle t.
inline Vec3d interpolate(const FlatRegion& region, const Tri& t, const Vec3d& l) {
  return l[0] * region.positions[t[0]] + l[1] * region.positions[t[1]] + l[2] * region.positions[t[2]];
}

//! Where a scale-space point lies in the flattened region: a triangle and
//! barycentric coordinates in it. tri is -1 only for a region without triangles.
struct Location {
  int tri = -1;
  Vec3d l{0, 0, 0};
  bool inside = false;  //!< p lies in the triangle (else l is its closest point's)
};

//! The flattened triangle containing p (the most interior one where several
//! do, up to rounding), or else the nearest one and the coordinates of its
//! point closest to p. Linear in the triangle count.
Location locate_linear(const FlatRegion& region, const Vec2d& p);

//! Point location in the flattened triangles: a uniform grid of triangle
//! bounding boxes (CSR), falling back to the nearest triangle. O(triangles)
//! to build; `region` must outlive it.
class FlatLocator {
public:
  explicit FlatLocator(const FlatRegion& region);

  //! The flattened triangle containing p, as locate_linear finds it, in the
  //! triangles of p's grid cell first.
  Location locate(const Vec2d& p) const;

  //! The flattened triangle containing p (tri -1 when none does): every
  //! triangle whose box holds p is in p's cell, so the cell alone decides.
  Location containing(const Vec2d& p) const;

  //! The surface point of scale-space point p (locate's point; the origin
  //! for a region without triangles).
  Vec3d map(const Vec2d& p) const;

  //! map(p) where p lies in a triangle; elsewhere the point closest to p of
  //! the triangles in p's grid cell (of all triangles when it has none): a
  //! point just outside the region costs no linear search, at the price of
  //! a nearby rather than the nearest triangle. Triangle `hint` (-1: none)
  //! is tried first, and set to the triangle used: a point that moves a
  //! little is found again in one test.
  Vec3d map_nearby(const Vec2d& p, int& hint) const;

private:
  int cell(double v, int axis) const;

  const FlatRegion& region_;
  Vec2d lo_, hi_, inv_cell_;
  int g_ = 1;
  std::vector<int> start_, items_;
};

// Inline: the deform's shell map and the stitch's smoothing call these per point.
inline Location FlatLocator::containing(const Vec2d& p) const {
  const int x = cell(p[0], 0), y = cell(p[1], 1);
  const std::size_t c = static_cast<std::size_t>(y) * g_ + x;
  Location best;
  double best_min = -1e-12;
  Vec3d l;
  for (int i = start_[c]; i < start_[c + 1]; ++i) {
    const Tri& t = region_.triangles[items_[i]];
    if (!barycentric(p, region_.uv[t[0]], region_.uv[t[1]], region_.uv[t[2]], l)) continue;
    const double m = std::min({l[0], l[1], l[2]});
    if (m > best_min) {
      best_min = m;
      best = {items_[i], l, true};
    }
  }
  return best;
}

inline int FlatLocator::cell(double v, int axis) const {
  const int c = static_cast<int>((v - lo_[axis]) * inv_cell_[axis]);
  return std::clamp(c, 0, g_ - 1);
}

}  // namespace scales
