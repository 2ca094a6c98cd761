//! Skirt padding (paper 4.1): a graded ring of flat triangles around a proxy,
//! meshed by CGAL's 2D constrained Delaunay refinement.

#include "stages/region/pad_proxy.h"

#include "engine/errors.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_mesh_face_base_2.h>
#include <CGAL/Delaunay_mesh_size_criteria_2.h>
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

double cross2(const Vec2d& a, const Vec2d& b) { return a[0] * b[1] - a[1] * b[0]; }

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

//! CGAL's size criteria with the pad's varying size bound (longest edge
//! against the bound at the centroid), and the angle bound of the mesher.
class PadCriteria : public CGAL::Delaunay_mesh_size_criteria_2<Cdt> {
public:
  using Base = CGAL::Delaunay_mesh_size_criteria_2<Cdt>;
  using Quality = Base::Quality;

  PadCriteria(double aspect_bound, const PadSizing& sizing)
      : CGAL::Delaunay_mesh_criteria_2<Cdt>(aspect_bound), Base(aspect_bound, 1.0), sizing_(&sizing) {}

  class Is_bad : public Base::Is_bad {
  public:
    Is_bad(const PadCriteria& c) : Base::Is_bad(c.bound(), 1.0, c.traits), sizing_(c.sizing_) {}
    using Base::Is_bad::operator();
    CGAL::Mesh_2::Face_badness operator()(const Cdt::Face_handle& fh, Quality& q) const {
      const Kernel::Point_2& pa = fh->vertex(0)->point();
      const Kernel::Point_2& pb = fh->vertex(1)->point();
      const Kernel::Point_2& pc = fh->vertex(2)->point();
      double e[3] = {CGAL::squared_distance(pb, pc), CGAL::squared_distance(pc, pa), CGAL::squared_distance(pa, pb)};
      std::sort(e, e + 3);
      const double h = sizing_->at(Vec2d((pa.x() + pb.x() + pc.x()) / 3, (pa.y() + pb.y() + pc.y()) / 3));
      q.second = e[2] / (h * h);
      if (q.size() > 1) {
        q.first = 1;
        return CGAL::Mesh_2::IMPERATIVELY_BAD;
      }
      const double area = 2 * CGAL::area(pa, pb, pc);
      q.first = area * area / (e[2] * e[1]);  // squared sine of the smallest angle
      return q.sine() < this->B ? CGAL::Mesh_2::BAD : CGAL::Mesh_2::NOT_BAD;
    }

  private:
    const PadSizing* sizing_;
  };

  Is_bad is_bad_object() const { return Is_bad(*this); }

private:
  const PadSizing* sizing_;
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

PadResult pad_proxy(PreparedProxy& proxy, double needed) {
  PadResult result;
  result.needed = needed;
  const std::vector<Vec2d>& outline = proxy.outline;
  const std::size_t n = outline.size();
  if (!(needed > 0) || n < 3) return result;
  const std::string where = "proxy '" + proxy.name + "'";
  if (proxy.outline_vertices.size() != n) throw InternalError(where + ": outline vertices not prepared");
  const Vec2d z0 = proxy.safety_centroid;

  std::vector<Kernel::Point_2> outline_pts;
  for (const Vec2d& p : outline) outline_pts.emplace_back(p[0], p[1]);
  if (!CGAL::is_simple_2(outline_pts.begin(), outline_pts.end(), Kernel())) {
    throw InvalidInput(where + ": its outer boundary, projected to the xy-plane, crosses itself; the skirt must be a "
                               "flat ring at z = 0 around the raised part");
  }
  if (footprint_clearance(proxy) >= needed) return result;

  // The outer circle: around the needed disk and the whole outline.
  double mean_edge = 0, reach = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mean_edge += (outline[(i + 1) % n] - outline[i]).norm();
    reach = std::max(reach, (outline[i] - z0).norm());
  }
  mean_edge /= static_cast<double>(n);
  PadSizing sizing;
  sizing.outline = &outline;
  sizing.near_edge = mean_edge;
  sizing.growth = 0.5;
  double radius = std::max(needed, reach + 2 * mean_edge);
  sizing.longest = std::max(mean_edge, radius / 4);
  const int segments = std::max(24, static_cast<int>(std::ceil(2 * M_PI * radius / sizing.longest)));
  radius /= std::cos(M_PI / segments);  // the polygon's inradius holds the disk

