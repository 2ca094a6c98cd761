// glTF 2.0 output (engine/io/gltf_writer.h): files written by write_mesh are
// read back with tinygltf (Debian's libtinygltf, an independent reader) and
// checked corner by corner against the mesh: positions, attributes, UVs
// (glTF's t = 1 - v), unit normals, the weld and crease splits, the
// primitives of `gltf_split: proxy`, determinism, errors; and one run of the
// `scales` binary written as .glb and as .ply.

#include "engine/core/errors.h"
#include "engine/io/mesh_io.h"
#include "engine/proxies/builtin_shapes.h"
#include "tests/engine_fixtures.h"
#include "tests/helpers.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tiny_gltf.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <set>
#include <string>
#include <vector>

namespace scales {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

// ------------------------------------------------------------ reading back

//! Reads a .glb or .gltf with tinygltf, checking every required section;
//! fails the test (and returns an empty model) when tinygltf refuses it.
tinygltf::Model load_gltf(const fs::path& file) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string error, warning;
  const bool ok = file.extension() == ".glb"
                      ? loader.LoadBinaryFromFile(&model, &error, &warning, file.string(), tinygltf::REQUIRE_ALL)
                      : loader.LoadASCIIFromFile(&model, &error, &warning, file.string(), tinygltf::REQUIRE_ALL);
  EXPECT_TRUE(ok) << file << ": " << error;
  EXPECT_TRUE(warning.empty()) << warning;
  return ok ? model : tinygltf::Model{};
}

//! The values of accessor `index` as T (float or uint32), `components` a
//! element, after checking its component type and that it lies in its buffer.
template <class T>
std::vector<T> accessor_values(const tinygltf::Model& model, int index, int components) {
  const tinygltf::Accessor& accessor = model.accessors.at(static_cast<std::size_t>(index));
  const int type = std::is_same_v<T, float> ? TINYGLTF_COMPONENT_TYPE_FLOAT : TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  EXPECT_EQ(accessor.componentType, type);
  EXPECT_EQ(tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(accessor.type)), components);
  const tinygltf::BufferView& view = model.bufferViews.at(static_cast<std::size_t>(accessor.bufferView));
  const tinygltf::Buffer& buffer = model.buffers.at(static_cast<std::size_t>(view.buffer));
  EXPECT_EQ((view.byteOffset + accessor.byteOffset) % 4, 0u);  // glTF: aligned to the component size
  const std::size_t stride = static_cast<std::size_t>(accessor.ByteStride(view));
  EXPECT_EQ(stride, sizeof(T) * static_cast<std::size_t>(components));
  std::vector<T> values(accessor.count * static_cast<std::size_t>(components));
  const std::size_t begin = view.byteOffset + accessor.byteOffset;
  if (!(begin + stride * accessor.count <= buffer.data.size() && stride * accessor.count <= view.byteLength)) {
    ADD_FAILURE() << "accessor " << index << " reaches past its buffer";
    return {};
  }
  for (std::size_t i = 0; i < accessor.count; ++i)
    std::memcpy(values.data() + i * static_cast<std::size_t>(components), buffer.data.data() + begin + i * stride,
                sizeof(T) * static_cast<std::size_t>(components));
  return values;
}

//! One primitive read back: its vertex attributes by name and its indices.
struct ReadPrimitive {
  std::size_t vertices = 0;
  std::map<std::string, std::vector<float>> attributes;
  std::vector<std::uint32_t> indices;
  int proxy_id = -1;  //!< extras.proxy_id; -1 without
};

