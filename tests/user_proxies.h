#pragma once
//! Proxies as users model them (users'-inputs issue), built in code for the
//! tests and perf/bench_user_proxies: a height-field dome on a skirt only 10 %
//! wider than it, a roof tile hinged at one edge that lies back over its
//! skirt, and a horn that bends over its own base. None comes with a skirt
//! large enough for elongated cells: the engine pads them.

#include "engine/io/mesh_io.h"
#include "engine/proxies/proxy.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace scales::test {

//! z = height (1 - r^2)^2 over the ellipse r < 1 of semi-axes (0.8, 0.95),
//! zero outside, on a regular grid over [-w, w]^2 with w = 1.1 x 0.95: a
//! displaced plane, the usual way a scale is modelled.
inline Proxy small_skirt_dome(int cells = 40, double height = 0.35) {
  const double a = 0.8, b = 0.95, w = 1.1 * b;
  Proxy proxy;
  proxy.name = "small_skirt_dome";
  TriMesh& mesh = proxy.mesh;
  std::vector<VertexHandle> vh;
  for (int j = 0; j <= cells; ++j) {
    for (int i = 0; i <= cells; ++i) {
      const double x = -w + 2 * w * i / cells, y = -w + 2 * w * j / cells;
      const double r2 = (x / a) * (x / a) + (y / b) * (y / b);
      const double z = r2 < 1 ? height * (1 - r2) * (1 - r2) : 0.0;
      vh.push_back(mesh.add_vertex(Vec3d(x, y, z)));
    }
  }
  auto at = [&](int i, int j) { return vh[j * (cells + 1) + i]; };
  for (int j = 0; j < cells; ++j) {
    for (int i = 0; i < cells; ++i) {
      mesh.add_face(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      mesh.add_face(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  }
  return proxy;
}

//! A tile (a slab of vertical thickness 2 tau over the half ellipse of
//! semi-axes (1, 0.5) from x = -0.5 to its free end at x = 0.5) that leaves
//! the skirt through a slot along its wide front edge (the hinge) at 30
//! degrees and lies back over the skirt, flattening to 12 degrees at its
//! rounded free end: its underside is an overhang.
//! Lofted in horizontal slices: the slice at height z is the thin band where
//! the slab crosses that height, so no two rings meet.
inline Proxy roof_tile() {
  const double cx = -0.5, a = 1.0, b = 0.5, tau = 0.05;
  const double steep = std::tan(30.0 * M_PI / 180.0), gentle = std::tan(12.0 * M_PI / 180.0);
  const double hinge = cx, tip = cx + a, length = tip - hinge;
  RaisedPart tile;
  tile.inside = Vec2d(hinge, 0);
  tile.surface = [=](double t, double q) {
    // The slab's mid-surface rises along x with slope steep (1 - u) + gentle u,
    // u = (x - hinge) / length; ring t is the slice at t times the top height.
    const double top = length * (0.5 * steep + 0.5 * gentle);
    const double z = t * top;
    // z = length (steep u - (steep - gentle) u^2 / 2): solve for u.
    const double k = steep - gentle;
    const double u = (steep - std::sqrt(std::max(0.0, steep * steep - 2 * k * z / length))) / k;
    const double x = hinge + u * length;
    const double slope = steep * (1 - u) + gentle * u;
    const double e = (x - cx) / a;
    const double w = b * std::sqrt(std::max(0.0, 1 - e * e));  // the tile's half width there
    const double band = tau * w / (b * slope);                   // half the slice's extent along x
    // A rounded-rectangle slice (superellipse): blunt ends where the slot
    // meets the skirt, not the needle ends of a thin ellipse.
    auto root = [](double c) { return std::copysign(std::sqrt(std::abs(c)), c); };
    return Vec3d(x + band * root(std::cos(q)), w * root(std::sin(q)), z);
  };
  return make_lofted_proxy("roof_tile", {tile}, 1.1 * 0.6);  // 10 % past the tile
}

//! A horn on a round base of radius 0.28 whose axis bends through 140
//! degrees towards +x, so that its outer half hangs over the skirt.
inline Proxy bent_horn() {
  const double r0 = 0.28, length = 1.1, bend = 140.0 * M_PI / 180.0;
  RaisedPart horn;
  horn.inside = Vec2d(0, 0);
  horn.surface = [=](double t, double q) {
    const double phi = bend * t, k = length / bend;
    const Vec3d centre(k * (1 - std::cos(phi)), 0, k * std::sin(phi));
    const Vec3d normal(std::cos(phi), 0, -std::sin(phi));
    const double r = r0 * std::pow(1 - t, 0.9);
    Vec3d p = centre + r * (std::cos(q) * normal + std::sin(q) * Vec3d(0, 1, 0));
    if (t == 0.0) p[2] = 0.0;
    return p;
  };
  return make_lofted_proxy("bent_horn", {horn}, 1.1 * 0.85);
}

//! Writes a proxy as OBJ (with its UVs when it has them) and returns the path.
inline std::filesystem::path write_proxy(const Proxy& proxy, const std::filesystem::path& dir) {
  FaceAttributes attributes;
  if (proxy.has_uv) {
    for (auto f : proxy.mesh.faces()) {
      CornerUvs uv;
      int i = 0;
      for (auto h : proxy.mesh.fh_range(f)) {
        const Vec2d t = proxy.mesh.texcoord2D(h);
        uv[i++] = Vec2f(static_cast<float>(t[0]), static_cast<float>(t[1]));
      }
      attributes.face_uv.push_back(uv);
      attributes.has_uv.push_back(1);
    }
  }
  const std::filesystem::path file = dir / (proxy.name + ".obj");
  write_mesh(file, proxy.mesh, attributes);
  return file;
}

}  // namespace scales::test
