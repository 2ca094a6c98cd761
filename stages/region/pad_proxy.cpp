//! Skirt padding (paper 4.1): a graded ring of flat triangles around a proxy,
//! meshed by CGAL's 2D constrained Delaunay refinement.

#include "stages/region/pad_proxy.h"

#include "engine/core/errors.h"
#include "engine/core/geometry2d.h"
#include "engine/mesh/graded_mesh_criteria.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_mesh_face_base_2.h>
#include <CGAL/Delaunay_mesh_vertex_base_2.h>
#include <CGAL/Delaunay_mesher_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2_algorithms.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <list>
#include <map>

namespace scales {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
//! >= 0: the outline position; -1: a point not yet numbered; <= -2: a new
//! point, proxy index -value - 2.
struct PadVertex {
  int value = -1;
};
using Vb = CGAL::Delaunay_mesh_vertex_base_2<Kernel, CGAL::Triangulation_vertex_base_with_info_2<PadVertex, Kernel>>;
using Fb = CGAL::Delaunay_mesh_face_base_2<Kernel>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Kernel, CGAL::Triangulation_data_structure_2<Vb, Fb>>;


double point_segment_distance(const Vec2d& p, const Vec2d& a, const Vec2d& b) {
  const Vec2d e = b - a;
  const double l2 = e.sqrnorm();
  const double t = l2 > 0 ? std::clamp(((p - a) | e) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * e)).norm();
}

double polygon_distance(const Vec2d& p, const std::vector<Vec2d>& poly) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, n = poly.size(); i < n; ++i) d = std::min(d, point_segment_distance(p, poly[i], poly[(i + 1) % n]));
  return d;
}

bool inside_polygon(const std::vector<Vec2d>& poly, const Vec2d& p) {
  std::vector<Kernel::Point_2> pts;
  pts.reserve(poly.size());
  for (const Vec2d& v : poly) pts.emplace_back(v[0], v[1]);
  return CGAL::bounded_side_2(pts.begin(), pts.end(), Kernel::Point_2(p[0], p[1]), Kernel()) == CGAL::ON_BOUNDED_SIDE;
}

//! The pad's size bound: edges as long as the outline's next to it, growing
//! by `growth` per unit of distance from it, at most `longest`.
struct PadSizing {
  const std::vector<Vec2d>* outline = nullptr;
  double near_edge = 1, growth = 0.5, longest = 1;
  double at(const Vec2d& p) const { return std::min(longest, near_edge + growth * polygon_distance(p, *outline)); }
};

//! The affine map xy -> uv that best fits (least squares) the proxy's UV
//! corners at its boundary vertices: extends a planar skirt UV layout.
Eigen::Matrix<double, 2, 3> boundary_uv_map(const PreparedProxy& proxy, const std::vector<Vec2d>& corner_uv) {
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 3, 2> atb = Eigen::Matrix<double, 3, 2>::Zero();
  for (std::size_t i = 0; i < proxy.outline_vertices.size(); ++i) {
    const Vec3d& p = proxy.points[proxy.outline_vertices[i]];
    const Eigen::Vector3d row(p[0], p[1], 1.0);
    ata += row * row.transpose();
    atb += row * Eigen::RowVector2d(corner_uv[i][0], corner_uv[i][1]);
  }
  const Eigen::Matrix<double, 3, 2> x = ata.ldlt().solve(atb);
  Eigen::Matrix<double, 2, 3> m = x.transpose();
  if (!m.allFinite()) m.setZero();
  return m;
}

}  // namespace

double fit_reach_bound(const std::vector<Vec2d>& poly) {
  const std::size_t n = poly.size();
  constexpr double kUnknown = std::numeric_limits<double>::infinity();
  if (n < 3) return kUnknown;
  double area2 = 0;
  Vec2d c(0, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double w = cross2(poly[i], poly[(i + 1) % n]);
    area2 += w;
    c += w * (poly[i] + poly[(i + 1) % n]);
  }
  if (!(area2 > 0)) return kUnknown;
  c /= 3 * area2;
  const Vec2d anchor = inside_polygon(poly, c) ? c : Vec2d(0, 0);
  if (!inside_polygon(poly, anchor)) return kUnknown;
  const double d = polygon_distance(anchor, poly);
  double diameter = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) diameter = std::max(diameter, (poly[i] - poly[j]).sqrnorm());
  }
  diameter = std::sqrt(diameter);
  return d > 0 ? 1.15 * diameter / d : kUnknown;
}