//! Every primitive of the one mesh, checking the types and counts of its accessors.
std::vector<ReadPrimitive> read_primitives(const tinygltf::Model& model) {
  std::vector<ReadPrimitive> out;
  EXPECT_EQ(model.meshes.size(), 1u);
  EXPECT_EQ(model.nodes.size(), 1u);
  if (model.meshes.size() != 1) return out;
  static const std::map<std::string, int> kComponents = {{"POSITION", 3},   {"NORMAL", 3},     {"TEXCOORD_0", 2},
                                                         {"_SCALE_ID", 1},  {"_PROXY_ID", 1},  {"_SCALE_RAND", 1},
                                                         {"_HEIGHT", 1}};
  for (const tinygltf::Primitive& primitive : model.meshes[0].primitives) {
    ReadPrimitive read;
    EXPECT_EQ(primitive.mode, TINYGLTF_MODE_TRIANGLES);
    read.vertices = model.accessors.at(static_cast<std::size_t>(primitive.attributes.at("POSITION"))).count;
    for (const auto& [name, index] : primitive.attributes) {
      SCOPED_TRACE(name);
      const auto components = kComponents.find(name);
      if (components == kComponents.end()) {
        ADD_FAILURE() << "unexpected attribute " << name;
        continue;
      }
      EXPECT_EQ(model.accessors.at(static_cast<std::size_t>(index)).count, read.vertices);
      read.attributes[name] = accessor_values<float>(model, index, components->second);
    }
    read.indices = accessor_values<std::uint32_t>(model, primitive.indices, 1);
    EXPECT_EQ(read.indices.size() % 3, 0u);
    for (const std::uint32_t i : read.indices) EXPECT_LT(i, read.vertices);
    if (primitive.extras.Has("proxy_id")) read.proxy_id = primitive.extras.Get("proxy_id").GetNumberAsInt();
    out.push_back(std::move(read));
  }
  return out;
}

// ------------------------------------------------------------ meshes

//! An axis-aligned cube [-1, 1]^3, two triangles a side, outward normals.
TriMesh make_cube() {
  TriMesh m;
  VertexHandle v[8];
  for (int i = 0; i < 8; ++i) v[i] = m.add_vertex(Vec3d(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1));
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.add_face(v[q[0]], v[q[1]], v[q[2]]);
    m.add_face(v[q[0]], v[q[2]], v[q[3]]);
  }
  return m;
}

//! The icosphere (`subdivisions` levels) with attributes like a run's: the
//! faces of each octant form a scale (ids 0..7; the octant x<0, y<0, z<0 is
//! kept surface, -1), proxy id = scale id % 3 (255 on the kept surface),
//! scale_rand = id / 10, heights = (z + 1) / 2, and UVs (a longitude-latitude
//! map) on the scales only.
struct AttributedMesh {
  TriMesh mesh;
  FaceAttributes attributes;
};

AttributedMesh attributed_sphere(int subdivisions = 2) {
  AttributedMesh out{make_builtin_shape("sphere", {{"subdivisions", subdivisions}}), {}};
  const TriMesh& mesh = out.mesh;
  FaceAttributes& a = out.attributes;
  for (const FaceHandle fh : mesh.faces()) {
    Vec3d c(0, 0, 0);
    for (const VertexHandle vh : mesh.fv_range(fh)) c += mesh.point(vh) / 3.0;
    const int octant = (c[0] > 0 ? 1 : 0) + (c[1] > 0 ? 2 : 0) + (c[2] > 0 ? 4 : 0);
    const int id = octant == 0 ? -1 : octant;
    a.scale_id.push_back(id);
    a.proxy_id.push_back(id < 0 ? kSurfaceProxyId : static_cast<std::uint8_t>(id % 3));
    a.scale_rand.push_back(id < 0 ? 0.0f : static_cast<float>(id) / 10.0f);
    CornerUvs uv{};
    int k = 0;
    for (const VertexHandle vh : mesh.fv_range(fh)) {
      const Vec3d& p = mesh.point(vh);
      uv[k++] = Vec2f(static_cast<float>(std::atan2(p[1], p[0]) / (2 * M_PI) + 0.5),
                      static_cast<float>(std::acos(std::clamp(p[2], -1.0, 1.0)) / M_PI));
    }
    a.face_uv.push_back(uv);
    a.has_uv.push_back(id >= 0);
  }
  for (const VertexHandle vh : mesh.vertices())
    a.vertex_height.push_back(static_cast<float>((mesh.point(vh)[2] + 1) / 2));
  return out;
}

//! The faces of `mesh` in the order the primitive of `proxy_id` holds them
//! (-1: every face).
std::vector<FaceHandle> faces_of(const AttributedMesh& m, int proxy_id) {
  std::vector<FaceHandle> faces;
  for (const FaceHandle fh : m.mesh.faces())
    if (proxy_id < 0 || m.attributes.proxy_id[static_cast<std::size_t>(fh.idx())] == proxy_id) faces.push_back(fh);
  return faces;
}

