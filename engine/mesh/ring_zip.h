#pragma once
//! Contour stitching: the triangle band between two closed rings of vertices
//! that share an angular parameter. The built-in shapes and proxies are made
//! of such bands (cylinder walls, concentric cap rings, lofted proxy parts).

#include <array>
#include <vector>

namespace scales {

//! A closed ring of vertex ids with a common angular parameter per vertex.
//! \pre angles strictly increasing and spanning less than 2 pi.
struct AngularRing {
  std::vector<int> ids;
  std::vector<double> angles;
};

//! Appends the triangles of the band between rings `a` and `b`: na + nb
//! triangles, advancing by the smaller angular skew at each step. Triangles are
//! (a_i, b_j, b_j+1) and (a_i, b_j, a_i+1): the band's faces run along `b` in
//! increasing angle and along `a` in decreasing angle, so swapping the rings
//! flips the band. A ring of one vertex gives a fan.
//! \pre each ring has at least one vertex, not both exactly one.
void zip_rings(const AngularRing& a, const AngularRing& b, std::vector<std::array<int, 3>>& out);

}  // namespace scales
