// Issue 18, item 3: the input mesh's texture coordinates. The readers keep
// them (OBJ `vt`, PLY face `texcoord` lists and vertex s/t), they follow the
// faces through triangulation and the inside-out repair, and the surface the
// output keeps carries them. Checked against the files' own numbers.

#include "engine_fixtures.h"

#include "engine/core/errors.h"
#include "stages/barrier/input_mesh.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>

namespace scales {
namespace {

using test::TempDir;
namespace fs = std::filesystem;

fs::path write_text(const TempDir& dir, const std::string& name, const std::string& text) {
  const fs::path file = dir / name;
  std::ofstream(file) << text;
  return file;
}

//! Per face corner of `data`: its vertex and its UV.
std::vector<std::pair<int, Vec2f>> corners(const MeshData& data) {
  std::vector<std::pair<int, Vec2f>> out;
  for (const FaceHandle f : data.mesh.faces()) {
    int k = 0;
    for (const VertexHandle v : data.mesh.fv_range(f)) out.emplace_back(v.idx(), data.face_uv[f.idx()][k++]);
  }
  return out;
}

std::string error_of(const fs::path& file) {
  try {
    read_mesh(file);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  ADD_FAILURE() << "read " << file;
  return {};
}

TEST(InputUvs, ObjCornersKeepTheirVtThroughTheTriangulation) {
  TempDir dir;
  // A quad and a triangle with UVs, a triangle without: the vt of each
  // vertex is (x / 2, y / 4), so every corner can be checked by its vertex.
  const fs::path file = write_text(dir, "m.obj",
                                   "v 0 0 0\nv 2 0 0\nv 2 4 0\nv 0 4 0\nv 4 0 0\nv 4 4 1\n"
                                   "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 2 0\n"
                                   "f 1/1 2/2 3/3 4/4\nf 2/2 5/-1 3/3\nf 5 6 3\n");
  const MeshData data = read_mesh(file);
  ASSERT_EQ(data.mesh.n_faces(), 4u);
  ASSERT_EQ(data.face_uv.size(), 4u);
  ASSERT_EQ(data.has_uv.size(), 4u);
  EXPECT_EQ(std::count(data.has_uv.begin(), data.has_uv.end(), 1), 3);
  const std::map<int, Vec2f> expected{{0, {0, 0}}, {1, {1, 0}}, {2, {1, 1}}, {3, {0, 1}}, {4, {2, 0}}};
  for (const FaceHandle f : data.mesh.faces()) {
    if (!data.has_uv[f.idx()]) continue;
    int k = 0;
    for (const VertexHandle v : data.mesh.fv_range(f)) {
      EXPECT_EQ(data.face_uv[f.idx()][k], expected.at(v.idx())) << "face " << f.idx() << " vertex " << v.idx();
      ++k;
    }
  }
}

TEST(InputUvs, AFaceWithoutUvsBeforeTheFirstWithThemHasNone) {
  TempDir dir;
  const MeshData data = read_mesh(write_text(dir, "late.obj",
                                             "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nf 1 2 3\n"
                                             "vt 0.5 0.25\nvt 1 0\nvt 0 1\nf 2/2 4/1 3/3\n"));
  ASSERT_EQ(data.has_uv, (std::vector<char>{0, 1}));
  std::map<int, Vec2f> second;
  int k = 0;
  for (const VertexHandle v : data.mesh.fv_range(FaceHandle(1))) second[v.idx()] = data.face_uv[1][k++];
  EXPECT_EQ(second.at(1), Vec2f(1, 0));
  EXPECT_EQ(second.at(3), Vec2f(0.5f, 0.25f));
  EXPECT_EQ(second.at(2), Vec2f(0, 1));
}

TEST(InputUvs, ObjTextureErrorsNameTheLine) {
  TempDir dir;
  EXPECT_EQ(error_of(write_text(dir, "a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2 3\n")),
            (dir / "a.obj").string() + ": line 5: the face gives texture coordinates for 1 of its 3 corners (all or none)");
  EXPECT_EQ(error_of(write_text(dir, "b.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/9\n")),
            (dir / "b.obj").string() + ": line 5: texture coordinate 2 does not exist (1 'vt' lines)");
  EXPECT_EQ(error_of(write_text(dir, "c.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 nan\nf 1 2 3\n")),
            (dir / "c.obj").string() + ": line 4: 'nan' is not a finite number");
}

TEST(InputUvs, PlyVertexStAndFaceTexcoordLists) {
  TempDir dir;
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                           "property float z\n";
  const MeshData st = read_mesh(write_text(
      dir, "st.ply",
      head + "property float s\nproperty float t\nelement face 2\nproperty list uchar int vertex_indices\n"
             "end_header\n0 0 0 0 0\n1 0 0 0.5 0\n1 1 0 0.5 0.25\n0 1 0 0 0.25\n3 0 1 2\n3 0 2 3\n"));
  ASSERT_EQ(st.face_uv.size(), 2u);
  for (const auto& [v, uv] : corners(st)) {
    const Vec3d& p = st.mesh.point(VertexHandle(v));
    EXPECT_EQ(uv, Vec2f(static_cast<float>(p[0] * 0.5), static_cast<float>(p[1] * 0.25)));
  }
  const MeshData lists = read_mesh(write_text(
      dir, "lists.ply",
      head + "element face 2\nproperty list uchar int vertex_indices\nproperty list uchar float texcoord\n"
             "end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2 6 0.1 0.2 0.3 0.4 0.5 0.6\n3 0 2 3 0\n"));
  ASSERT_EQ(lists.has_uv, (std::vector<char>{1, 0}));
  std::map<int, Vec2f> first;
  int k = 0;
  for (const VertexHandle v : lists.mesh.fv_range(FaceHandle(0))) first[v.idx()] = lists.face_uv[0][k++];
  EXPECT_EQ(first.at(0), Vec2f(0.1f, 0.2f));
  EXPECT_EQ(first.at(1), Vec2f(0.3f, 0.4f));
  EXPECT_EQ(first.at(2), Vec2f(0.5f, 0.6f));
  EXPECT_NE(error_of(write_text(dir, "bad.ply",
                                head + "element face 1\nproperty list uchar int vertex_indices\n"
                                       "property list uchar float texcoord\nend_header\n0 0 0\n1 0 0\n1 1 0\n"
                                       "0 1 0\n3 0 1 2 4 0 0 1 1\n"))
                .find("list 'texcoord' has 4 values for 3 corners (2 per corner, or none)"),
            std::string::npos);
}

TEST(InputUvs, TheWritersUvsReadBackExactly) {
  TempDir dir;
  MeshData data = read_mesh(test::source_path("configs/meshes/spot.obj"));
  ASSERT_EQ(data.face_uv.size(), data.mesh.n_faces());
  ASSERT_EQ(std::count(data.has_uv.begin(), data.has_uv.end(), 1), static_cast<long>(data.mesh.n_faces()));
  FaceAttributes attributes;
  attributes.face_uv = data.face_uv;
  attributes.has_uv = data.has_uv;
  for (const char* name : {"spot.ply", "spot.obj"}) {
    write_mesh(dir / name, data.mesh, attributes);
    const MeshData back = read_mesh(dir / name);
    ASSERT_EQ(back.mesh.n_faces(), data.mesh.n_faces()) << name;
    // Vertex order is kept, so corner by corner with the same vertex.
    const auto a = corners(data), b = corners(back);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].first, b[i].first);
      EXPECT_EQ(a[i].second, b[i].second) << name << " corner " << i;
    }
  }
}

