// compute_topology on meshes built in code with known figures, and on the
// real meshes of configs/meshes, cross-checked against an independent count
// made here straight from the OBJ text.

#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "tests/helpers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <numeric>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace scales {
namespace {

TriMesh make_cube() {
  TriMesh m;
  std::vector<VertexHandle> v;
  for (int i = 0; i < 8; ++i) v.push_back(m.add_vertex(Vec3d(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1)));
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.add_face(v[q[0]], v[q[1]], v[q[2]]);
    m.add_face(v[q[0]], v[q[2]], v[q[3]]);
  }
  return m;
}

//! A grid of n x m quads (two triangles each) on a torus, or on an open tube
//! when `close_v` is false.
TriMesh make_grid(int n, int m, bool close_v, Vec3d offset = Vec3d(0, 0, 0)) {
  TriMesh mesh;
  const int rows = close_v ? m : m + 1;
  std::vector<VertexHandle> v;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < n; ++i) {
      const double u = 2 * M_PI * i / n, w = 2 * M_PI * j / m;
      const Vec3d p = close_v ? Vec3d((3 + std::cos(w)) * std::cos(u), (3 + std::cos(w)) * std::sin(u), std::sin(w))
                              : Vec3d(std::cos(u), std::sin(u), static_cast<double>(j));
      v.push_back(mesh.add_vertex(p + offset));
    }
  auto at = [&](int i, int j) { return v[(j % rows) * n + (i % n)]; };
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i) {
      EXPECT_TRUE(mesh.add_face(at(i, j), at(i + 1, j), at(i + 1, j + 1)).is_valid());
      EXPECT_TRUE(mesh.add_face(at(i, j), at(i + 1, j + 1), at(i, j + 1)).is_valid());
    }
  return mesh;
}

//! Copies `b` into `a` as a separate component.
void append(TriMesh& a, const TriMesh& b) {
  const int base = static_cast<int>(a.n_vertices());
  for (const VertexHandle vh : b.vertices()) a.add_vertex(b.point(vh));
  for (const FaceHandle fh : b.faces()) {
    std::vector<VertexHandle> f;
    for (const VertexHandle vh : b.fv_range(fh)) f.emplace_back(vh.idx() + base);
    a.add_face(f);
  }
}

TEST(Topology, EmptyMesh) {
  const Topology t = compute_topology(TriMesh());
  EXPECT_EQ(t.vertices, 0);
  EXPECT_EQ(t.faces, 0);
  EXPECT_EQ(t.components, 0);
  EXPECT_FALSE(t.closed);
  EXPECT_TRUE(t.manifold);
  EXPECT_EQ(t.bbox_min, (std::array<double, 3>{0, 0, 0}));
}

TEST(Topology, SingleTriangleIsAnOpenDisk) {
  TriMesh m;
  m.add_face(m.add_vertex({0, 0, 0}), m.add_vertex({2, 0, 0}), m.add_vertex({0, 1, -1}));
  const Topology t = compute_topology(m);
  EXPECT_EQ(t.vertices, 3);
  EXPECT_EQ(t.edges, 3);
  EXPECT_EQ(t.faces, 1);
  EXPECT_EQ(t.boundary_edges, 3);
  EXPECT_EQ(t.boundary_loops, 1);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.euler, 1);
  EXPECT_EQ(t.genus, 0);
  EXPECT_FALSE(t.closed);
  EXPECT_TRUE(t.manifold);
  EXPECT_EQ(t.bbox_min, (std::array<double, 3>{0, 0, -1}));
  EXPECT_EQ(t.bbox_max, (std::array<double, 3>{2, 1, 0}));
}

TEST(Topology, CubeIsAClosedSphere) {
  const Topology t = compute_topology(make_cube());
  EXPECT_EQ(t.vertices, 8);
  EXPECT_EQ(t.edges, 18);
  EXPECT_EQ(t.faces, 12);
  EXPECT_EQ(t.boundary_loops, 0);
  EXPECT_EQ(t.euler, 2);
  EXPECT_EQ(t.genus, 0);
  EXPECT_TRUE(t.closed);
  EXPECT_TRUE(t.manifold);
}

TEST(Topology, TorusHasGenusOne) {
  const Topology t = compute_topology(make_grid(12, 8, true));
  EXPECT_EQ(t.vertices, 96);
  EXPECT_EQ(t.edges, 3 * 96);
  EXPECT_EQ(t.faces, 2 * 96);
  EXPECT_EQ(t.euler, 0);
  EXPECT_EQ(t.genus, 1);
  EXPECT_TRUE(t.closed);
}

TEST(Topology, OpenTubeHasTwoBoundaryLoops) {
  const Topology t = compute_topology(make_grid(10, 3, false));
  EXPECT_EQ(t.vertices, 40);
  EXPECT_EQ(t.boundary_edges, 20);
  EXPECT_EQ(t.boundary_loops, 2);
  EXPECT_EQ(t.euler, 0);
  EXPECT_EQ(t.genus, 0);
  EXPECT_FALSE(t.closed);
}

