//! Proxy preparation (paper 4.1): the safety region and its hull, the footprint.

#include "stages/region/prepare_proxy.h"

#include "engine/core/errors.h"
#include "engine/core/geometry2d.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/convex_hull_2.h>

#include <algorithm>
#include <cmath>

namespace scales {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

Vec2d xy(const Vec3d& p) { return Vec2d(p[0], p[1]); }

//! The boundary loops of the mesh as vertex-index loops.
std::vector<std::vector<int>> boundary_loops(const TriMesh& mesh) {
  std::vector<std::vector<int>> loops;
  std::vector<char> seen(mesh.n_halfedges(), 0);
  for (auto h : mesh.halfedges()) {
    if (!mesh.is_boundary(h) || seen[h.idx()]) continue;
    std::vector<int> loop;
    auto c = h;
    do {
      seen[c.idx()] = 1;
      loop.push_back(mesh.from_vertex_handle(c).idx());
      c = mesh.next_halfedge_handle(c);
    } while (c != h && loop.size() <= mesh.n_halfedges());
    loops.push_back(std::move(loop));
  }
  return loops;
}

using Triangle3 = K::Triangle_3;
using Primitive = CGAL::AABB_triangle_primitive<K, std::vector<Triangle3>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

//! What lies below what: per face, 1 when it faces up (CCW seen from +z) and
//! nothing of the proxy lies below it, so that a cut boundary point projected
//! along z lands on it and not on a face above it (an overhang); per point,
//! 1 when something lies below it. Vertical segments go down from seven
//! points of each face (its centroid, points inset from its corners and edge
//! midpoints) and from each point, just below it, against every face.
struct Layers {
  std::vector<char> face_ground, point_over;
};

Layers layers(const std::vector<Vec3d>& points, const std::vector<Tri>& triangles) {
  std::vector<Triangle3> soup;
  soup.reserve(triangles.size());
  double lo = 0, hi = 0;
  for (const Vec3d& p : points) lo = std::min(lo, p[2]), hi = std::max(hi, p[2]);
  for (const Tri& t : triangles) {
    const Vec3d &a = points[t[0]], &b = points[t[1]], &c = points[t[2]];
    soup.emplace_back(K::Point_3(a[0], a[1], a[2]), K::Point_3(b[0], b[1], b[2]), K::Point_3(c[0], c[1], c[2]));
  }
  const Tree tree(soup.begin(), soup.end());
  const double below = lo - 1 - (hi - lo), eps = 1e-7 * (1 + hi - lo);
  auto covered = [&](const Vec3d& p) {
    if (p[2] <= lo + eps) return false;  // on the lowest plane: nothing is below
    return tree.do_intersect(K::Segment_3(K::Point_3(p[0], p[1], p[2] - eps), K::Point_3(p[0], p[1], below)));
  };
  Layers out;
  out.face_ground.assign(triangles.size(), 0);
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    const Tri& t = triangles[f];
    if (!(cross2(xy(points[t[1]]) - xy(points[t[0]]), xy(points[t[2]]) - xy(points[t[0]])) > 0)) continue;
    const Vec3d c = (points[t[0]] + points[t[1]] + points[t[2]]) / 3.0;
    bool over = covered(c);
    for (int k = 0; k < 3 && !over; ++k) {
      over = covered(c + 0.9 * (points[t[k]] - c)) ||
             covered(c + 0.9 * (0.5 * (points[t[k]] + points[t[(k + 1) % 3]]) - c));
    }
    out.face_ground[f] = over ? 0 : 1;
  }
  out.point_over.resize(points.size());
  for (std::size_t v = 0; v < points.size(); ++v) out.point_over[v] = covered(points[v]) ? 1 : 0;
  return out;
}

}  // namespace

