// Growth region selection: every kind on a small flat grid, files included,
// and the errors that name the file, line, key or element.

#include "stages/barrier/growth_region.h"

#include "engine/core/errors.h"
#include "engine/proxies/builtin_shapes.h"
#include "tests/helpers.h"

#include <gtest/gtest.h>

#include <sstream>

namespace scales {
namespace {

//! A 4 x 4 grid of the square [-1, 1]^2 in z = 0: 25 vertices, 32 faces.
MeshData grid() {
  MeshData d;
  d.mesh = make_builtin_shape("flat_patch", {{"size", 2.0}, {"resolution", 4}});
  return d;
}

int count(const std::vector<char>& sel) {
  int n = 0;
  for (char c : sel) n += c ? 1 : 0;
  return n;
}

Vec3d centroid(const TriMesh& m, int f) { return m.calc_face_centroid(FaceHandle(f)); }

//! The message of the error `fn` throws as E; fails the test if none is thrown.
template <class E, class Fn>
std::string message_of(Fn fn) {
  try {
    fn();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an error";
  return {};
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

//! An ASCII PLY of `mesh` with per-vertex colours (x < 0 blue, else red) and a float `mask` = x.
std::string colored_ply(const TriMesh& mesh, double shift_vertex0 = 0) {
  std::ostringstream out;
  out << "ply\nformat ascii 1.0\nelement vertex " << mesh.n_vertices()
      << "\nproperty double x\nproperty double y\nproperty double z\n"
         "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float mask\n"
         "element face "
      << mesh.n_faces() << "\nproperty list uchar int vertex_indices\nend_header\n";
  out.precision(17);
  for (auto v : mesh.vertices()) {
    Vec3d p = mesh.point(v);
    if (v.idx() == 0) p[2] += shift_vertex0;
    const bool blue = p[0] < 0;
    out << p[0] << ' ' << p[1] << ' ' << p[2] << ' ' << (blue ? "0 0 255" : "255 0 0") << ' ' << p[0]
        << '\n';
  }
  for (auto f : mesh.faces()) {
    out << 3;
    for (auto v : mesh.fv_range(f)) out << ' ' << v.idx();
    out << '\n';
  }
  return out.str();
}

TEST(GrowthRegion, AllSelectsEveryFace) {
  const MeshData d = grid();
  const auto sel = select_growth_faces(d, {}, "grid.obj");
  ASSERT_EQ(sel.size(), 32u);
  EXPECT_EQ(count(sel), 32);
}

TEST(GrowthRegion, VertexColorFromTheMeshItselfByMajority) {
  MeshData d = grid();
  // Painted (near) blue where x < 0; a face is in when 2 of its 3 vertices are.
  for (auto v : d.mesh.vertices())
    d.vertex_colors.push_back(d.mesh.point(v)[0] < 0 ? std::array<std::uint8_t, 3>{10, 10, 245}
                                                     : std::array<std::uint8_t, 3>{255, 0, 0});
  GrowthRegionSpec spec;
  spec.kind = GrowthRegionSpec::Kind::vertex_color;
  spec.color = {0, 0, 255};
  spec.color_tolerance = 0.1;  // (10, 10, 10) / 255 is 0.068 away
  const auto sel = select_growth_faces(d, spec, "grid.ply");
  // Column x in [-1, -0.5]: both triangles of its 4 cells; column [-0.5, 0]: one
  // triangle per cell has two vertices at x = -0.5 (whatever the diagonal).
  EXPECT_EQ(count(sel), 4 * 2 + 4 * 1);
  for (size_t f = 0; f < sel.size(); ++f) {
    if (sel[f]) {
      EXPECT_LT(centroid(d.mesh, static_cast<int>(f))[0], 0.0);
    }
  }
  spec.color_tolerance = 0.05;  // the paint is now too far from pure blue
  EXPECT_TRUE(contains(message_of<ConfigError>([&] { select_growth_faces(d, spec, "grid.ply"); }),
                       "selects no faces"));
  d.vertex_colors.clear();
  EXPECT_TRUE(contains(message_of<InvalidInput>([&] { select_growth_faces(d, spec, "grid.ply"); }),
                       "grid.ply"));
}

TEST(GrowthRegion, VertexColorAndMaskFromAPlyFile) {
  const MeshData d = grid();
  test::TempDir dir;
  const auto file = dir.write("paint.ply", colored_ply(d.mesh));
  GrowthRegionSpec spec;
  spec.kind = GrowthRegionSpec::Kind::vertex_color;
  spec.file = file;
  EXPECT_EQ(count(select_growth_faces(d, spec, "grid.obj")), 12);
  spec.kind = GrowthRegionSpec::Kind::vertex_mask;
  spec.property = "mask";
  spec.threshold = 0.25;  // x >= 0.25: columns at x = 0.5 and 1
  const auto sel = select_growth_faces(d, spec, "grid.obj");
  EXPECT_EQ(count(sel), 12);
  for (size_t f = 0; f < sel.size(); ++f) {
    if (sel[f]) {
      EXPECT_GT(centroid(d.mesh, static_cast<int>(f))[0], 0.0);
    }
  }

  // Another mesh (vertex 0 moved): InvalidInput naming the file and the vertex.
  const auto other = dir.write("other.ply", colored_ply(d.mesh, 0.5));
  spec.file = other;
  const std::string msg = message_of<InvalidInput>([&] { select_growth_faces(d, spec, "grid.obj"); });
  EXPECT_TRUE(contains(msg, "other.ply")) << msg;
  EXPECT_TRUE(contains(msg, "vertex 0")) << msg;
  spec.file = dir / "missing.ply";
  EXPECT_THROW(select_growth_faces(d, spec, "grid.obj"), MissingFile);
}

TEST(GrowthRegion, VertexMaskFromTheMeshAndMissingProperty) {
  MeshData d = grid();
  auto& mask = d.vertex_properties["weight"];
  for (auto v : d.mesh.vertices()) mask.push_back(d.mesh.point(v)[0]);
  GrowthRegionSpec spec;
  spec.kind = GrowthRegionSpec::Kind::vertex_mask;
  spec.property = "weight";
  spec.threshold = 0.25;
  EXPECT_EQ(count(select_growth_faces(d, spec, "grid.ply")), 12);
  spec.property = "mask";
  const std::string msg = message_of<ConfigError>([&] { select_growth_faces(d, spec, "grid.ply"); });
  EXPECT_TRUE(contains(msg, "growth_region.property")) << msg;
  EXPECT_TRUE(contains(msg, "weight")) << msg;  // lists what is there
}

TEST(GrowthRegion, FaceListWithCommentsAndErrors) {
  const MeshData d = grid();
  test::TempDir dir;
  GrowthRegionSpec spec;
  spec.kind = GrowthRegionSpec::Kind::face_list;
  spec.file = dir.write("faces.txt", "# painted faces\n0 3\n5\t# five\n\n  7\n31");
  const auto sel = select_growth_faces(d, spec, "grid.obj");
  EXPECT_EQ(count(sel), 5);
  for (int f : {0, 3, 5, 7, 31}) EXPECT_TRUE(sel[f]) << f;

  spec.file = dir.write("bad.txt", "1\n2 32\n");
  std::string msg = message_of<InvalidInput>([&] { select_growth_faces(d, spec, "grid.obj"); });
  EXPECT_TRUE(contains(msg, "bad.txt") && contains(msg, "line 2") && contains(msg, "32")) << msg;
  spec.file = dir.write("neg.txt", "-1\n");
  EXPECT_THROW(select_growth_faces(d, spec, "grid.obj"), InvalidInput);
  spec.file = dir.write("word.txt", "1 2\nthree\n");
  msg = message_of<InvalidInput>([&] { select_growth_faces(d, spec, "grid.obj"); });
  EXPECT_TRUE(contains(msg, "line 2") && contains(msg, "three")) << msg;
  spec.file = dir / "none.txt";
  EXPECT_THROW(select_growth_faces(d, spec, "grid.obj"), MissingFile);
  spec.file = dir.write("empty.txt", "# nothing\n");
  EXPECT_THROW(select_growth_faces(d, spec, "grid.obj"), ConfigError);
}

TEST(GrowthRegion, ObjGroupsFromTheMeshAndUnknownGroup) {
  MeshData d = grid();
  for (int f = 0; f < 32; ++f) d.face_groups[f < 20 ? "body" : "fin"].push_back(f);
  GrowthRegionSpec spec;
  spec.kind = GrowthRegionSpec::Kind::obj_group;
  spec.groups = {"fin"};
  auto sel = select_growth_faces(d, spec, "fish.obj");
  EXPECT_EQ(count(sel), 12);
  for (int f = 20; f < 32; ++f) EXPECT_TRUE(sel[f]);
  spec.invert = true;
  sel = select_growth_faces(d, spec, "fish.obj");
  EXPECT_EQ(count(sel), 20);
  for (int f = 0; f < 20; ++f) EXPECT_TRUE(sel[f]);
  spec.groups = {"body", "tail"};
  const std::string msg = message_of<ConfigError>([&] { select_growth_faces(d, spec, "fish.obj"); });
  EXPECT_TRUE(contains(msg, "growth_region.groups") && contains(msg, "tail") && contains(msg, "body, fin"))
      << msg;
}

TEST(GrowthRegion, ObjGroupsFromAFile) {
  const MeshData d = grid();
  std::ostringstream obj;
  obj.precision(17);
  for (auto v : d.mesh.vertices())
    obj << "v " << d.mesh.point(v)[0] << ' ' << d.mesh.point(v)[1] << ' ' << d.mesh.point(v)[2] << '\n';
  int f = 0;
  for (auto fh : d.mesh.faces()) {
    if (f == 0) obj << "g body\n";
    if (f == 10) obj << "g fin\n";
    obj << 'f';
    for (auto v : d.mesh.fv_range(fh)) obj << ' ' << v.idx() + 1;
    obj << '\n';
    ++f;
  }
  test::TempDir dir;
  GrowthRegionSpec spec;
  spec.kind = GrowthRegionSpec::Kind::obj_group;
  spec.file = dir.write("groups.obj", obj.str());
  spec.groups = {"body"};
  const auto sel = select_growth_faces(d, spec, "grid.ply");
  EXPECT_EQ(count(sel), 10);
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(sel[k]);
}

TEST(GrowthRegion, ShapesByFaceCentroid) {
  const MeshData d = grid();
  GrowthRegionSpec spec;
  spec.kind = GrowthRegionSpec::Kind::box;
  spec.min = {-2, -2, -1};
  spec.max = {0, 2, 1};
  EXPECT_EQ(count(select_growth_faces(d, spec, "")), 16);  // no centroid has x = 0
  spec.min = {-0.5, -0.5, -1};
  spec.max = {0.5, 0.5, 1};
  EXPECT_EQ(count(select_growth_faces(d, spec, "")), 8);  // the 4 middle cells
  spec.min = {1, 0, 0};
  spec.max = {0, 1, 1};
  EXPECT_THROW(select_growth_faces(d, spec, ""), ConfigError);

  spec.kind = GrowthRegionSpec::Kind::sphere;
  spec.center = {0, 0, 0};
  spec.radius = 0.5;  // middle cells' centroids: 0.236 to 0.471 away; the next ring's >= 0.687
  auto sel = select_growth_faces(d, spec, "");
  EXPECT_EQ(count(sel), 8);
  spec.radius = 0;
  EXPECT_THROW(select_growth_faces(d, spec, ""), ConfigError);

  spec.kind = GrowthRegionSpec::Kind::half_space;
  spec.point = {0, 0, 0};
  spec.normal = {0, 1, 0};
  sel = select_growth_faces(d, spec, "");
  EXPECT_EQ(count(sel), 16);
  for (size_t f = 0; f < sel.size(); ++f)
    EXPECT_EQ(sel[f] != 0, centroid(d.mesh, static_cast<int>(f))[1] > 0);
  spec.invert = true;
  const auto inv = select_growth_faces(d, spec, "");
  for (size_t f = 0; f < sel.size(); ++f) EXPECT_NE(sel[f], inv[f]);
  spec.normal = {0, 0, 0};
  EXPECT_THROW(select_growth_faces(d, spec, ""), ConfigError);
}

TEST(GrowthRegion, EmptySelectionIsAConfigError) {
  const MeshData d = grid();
  GrowthRegionSpec spec;
  spec.kind = GrowthRegionSpec::Kind::sphere;
  spec.center = {10, 0, 0};
  spec.radius = 1;
  EXPECT_TRUE(contains(message_of<ConfigError>([&] { select_growth_faces(d, spec, "grid.obj"); }),
                       "growth_region: selects no faces"));
  spec.kind = GrowthRegionSpec::Kind::all;
  spec.invert = true;
  EXPECT_THROW(select_growth_faces(d, spec, "grid.obj"), ConfigError);
}

}  // namespace
}  // namespace scales