TEST(Topology, GenusIsSummedOverComponents) {
  TriMesh m = make_grid(12, 8, true);
  append(m, make_cube());
  append(m, make_grid(9, 6, true, Vec3d(20, 0, 0)));
  const Topology t = compute_topology(m);
  EXPECT_EQ(t.components, 3);
  EXPECT_EQ(t.genus, 2);
  EXPECT_EQ(t.euler, 0 + 2 + 0);
  EXPECT_TRUE(t.closed);
  EXPECT_EQ(t.bbox_max[0], 24);
}

TEST(Topology, TwoFansAtAVertexIsNotManifold) {
  TriMesh m;
  const VertexHandle c = m.add_vertex({0, 0, 0});
  m.add_face(c, m.add_vertex({1, 0, 0}), m.add_vertex({1, 1, 0}));
  m.add_face(c, m.add_vertex({-1, 0, 0}), m.add_vertex({-1, -1, 0}));
  const Topology t = compute_topology(m);
  EXPECT_FALSE(t.manifold);
  EXPECT_EQ(t.components, 1);  // joined through the shared vertex
  EXPECT_EQ(t.boundary_edges, 6);
}

// ---------------------------------------------------------------------------
// Real meshes, checked against a count made here from the OBJ text alone.

struct Reference {
  long long vertices = 0, faces = 0, edges = 0, boundary_edges = 0, boundary_loops = 0;
};

Reference count_from_obj_text(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::vector<std::vector<int>> faces;
  Reference r;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string key;
    s >> key;
    if (key == "v") ++r.vertices;
    if (key != "f") continue;
    std::vector<int> f;
    for (std::string corner; s >> corner;) f.push_back(std::stoi(corner.substr(0, corner.find('/'))) - 1);
    faces.push_back(f);
  }
  r.faces = static_cast<long long>(faces.size());
  std::map<std::pair<int, int>, int> uses;
  for (const auto& f : faces)
    for (std::size_t k = 0; k < f.size(); ++k) {
      const int a = f[k], b = f[(k + 1) % f.size()];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  r.edges = static_cast<long long>(uses.size());
  // Boundary loops: connected pieces of the graph of boundary edges (each
  // boundary vertex of these meshes has two boundary edges, checked below).
  std::vector<int> parent(static_cast<std::size_t>(r.vertices));
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  std::map<int, int> degree;
  for (const auto& [edge, n] : uses)
    if (n == 1) {
      ++r.boundary_edges;
      ++degree[edge.first];
      ++degree[edge.second];
      parent[find(edge.first)] = find(edge.second);
    }
  for (const auto& [v, d] : degree) EXPECT_EQ(d, 2) << "boundary vertex " << v << " of " << file;
  std::map<int, int> roots;
  for (const auto& [v, d] : degree) roots[find(v)] = 1;
  r.boundary_loops = static_cast<long long>(roots.size());
  return r;
}

struct Expected {
  const char* file;
  int vertices, faces, boundary_edges, boundary_loops, genus;
};

class RealMesh : public ::testing::TestWithParam<Expected> {};

TEST_P(RealMesh, FiguresMatchTheIndependentCountAndTheKnownValues) {
  const Expected& e = GetParam();
  const auto file = test::source_path(std::string("configs/meshes/") + e.file);
  const MeshData data = read_mesh(file);
  const Topology t = compute_topology(data.mesh);
  const Reference r = count_from_obj_text(file);

  EXPECT_EQ(data.removed_degenerate_faces, 0);
  EXPECT_EQ(t.vertices, r.vertices);
  EXPECT_EQ(t.faces, r.faces);
  EXPECT_EQ(t.edges, r.edges);
  EXPECT_EQ(t.boundary_edges, r.boundary_edges);
  EXPECT_EQ(t.boundary_loops, r.boundary_loops);

  EXPECT_EQ(t.vertices, e.vertices);
  EXPECT_EQ(t.faces, e.faces);
  EXPECT_EQ(t.boundary_edges, e.boundary_edges);
  EXPECT_EQ(t.boundary_loops, e.boundary_loops);
  EXPECT_EQ(t.genus, e.genus);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.euler, 2 - 2 * e.genus - e.boundary_loops);
  EXPECT_EQ(t.closed, e.boundary_edges == 0);
  EXPECT_TRUE(t.manifold);
  for (int k = 0; k < 3; ++k) EXPECT_LE(t.bbox_min[k], t.bbox_max[k]);
}

// Vertex, face and boundary-edge counts as meshes/SOURCES.md gives them.
INSTANTIATE_TEST_SUITE_P(ConfigMeshes, RealMesh,
                         ::testing::Values(Expected{"fish.obj", 5952, 11900, 0, 0, 0},
                                           Expected{"fertility.obj", 4494, 9000, 0, 0, 4},
                                           Expected{"spot.obj", 2930, 5856, 0, 0, 0},
                                           Expected{"alligator.obj", 3208, 5981, 433, 1, 0},
                                           Expected{"woody.obj", 694, 1267, 119, 1, 0}),
                         [](const auto& info) {
                           std::string name = info.param.file;
                           return name.substr(0, name.find('.'));
                         });

TEST(Topology, FishBoundingBox) {
  const Topology t = compute_topology(read_mesh(test::source_path("configs/meshes/fish.obj")).mesh);
  EXPECT_EQ(t.edges, 17850);
  EXPECT_DOUBLE_EQ(t.bbox_min[2], -173.726776);
  EXPECT_DOUBLE_EQ(t.bbox_max[2], -143.352463);
}

}  // namespace
}  // namespace scales
