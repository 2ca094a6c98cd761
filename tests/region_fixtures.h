#pragma once
//! Regions and proxies built in code for the per-region stage tests
//! (flatten, fit, deform, synthesis): a planar hexagon, a planar diamond
//! (the alpha > 0 shape), spherical caps, and small bump proxies.

#include "engine/core/mesh.h"
#include "engine/core/scale_types.h"
#include "engine/core/squamation.h"
#include "engine/mesh/topology.h"
#include "engine/proxies/proxy.h"


#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <vector>

namespace scales::test {

//! A surface with one region on it.
struct RegionCase {
  TriMesh surface;
  Region region;
};

//! The boundary loop of a face set of `mesh`, in the faces' direction (CCW
//! seen from outside), starting at the smallest vertex id.
inline std::vector<int> face_set_boundary(const TriMesh& mesh, const std::vector<int>& faces) {
  std::vector<char> in(mesh.n_faces(), 0);
  for (int f : faces) in[f] = 1;
  std::map<int, int> next;
  for (int f : faces) {
    for (auto h : mesh.fh_range(FaceHandle(f))) {
      const auto o = mesh.face_handle(mesh.opposite_halfedge_handle(h));
      if (o.is_valid() && in[o.idx()]) continue;
      next[mesh.from_vertex_handle(h).idx()] = mesh.to_vertex_handle(h).idx();
    }
  }
  std::vector<int> loop;
  if (next.empty()) return loop;
  const int start = next.begin()->first;
  int v = start;
  do {
    loop.push_back(v);
    v = next.at(v);
  } while (v != start && loop.size() <= next.size());
  return loop;
}

inline Region make_region(const TriMesh& mesh, std::vector<int> faces, const Vec3d& site, const Frame& frame,
                          int id = 7) {
  Region r;
  r.id = id;
  r.site.position = site;
  r.site.frame = frame;
  r.faces = std::move(faces);
  r.boundary = face_set_boundary(mesh, r.faces);
  return r;
}

//! A planar hexagon of circumradius `radius` with `rings` lattice rings inside,
//! embedded in a larger hexagon of the same lattice (two more rings). Site at
//! `site`, frame = world axes. With stretch != 1 the hexagon is turned to
//! point along y and stretched along y by that factor: the elongated,
//! pointed shape the anisotropic CVT (alpha > 0) makes.
inline RegionCase hexagon_case(int rings = 4, double radius = 1.0, Vec3d site = Vec3d(0, 0, 0),
                               double stretch = 1.0) {
  RegionCase c;
  const int outer = rings + 2;
  const double h = radius / rings;
  auto norm = [](int a, int b) { return std::max({std::abs(a), std::abs(b), std::abs(a + b)}); };
  std::map<std::pair<int, int>, VertexHandle> vid;
  for (int a = -outer; a <= outer; ++a) {
    for (int b = -outer; b <= outer; ++b) {
      if (norm(a, b) > outer) continue;
      const double x = (a + 0.5 * b) * h, y = b * std::sqrt(3.0) / 2 * h;
      vid[{a, b}] = c.surface.add_vertex(stretch == 1.0 ? Vec3d(x, y, 0) : Vec3d(-y, x * stretch, 0));
    }
  }
  std::vector<int> faces;
  auto add = [&](std::pair<int, int> p, std::pair<int, int> q, std::pair<int, int> r) {
    if (!vid.count(p) || !vid.count(q) || !vid.count(r)) return;
    const auto f = c.surface.add_face(vid[p], vid[q], vid[r]);
    const int m = std::max({norm(p.first, p.second), norm(q.first, q.second), norm(r.first, r.second)});
    if (m <= rings) faces.push_back(f.idx());
  };
  for (int a = -outer; a <= outer; ++a) {
    for (int b = -outer; b <= outer; ++b) {
      add({a, b}, {a + 1, b}, {a, b + 1});
      add({a + 1, b}, {a + 1, b + 1}, {a, b + 1});
    }
  }
  c.region = make_region(c.surface, faces, site, Frame{});
  return c;
}

//! A planar diamond (rhombus) with half-diagonals a along x and b along y
//! (b > a: the anisotropic alpha > 0 shape), an n x n grid inside, embedded
//! in a grid 1.5 times larger.
inline RegionCase diamond_case(double a = 0.6, double b = 1.2, int n = 8) {
  RegionCase c;
  const int g = n / 2 * 3 / 2;  // grid half-size in cells; the region has n/2 cells each side of 0
  std::map<std::pair<int, int>, VertexHandle> vid;
  for (int i = -g; i <= g; ++i) {
    for (int j = -g; j <= g; ++j) {
      const double u = 2.0 * i / n, v = 2.0 * j / n;
      vid[{i, j}] = c.surface.add_vertex(Vec3d(a * (u - v) / 2, b * (u + v) / 2, 0));
    }
  }
  std::vector<int> faces;
  for (int i = -g; i < g; ++i) {
    for (int j = -g; j < g; ++j) {
      const bool inside = i >= -n / 2 && i + 1 <= n / 2 && j >= -n / 2 && j + 1 <= n / 2;
      const auto f0 = c.surface.add_face(vid[{i, j}], vid[{i + 1, j}], vid[{i + 1, j + 1}]);
      const auto f1 = c.surface.add_face(vid[{i, j}], vid[{i + 1, j + 1}], vid[{i, j + 1}]);
      if (inside) {
        faces.push_back(f0.idx());
        faces.push_back(f1.idx());
      }
    }
  }
  c.region = make_region(c.surface, faces, Vec3d(0, 0, 0), Frame{});
  return c;
}

//! A spherical cap of the sphere of radius `r` about the north pole: rings of
//! `per_ring` vertices every `step` radians of polar angle; the region has
//! `region_rings` rings, the surface two more. Site at the pole, o_z = +z.
inline RegionCase cap_case(int region_rings, double step, double r = 1.0, int per_ring = 24) {
  RegionCase c;
  const int rings = region_rings + 2;
  std::vector<std::vector<VertexHandle>> ring(rings + 1);
  ring[0].push_back(c.surface.add_vertex(Vec3d(0, 0, r)));
  for (int k = 1; k <= rings; ++k) {
    const double phi = k * step;
    for (int j = 0; j < per_ring; ++j) {
      const double lam = 2 * M_PI * j / per_ring;
      ring[k].push_back(c.surface.add_vertex(
          Vec3d(r * std::sin(phi) * std::cos(lam), r * std::sin(phi) * std::sin(lam), r * std::cos(phi))));
    }
  }
  std::vector<int> faces;
  for (int j = 0; j < per_ring; ++j) {
    faces.push_back(c.surface.add_face(ring[0][0], ring[1][j], ring[1][(j + 1) % per_ring]).idx());
  }
  for (int k = 1; k < rings; ++k) {
    for (int j = 0; j < per_ring; ++j) {
      const int jn = (j + 1) % per_ring;
      const auto f0 = c.surface.add_face(ring[k][j], ring[k + 1][j], ring[k + 1][jn]);
      const auto f1 = c.surface.add_face(ring[k][j], ring[k + 1][jn], ring[k][jn]);
      if (k < region_rings) {
        faces.push_back(f0.idx());
        faces.push_back(f1.idx());
      }
    }
  }
  c.region = make_region(c.surface, faces, Vec3d(0, 0, r), Frame{});
  return c;
}

//! A square skirt [-half, half]^2 (an n x n grid at z = 0) with raised bumps
//! z = height cos^2(pi d / (2 radius)) inside each (centre, radius). With
//! `uv` the halfedges carry texcoords (x, y) / (2 half) + 0.5.
struct Bump {
  Vec2d centre;
  double radius;
  double height;
};
inline Proxy bump_proxy(const std::vector<Bump>& bumps = {{Vec2d(0, 0), 0.45, 0.3}}, int n = 24, double half = 1.0,
                        bool uv = false, const std::string& name = "bump") {
  Proxy p;
  p.name = name;
  p.has_uv = uv;
  if (uv) p.mesh.request_halfedge_texcoords2D();
  std::vector<VertexHandle> v;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const double x = -half + 2 * half * i / n, y = -half + 2 * half * j / n;
      double z = 0;
      for (const Bump& b : bumps) {
        const double d = (Vec2d(x, y) - b.centre).norm();
        if (d < b.radius) z = std::max(z, b.height * std::pow(std::cos(M_PI * d / (2 * b.radius)), 2));
      }
      v.push_back(p.mesh.add_vertex(Vec3d(x, y, z)));
    }
  }
  auto id = [&](int i, int j) { return v[j * (n + 1) + i]; };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      p.mesh.add_face(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      p.mesh.add_face(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  }
  if (uv) {
    for (auto h : p.mesh.halfedges()) {
      const Vec3d q = p.mesh.point(p.mesh.to_vertex_handle(h));
      p.mesh.set_texcoord2D(h, Vec2d(q[0] / (2 * half) + 0.5, q[1] / (2 * half) + 0.5));
    }
  }
  return p;
}