Vec3d face_normal(const TriMesh& mesh, FaceHandle fh) {
  std::array<Vec3d, 3> p;
  int k = 0;
  for (const VertexHandle vh : mesh.fv_range(fh)) p[static_cast<std::size_t>(k++)] = mesh.point(vh);
  return OpenMesh::cross(p[1] - p[0], p[2] - p[0]).normalized();
}

//! Checks a primitive corner by corner against `faces` of `m`: positions,
//! the per-face and per-vertex attributes, UVs (u, 1 - v; (0, 0) without),
//! and unit normals on the outer side of their face.
void expect_matches(const ReadPrimitive& read, const AttributedMesh& m, const std::vector<FaceHandle>& faces) {
  const FaceAttributes& a = m.attributes;
  ASSERT_EQ(read.indices.size(), 3 * faces.size());
  for (const char* name : {"POSITION", "NORMAL", "TEXCOORD_0", "_SCALE_ID", "_PROXY_ID", "_SCALE_RAND", "_HEIGHT"})
    ASSERT_TRUE(read.attributes.count(name)) << name;
  const auto& position = read.attributes.at("POSITION");
  const auto& normal = read.attributes.at("NORMAL");
  const auto& uv = read.attributes.at("TEXCOORD_0");
  for (std::size_t t = 0; t < faces.size(); ++t) {
    const FaceHandle fh = faces[t];
    const std::size_t f = static_cast<std::size_t>(fh.idx());
    const Vec3d n_face = face_normal(m.mesh, fh);
    int k = 0;
    for (const VertexHandle vh : m.mesh.fv_range(fh)) {
      const std::size_t g = read.indices[3 * t + static_cast<std::size_t>(k)];
      const Vec3d& p = m.mesh.point(vh);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(position[3 * g + c], p[c], 1e-6) << "face " << f << " corner " << k;
      const Vec3d n(normal[3 * g], normal[3 * g + 1], normal[3 * g + 2]);
      EXPECT_NEAR(n.norm(), 1.0, 1e-6);
      EXPECT_GT(OpenMesh::dot(n, n_face), 0.5) << "face " << f;  // within the crease angle of its face
      EXPECT_EQ(read.attributes.at("_SCALE_ID")[g], static_cast<float>(a.scale_id[f])) << "face " << f;
      EXPECT_EQ(read.attributes.at("_PROXY_ID")[g], static_cast<float>(a.proxy_id[f]));
      EXPECT_EQ(read.attributes.at("_SCALE_RAND")[g], a.scale_rand[f]);
      EXPECT_EQ(read.attributes.at("_HEIGHT")[g], a.vertex_height[static_cast<std::size_t>(vh.idx())]);
      const Vec2f expected = a.has_uv[f] ? Vec2f(a.face_uv[f][k][0], 1.0f - a.face_uv[f][k][1]) : Vec2f(0, 0);
      EXPECT_EQ(uv[2 * g], expected[0]) << "face " << f << " corner " << k;
      EXPECT_EQ(uv[2 * g + 1], expected[1]) << "face " << f << " corner " << k;
      ++k;
    }
  }
}

// ------------------------------------------------------------ tests

