// SurfaceQuery: closest point, ray shooting both ways, normals, on meshes
// built in code with known answers.

#include "engine/core/errors.h"
#include "engine/mesh/surface_query.h"

#include <gtest/gtest.h>

#include <cmath>

namespace scales {
namespace {

//! An axis-aligned closed cube [-1,1]^3, two triangles a side, outward.
TriMesh make_cube() {
  TriMesh m;
  std::array<VertexHandle, 8> v;
  for (int i = 0; i < 8; ++i)
    v[i] = m.add_vertex(Vec3d(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1));
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (auto& q : quads) {
    m.add_face(v[q[0]], v[q[1]], v[q[2]]);
    m.add_face(v[q[0]], v[q[2]], v[q[3]]);
  }
  return m;
}

TEST(SurfaceQuery, ClosestPointOnCubeFaceHasBarycentricsThatReproduceIt) {
  const TriMesh cube = make_cube();
  SurfaceQuery query(cube);
  const SurfacePoint p = query.closest_point(Vec3d(0.25, -0.5, 3.0));
  EXPECT_NEAR(p.point[0], 0.25, 1e-12);
  EXPECT_NEAR(p.point[1], -0.5, 1e-12);
  EXPECT_NEAR(p.point[2], 1.0, 1e-12);
  EXPECT_NEAR(p.distance, 2.0, 1e-12);
  Vec3d rebuilt(0, 0, 0);
  int i = 0;
  for (auto fv : cube.fv_range(p.face)) rebuilt += cube.point(fv) * p.barycentric[i++];
  EXPECT_NEAR((rebuilt - p.point).norm(), 0.0, 1e-12);
  EXPECT_NEAR(p.barycentric[0] + p.barycentric[1] + p.barycentric[2], 1.0, 1e-12);
  const Vec3d n = query.face_normal(p.face);
  EXPECT_NEAR(n[2], 1.0, 1e-12);
}

TEST(SurfaceQuery, RayHitsNearestFaceForwardOnly) {
  const TriMesh cube = make_cube();
  SurfaceQuery query(cube);
  auto hit = query.ray_hit(Vec3d(0.1, 0.2, 5), Vec3d(0, 0, -1));
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->point[2], 1.0, 1e-12);
  EXPECT_NEAR(hit->distance, 4.0, 1e-12);
  EXPECT_FALSE(query.ray_hit(Vec3d(0.1, 0.2, 5), Vec3d(0, 0, 1)).has_value());
  EXPECT_FALSE(query.ray_hit(Vec3d(3, 3, 5), Vec3d(0, 0, -1)).has_value());
}

TEST(SurfaceQuery, LineHitShootsBothWaysAndTakesTheNearer) {
  const TriMesh cube = make_cube();
  SurfaceQuery query(cube);
  // From inside, 0.3 below the top face and 1.7 above the bottom one.
  auto hit = query.line_hit(Vec3d(0.1, 0.1, 0.7), Vec3d(0, 0, -1));
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->point[2], 1.0, 1e-12);
  EXPECT_NEAR(hit->distance, 0.3, 1e-12);
  // From outside, above: the backward ray misses, the forward one hits.
  hit = query.line_hit(Vec3d(0.1, 0.1, 2.0), Vec3d(0, 0, 1));
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->point[2], 1.0, 1e-12);
}

TEST(SurfaceQuery, NormalAtFaceCentreIsOutwardAndUnit) {
  const TriMesh cube = make_cube();
  SurfaceQuery query(cube);
  const SurfacePoint p = query.closest_point(Vec3d(-4, 0.1, 0.2));
  const Vec3d n = query.normal_at(p);
  EXPECT_NEAR(n.norm(), 1.0, 1e-12);
  EXPECT_LT(n[0], -0.5);  // interpolated vertex normals lean towards the corners, but point out
}

TEST(SurfaceQuery, RejectsMeshWithoutFaces) {
  TriMesh empty;
  EXPECT_THROW(SurfaceQuery{empty}, InvalidInput);
}

}  // namespace
}  // namespace scales