  Cdt cdt;
  std::vector<Cdt::Vertex_handle> rim;
  for (std::size_t i = 0; i < n; ++i) {
    auto v = cdt.insert(outline_pts[i]);
    v->info().value = static_cast<int>(i);
    rim.push_back(v);
  }
  for (std::size_t i = 0; i < n; ++i) cdt.insert_constraint(rim[i], rim[(i + 1) % n]);
  std::vector<Cdt::Vertex_handle> circle;
  for (int k = 0; k < segments; ++k) {
    const double a = 2 * M_PI * k / segments;
    auto v = cdt.insert(Kernel::Point_2(z0[0] + radius * std::cos(a), z0[1] + radius * std::sin(a)));
    circle.push_back(v);
  }
  for (int k = 0; k < segments; ++k) cdt.insert_constraint(circle[k], circle[(k + 1) % segments]);
  if (static_cast<std::size_t>(cdt.number_of_vertices()) != n + static_cast<std::size_t>(segments)) {
    throw InvalidInput(where + ": its outer boundary has repeated vertices in xy");
  }
  // A point inside the outline: the centroid of a safe proxy triangle.
  std::list<Kernel::Point_2> seeds;
  for (std::size_t f = 0; f < proxy.triangles.size() && seeds.empty(); ++f) {
    if (!proxy.face_safe[f]) continue;
    const Tri& t = proxy.triangles[f];
    const Vec3d c = (proxy.points[t[0]] + proxy.points[t[1]] + proxy.points[t[2]]) / 3.0;
    seeds.emplace_back(c[0], c[1]);
  }
  CGAL::refine_Delaunay_mesh_2(cdt, seeds.begin(), seeds.end(), PadCriteria(0.125, sizing));

  // Points: outline vertices keep their proxy index; new ones are appended.
  const bool has_uv = !proxy.face_uv.empty();
  std::vector<Vec2d> corner_uv(n, Vec2d(0, 0));  // per outline vertex: its UV in the boundary triangle
  std::map<std::pair<int, int>, std::pair<int, int>> boundary_edge;  // (a, b) -> (triangle, corner of a)
  for (std::size_t f = 0; f < proxy.triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (proxy.face_neighbor.empty() || proxy.face_neighbor[f][k] < 0) {
        boundary_edge[{proxy.triangles[f][k], proxy.triangles[f][(k + 1) % 3]}] = {static_cast<int>(f), k};
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const int a = proxy.outline_vertices[i], b = proxy.outline_vertices[(i + 1) % n];
    const auto it = boundary_edge.find({a, b});
    if (it == boundary_edge.end()) throw InternalError(where + ": outline edge " + std::to_string(i) + " is on no triangle");
    if (has_uv) corner_uv[i] = proxy.face_uv[it->second.first][it->second.second];
  }
  const Eigen::Matrix<double, 2, 3> uv_map = has_uv ? boundary_uv_map(proxy, corner_uv) : Eigen::Matrix<double, 2, 3>::Zero();
  auto uv_at = [&](const Vec2d& p) {
    const Eigen::Vector2d u = uv_map * Eigen::Vector3d(p[0], p[1], 1.0);
    return Vec2d(u[0], u[1]);
  };

  const int first_new = static_cast<int>(proxy.points.size());
  auto point_index = [&](Cdt::Vertex_handle v) {
    if (v->info().value >= 0) return proxy.outline_vertices[v->info().value];
    if (v->info().value == -1) {
      v->info().value = -static_cast<int>(proxy.points.size()) - 2;
      proxy.points.emplace_back(v->point().x(), v->point().y(), 0.0);
      proxy.point_over.push_back(0);
    }
    return -v->info().value - 2;
  };
  const std::size_t first_tri = proxy.triangles.size();
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    if (!f->is_in_domain()) continue;
    Tri t{};
    std::array<Vec2d, 3> uv{};
    for (int k = 0; k < 3; ++k) {
      const auto v = f->vertex(k);
      t[k] = point_index(v);
      uv[k] = v->info().value >= 0 ? corner_uv[v->info().value] : uv_at(Vec2d(v->point().x(), v->point().y()));
    }
    proxy.triangles.push_back(t);  // CGAL's faces are CCW
    proxy.face_safe.push_back(1);
    proxy.face_ground.push_back(1);
    if (has_uv) proxy.face_uv.push_back(uv);
  }