TEST(Gltf, GlbAndGltfHoldTheMeshAndEveryAttributeCornerByCorner) {
  TempDir dir;
  const AttributedMesh m = attributed_sphere();
  for (const std::string name : {"sphere.glb", "sphere.gltf"}) {
    SCOPED_TRACE(name);
    write_mesh(dir / name, m.mesh, m.attributes);
    const tinygltf::Model model = load_gltf(dir / name);
    const std::vector<ReadPrimitive> primitives = read_primitives(model);
    ASSERT_EQ(primitives.size(), 1u);
    EXPECT_EQ(primitives[0].proxy_id, -1);
    expect_matches(primitives[0], m, faces_of(m, -1));
    // The POSITION bounds glTF requires: those of the data.
    const tinygltf::Accessor& accessor =
        model.accessors.at(static_cast<std::size_t>(model.meshes[0].primitives[0].attributes.at("POSITION")));
    ASSERT_EQ(accessor.minValues.size(), 3u);
    ASSERT_EQ(accessor.maxValues.size(), 3u);
    const auto& position = primitives[0].attributes.at("POSITION");
    for (int c = 0; c < 3; ++c) {
      float lo = position[c], hi = position[c];
      for (std::size_t g = 0; g < primitives[0].vertices; ++g)
        lo = std::min(lo, position[3 * g + c]), hi = std::max(hi, position[3 * g + c]);
      EXPECT_EQ(accessor.minValues[c], lo);
      EXPECT_EQ(accessor.maxValues[c], hi);
    }
    // One glTF vertex per (mesh vertex, scale): the octants' welds are split,
    // nothing else is (the icosphere has no crease at 60 degrees), except
    // where the longitude-latitude UVs wrap around.
    EXPECT_GT(primitives[0].vertices, m.mesh.n_vertices());
    EXPECT_LT(primitives[0].vertices, 2 * m.mesh.n_vertices());
  }
  // The .glb container: header magic, version 2 and the file's length.
  const std::string bytes = test::read_bytes(dir / "sphere.glb");
  ASSERT_GE(bytes.size(), 20u);
  std::uint32_t version = 0, length = 0;
  std::memcpy(&version, bytes.data() + 4, 4);
  std::memcpy(&length, bytes.data() + 8, 4);
  EXPECT_EQ(bytes.substr(0, 4), "glTF");
  EXPECT_EQ(version, 2u);
  EXPECT_EQ(length, bytes.size());
}

TEST(Gltf, SplitByProxyGivesOnePrimitivePerProxyIdInIncreasingOrder) {
  TempDir dir;
  const AttributedMesh m = attributed_sphere();
  MeshWriteOptions options;
  options.gltf_split_by_proxy = true;
  for (const std::string name : {"split.glb", "split.gltf"}) {
    SCOPED_TRACE(name);
    write_mesh(dir / name, m.mesh, m.attributes, options);
    const std::vector<ReadPrimitive> primitives = read_primitives(load_gltf(dir / name));
    // Proxy ids 0, 1, 2 (the scales) and 255 (the kept surface), last.
    ASSERT_EQ(primitives.size(), 4u);
    const int expected[] = {0, 1, 2, kSurfaceProxyId};
    std::size_t triangles = 0;
    for (std::size_t p = 0; p < primitives.size(); ++p) {
      SCOPED_TRACE(p);
      EXPECT_EQ(primitives[p].proxy_id, expected[p]);
      expect_matches(primitives[p], m, faces_of(m, expected[p]));
      triangles += primitives[p].indices.size() / 3;
      // Each primitive's vertices are its own: all of them are used.
      std::set<std::uint32_t> used(primitives[p].indices.begin(), primitives[p].indices.end());
      EXPECT_EQ(used.size(), primitives[p].vertices);
    }
    EXPECT_EQ(triangles, m.mesh.n_faces());
  }
}

//! The glTF vertices and normals of the cube written with `crease` degrees.
ReadPrimitive cube_primitive(const TempDir& dir, double crease, const FaceAttributes& attributes = {}) {
  MeshWriteOptions options;
  options.crease_angle_deg = crease;
  const fs::path file = dir / ("cube_" + std::to_string(static_cast<int>(crease)) + ".glb");
  write_mesh(file, make_cube(), attributes, options);
  const std::vector<ReadPrimitive> primitives = read_primitives(load_gltf(file));
  EXPECT_EQ(primitives.size(), 1u);
  return primitives.empty() ? ReadPrimitive{} : primitives[0];
}

TEST(Gltf, CubeNormalsAreSplitAboveTheCreaseAngleOnly) {
  TempDir dir;
  // 90-degree edges, crease 60: every side is flat, 3 vertices a corner.
  const ReadPrimitive sharp = cube_primitive(dir, 60);
  EXPECT_EQ(sharp.vertices, 24u);
  EXPECT_EQ(sharp.indices.size(), 36u);
  const auto& n = sharp.attributes.at("NORMAL");
  for (std::size_t g = 0; g < sharp.vertices; ++g) {
    int axis_aligned = 0;
    for (int c = 0; c < 3; ++c) axis_aligned += std::abs(std::abs(n[3 * g + c]) - 1.0f) < 1e-6f;
    EXPECT_EQ(axis_aligned, 1) << "vertex " << g;
  }
  // Crease 100: one smooth vertex a corner. Angle weights (90 degrees from
  // each side, however the side is cut in two) give the exact diagonal.
  const ReadPrimitive smooth = cube_primitive(dir, 100);
  EXPECT_EQ(smooth.vertices, 8u);
  const auto& p = smooth.attributes.at("POSITION");
  const auto& s = smooth.attributes.at("NORMAL");
  for (std::size_t g = 0; g < smooth.vertices; ++g)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(s[3 * g + c], p[3 * g + c] / std::sqrt(3.0f), 1e-6f) << "vertex " << g;
}

