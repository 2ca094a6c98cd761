// The direct half-edge builder against OpenMesh's add_face: same faces in
// the same circulation order, a consistent half-edge structure (OpenMesh's
// own MeshChecker), the same CGAL validation, and refusal of what is not an
// oriented 2-manifold.

#include "engine/mesh/mesh_builder.h"
#include "engine/mesh/validation.h"
#include "engine/proxies/builtin_shapes.h"

#include <OpenMesh/Tools/Utils/MeshCheckerT.hh>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <sstream>

namespace scales {
namespace {

using Triangles = std::vector<std::array<int, 3>>;

void to_arrays(const TriMesh& mesh, std::vector<Vec3d>& points, Triangles& triangles) {
  for (auto v : mesh.vertices()) points.push_back(mesh.point(v));
  for (auto f : mesh.faces()) {
    std::array<int, 3> t;
    int i = 0;
    for (auto v : mesh.fv_range(f)) t[i++] = v.idx();
    triangles.push_back(t);
  }
}

TriMesh with_add_face(const std::vector<Vec3d>& points, const Triangles& triangles) {
  TriMesh mesh;
  for (const Vec3d& p : points) mesh.add_vertex(p);
  for (const auto& t : triangles) mesh.add_face(VertexHandle(t[0]), VertexHandle(t[1]), VertexHandle(t[2]));
  return mesh;
}

void expect_same_mesh(const TriMesh& built, const TriMesh& reference) {
  ASSERT_EQ(built.n_vertices(), reference.n_vertices());
  ASSERT_EQ(built.n_faces(), reference.n_faces());
  ASSERT_EQ(built.n_edges(), reference.n_edges());
  for (auto f : reference.faces()) {
    std::vector<int> a, b;
    for (auto v : reference.fv_range(f)) a.push_back(v.idx());
    for (auto v : built.fv_range(FaceHandle(f.idx()))) b.push_back(v.idx());
    ASSERT_EQ(a, b) << "face " << f.idx();
  }
  for (auto v : reference.vertices()) {
    const VertexHandle w(v.idx());
    EXPECT_EQ(built.is_boundary(w), reference.is_boundary(v)) << "vertex " << v.idx();
    EXPECT_EQ(built.valence(w), reference.valence(v)) << "vertex " << v.idx();
    // Circulators start where add_face's do (a boundary vertex: its boundary half-edge).
    if (!reference.is_isolated(v)) {
      EXPECT_EQ(built.to_vertex_handle(built.halfedge_handle(w)).idx(),
              reference.to_vertex_handle(reference.halfedge_handle(v)).idx()) << "vertex " << v.idx();
    }
  }
  std::ostringstream log;
  OpenMesh::Utils::MeshCheckerT<TriMesh> checker(built);
  EXPECT_TRUE(checker.check(OpenMesh::Utils::MeshCheckerT<TriMesh>::CHECK_ALL, log)) << log.str();
  const MeshValidation x = validate_mesh(built, false), y = validate_mesh(reference, false);
  EXPECT_EQ(x.closed, y.closed);
  EXPECT_EQ(x.manifold, y.manifold);
  EXPECT_EQ(x.components, y.components);
  EXPECT_EQ(x.euler, y.euler);
  EXPECT_EQ(x.boundary_edges, y.boundary_edges);
}

class BuiltinShape : public ::testing::TestWithParam<const char*> {};

TEST_P(BuiltinShape, MatchesAddFace) {
  const TriMesh shape = make_builtin_shape(GetParam(), {});
  std::vector<Vec3d> points;
  Triangles triangles;
  to_arrays(shape, points, triangles);
  TriMesh built;
  ASSERT_TRUE(build_trimesh(points, triangles, built));
  expect_same_mesh(built, with_add_face(points, triangles));
}

INSTANTIATE_TEST_SUITE_P(Shapes, BuiltinShape,
                         ::testing::Values("sphere", "cylinder", "bent_cylinder", "torus", "saddle", "flat_patch"));

TEST(MeshBuilder, SameResultAtOneAndTwoThreads) {
  const TriMesh shape = make_builtin_shape("torus", {});
  std::vector<Vec3d> points;
  Triangles triangles;
  to_arrays(shape, points, triangles);
  TriMesh one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    ASSERT_TRUE(build_trimesh(points, triangles, one));
  }
  ASSERT_TRUE(build_trimesh(points, triangles, two));
  for (auto h : one.halfedges()) {
    const HalfedgeHandle g(h.idx());
    ASSERT_EQ(one.next_halfedge_handle(h), two.next_halfedge_handle(g));
    ASSERT_EQ(one.to_vertex_handle(h), two.to_vertex_handle(g));
    ASSERT_EQ(one.face_handle(h), two.face_handle(g));
  }
}

TEST(MeshBuilder, KeepsIsolatedVertices) {
  const std::vector<Vec3d> points{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}};
  TriMesh built;
  ASSERT_TRUE(build_trimesh(points, {{0, 1, 2}}, built));
  EXPECT_EQ(built.n_vertices(), 4u);
  EXPECT_TRUE(built.is_isolated(VertexHandle(3)));
  EXPECT_EQ(built.n_edges(), 3u);
  EXPECT_EQ(built.point(VertexHandle(3)), Vec3d(5, 5, 5));
}

