#pragma once
//! Fixtures for the restricted-Voronoi, CVT and region tests: sites built in
//! code (Fibonacci points on a sphere, a hexagonal lattice on a flat patch),
//! so that these tests do not depend on the spawning stage.

#include "engine/core/mesh.h"
#include "engine/core/squamation.h"
#include "engine/mesh/site_coloring.h"
#include "engine/mesh/surface_query.h"
#include "engine/proxies/builtin_shapes.h"
#include "stages/barrier/cvt.h"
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

//! The mean, over the sites with x in [x_lo, x_hi] and |y| <= y_half, of
//! M_yy / M_xx: each region's second moments (vertex-lumped areas) in its
//! site's frame; > 1 means elongated along o_y. `count`: how many sites.
struct MomentRatio {
  double mean = 0;
  int count = 0;
};
inline MomentRatio mean_moment_ratio(const TriMesh& surface, const VoronoiColoring& coloring,
                                     const std::vector<Site>& sites, double x_lo, double x_hi, double y_half) {
  const std::size_t ns = sites.size();
  std::vector<double> mxx(ns, 0), myy(ns, 0);
  for (auto f : surface.faces()) {
    const double a = surface.calc_face_area(f) / 3;
    for (auto v : surface.fv_range(f)) {
      const int site = coloring.site[v.idx()];
      const Vec3d d = surface.point(v) - sites[site].position;
      mxx[site] += a * std::pow(OpenMesh::dot(d, sites[site].frame.ox), 2);
      myy[site] += a * std::pow(OpenMesh::dot(d, sites[site].frame.oy), 2);
    }
  }
  MomentRatio out;
  double sum = 0;
  for (std::size_t i = 0; i < ns; ++i) {
    const Vec3d& p = sites[i].position;
    if (p[0] < x_lo || p[0] > x_hi || std::abs(p[1]) > y_half) continue;  // away from the patch's rim
    sum += myy[i] / mxx[i];
    ++out.count;
  }
  out.mean = out.count > 0 ? sum / out.count : 0.0;
  return out;
}

//! Lloyd's algorithm as cvt.h states it, with nothing saved: every step a
//! full colouring and a projection of every non-lateral site. run_cvt must
//! give the same sites and energies, bit for bit. With `factor` (per vertex of
//! `surface`), the weighted CVT of a sizing field: vertex masses times f^-4,
//! and each moved site's size is f at its point (1 when `scale_alpha` is false).
inline std::vector<double> reference_lloyd(const TriMesh& surface, const std::vector<char>& in_region,
                                           const SurfaceQuery& query, std::vector<Site>& sites,
                                           const DirectionAt& dir, const CvtParams& params,
                                           const std::vector<double>* factor = nullptr, bool scale_alpha = true) {
  const int nv = static_cast<int>(surface.n_vertices());
  std::vector<double> mass(nv, 0.0);
  for (auto f : surface.faces()) {
    if (!in_region[f.idx()]) continue;
    auto h = surface.halfedge_handle(f);
    const Vec3d a = surface.point(surface.from_vertex_handle(h));
    const Vec3d b = surface.point(surface.to_vertex_handle(h));
    const Vec3d c = surface.point(surface.to_vertex_handle(surface.next_halfedge_handle(h)));
    const double third = OpenMesh::cross(b - a, c - a).norm() / 6.0;
    for (auto v : surface.fv_range(f)) mass[v.idx()] += third;
  }
  if (factor)
    for (int v = 0; v < nv; ++v) {
      const double f2 = (*factor)[v] * (*factor)[v];
      mass[v] /= f2 * f2;
    }
  auto energy = [&](const VoronoiColoring& c) {
    double e = 0;
    for (int v = 0; v < nv; ++v)
      if (c.site[v] >= 0) e += mass[v] * c.distance[v] * c.distance[v];
    return e;
  };
  VoronoiColoring col = color_vertices(surface, in_region, sites, params.alpha);
  std::vector<double> out{energy(col)};
  for (int it = 1; it <= params.max_iterations; ++it) {
    std::vector<Site> next_sites = sites;
    for (int i = 0; i < static_cast<int>(sites.size()); ++i) {
      if (sites[i].lateral) continue;
      double m = 0, e_old = 0;
      Vec3d c(0, 0, 0);
      for (int v = 0; v < nv; ++v)
        if (col.site[v] == i) {
          m += mass[v];
          c += mass[v] * surface.point(VertexHandle(v));
          e_old += mass[v] * col.distance[v] * col.distance[v];
        }
      if (!(m > 0)) continue;
      const SurfacePoint q = query.closest_point(c / m);
      Site next = sites[i];
      next.position = q.point;
      next.frame.oz = query.normal_at(q);
      const Vec3d d = dir(q, next.frame.oz);
      next.frame.ox = (d - OpenMesh::dot(d, next.frame.oz) * next.frame.oz).normalized();
      next.frame.oy = OpenMesh::cross(next.frame.oz, next.frame.ox);
      if (factor) {
        double f = 0;
        int k = 0;
        for (auto v : surface.fv_range(q.face)) f += q.barycentric[k++] * (*factor)[v.idx()];
        next.size = scale_alpha ? f : 1.0;
      }
      double e_new = 0;
      for (int v = 0; v < nv; ++v)
        if (col.site[v] == i) {
          const double dist = site_distance(surface.point(VertexHandle(v)), next, params.alpha);
          e_new += mass[v] * dist * dist;
        }
      if (!(e_new > e_old)) next_sites[i] = next;
    }
    sites = next_sites;
    col = color_vertices(surface, in_region, sites, params.alpha);
    out.push_back(energy(col));
    if (std::abs(out[out.size() - 2] - out.back()) / out.back() < params.tolerance) break;
  }
  return out;
}

}  // namespace scales::test
