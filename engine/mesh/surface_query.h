#pragma once
//! One reusable query object over a CGAL AABB tree of a TriMesh: closest
//! point, ray shooting (one way or both ways along a line) and the normal at
//! a point. Built once per surface; all queries are const and thread-safe.

#include "engine/core/mesh.h"

#include <memory>
#include <optional>

namespace scales {

//! A point on the surface: the face it lies in and its barycentric coordinates
//! with respect to that face's vertices in OpenMesh's circulation order.
struct SurfacePoint {
  Vec3d point{0, 0, 0};
  FaceHandle face;
  Vec3d barycentric{1, 0, 0};
  double distance = 0;  //!< from the query point (closest point) or the ray origin (hits)
};

class SurfaceQuery {
public:
  //! \pre `mesh` is a triangle mesh with at least one face; it must outlive this object
  //! and its points must not change while the query is in use.
  explicit SurfaceQuery(const TriMesh& mesh);
  ~SurfaceQuery();
  SurfaceQuery(const SurfaceQuery&) = delete;
  SurfaceQuery& operator=(const SurfaceQuery&) = delete;

  const TriMesh& mesh() const { return *mesh_; }

  //! The closest point of the surface to `q`.
  SurfacePoint closest_point(const Vec3d& q) const;

  //! The first hit of the ray origin + t * direction, t > 0.
  std::optional<SurfacePoint> ray_hit(const Vec3d& origin, const Vec3d& direction) const;

  //! The hit nearest to `origin` on the whole line through it along `direction`
  //! (shooting both ways), as the spawning of paper 3.1 projects along o_z.
  std::optional<SurfacePoint> line_hit(const Vec3d& origin, const Vec3d& direction) const;

  //! The unit normal at a surface point: vertex normals (angle-weighted)
  //! interpolated with the barycentric coordinates.
  Vec3d normal_at(const SurfacePoint& p) const;

  //! The unit normal of a face.
  Vec3d face_normal(FaceHandle f) const;

  //! Per vertex, the unit angle-weighted normal of its faces (summed in
  //! face order); zero for a vertex without a face of any area.
  const std::vector<Vec3d>& vertex_normals() const { return vertex_normals_; }

private:
  void build_tree();
  void compute_vertex_normals();
  SurfacePoint make_point(const Vec3d& p, FaceHandle f, double distance) const;

  struct Tree;
  const TriMesh* mesh_;
  std::unique_ptr<Tree> tree_;
  std::vector<Vec3d> vertex_normals_;
};

}  // namespace scales