TEST(MeshBuilder, ConnectivityAloneIsTheSameMeshWithItsPointsLeftToTheCaller) {
  const TriMesh shape = make_builtin_shape("torus", {});
  std::vector<Vec3d> points;
  Triangles triangles;
  to_arrays(shape, points, triangles);
  TriMesh built;
  ASSERT_TRUE(build_trimesh_connectivity(points.size(), triangles, built));
  ASSERT_EQ(built.n_vertices(), points.size());
  for (auto v : built.vertices()) built.set_point(v, points[v.idx()]);  // unset until now
  expect_same_mesh(built, with_add_face(points, triangles));
  Triangles flipped = triangles;
  std::swap(flipped[0][1], flipped[0][2]);
  EXPECT_FALSE(build_trimesh_connectivity(points.size(), flipped, built));
  EXPECT_EQ(built.n_vertices(), 0u);
}

// A fan of four triangles around vertex 0 in the plane, square 1..4.
const std::vector<Vec3d> kFanPoints{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}, {0, 0, 1}, {2, 2, 0}};
const Triangles kFan{{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 1}};

TEST(MeshBuilder, OpenFanMatchesAddFace) {
  TriMesh built;
  ASSERT_TRUE(build_trimesh(kFanPoints, kFan, built));
  expect_same_mesh(built, with_add_face(kFanPoints, kFan));
}

TEST(MeshBuilder, RefusesWhatIsNotAnOrientedManifold) {
  TriMesh built;
  Triangles flipped = kFan;
  flipped[1] = {0, 3, 2};  // edge 0-2 twice in the same direction
  EXPECT_FALSE(build_trimesh(kFanPoints, flipped, built));
  EXPECT_EQ(built.n_faces(), 0u);
  Triangles fin = kFan;
  fin.push_back({2, 0, 5});  // edge 0-2 on a third face
  fin.push_back({0, 2, 6});
  EXPECT_FALSE(build_trimesh(kFanPoints, fin, built));
  // Two triangles touching at vertex 0 only: a pinched (bow-tie) vertex.
  EXPECT_FALSE(build_trimesh(kFanPoints, {{0, 1, 2}, {0, 3, 4}}, built));
  EXPECT_FALSE(build_trimesh(kFanPoints, {{0, 1, 1}}, built));   // repeated corner
  EXPECT_FALSE(build_trimesh(kFanPoints, {{0, 1, 9}}, built));   // out of range
  EXPECT_FALSE(build_trimesh(kFanPoints, {{0, 1, -1}}, built));
}

}  // namespace
}  // namespace scales