//! Builds a TriMesh of a triangle list; adds failures (non-manifold or
//! inconsistently oriented faces) to `rejected`.
inline TriMesh to_trimesh(const std::vector<Vec3d>& points, const std::vector<Tri>& tris, int& rejected) {
  TriMesh m;
  std::vector<VertexHandle> vh;
  for (const Vec3d& p : points) vh.push_back(m.add_vertex(p));
  rejected = 0;
  for (const Tri& t : tris) {
    if (!m.add_face(vh[t[0]], vh[t[1]], vh[t[2]]).is_valid()) ++rejected;
  }
  return m;
}

//! The boundary loop of a triangle list in the faces' direction, starting at
//! `start`; empty when `start` is not on a boundary or the loop is not simple.
inline std::vector<int> triangle_boundary_from(const std::vector<Tri>& tris, int start) {
  std::map<std::pair<int, int>, int> count;
  for (const Tri& t : tris) {
    for (int k = 0; k < 3; ++k) count[{t[k], t[(k + 1) % 3]}]++;
  }
  std::map<int, int> next;
  for (const auto& [e, n] : count) {
    if (!count.count({e.second, e.first})) {
      if (next.count(e.first)) return {};  // pinched
      next[e.first] = e.second;
    }
  }
  std::vector<int> loop;
  if (!next.count(start)) return loop;
  int v = start;
  do {
    loop.push_back(v);
    v = next.at(v);
  } while (v != start && loop.size() <= next.size());
  if (loop.size() != next.size()) return {};  // more than one loop
  return loop;
}

}  // namespace scales::test