std::vector<Vec2d> projected_boundary(const TriMesh& surface, const Region& region) {
  std::vector<Vec2d> uv;
  uv.reserve(region.boundary.size());
  const Vec3d& p = region.site.position;
  for (int v : region.boundary) {
    const Vec3d d = surface.point(VertexHandle(v)) - p;
    uv.emplace_back(d | region.site.frame.ox, d | region.site.frame.oy);
  }
  return uv;
}

double fit_reach_bound(const TriMesh& surface, const Region& region) {
  const Vec3d& oz = region.site.frame.oz;
  for (int f : region.faces) {
    Vec3d q[3];
    int k = 0;
    for (auto v : surface.fv_range(FaceHandle(f))) q[k++] = surface.point(v);
    if (!((((q[1] - q[0]) % (q[2] - q[0])) | oz) > 0)) return std::numeric_limits<double>::infinity();
  }
  return fit_reach_bound(projected_boundary(surface, region));
}

double footprint_clearance(const PreparedProxy& proxy) {
  if (proxy.outline.size() < 3 || !inside_polygon(proxy.outline, proxy.safety_centroid)) return 0;
  return polygon_distance(proxy.safety_centroid, proxy.outline);
}

double safety_hull_radius(const PreparedProxy& proxy) {
  double r = 0;
  for (const Vec2d& p : proxy.safety_hull) r = std::max(r, (p - proxy.safety_centroid).norm());
  return r;
}

namespace {

//! The padding of one proxy, phase by phase (see pad_proxy).
class SkirtPadder {
public:
  SkirtPadder(PreparedProxy& proxy, double needed)
      : proxy_(proxy), needed_(needed), where_("proxy '" + proxy.name + "'"), n_(proxy.outline.size()) {}

  PadResult run() {
    PadResult result;
    result.needed = needed_;
    if (!(needed_ > 0) || n_ < 3) return result;
    if (proxy_.outline_vertices.size() != n_) throw InternalError(where_ + ": outline vertices not prepared");
    check_outline();
    if (footprint_clearance(proxy_) >= needed_) return result;
    const std::size_t first_tri = proxy_.triangles.size(), first_point = proxy_.points.size();
    mesh_ring();
    read_rim_uvs();
    add_ring_faces();
    split_rim_edges();
    proxy_.face_neighbor = compute_face_neighbors(proxy_.triangles);
    take_new_outline();
    result.padded = true;
    result.radius = radius_;
    result.added_triangles = static_cast<int>(proxy_.triangles.size() - first_tri);
    result.added_points = static_cast<int>(proxy_.points.size() - first_point);
    return result;
  }

private:
  void check_outline() {
    for (const Vec2d& p : proxy_.outline) rim_pts_.emplace_back(p[0], p[1]);
    if (!CGAL::is_simple_2(rim_pts_.begin(), rim_pts_.end(), Kernel())) {
      throw InvalidInput(where_ + ": its outer boundary, projected to the xy-plane, crosses itself; the skirt must "
                                  "be a flat ring at z = 0 around the raised part");
    }
  }

  //! The ring between the outline and a circle about the safety centroid
  //! around the needed disk, meshed by CGAL's Delaunay refinement with edges
  //! as long as the outline's next to it, growing outward.
  void mesh_ring() {
    const std::vector<Vec2d>& outline = proxy_.outline;
    const Vec2d z0 = proxy_.safety_centroid;
    double mean_edge = 0, reach = 0;
    for (std::size_t i = 0; i < n_; ++i) {
      mean_edge += (outline[(i + 1) % n_] - outline[i]).norm();
      reach = std::max(reach, (outline[i] - z0).norm());
    }
    mean_edge /= static_cast<double>(n_);
    radius_ = std::max(needed_, reach + 2 * mean_edge);
    const double longest = std::max(mean_edge, radius_ / 4);
    const int segments = std::max(24, static_cast<int>(std::ceil(2 * M_PI * radius_ / longest)));
    radius_ /= std::cos(M_PI / segments);  // the polygon's inradius holds the disk

    std::vector<Cdt::Vertex_handle> rim;
    for (std::size_t i = 0; i < n_; ++i) {
      auto v = cdt_.insert(rim_pts_[i]);
      v->info().value = static_cast<int>(i);
      rim.push_back(v);
    }
    for (std::size_t i = 0; i < n_; ++i) cdt_.insert_constraint(rim[i], rim[(i + 1) % n_]);
    for (int k = 0; k < segments; ++k) {
      const double a = 2 * M_PI * k / segments;
      circle_.push_back(cdt_.insert(Kernel::Point_2(z0[0] + radius_ * std::cos(a), z0[1] + radius_ * std::sin(a))));
    }
    for (int k = 0; k < segments; ++k) cdt_.insert_constraint(circle_[k], circle_[(k + 1) % segments]);
    if (static_cast<std::size_t>(cdt_.number_of_vertices()) != n_ + static_cast<std::size_t>(segments)) {
      throw InvalidInput(where_ + ": its outer boundary has repeated vertices in xy");
    }
    // The hole: a point inside the outline, the centroid of a safe proxy triangle.
    std::list<Kernel::Point_2> seeds;
    for (std::size_t f = 0; f < proxy_.triangles.size() && seeds.empty(); ++f) {
      if (!proxy_.face_safe[f]) continue;
      const Tri& t = proxy_.triangles[f];
      const Vec3d c = (proxy_.points[t[0]] + proxy_.points[t[1]] + proxy_.points[t[2]]) / 3.0;
      seeds.emplace_back(c[0], c[1]);
    }
    PadSizing sizing;
    sizing.outline = &outline;
    sizing.near_edge = mean_edge;
    sizing.longest = longest;
    const auto size_at = [&sizing](double x, double y) { return sizing.at(Vec2d(x, y)); };
    CGAL::refine_Delaunay_mesh_2(cdt_, seeds.begin(), seeds.end(),
                                 GradedSizeCriteria<Cdt, decltype(size_at)>(0.125, size_at));
  }

