// validate_mesh (CGAL) on meshes with known defects built in code, and
// validate_mesh_arrays (the run's flat-array check) against CGAL on each
// defect: a hole, an edge of three faces, a pinched vertex (open and closed
// fans), a flipped face.

#include "engine/mesh/mesh_builder.h"
#include "engine/mesh/validation.h"

#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <vector>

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

// ------------------------------------------------------------ flat arrays

using Triangles = std::vector<std::array<int, 3>>;

//! make_tetrahedron() as flat arrays.
MeshArrays tetrahedron_arrays() {
  MeshArrays a;
  a.points = {Vec3d(0, 0, 0), Vec3d(1, 0, 0), Vec3d(0, 1, 0), Vec3d(0, 0, 1)};
  a.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return a;
}

//! CGAL's verdict on the triangles as a polygon soup: whether they make a
//! valid polygon mesh (every edge manifold and consistently oriented, every
//! vertex one fan).
bool cgal_soup_is_mesh(const Triangles& triangles) {
  std::vector<std::vector<std::size_t>> polygons;
  for (const auto& t : triangles) polygons.push_back({std::size_t(t[0]), std::size_t(t[1]), std::size_t(t[2])});
  return CGAL::Polygon_mesh_processing::is_polygon_soup_a_polygon_mesh(polygons);
}

//! The arrays' figures equal CGAL's, on the TriMesh add_face builds of them
//! where it can, and their manifoldness equals CGAL's soup test.
void expect_agrees_with_cgal(const MeshArrays& a, bool cgal_can_build) {
  const MeshValidation flat = validate_mesh_arrays(a);
  EXPECT_EQ(flat.manifold, cgal_soup_is_mesh(a.triangles));
  if (!cgal_can_build) return;
  TriMesh mesh;
  ASSERT_EQ(fill_trimesh(a, mesh), -1);
  const MeshValidation cgal = validate_mesh(mesh);
  EXPECT_EQ(flat.closed, cgal.closed);
  EXPECT_EQ(flat.manifold, cgal.manifold);
  EXPECT_EQ(flat.non_manifold_vertices, cgal.non_manifold_vertices);
  EXPECT_EQ(flat.components, cgal.components);
  EXPECT_EQ(flat.euler, cgal.euler);
  EXPECT_EQ(flat.boundary_edges, cgal.boundary_edges);
  EXPECT_EQ(flat.self_intersections, cgal.self_intersections);
}

TEST(ValidationArrays, ClosedTetrahedronAgreesWithCgal) {
  const MeshArrays a = tetrahedron_arrays();
  const MeshValidation v = validate_mesh_arrays(a);
  EXPECT_TRUE(v.closed);
  EXPECT_TRUE(v.manifold);
  EXPECT_EQ(v.components, 1);
  EXPECT_EQ(v.euler, 2);
  EXPECT_EQ(v.self_intersections, 0);
  EXPECT_EQ(validate_mesh_arrays(a, false).self_intersections, -1);
  expect_agrees_with_cgal(a, true);
}

TEST(ValidationArrays, HoleIsOpenWithItsBoundaryEdges) {
  MeshArrays a = tetrahedron_arrays();
  a.triangles.pop_back();
  const MeshValidation v = validate_mesh_arrays(a);
  EXPECT_FALSE(v.closed);
  EXPECT_TRUE(v.manifold);
  EXPECT_EQ(v.boundary_edges, 3);
  EXPECT_EQ(v.euler, 1);
  expect_agrees_with_cgal(a, true);
}

TEST(ValidationArrays, EdgeOfThreeFacesIsNonManifold) {
  MeshArrays a = tetrahedron_arrays();
  a.points.push_back(Vec3d(1, 1, 1));
  a.triangles.push_back({1, 2, 4});  // a fin on edge 1 -- 2
  const MeshValidation v = validate_mesh_arrays(a);
  EXPECT_FALSE(v.manifold);
  EXPECT_EQ(v.non_manifold_edges, 1);
  EXPECT_EQ(v.components, 1);
  expect_agrees_with_cgal(a, false);
}