TEST(Gltf, ScaleBoundariesAndDistinctUvsSplitVerticesButUvsKeepNormalsSmooth) {
  TempDir dir;
  const TriMesh cube = make_cube();
  // Each side its own scale: split at every edge even with crease 100.
  FaceAttributes by_side;
  for (const FaceHandle fh : cube.faces()) by_side.scale_id.push_back(fh.idx() / 2);
  const ReadPrimitive sides = cube_primitive(dir, 100, by_side);
  EXPECT_EQ(sides.vertices, 24u);
  // One scale, but each side its own UV square: 24 vertices again, now with
  // the smooth diagonal normal at all three copies of a corner.
  FaceAttributes uvs;
  for (const FaceHandle fh : cube.faces()) {
    CornerUvs uv{};
    int k = 0;
    for (const VertexHandle vh : cube.fv_range(fh)) {
      const Vec3d& q = cube.point(vh);
      uv[k++] = Vec2f(static_cast<float>(fh.idx() / 2) + static_cast<float>(q[0] + q[1] + 2) / 8,
                      static_cast<float>(q[2] + 1) / 4);
    }
    uvs.face_uv.push_back(uv);
    uvs.has_uv.push_back(1);
  }
  const ReadPrimitive textured = cube_primitive(dir, 100, uvs);
  EXPECT_EQ(textured.vertices, 24u);
  const auto& p = textured.attributes.at("POSITION");
  const auto& n = textured.attributes.at("NORMAL");
  for (std::size_t g = 0; g < textured.vertices; ++g)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(n[3 * g + c], p[3 * g + c] / std::sqrt(3.0f), 1e-6f) << "vertex " << g;
}

TEST(Gltf, UvsFollowGltfsTopLeftOrigin) {
  // A face with PLY/OBJ UVs (origin bottom left) reads back as t = 1 - v.
  TempDir dir;
  TriMesh m;
  const VertexHandle a = m.add_vertex({0, 0, 0}), b = m.add_vertex({1, 0, 0}), c = m.add_vertex({0, 1, 0});
  m.add_face(a, b, c);
  FaceAttributes attributes;
  attributes.face_uv.push_back({Vec2f(0, 0), Vec2f(1, 0.25f), Vec2f(0.5f, 1)});
  attributes.has_uv.push_back(1);
  write_mesh(dir / "uv.gltf", m, attributes);
  const std::vector<ReadPrimitive> primitives = read_primitives(load_gltf(dir / "uv.gltf"));
  ASSERT_EQ(primitives.size(), 1u);
  const auto& uv = primitives[0].attributes.at("TEXCOORD_0");
  const std::vector<std::uint32_t>& i = primitives[0].indices;
  ASSERT_EQ(i.size(), 3u);
  EXPECT_EQ(uv[2 * i[0]], 0.0f);
  EXPECT_EQ(uv[2 * i[0] + 1], 1.0f);
  EXPECT_EQ(uv[2 * i[1]], 1.0f);
  EXPECT_EQ(uv[2 * i[1] + 1], 0.75f);
  EXPECT_EQ(uv[2 * i[2]], 0.5f);
  EXPECT_EQ(uv[2 * i[2] + 1], 0.0f);
  // Without face attributes only POSITION and NORMAL are written.
  write_mesh(dir / "plain.glb", m);
  const std::vector<ReadPrimitive> plain = read_primitives(load_gltf(dir / "plain.glb"));
  ASSERT_EQ(plain.size(), 1u);
  EXPECT_EQ(plain[0].attributes.size(), 2u);
  EXPECT_EQ(plain[0].attributes.count("NORMAL"), 1u);
}

