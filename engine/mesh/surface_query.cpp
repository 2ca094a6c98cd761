// Surface queries over a CGAL AABB tree of the TriMesh's triangles, read
// from flat copies of its points and corners.

#include "engine/mesh/surface_query.h"

#include "engine/core/errors.h"
#include "engine/system/side_by_side.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_tree/internal/AABB_search_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace scales {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point3 = Kernel::Point_3;

//! The mesh's points and, per face index, its corners (the order CGAL's
//! face-graph primitive reads them in: the targets of the face's half-edge
//! and of the next, then the source), so that a primitive's triangle is
//! three loads, where CGAL's BGL adaptor walked OpenMesh's half-edges for
//! it at every box, split and distance of the build and of each query.
struct FlatTriangles {
  std::vector<Point3> points;
  std::vector<std::array<int, 3>> corners;
};

//! A face of FlatTriangles, by index: CGAL's AABBPrimitiveWithSharedData.
class FlatTrianglePrimitive {
public:
  using Id = int;
  using Point = Point3;
  using Datum = Kernel::Triangle_3;
  using Shared_data = const FlatTriangles*;

  FlatTrianglePrimitive() = default;
  template <class Iterator>
  FlatTrianglePrimitive(Iterator face, const FlatTriangles&) : id_(*face) {}

  static Shared_data construct_shared_data(const FlatTriangles& triangles) { return &triangles; }
  Id id() const { return id_; }
  Datum datum(Shared_data t) const {
    const std::array<int, 3>& c = t->corners[id_];
    return Datum(t->points[c[0]], t->points[c[1]], t->points[c[2]]);
  }
  Point reference_point(Shared_data t) const { return t->points[t->corners[id_][0]]; }

private:
  int id_ = -1;
};

using Traits = CGAL::AABB_traits<Kernel, FlatTrianglePrimitive>;
using Tree = CGAL::AABB_tree<Traits>;
//! The KD-tree of one point per face that AABB_tree::accelerate_distance_queries
//! builds for the closest-point queries' first guess; held here so that
//! it is built beside the tree instead of after it.
using HintTree = CGAL::AABB_search_tree<Traits>;

Vec3d to_vec(const Point3& p) { return {p.x(), p.y(), p.z()}; }

}  // namespace

struct SurfaceQuery::Tree {
  FlatTriangles triangles;  // before the trees, which point into it
  ::scales::Tree tree;
  std::unique_ptr<const HintTree> hints;
};

SurfaceQuery::SurfaceQuery(const TriMesh& mesh) : mesh_(&mesh), tree_(std::make_unique<Tree>()) {
  if (mesh.n_faces() == 0) throw InvalidInput("surface query: the mesh has no faces");
  // The trees (CGAL builds each serially) and the vertex normals need only
  // the mesh: they are made side by side.
  run_side_by_side([&] { build_tree(); }, [&] { compute_vertex_normals(); });
}

void SurfaceQuery::build_tree() {
  const TriMesh& mesh = *mesh_;
  FlatTriangles& triangles = tree_->triangles;
  triangles.points.reserve(mesh.n_vertices());
  for (std::size_t v = 0; v < mesh.n_vertices(); ++v) {
    const Vec3d& p = mesh.point(VertexHandle(static_cast<int>(v)));
    triangles.points.emplace_back(p[0], p[1], p[2]);
  }
  triangles.corners.resize(mesh.n_faces());
  std::vector<int> live;  // the faces, in the mesh's order
  live.reserve(mesh.n_faces());
  for (auto f : mesh.faces()) {
    const auto h = mesh.halfedge_handle(f);
    triangles.corners[f.idx()] = {mesh.to_vertex_handle(h).idx(),
                                  mesh.to_vertex_handle(mesh.next_halfedge_handle(h)).idx(),
                                  mesh.from_vertex_handle(h).idx()};
    live.push_back(f.idx());
  }
  // The first guesses come from `hints`, never from a KD-tree of CGAL's own:
  // built now, the queries are const and thread-safe.
  tree_->tree.do_not_accelerate_distance_queries();
  run_side_by_side(
      [&] {
        tree_->tree.insert(live.begin(), live.end(), triangles);
        tree_->tree.build();
      },
      [&] {
        std::vector<Traits::Point_and_primitive_id> samples;  // each face's reference point
        samples.reserve(live.size());
        for (const int f : live) samples.emplace_back(triangles.points[triangles.corners[f][0]], f);
        tree_->hints = std::make_unique<const HintTree>(samples.begin(), samples.end());
      });
}

