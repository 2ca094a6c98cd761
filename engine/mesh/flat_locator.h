#pragma once
//! Point location in a flattened region (scale space): which flattened
//! triangle holds a point, and the surface point it stands for (the
//! piecewise-linear inverse of the flattening). The deform places ring 2
//! there; the stitch measures its strip's triangles there, on the surface,
//! rather than in scale space, where the projection may squash them.

#include "engine/core/scale_types.h"

#include <vector>

namespace scales {

//! Barycentric coordinates of p in (a, b, c); false for a degenerate triangle.
bool barycentric(const Vec2d& p, const Vec2d& a, const Vec2d& b, const Vec2d& c, Vec3d& l);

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

}  // namespace scales