TEST(Gltf, SameBytesWhenWrittenTwiceAndForAnyThreadCount) {
  TempDir dir;
  // 81920 faces: the parallel loops split it into many tasks.
  const AttributedMesh m = attributed_sphere(6);
  MeshWriteOptions options;
  options.gltf_split_by_proxy = true;
  for (const std::string ext : {".glb", ".gltf"}) {
    SCOPED_TRACE(ext);
    {
      const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
      write_mesh(dir / ("one" + ext), m.mesh, m.attributes, options);
    }
    write_mesh(dir / ("all" + ext), m.mesh, m.attributes, options);
    write_mesh(dir / ("again" + ext), m.mesh, m.attributes, options);
    const std::string bytes = test::read_bytes(dir / ("all" + ext));
    ASSERT_GT(bytes.size(), 1000u);
    EXPECT_TRUE(bytes == test::read_bytes(dir / ("again" + ext)));
    EXPECT_TRUE(bytes == test::read_bytes(dir / ("one" + ext)));
  }
}

//! Runs `f`, expects CannotWrite whose message contains every one of `parts`.
template <class F>
void expect_cannot_write(F&& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const CannotWrite& e) {
    const std::string message = e.what();
    for (const std::string& part : parts)
      EXPECT_NE(message.find(part), std::string::npos) << "message: " << message << "\nlacks: " << part;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

TEST(Gltf, AnEmptyMeshOrAnUnwritablePathIsCannotWriteNamingTheFile) {
  TempDir dir;
  expect_cannot_write([&] { write_mesh(dir / "empty.glb", TriMesh()); }, {"empty.glb", "no faces"});
  expect_cannot_write([&] { write_mesh(dir / "empty.gltf", TriMesh()); }, {"empty.gltf", "no faces"});
  EXPECT_TRUE(test::files_containing(dir.path(), "empty").empty());  // no temporary left
  expect_cannot_write([&] { write_mesh(dir / "missing" / "out.glb", make_cube()); }, {"out.glb", "No such file"});
}

// ------------------------------------------------------------ the binary

TEST(Gltf, ARunWrittenAsGlbHasTheTrianglesOfTheSameRunAsPly) {
  TempDir dir;
  const fs::path config = dir.write("sphere.yaml",
                                    "mesh: builtin:sphere\n"
                                    "lateral_line:\n"
                                    "  polyline: [[0, -1, 0], [0.7071, -0.7071, 0], [1, 0, 0], [0.7071, 0.7071, 0], "
                                    "[0, 1, 0]]\n"
                                    "scales: {gamma: 0.3}\n");
  const auto ply = test::run_scales({"run", config.string(), "-o", (dir / "out.ply").string(), "--no-progress"}, dir);
  ASSERT_EQ(ply.exit_code, 0) << ply.stderr_text;
  const auto glb = test::run_scales({"run", config.string(), "-o", (dir / "out.glb").string(), "--no-progress",
                                     "--set", "output.gltf_split=proxy"},
                                    dir);
  ASSERT_EQ(glb.exit_code, 0) << glb.stderr_text;
  const MeshData mesh = read_mesh(dir / "out.ply");
  const std::vector<ReadPrimitive> primitives = read_primitives(load_gltf(dir / "out.glb"));
  std::size_t triangles = 0;
  for (const ReadPrimitive& p : primitives) triangles += p.indices.size() / 3;
  EXPECT_EQ(triangles, mesh.mesh.n_faces());
  // output.gltf_split reaches the writer: one primitive per proxy id of the run.
  std::set<int> proxy_ids;
  for (const double id : mesh.face_properties.at(kProxyIdProperty)) proxy_ids.insert(static_cast<int>(id));
  ASSERT_EQ(primitives.size(), proxy_ids.size());
  std::size_t p = 0;
  for (const int id : proxy_ids) {
    SCOPED_TRACE(id);
    EXPECT_EQ(primitives[p].proxy_id, id);
    // The kept surface's primitive (255, last) holds scale id -1 only, the others none.
    for (const float scale : primitives[p].attributes.at("_SCALE_ID"))
      EXPECT_EQ(scale < 0, id == kSurfaceProxyId);
    ++p;
  }
}

}  // namespace
}  // namespace scales