void SurfaceQuery::compute_vertex_normals() {
  const TriMesh& mesh = *mesh_;
  // Angle-weighted vertex normals: robust on irregular triangulations.
  vertex_normals_.assign(mesh.n_vertices(), Vec3d(0, 0, 0));
  for (auto f : mesh.faces()) {
    std::array<VertexHandle, 3> v;
    int i = 0;
    for (auto fv : mesh.fv_range(f)) v[i++] = fv;
    const Vec3d n = face_normal(f);
    for (int k = 0; k < 3; ++k) {
      const Vec3d a = (mesh.point(v[(k + 1) % 3]) - mesh.point(v[k]));
      const Vec3d b = (mesh.point(v[(k + 2) % 3]) - mesh.point(v[k]));
      const double la = a.norm(), lb = b.norm();
      if (la == 0 || lb == 0) continue;
      const double angle = std::acos(std::clamp(OpenMesh::dot(a, b) / (la * lb), -1.0, 1.0));
      vertex_normals_[v[k].idx()] += n * angle;
    }
  }
  for (auto& n : vertex_normals_) {
    const double len = n.norm();
    if (len > 0) n /= len;
  }
}

SurfaceQuery::~SurfaceQuery() = default;

Vec3d SurfaceQuery::face_normal(FaceHandle f) const {
  auto h = mesh_->halfedge_handle(f);
  const Vec3d& a = mesh_->point(mesh_->from_vertex_handle(h));
  const Vec3d& b = mesh_->point(mesh_->to_vertex_handle(h));
  const Vec3d& c = mesh_->point(mesh_->to_vertex_handle(mesh_->next_halfedge_handle(h)));
  Vec3d n = OpenMesh::cross(b - a, c - a);
  const double len = n.norm();
  return len > 0 ? n / len : Vec3d(0, 0, 0);
}

SurfacePoint SurfaceQuery::make_point(const Vec3d& p, FaceHandle f, double distance) const {
  SurfacePoint out;
  out.point = p;
  out.face = f;
  out.distance = distance;
  // Barycentric coordinates with respect to the face's vertices in circulation order.
  std::array<Vec3d, 3> v;
  int i = 0;
  for (auto fv : mesh_->fv_range(f)) v[i++] = mesh_->point(fv);
  const Vec3d e0 = v[1] - v[0], e1 = v[2] - v[0], d = p - v[0];
  const double d00 = OpenMesh::dot(e0, e0), d01 = OpenMesh::dot(e0, e1), d11 = OpenMesh::dot(e1, e1);
  const double d20 = OpenMesh::dot(d, e0), d21 = OpenMesh::dot(d, e1);
  const double denom = d00 * d11 - d01 * d01;
  if (denom > 0) {
    const double b1 = (d11 * d20 - d01 * d21) / denom;
    const double b2 = (d00 * d21 - d01 * d20) / denom;
    out.barycentric = Vec3d(1 - b1 - b2, b1, b2);
  } else {
    out.barycentric = Vec3d(1.0 / 3, 1.0 / 3, 1.0 / 3);
  }
  return out;
}

SurfacePoint SurfaceQuery::closest_point(const Vec3d& q) const {
  const Point3 query(q[0], q[1], q[2]);
  const auto [point, face] = tree_->tree.closest_point_and_primitive(query, tree_->hints->closest_point(query));
  const Vec3d p = to_vec(point);
  return make_point(p, FaceHandle(face), (p - q).norm());
}

std::optional<SurfacePoint> SurfaceQuery::ray_hit(const Vec3d& origin, const Vec3d& direction) const {
  if (!(direction.norm() > 0)) return std::nullopt;
  const Kernel::Ray_3 ray(Point3(origin[0], origin[1], origin[2]),
                          Kernel::Vector_3(direction[0], direction[1], direction[2]));
  const auto hit = tree_->tree.first_intersection(ray);
  if (!hit) return std::nullopt;
  const Point3* point = boost::get<Point3>(&hit->first);
  Vec3d p;
  if (point) {
    p = to_vec(*point);
  } else {
    // The ray runs inside a triangle's plane: take the segment's near end.
    const auto* segment = boost::get<Kernel::Segment_3>(&hit->first);
    if (!segment) return std::nullopt;
    const Vec3d s = to_vec(segment->source()), t = to_vec(segment->target());
    p = (s - origin).norm() <= (t - origin).norm() ? s : t;
  }
  return make_point(p, FaceHandle(hit->second), (p - origin).norm());
}

std::optional<SurfacePoint> SurfaceQuery::line_hit(const Vec3d& origin, const Vec3d& direction) const {
  auto forward = ray_hit(origin, direction);
  auto backward = ray_hit(origin, -direction);
  if (!forward) return backward;
  if (!backward) return forward;
  return forward->distance <= backward->distance ? forward : backward;
}

Vec3d SurfaceQuery::normal_at(const SurfacePoint& p) const {
  Vec3d n(0, 0, 0);
  int i = 0;
  for (auto fv : mesh_->fv_range(p.face)) n += vertex_normals_[fv.idx()] * p.barycentric[i++];
  const double len = n.norm();
  return len > 1e-12 ? n / len : face_normal(p.face);
}

}  // namespace scales