PreparedProxy prepare_proxy(const Proxy& proxy, int id, double safety_height) {
  const TriMesh& mesh = proxy.mesh;
  const std::string where = "proxy '" + proxy.name + "'";
  if (mesh.n_faces() == 0) throw InvalidInput(where + ": has no faces");

  PreparedProxy out;
  out.id = id;
  out.name = proxy.name;
  out.genus = proxy.genus;
  out.reach_above = proxy.reach_above;
  out.points.reserve(mesh.n_vertices());
  for (auto v : mesh.vertices()) out.points.push_back(mesh.point(v));

  out.triangles.reserve(mesh.n_faces());
  if (proxy.has_uv) out.face_uv.reserve(mesh.n_faces());
  for (auto f : mesh.faces()) {
    Tri t{};
    std::array<Vec2d, 3> uv{};
    int k = 0;
    // Walk the face's halfedges so that each corner's texcoord pairs with its vertex.
    for (auto h : mesh.fh_range(f)) {
      if (k == 3) throw InvalidInput(where + ": face " + std::to_string(f.idx()) + " is not a triangle");
      t[k] = mesh.to_vertex_handle(h).idx();
      if (proxy.has_uv) uv[k] = mesh.texcoord2D(h);
      ++k;
    }
    if (k != 3) throw InvalidInput(where + ": face " + std::to_string(f.idx()) + " is not a triangle");
    out.triangles.push_back(t);
    if (proxy.has_uv) out.face_uv.push_back(uv);
  }

  // Orientation: CCW from +z as a whole (single faces of spines may face sideways).
  double projected = 0;
  for (const Tri& t : out.triangles) {
    projected += cross2(xy(out.points[t[1]]) - xy(out.points[t[0]]), xy(out.points[t[2]]) - xy(out.points[t[0]]));
  }
  if (projected < 0) {
    for (Tri& t : out.triangles) std::swap(t[1], t[2]);
    for (auto& uv : out.face_uv) std::swap(uv[1], uv[2]);
  }

  out.face_neighbor = compute_face_neighbors(out.triangles);

  // Safety region: a face may be cut when none of its vertices is above the
  // height, it faces up (CCW seen from +z) and nothing of the proxy is below
  // it: the cut projects along z onto this ground layer, never onto an
  // overhang or the underside of a raised part.
  std::vector<char> low(out.triangles.size(), 0);
  for (std::size_t f = 0; f < out.triangles.size(); ++f) {
    const Tri& t = out.triangles[f];
    const Vec3d &a = out.points[t[0]], &b = out.points[t[1]], &c = out.points[t[2]];
    low[f] = a[2] <= safety_height && b[2] <= safety_height && c[2] <= safety_height;
  }
  Layers layered = layers(out.points, out.triangles);
  out.face_safe.resize(out.triangles.size());
  for (std::size_t f = 0; f < out.triangles.size(); ++f) out.face_safe[f] = low[f] && layered.face_ground[f];
  out.face_ground = std::move(layered.face_ground);
  out.point_over = std::move(layered.point_over);
  out.has_overhang = std::count(out.point_over.begin(), out.point_over.end(), 1) > 0;
  const int n_safe = static_cast<int>(std::count(out.face_safe.begin(), out.face_safe.end(), 1));
  if (n_safe == 0) {
    throw InvalidInput(where + ": no safe face (every face has a vertex above the safety height " +
                       std::to_string(safety_height) + ", faces down or lies over another part of the proxy)");
  }
  if (n_safe == static_cast<int>(out.triangles.size())) {
    throw InvalidInput(where + ": nothing protrudes above the safety height " + std::to_string(safety_height));
  }

  // Safety boundary: edges of unsafe faces whose other side is safe or the proxy boundary.
  for (auto e : mesh.edges()) {
    const auto h0 = mesh.halfedge_handle(e, 0), h1 = mesh.halfedge_handle(e, 1);
    const auto f0 = mesh.face_handle(h0), f1 = mesh.face_handle(h1);
    const int s0 = f0.is_valid() ? out.face_safe[f0.idx()] : 1;
    const int s1 = f1.is_valid() ? out.face_safe[f1.idx()] : 1;
    if (s0 == s1) continue;
    out.safety_boundary.push_back({xy(mesh.point(mesh.from_vertex_handle(h0))), xy(mesh.point(mesh.to_vertex_handle(h0)))});
  }

  // Centroid of the unsafe part, weighted by 3D area: raised parts can be
  // vertical (a spine's flanks project to nothing) yet are what must be kept.
  // Only what lies below proxy.reach_above counts (an imbricate scale's free
  // rear may reach past the cell): its faces' vertices below that height and
  // the points where their edges cross it.
  const double reach = proxy.reach_above;
  double wsum = 0;
  Vec2d c(0, 0);
  std::vector<K::Point_2> unsafe_points;
  for (std::size_t f = 0; f < out.triangles.size(); ++f) {
    if (out.face_safe[f]) continue;
    const Tri& t = out.triangles[f];
    const Vec3d& a = out.points[t[0]];
    const Vec3d& b = out.points[t[1]];
    const Vec3d& d = out.points[t[2]];
    if (std::min({a[2], b[2], d[2]}) > reach) continue;
    const double w = 0.5 * ((b - a) % (d - a)).norm();
    c += w * xy((a + b + d) / 3.0);
    wsum += w;
    for (int k = 0; k < 3; ++k) {
      const Vec3d& p = out.points[t[k]];
      const Vec3d& q = out.points[t[(k + 1) % 3]];
      if (p[2] <= reach) unsafe_points.emplace_back(p[0], p[1]);
      if ((p[2] < reach) != (q[2] < reach)) {
        const Vec3d x = p + (q - p) * ((reach - p[2]) / (q[2] - p[2]));
        unsafe_points.emplace_back(x[0], x[1]);
      }
    }
  }
  if (!(wsum > 0)) throw InvalidInput(where + ": the raised part has zero area");
  out.safety_centroid = c / wsum;

  std::vector<K::Point_2> hull;
  CGAL::convex_hull_2(unsafe_points.begin(), unsafe_points.end(), std::back_inserter(hull));  // CCW
  out.safety_hull.reserve(hull.size());
  for (const auto& p : hull) out.safety_hull.emplace_back(p.x(), p.y());
  if (out.safety_hull.size() < 3) throw InvalidInput(where + ": the raised part has no extent in xy");

  out.bbox_min = out.bbox_max = xy(out.points[0]);
  for (const Vec3d& p : out.points) {
    for (int k = 0; k < 2; ++k) {
      out.bbox_min[k] = std::min(out.bbox_min[k], p[k]);
      out.bbox_max[k] = std::max(out.bbox_max[k], p[k]);
    }
  }

  // Footprint: the boundary loop of largest projected area, made CCW.
  auto loops = boundary_loops(mesh);
  if (loops.empty()) throw InvalidInput(where + ": has no boundary (a proxy must be open at z = 0)");
  auto loop_xy = [&](const std::vector<int>& loop) {
    std::vector<Vec2d> poly;
    poly.reserve(loop.size());
    for (int v : loop) poly.push_back(xy(out.points[v]));
    return poly;
  };
  std::size_t best = 0;
  for (std::size_t i = 1; i < loops.size(); ++i) {
    if (std::abs(signed_area(loop_xy(loops[i]))) > std::abs(signed_area(loop_xy(loops[best])))) best = i;
  }
  out.outline_vertices = std::move(loops[best]);
  out.outline = loop_xy(out.outline_vertices);
  if (signed_area(out.outline) < 0) {
    std::reverse(out.outline.begin(), out.outline.end());
    std::reverse(out.outline_vertices.begin(), out.outline_vertices.end());
  }
  return out;
}

}  // namespace scales