TEST(InputUvs, TheInsideOutRepairKeepsEachCornersUv) {
  TempDir dir;
  // A tetrahedron wound inwards; each vertex's vt is (i / 4, 1 - i / 4).
  const fs::path file = write_text(dir, "in.obj",
                                   "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                   "vt 0 1\nvt 0.25 0.75\nvt 0.5 0.5\nvt 0.75 0.25\n"
                                   "f 1/1 2/2 3/3\nf 1/1 4/4 2/2\nf 1/1 3/3 4/4\nf 2/2 4/4 3/3\n");
  MeshData data = read_mesh(file);
  const InputMeshRepairs repairs = check_input_mesh(data, RepairSpec{}, file.string());
  ASSERT_TRUE(repairs.flipped);
  for (const auto& [v, uv] : corners(data))
    EXPECT_EQ(uv, Vec2f(static_cast<float>(v) / 4, 1 - static_cast<float>(v) / 4)) << "vertex " << v;
}

TEST(InputUvs, TheKeptSurfaceOfAnOutputCarriesTheInputsUvs) {
  TempDir dir;
  // Spot (UV-mapped), scales on its upper part only.
  const Config config = test::config_from_yaml(
      "mesh: configs/meshes/spot.obj\n"
      "growth_region: {kind: half_space, point: [0, 0.45, 0], normal: [0, 1, 0]}\n"
      "lateral_line:\n  polyline: [[-0.3, 0.6, 0.2], [0.0, 0.65, 0.2], [0.3, 0.6, 0.2]]\n"
      "scales: {gamma: 0.12}\n");
  const test::EngineRun run = test::run_engine(config, dir, "spot_uv");
  const MeshData out = read_mesh(run.output);
  const MeshData in = read_mesh(test::source_path("configs/meshes/spot.obj"));
  ASSERT_EQ(out.face_uv.size(), out.mesh.n_faces());
  // An input face kept as it was (far from the scales, not refined) is
  // found in the output by its three corners' positions: its UVs must be
  // the file's, corner by corner.
  std::map<std::array<double, 9>, std::array<Vec2f, 3>> input_faces;
  auto key_of = [](const TriMesh& mesh, FaceHandle f) {
    std::array<Vec3d, 3> p;
    int k = 0;
    for (const VertexHandle v : mesh.fv_range(f)) p[k++] = mesh.point(v);
    // Rotate so the lexicographically smallest corner is first.
    int first = 0;
    for (int i = 1; i < 3; ++i)
      if (std::lexicographical_compare(p[i].data(), p[i].data() + 3, p[first].data(), p[first].data() + 3)) first = i;
    std::array<double, 9> key;
    for (int i = 0; i < 3; ++i)
      for (int c = 0; c < 3; ++c) key[3 * i + c] = p[(first + i) % 3][c];
    return std::pair{key, first};
  };
  for (const FaceHandle f : in.mesh.faces()) {
    const auto [key, first] = key_of(in.mesh, f);
    std::array<Vec2f, 3> uv;
    for (int i = 0; i < 3; ++i) uv[i] = in.face_uv[f.idx()][(first + i) % 3];
    input_faces[key] = uv;
  }
  const auto& scale_id = out.face_properties.at("scale_id");
  int kept = 0, matched = 0, kept_without_uv = 0;
  for (const FaceHandle f : out.mesh.faces()) {
    if (scale_id[f.idx()] >= 0) continue;
    ++kept;
    kept_without_uv += !out.has_uv[f.idx()];
    const auto [key, first] = key_of(out.mesh, f);
    const auto it = input_faces.find(key);
    if (it == input_faces.end()) continue;
    ++matched;
    for (int i = 0; i < 3; ++i) {
      const Vec2f got = out.face_uv[f.idx()][(first + i) % 3], want = it->second[i];
      EXPECT_NEAR(got[0], want[0], 1e-5);
      EXPECT_NEAR(got[1], want[1], 1e-5);
    }
  }
  EXPECT_EQ(kept_without_uv, 0);
  EXPECT_GT(matched, 1000);
  EXPECT_GT(kept, matched);  // and refined faces next to the scales, interpolated
}

}  // namespace
}  // namespace scales
