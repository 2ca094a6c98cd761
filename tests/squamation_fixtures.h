#pragma once
//! Fixtures for the restricted-Voronoi, CVT and region tests: sites built in
//! code (Fibonacci points on a sphere, a hexagonal lattice on a flat patch),
//! so that these tests do not depend on the spawning stage.

#include "engine/builtin_shapes.h"
#include "engine/mesh.h"
#include "engine/squamation.h"
#include "stages/barrier/voronoi.h"

#include <cmath>
#include <map>
#include <vector>

namespace scales::test {

inline TriMesh sphere_mesh(int subdivisions, double radius = 1.0) {
  return make_builtin_shape("sphere", {{"radius", radius}, {"subdivisions", double(subdivisions)}});
}

//! A frame with o_z = n and o_x the tangent part of `dir` (or of another axis).
inline Frame tangent_frame(const Vec3d& n_in, const Vec3d& dir) {
  Frame f;
  f.oz = n_in.normalized();
  Vec3d x = dir - OpenMesh::dot(dir, f.oz) * f.oz;
  if (x.norm() < 1e-6) {
    const Vec3d other = std::abs(f.oz[0]) < 0.9 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0);
    x = other - OpenMesh::dot(other, f.oz) * f.oz;
  }
  f.ox = x.normalized();
  f.oy = OpenMesh::cross(f.oz, f.ox);
  return f;
}

//! The latitude direction on a sphere (ez x n), a smooth field away from the poles.
inline Vec3d latitude(const Vec3d& n) { return OpenMesh::cross(Vec3d(0, 0, 1), n); }

//! n Fibonacci points on the sphere of `radius` (positions on the exact sphere;
//! callers that need them on the mesh project them), frames along latitudes.
//! `jitter` in [0, 1) displaces them pseudo-randomly by that fraction of the spacing.
inline std::vector<Site> fibonacci_sites(int n, double radius = 1.0, double jitter = 0.0) {
  std::vector<Site> sites(n);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  const double spacing = std::sqrt(4 * M_PI / n);
  unsigned state = 12345u;
  auto rnd = [&] {
    state = state * 1664525u + 1013904223u;
    return (state >> 8) / double(1u << 24) - 0.5;
  };
  for (int i = 0; i < n; ++i) {
    const double z = 1 - (2.0 * i + 1) / n;
    const double r = std::sqrt(1 - z * z);
    Vec3d p(r * std::cos(golden * i), r * std::sin(golden * i), z);
    p += jitter * spacing * Vec3d(rnd(), rnd(), rnd());
    p.normalize();
    sites[i].position = radius * p;
    sites[i].frame = tangent_frame(p, latitude(p));
  }
  return sites;
}

//! Sites of a hexagonal lattice of `spacing` in z = 0 within |x|, |y| <= half,
//! frame o_x = e_x, o_y = e_y, o_z = e_z.
inline std::vector<Site> lattice_sites(double spacing, double half) {
  std::vector<Site> sites;
  const double dy = spacing * std::sqrt(3.0) / 2;
  for (int j = 0; -half + j * dy <= half + 1e-12; ++j)
    for (int i = 0;; ++i) {
      const double x = -half + i * spacing + ((j % 2) ? spacing / 2 : 0.0);
      if (x > half + 1e-12) break;
      Site s;
      s.position = Vec3d(x, -half + j * dy, 0);
      sites.push_back(s);
    }
  return sites;
}

//! The reference colouring: every site tried for every vertex, with the same
//! normal guard and tie rule as color_vertices.
inline std::vector<int> brute_force_coloring(const TriMesh& mesh, const std::vector<char>& in_region,
                                             const std::vector<Site>& sites, double alpha) {
  std::vector<int> out(mesh.n_vertices(), -1);
  for (auto v : mesh.vertices()) {
    bool touches = false;
    Vec3d n(0, 0, 0);
    for (auto f : mesh.vf_range(v)) {
      touches = touches || in_region[f.idx()];
      auto h = mesh.halfedge_handle(f);
      const Vec3d a = mesh.point(mesh.from_vertex_handle(h)), b = mesh.point(mesh.to_vertex_handle(h));
      const Vec3d c = mesh.point(mesh.to_vertex_handle(mesh.next_halfedge_handle(h)));
      n += OpenMesh::cross(b - a, c - a);
    }
    if (!touches) continue;
    n.normalize();
    for (int pass = 0; pass < 2 && out[v.idx()] < 0; ++pass) {
      double best = 1e300;
      for (int s = 0; s < static_cast<int>(sites.size()); ++s) {
        if (pass == 0 && OpenMesh::dot(n, sites[s].frame.oz) < kOpposingNormal) continue;
        const double d = site_distance(mesh.point(v), sites[s], alpha);
        if (d < best) {
          best = d;
          out[v.idx()] = s;
        }
      }
    }
  }
  return out;
}

//! Neighbour counts per site from the site graph.
inline std::vector<int> neighbour_counts(const SiteGraph& g, int n_sites) {
  std::vector<int> count(n_sites, 0);
  for (const auto& e : g.edges) {
    ++count[e[0]];
    ++count[e[1]];
  }
  return count;
}

}  // namespace scales::test
