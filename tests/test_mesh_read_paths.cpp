// The two ways build_mesh makes a mesh: the fast one (build_trimesh, one pass
// over the half-edges) and the general one (soup checks, then OpenMesh's
// add_face). On anything the fast path accepts they must give the same
// MeshData down to every half-edge link; on anything it declines the error
// must be the general path's, naming the file's own vertices and faces.

#include "engine/core/errors.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/mesh_builder.h"
#include "engine/mesh/polygon_soup.h"
#include "engine/proxies/builtin_shapes.h"
#include "engine_fixtures.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <string>
#include <vector>

namespace scales {
namespace {

using detail::BuildPath;
using detail::build_mesh;
using detail::PolygonSoup;
using detail::read_soup;
using test::TempDir;

//! Same vertices (exact), faces, circulations, half-edge links, outgoing
//! half-edges and attributes.
void expect_identical(const MeshData& a, const MeshData& b) {
  const TriMesh& m = a.mesh;
  const TriMesh& n = b.mesh;
  ASSERT_EQ(m.n_vertices(), n.n_vertices());
  ASSERT_EQ(m.n_faces(), n.n_faces());
  ASSERT_EQ(m.n_edges(), n.n_edges());
  for (const VertexHandle v : m.vertices()) {
    ASSERT_EQ(m.point(v), n.point(v)) << "vertex " << v.idx();
    ASSERT_EQ(m.halfedge_handle(v), n.halfedge_handle(v)) << "outgoing half-edge of vertex " << v.idx();
  }
  for (const FaceHandle f : m.faces()) {
    ASSERT_EQ(m.halfedge_handle(f), n.halfedge_handle(f)) << "face " << f.idx();
    std::vector<int> x, y;
    for (const VertexHandle v : m.fv_range(f)) x.push_back(v.idx());
    for (const VertexHandle v : n.fv_range(f)) y.push_back(v.idx());
    ASSERT_EQ(x, y) << "circulation of face " << f.idx();
  }
  for (const HalfedgeHandle h : m.halfedges()) {
    ASSERT_EQ(m.to_vertex_handle(h), n.to_vertex_handle(h)) << "half-edge " << h.idx();
    ASSERT_EQ(m.next_halfedge_handle(h), n.next_halfedge_handle(h)) << "half-edge " << h.idx();
    ASSERT_EQ(m.prev_halfedge_handle(h), n.prev_halfedge_handle(h)) << "half-edge " << h.idx();
    ASSERT_EQ(m.face_handle(h), n.face_handle(h)) << "half-edge " << h.idx();
  }
  EXPECT_EQ(a.vertex_colors, b.vertex_colors);
  EXPECT_EQ(a.vertex_properties, b.vertex_properties);
  EXPECT_EQ(a.face_properties, b.face_properties);
  EXPECT_EQ(a.face_groups, b.face_groups);
  EXPECT_EQ(a.removed_degenerate_faces, b.removed_degenerate_faces);
}

//! The file read both ways (and by read_mesh, which takes the fast path).
void expect_paths_agree(const std::filesystem::path& file) {
  const PolygonSoup soup = read_soup(file);
  const MeshData fast = build_mesh(PolygonSoup(soup), BuildPath::fast);
  const MeshData general = build_mesh(PolygonSoup(soup), BuildPath::general);
  expect_identical(fast, general);
  expect_identical(read_mesh(file), general);
}

//! The triangles of a soup of triangles, as build_trimesh takes them.
std::vector<std::array<int, 3>> soup_triangles(const PolygonSoup& soup) {
  std::vector<std::array<int, 3>> triangles;
  for (std::size_t f = 0; f < soup.polygons.size(); ++f) {
    const std::size_t b = soup.polygons.begin_of(f);
    EXPECT_EQ(soup.polygons.end_of(f), b + 3);
    triangles.push_back({soup.polygons.corner(b), soup.polygons.corner(b + 1), soup.polygons.corner(b + 2)});
  }
  return triangles;
}

//! The message of the InvalidInput that `build` throws ("" and a failure if none).
template <class F>
std::string error_of(F&& build) {
  try {
    build();
  } catch (const InvalidInput& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InvalidInput";
  return "";
}

//! A pipeline output (binary PLY with scale_id, proxy_id and texcoord lists),
//! and the same mesh as OBJ with scale groups: both paths agree on both.
TEST(MeshReadPaths, PipelineOutputWithScaleIdsAndUvs) {
  TempDir dir;
  const Config config = test::config_from_yaml(
      "mesh: builtin:sphere\n"
      "growth_region: {kind: half_space, point: [0, 0, 0], normal: [1, 0, 0]}\n"
      "lateral_line: {polyline: [[1, 0, -0.5], [1, 0, 0.5]]}\n"
      "scales: {gamma: 0.3}\n");
  const test::EngineRun run = test::run_engine(config, dir, "out");
  const std::string bytes = test::read_bytes(run.output);
  const std::string header = bytes.substr(0, bytes.find("end_header"));
  ASSERT_NE(header.find("property int scale_id"), std::string::npos);
  ASSERT_NE(header.find("property list uchar float texcoord"), std::string::npos);

  const MeshData data = read_mesh(run.output);
  ASSERT_GT(test::scale_ids(data).size(), 10u);
  ASSERT_EQ(data.face_properties.at("scale_id").size(), data.mesh.n_faces());
  ASSERT_EQ(data.face_properties.at("proxy_id").size(), data.mesh.n_faces());
  // An oriented 2-manifold: the fast path takes it.
  const PolygonSoup soup = read_soup(run.output);
  TriMesh built;
  EXPECT_TRUE(build_trimesh(soup.points, soup_triangles(soup), built));
  expect_paths_agree(run.output);

  // Scale ids as OBJ groups: face_groups must agree too.
  FaceAttributes attributes;
  for (const double id : data.face_properties.at("scale_id")) attributes.scale_id.push_back(static_cast<int>(id));
  const auto obj = dir / "out.obj";
  write_mesh(obj, data.mesh, attributes);
  const MeshData from_obj = read_mesh(obj);
  EXPECT_GT(from_obj.face_groups.size(), 10u);
  expect_paths_agree(obj);
}

//! The same at one thread and at two: the fast path is deterministic.
TEST(MeshReadPaths, FastPathIsTheSameAtOneAndTwoThreads) {
  TempDir dir;
  const auto file = dir / "torus.ply";
  write_mesh(file, make_builtin_shape("torus", {}));
  const PolygonSoup soup = read_soup(file);
  MeshData one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = build_mesh(PolygonSoup(soup), BuildPath::fast);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = build_mesh(PolygonSoup(soup), BuildPath::fast);
  }
  expect_identical(one, two);
  expect_paths_agree(file);
}

//! Unused vertices, degenerate faces, a quad and a pentagon, colours and
//! extra properties: the points are renumbered and the polygon values follow
//! their triangles; both paths agree and the counts are exact.
TEST(MeshReadPaths, RenumberedPointsAndTriangulatedPolygons) {
  TempDir dir;
  // A 3 x 2 grid of points 1..6 (0 and 7 unused): a quad 1 2 5 4 and a
  // pentagon 2 3 6 5 with a repeated corner, a zero-area triangle 1 2 3
  // (collinear), a triangle with a repeated vertex, and a triangle 4 5 7.
  const auto file = dir.write("mixed.ply",
                              "ply\nformat ascii 1.0\n"
                              "element vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
                              "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float quality\n"
                              "element face 5\nproperty list uchar int vertex_indices\nproperty int scale_id\n"
                              "end_header\n"
                              "9 9 9 1 1 1 0.5\n"
                              "0 0 0 10 0 0 1.5\n1 0 0 20 0 0 2.5\n2 0 0 30 0 0 3.5\n"
                              "0 1 0 40 0 0 4.5\n1 1 0 50 0 0 5.5\n2 1 0 60 0 0 6.5\n"
                              "0.5 2 0 70 0 0 7.5\n"
                              "3 1 2 3 7\n"
                              "4 1 2 5 4 8\n"
                              "5 2 3 6 5 5 9\n"
                              "3 4 4 5 10\n"
                              "3 4 5 7 11\n");
  const MeshData data = read_mesh(file);
  EXPECT_EQ(data.mesh.n_vertices(), 7u);  // point 0 unused
  EXPECT_EQ(data.mesh.n_faces(), 5u);     // 2 + 2 + 1
  EXPECT_EQ(data.removed_degenerate_faces, 2);
  EXPECT_EQ(data.face_properties.at("scale_id"), (std::vector<double>{8, 8, 9, 9, 11}));
  EXPECT_EQ(data.vertex_properties.at("quality"), (std::vector<double>{1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5}));
  ASSERT_EQ(data.vertex_colors.size(), 7u);
  EXPECT_EQ(data.vertex_colors[0][0], 10);
  EXPECT_EQ(data.vertex_colors[6][0], 70);
  expect_paths_agree(file);

  // OBJ with groups: a quad (two triangles of polygon 0), a triangle, and a
  // degenerate triangle last.
  const auto obj = dir.write("mixed.obj",
                             "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 5 5 5\n"
                             "g a\nf 1 2 4 3\ng b\nf 2 1 5\nf 1 1 2\n");
  const MeshData from_obj = read_mesh(obj);
  EXPECT_EQ(from_obj.mesh.n_faces(), 3u);
  EXPECT_EQ(from_obj.removed_degenerate_faces, 1);
  EXPECT_EQ(from_obj.face_groups.at("a"), (std::vector<int>{0, 1}));
  EXPECT_EQ(from_obj.face_groups.at("b"), (std::vector<int>{2}));
  expect_paths_agree(obj);
}

//! Non-manifold soups: build_trimesh declines, and read_mesh gives exactly
//! the general path's error, in the file's numbering even though an unused
//! point was dropped before the check (so vertex numbers are renumbered
//! inside and must be named as the file has them).
TEST(MeshReadPaths, DeclinedSoupsGiveTheGeneralPathsError) {
  TempDir dir;
  struct Case {
    std::string name, text, expected;
  };
  const std::vector<Case> cases = {
      {"fin.obj",
       "v 9 9 9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 2 3 4\nf 3 2 5\nf 2 3 6\n",
       "fin.obj: 1 non-manifold edge (an edge shared by more than two faces, or traversed twice in the same "
       "direction by faces of inconsistent orientation): the edge between vertex 2 (line 2) at (0, 0, 0) and "
       "vertex 3 (line 3) at (1, 0, 0) is shared by 3 faces: face 1 (line 7), face 2 (line 8), face 3 (line 9)"},
      {"same.off", "OFF\n5 2 0\n9 9 9\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 1 2 3\n3 2 3 4\n",
       "same.off: 1 non-manifold edge (an edge shared by more than two faces, or traversed twice in the same "
       "direction by faces of inconsistent orientation): the edge between vertex 2 (line 5) at (1, 0, 0) and "
       "vertex 3 (line 6) at (0, 1, 0) is traversed in the same direction by two faces (inconsistent "
       "orientation): face 0 (line 8), face 1 (line 9)"},
      {"bowtie.obj", "v 9 9 9\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv -1 0 0\nv -1 -1 0\nf 2 3 4\nf 2 5 6\n",
       "bowtie.obj: 1 non-manifold vertex (the faces around each form more than one fan, e.g. two sheets "
       "touching at a point): vertex 2 (line 2) at (0, 0, 0) joins 2 separate fans of faces"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const auto file = dir.write(c.name, c.text);
    const PolygonSoup soup = read_soup(file);
    std::vector<std::array<int, 3>> triangles = soup_triangles(soup);
    for (auto& t : triangles)
      for (int& v : t) --v;  // without the unused point 0
    std::vector<Vec3d> points(soup.points.begin() + 1, soup.points.end());
    TriMesh built;
    EXPECT_FALSE(build_trimesh(points, triangles, built));

    const std::string general = error_of([&] { build_mesh(PolygonSoup(soup), BuildPath::general); });
    EXPECT_EQ(general, dir.path().string() + "/" + c.expected);
    EXPECT_EQ(error_of([&] { build_mesh(PolygonSoup(soup), BuildPath::fast); }), general);
    EXPECT_EQ(error_of([&] { read_mesh(file); }), general);
  }
}

//! Indices that do not fit an int are kept exactly for the message.
TEST(MeshReadPaths, IndicesBeyondIntAreNamedExactly) {
  TempDir dir;
  const auto obj = dir.write("wide.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 5000000000\n");
  EXPECT_EQ(error_of([&] { read_mesh(obj); }),
            obj.string() +
                ": 1 face corner refers to a vertex index out of range (the file has 3 vertices, numbered 1 to 3): "
                "face 2 (line 5) refers to vertex 5000000000");
  const auto ply = dir.write("wide.ply",
                             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                             "property float z\nelement face 2\nproperty list uchar double vertex_indices\n"
                             "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -2147483648\n4 0 1 2 -9000000000000000000\n");
  EXPECT_EQ(error_of([&] { read_mesh(ply); }),
            ply.string() +
                ": 2 face corners refer to a vertex index out of range (the file has 3 vertices, numbered 0 to 2): "
                "face 0 (line 13) refers to vertex -2147483648; face 1 (line 14) refers to vertex "
                "-9000000000000000000");
}

//! Binary integer lists skip the integer check; text values do not, whatever
//! type the header declares.
TEST(MeshReadPaths, TextValuesOfIntegerListsAreChecked) {
  TempDir dir;
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  const auto index = dir.write("index.ply", head + "3 0 1 1.5\n");
  EXPECT_EQ(error_of([&] { read_mesh(index); }),
            index.string() + ": element 'face' 0 (of 1): vertex index 1.5 is not an integer");
  const auto count = dir.write("count.ply", head + "2.5 0 1 2\n");
  EXPECT_EQ(error_of([&] { read_mesh(count); }),
            count.string() + ": element 'face' 0 (of 1): list 'vertex_indices' has an invalid length 2.5");
}

//! The flat polygon list: no offsets while all are triangles, exact ones after.
TEST(MeshReadPaths, PolygonListStoresOffsetsOnlyWhenNeeded) {
  detail::PolygonList list;
  list.add_polygon({0, 1, 2});
  list.add_polygon({2, 1, 3});
  EXPECT_TRUE(list.all_triangles());
  EXPECT_EQ(list.begin_of(1), 3u);
  list.add_polygon({4, 5, 6, 7});
  list.add_polygon({});
  list.add_polygon({8, 9, 3000000000LL});
  EXPECT_FALSE(list.all_triangles());
  ASSERT_EQ(list.size(), 5u);
  const std::size_t begins[] = {0, 3, 6, 10, 10}, ends[] = {3, 6, 10, 10, 13};
  for (std::size_t f = 0; f < 5; ++f) {
    EXPECT_EQ(list.begin_of(f), begins[f]) << f;
    EXPECT_EQ(list.end_of(f), ends[f]) << f;
  }
  EXPECT_EQ(list.corner(12), detail::PolygonList::kWide);
  EXPECT_EQ(list.corner_value(12), 3000000000LL);
  EXPECT_EQ(list.corner_value(11), 9);
}

}  // namespace
}  // namespace scales