TEST(ValidationArrays, FlippedFaceIsNonManifold) {
  MeshArrays a = tetrahedron_arrays();
  std::swap(a.triangles[3][1], a.triangles[3][2]);
  const MeshValidation v = validate_mesh_arrays(a);
  EXPECT_FALSE(v.manifold);
  EXPECT_EQ(v.non_manifold_edges, 3);  // each of its edges is used twice in one direction
  EXPECT_TRUE(v.closed);
  EXPECT_EQ(v.self_intersections, -1);  // no mesh to run CGAL's test on
  expect_agrees_with_cgal(a, false);
}

TEST(ValidationArrays, PinchedVertexOfOpenFansAgreesWithCgal) {
  MeshArrays a;  // two triangles that share vertex 0 only (a bowtie)
  a.points = {Vec3d(0, 0, 0), Vec3d(1, 0, 0), Vec3d(1, 1, 0), Vec3d(-1, 0, 0), Vec3d(-1, -1, 0)};
  a.triangles = {{0, 1, 2}, {0, 3, 4}};
  const MeshValidation v = validate_mesh_arrays(a);
  EXPECT_FALSE(v.manifold);
  EXPECT_EQ(v.non_manifold_vertices, 1);
  EXPECT_EQ(v.components, 2);
  expect_agrees_with_cgal(a, true);
}

TEST(ValidationArrays, PinchedVertexOfClosedFansIsNonManifold) {
  MeshArrays a = tetrahedron_arrays();  // a second tetrahedron on vertex 0
  a.points.insert(a.points.end(), {Vec3d(-1, 0, 0), Vec3d(0, -1, 0), Vec3d(0, 0, -1)});
  for (const auto& t : Triangles{{0, 5, 4}, {0, 4, 6}, {0, 6, 5}, {4, 5, 6}}) a.triangles.push_back(t);
  const MeshValidation v = validate_mesh_arrays(a);
  EXPECT_TRUE(v.closed);
  EXPECT_FALSE(v.manifold);
  EXPECT_EQ(v.non_manifold_vertices, 1);
  EXPECT_EQ(v.non_manifold_edges, 0);
  EXPECT_EQ(v.components, 2);
  expect_agrees_with_cgal(a, false);
}

TEST(ValidationArrays, InvalidFacesAreCountedAndLeftOut) {
  MeshArrays a = tetrahedron_arrays();
  a.triangles.push_back({0, 0, 1});
  a.triangles.push_back({0, 1, 9});
  const MeshValidation v = validate_mesh_arrays(a);
  EXPECT_EQ(v.invalid_faces, 2);
  EXPECT_FALSE(v.manifold);
  EXPECT_TRUE(v.closed);
  EXPECT_EQ(v.euler, 2);
}

//! A bigger mesh, many faces a vertex and several components: the same
//! figures as CGAL's at 1 and 2 threads.
TEST(ValidationArrays, AgreesWithCgalOnTwoIntersectingTetrahedraAndAnOpenFan) {
  TriMesh m = make_tetrahedron();
  append(m, make_tetrahedron(Vec3d(0.2, 0.2, 0.2)));
  const VertexHandle hub = m.add_vertex(Vec3d(9, 0, 0));
  std::vector<VertexHandle> ring;
  for (int i = 0; i < 40; ++i)
    ring.push_back(m.add_vertex(Vec3d(9 + std::cos(i * 0.1), std::sin(i * 0.1), 0.01 * i)));
  for (int i = 0; i + 1 < 40; ++i) m.add_face(hub, ring[i], ring[i + 1]);
  MeshArrays a;
  for (auto v : m.vertices()) a.points.push_back(m.point(v));
  for (auto f : m.faces()) {
    std::array<int, 3> t;
    int k = 0;
    for (auto v : m.fv_range(f)) t[k++] = v.idx();
    a.triangles.push_back(t);
  }
  for (int threads : {1, 2}) {
    tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, threads);
    expect_agrees_with_cgal(a, true);
    EXPECT_EQ(validate_mesh_arrays(a).components, 3);
  }
}

}  // namespace
}  // namespace scales