  // Refinement points on an outline edge: split the proxy's triangle there too.
  std::map<std::pair<int, int>, std::vector<int>> splits;  // outline edge (a, b) -> new points on it, from a
  for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) {
    if (v->info().value > -2) continue;
    const int id = -v->info().value - 2;
    for (std::size_t i = 0; i < n; ++i) {
      const Kernel::Point_2& a = outline_pts[i];
      const Kernel::Point_2& b = outline_pts[(i + 1) % n];
      if (CGAL::collinear(a, v->point(), b) && CGAL::collinear_are_strictly_ordered_along_line(a, v->point(), b)) {
        splits[{proxy.outline_vertices[i], proxy.outline_vertices[(i + 1) % n]}].push_back(id);
      }
    }
  }
  for (auto& [edge, points] : splits) {
    const Vec3d& pa = proxy.points[edge.first];
    std::sort(points.begin(), points.end(), [&](int x, int y) {
      return (proxy.points[x] - pa).sqrnorm() < (proxy.points[y] - pa).sqrnorm();
    });
    const auto [f, k] = boundary_edge.at(edge);
    const Tri t = proxy.triangles[f];
    const int c = t[(k + 2) % 3];
    std::array<Vec2d, 3> uv{};
    if (has_uv) uv = proxy.face_uv[f];
    const double length = (proxy.points[edge.second] - pa).norm();
    std::vector<int> chain{edge.first};
    chain.insert(chain.end(), points.begin(), points.end());
    chain.push_back(edge.second);
    for (std::size_t s = 0; s + 1 < chain.size(); ++s) {
      const Tri piece{chain[s], chain[s + 1], c};
      std::array<Vec2d, 3> piece_uv{};
      if (has_uv) {
        for (int j = 0; j < 2; ++j) {
          const double w = (proxy.points[chain[s + j]] - pa).norm() / length;
          piece_uv[j] = uv[k] * (1 - w) + uv[(k + 1) % 3] * w;
        }
        piece_uv[2] = uv[(k + 2) % 3];
      }
      if (s == 0) {
        proxy.triangles[f] = piece;
        if (has_uv) proxy.face_uv[f] = piece_uv;
      } else {
        proxy.triangles.push_back(piece);
        proxy.face_safe.push_back(proxy.face_safe[f]);
        proxy.face_ground.push_back(proxy.face_ground[f]);
        if (has_uv) proxy.face_uv.push_back(piece_uv);
      }
    }
  }

  proxy.face_neighbor = compute_face_neighbors(proxy.triangles);
  // The new outline: the boundary loop of the padded mesh (the circle, with
  // any point the refinement put on it), CCW like the triangles' edges.
  std::map<int, int> next_on_boundary;
  for (std::size_t f = 0; f < proxy.triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (proxy.face_neighbor[f][k] < 0) next_on_boundary[proxy.triangles[f][k]] = proxy.triangles[f][(k + 1) % 3];
    }
  }
  proxy.outline.clear();
  proxy.outline_vertices.clear();
  const int start = point_index(circle[0]);
  for (int v = start; proxy.outline_vertices.empty() || v != start; v = next_on_boundary.at(v)) {
    if (proxy.outline_vertices.size() > next_on_boundary.size())
      throw InternalError(where + ": the padded skirt's boundary is not one loop");
    proxy.outline_vertices.push_back(v);
    proxy.outline.emplace_back(proxy.points[v][0], proxy.points[v][1]);
  }
  if (proxy.outline_vertices.size() != next_on_boundary.size())
    throw InternalError(where + ": the padded skirt has more than one boundary loop");
  for (const Vec3d& p : proxy.points) {
    proxy.bbox_min.minimize(Vec2d(p[0], p[1]));
    proxy.bbox_max.maximize(Vec2d(p[0], p[1]));
  }
  result.padded = true;
  result.radius = radius;
  result.added_triangles = static_cast<int>(proxy.triangles.size() - first_tri);
  result.added_points = static_cast<int>(proxy.points.size()) - first_new;
  return result;
}

}  // namespace scales