  //! Each outline edge's proxy triangle, and each outline vertex's UV in it.
  void read_rim_uvs() {
    has_uv_ = !proxy_.face_uv.empty();
    for (std::size_t f = 0; f < proxy_.triangles.size(); ++f) {
      for (int k = 0; k < 3; ++k) {
        if (proxy_.face_neighbor[f][k] < 0)
          rim_edge_[{proxy_.triangles[f][k], proxy_.triangles[f][(k + 1) % 3]}] = {static_cast<int>(f), k};
      }
    }
    rim_uv_.assign(n_, Vec2d(0, 0));
    for (std::size_t i = 0; i < n_; ++i) {
      const auto it = rim_edge_.find({proxy_.outline_vertices[i], proxy_.outline_vertices[(i + 1) % n_]});
      if (it == rim_edge_.end()) throw InternalError(where_ + ": outline edge " + std::to_string(i) + " is on no triangle");
      if (has_uv_) rim_uv_[i] = proxy_.face_uv[it->second.first][it->second.second];
    }
    if (has_uv_) uv_map_ = boundary_uv_map(proxy_, rim_uv_);
  }

  //! The proxy index of a ring vertex: its outline vertex, or a new point at z = 0.
  int point_index(Cdt::Vertex_handle v) {
    int& value = v->info().value;
    if (value >= 0) return proxy_.outline_vertices[value];
    if (value == -1) {
      value = -static_cast<int>(proxy_.points.size()) - 2;
      proxy_.points.emplace_back(v->point().x(), v->point().y(), 0.0);
      proxy_.point_over.push_back(0);
    }
    return -value - 2;
  }

  void add_ring_faces() {
    for (auto f = cdt_.finite_faces_begin(); f != cdt_.finite_faces_end(); ++f) {
      if (!f->is_in_domain()) continue;
      Tri t{};
      std::array<Vec2d, 3> uv{};
      for (int k = 0; k < 3; ++k) {
        const auto v = f->vertex(k);
        t[k] = point_index(v);
        if (!has_uv_) continue;
        if (v->info().value >= 0) {
          uv[k] = rim_uv_[v->info().value];
        } else {
          const Eigen::Vector2d u = uv_map_ * Eigen::Vector3d(v->point().x(), v->point().y(), 1.0);
          uv[k] = Vec2d(u[0], u[1]);
        }
      }
      proxy_.triangles.push_back(t);  // CGAL's faces are CCW
      proxy_.face_safe.push_back(1);
      proxy_.face_ground.push_back(1);
      if (has_uv_) proxy_.face_uv.push_back(uv);
    }
  }

