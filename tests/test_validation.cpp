// validate_mesh (CGAL) on meshes with known defects built in code.

#include "engine/mesh/validation.h"

#include <gtest/gtest.h>

namespace scales {
namespace {

TriMesh make_tetrahedron(const Vec3d& offset = Vec3d(0, 0, 0)) {
  TriMesh m;
  auto a = m.add_vertex(Vec3d(0, 0, 0) + offset), b = m.add_vertex(Vec3d(1, 0, 0) + offset);
  auto c = m.add_vertex(Vec3d(0, 1, 0) + offset), d = m.add_vertex(Vec3d(0, 0, 1) + offset);
  m.add_face(a, c, b);
  m.add_face(a, b, d);
  m.add_face(a, d, c);
  m.add_face(b, c, d);
  return m;
}

void append(TriMesh& to, const TriMesh& from) {
  std::vector<VertexHandle> map;
  for (auto v : from.vertices()) map.push_back(to.add_vertex(from.point(v)));
  for (auto f : from.faces()) {
    std::vector<VertexHandle> fv;
    for (auto v : from.fv_range(f)) fv.push_back(map[v.idx()]);
    to.add_face(fv);
  }
}

TEST(Validation, ClosedTetrahedronIsCleanWithEulerTwo) {
  const MeshValidation v = validate_mesh(make_tetrahedron());
  EXPECT_TRUE(v.closed);
  EXPECT_TRUE(v.manifold);
  EXPECT_EQ(v.components, 1);
  EXPECT_EQ(v.euler, 2);
  EXPECT_EQ(v.boundary_edges, 0);
  EXPECT_EQ(v.self_intersections, 0);
}

TEST(Validation, OpenMeshReportsBoundary) {
  TriMesh m = make_tetrahedron();
  m.delete_face(*m.faces_begin(), false);
  m.garbage_collection();
  const MeshValidation v = validate_mesh(m);
  EXPECT_FALSE(v.closed);
  EXPECT_EQ(v.boundary_edges, 3);
  EXPECT_EQ(v.euler, 1);
}

TEST(Validation, CountsIntersectingFacePairsAndComponents) {
  TriMesh m = make_tetrahedron();
  append(m, make_tetrahedron(Vec3d(0.2, 0.2, 0.2)));  // pokes through the first one
  const MeshValidation v = validate_mesh(m);
  EXPECT_EQ(v.components, 2);
  EXPECT_GT(v.self_intersections, 0);
  TriMesh apart = make_tetrahedron();
  append(apart, make_tetrahedron(Vec3d(5, 0, 0)));
  EXPECT_EQ(validate_mesh(apart).self_intersections, 0);
  EXPECT_EQ(validate_mesh(apart, false).self_intersections, -1);
}

}  // namespace
}  // namespace scales