  //! Refinement points on an outline edge: the proxy triangle on that edge is
  //! split into a fan from its third corner, so that the mesh stays conforming.
  void split_rim_edges() {
    std::map<std::pair<int, int>, std::vector<int>> splits;  // outline edge (a, b) -> new points on it
    for (auto v = cdt_.finite_vertices_begin(); v != cdt_.finite_vertices_end(); ++v) {
      if (v->info().value > -2) continue;
      for (std::size_t i = 0; i < n_; ++i) {
        const Kernel::Point_2& a = rim_pts_[i];
        const Kernel::Point_2& b = rim_pts_[(i + 1) % n_];
        if (CGAL::collinear(a, v->point(), b) && CGAL::collinear_are_strictly_ordered_along_line(a, v->point(), b)) {
          splits[{proxy_.outline_vertices[i], proxy_.outline_vertices[(i + 1) % n_]}].push_back(-v->info().value - 2);
        }
      }
    }
    for (auto& [edge, points] : splits) {
      const Vec3d& pa = proxy_.points[edge.first];
      std::sort(points.begin(), points.end(), [&](int x, int y) {
        return (proxy_.points[x] - pa).sqrnorm() < (proxy_.points[y] - pa).sqrnorm();
      });
      const auto [f, k] = rim_edge_.at(edge);
      const int c = proxy_.triangles[f][(k + 2) % 3];
      const std::array<Vec2d, 3> uv = has_uv_ ? proxy_.face_uv[f] : std::array<Vec2d, 3>{};
      const double length = (proxy_.points[edge.second] - pa).norm();
      std::vector<int> chain{edge.first};
      chain.insert(chain.end(), points.begin(), points.end());
      chain.push_back(edge.second);
      for (std::size_t s = 0; s + 1 < chain.size(); ++s) {
        std::array<Vec2d, 3> piece_uv{};
        for (int j = 0; j < 2 && has_uv_; ++j) {
          const double w = (proxy_.points[chain[s + j]] - pa).norm() / length;
          piece_uv[j] = uv[k] * (1 - w) + uv[(k + 1) % 3] * w;
        }
        piece_uv[2] = uv[(k + 2) % 3];
        const Tri piece{chain[s], chain[s + 1], c};
        if (s == 0) {
          proxy_.triangles[f] = piece;
          if (has_uv_) proxy_.face_uv[f] = piece_uv;
          continue;
        }
        proxy_.triangles.push_back(piece);
        proxy_.face_safe.push_back(proxy_.face_safe[f]);
        proxy_.face_ground.push_back(proxy_.face_ground[f]);
        if (has_uv_) proxy_.face_uv.push_back(piece_uv);
      }
    }
  }

  //! The new outline: the padded mesh's boundary loop (the circle, with any
  //! point the refinement put on it), CCW like the triangles' edges.
  void take_new_outline() {
    std::map<int, int> next_on_boundary;
    for (std::size_t f = 0; f < proxy_.triangles.size(); ++f) {
      for (int k = 0; k < 3; ++k) {
        if (proxy_.face_neighbor[f][k] < 0) next_on_boundary[proxy_.triangles[f][k]] = proxy_.triangles[f][(k + 1) % 3];
      }
    }
    proxy_.outline.clear();
    proxy_.outline_vertices.clear();
    const int start = point_index(circle_[0]);
    for (int v = start; proxy_.outline_vertices.empty() || v != start; v = next_on_boundary.at(v)) {
      if (proxy_.outline_vertices.size() > next_on_boundary.size())
        throw InternalError(where_ + ": the padded skirt's boundary is not one loop");
      proxy_.outline_vertices.push_back(v);
      proxy_.outline.emplace_back(proxy_.points[v][0], proxy_.points[v][1]);
    }
    if (proxy_.outline_vertices.size() != next_on_boundary.size())
      throw InternalError(where_ + ": the padded skirt has more than one boundary loop");
    for (const Vec3d& p : proxy_.points) {
      proxy_.bbox_min.minimize(Vec2d(p[0], p[1]));
      proxy_.bbox_max.maximize(Vec2d(p[0], p[1]));
    }
  }

  PreparedProxy& proxy_;
  const double needed_;
  const std::string where_;
  const std::size_t n_;  // outline vertices
  std::vector<Kernel::Point_2> rim_pts_;
  Cdt cdt_;
  std::vector<Cdt::Vertex_handle> circle_;
  double radius_ = 0;
  bool has_uv_ = false;
  std::map<std::pair<int, int>, std::pair<int, int>> rim_edge_;  // outline edge (a, b) -> (triangle, corner of a)
  std::vector<Vec2d> rim_uv_;
  Eigen::Matrix<double, 2, 3> uv_map_ = Eigen::Matrix<double, 2, 3>::Zero();
};

}  // namespace

PadResult pad_proxy(PreparedProxy& proxy, double needed) { return SkirtPadder(proxy, needed).run(); }

}  // namespace scales
