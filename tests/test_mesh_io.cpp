// Mesh readers and writers: round trips with face attributes, PLY ASCII and
// binary with colours and extra properties, OBJ groups after triangulation,
// STL and OFF, and one test per defect that must be an error naming the file
// and the element. Small meshes are written from the test into a TempDir.

#include "engine/core/errors.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/mesh_builder.h"
#include "engine/mesh/polygon_soup.h"
#include "tests/helpers.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace scales {
namespace {

using test::read_bytes;
using test::TempDir;
namespace fs = std::filesystem;

//! Runs `f`, expects an error of type E whose message contains every one of `parts`.
template <class E, class F>
void expect_error(F&& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const E& e) {
    const std::string message = e.what();
    for (const std::string& part : parts)
      EXPECT_NE(message.find(part), std::string::npos) << "message: " << message << "\nlacks: " << part;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

//! A closed octahedron with awkward coordinates (not short decimals).
TriMesh make_octahedron() {
  TriMesh m;
  const double a = 1.0 / 3.0, b = std::sqrt(2.0), c = 1e-300;
  const VertexHandle v[6] = {m.add_vertex({a, c, 0}),  m.add_vertex({-a, 0, -c}), m.add_vertex({0, b, 0.1}),
                             m.add_vertex({0, -b, 0}), m.add_vertex({0, 0, 7e22}), m.add_vertex({c, 0, -M_PI})};
  const int f[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (const auto& t : f) EXPECT_TRUE(m.add_face(v[t[0]], v[t[1]], v[t[2]]).is_valid());
  return m;
}

std::vector<int> face_cycle(const TriMesh& m, FaceHandle fh) {
  std::vector<int> v;
  for (const VertexHandle vh : m.fv_range(fh)) v.push_back(vh.idx());
  std::rotate(v.begin(), std::min_element(v.begin(), v.end()), v.end());
  return v;
}

void expect_same_mesh(const TriMesh& a, const TriMesh& b) {
  ASSERT_EQ(a.n_vertices(), b.n_vertices());
  ASSERT_EQ(a.n_faces(), b.n_faces());
  for (std::size_t i = 0; i < a.n_vertices(); ++i) {
    const Vec3d& p = a.point(VertexHandle(static_cast<int>(i)));
    const Vec3d& q = b.point(VertexHandle(static_cast<int>(i)));
    for (int k = 0; k < 3; ++k) EXPECT_EQ(p[k], q[k]) << "vertex " << i;  // exact, not near
  }
  for (std::size_t f = 0; f < a.n_faces(); ++f)
    EXPECT_EQ(face_cycle(a, FaceHandle(static_cast<int>(f))), face_cycle(b, FaceHandle(static_cast<int>(f))));
}

//! Little/big-endian byte builder for binary test files.
struct Bytes {
  std::string data;
  bool big = false;
  template <class T>
  Bytes& put(T value) {
    char b[sizeof(T)];
    std::memcpy(b, &value, sizeof(T));
    if (big != (std::endian::native == std::endian::big)) std::reverse(b, b + sizeof(T));
    data.append(b, sizeof(T));
    return *this;
  }
  Bytes& text(const std::string& s) {
    data += s;
    return *this;
  }
};

// ---------------------------------------------------------------------------
// Round trips

TEST(MeshIo, PlyRoundTripKeepsPositionsExactlyAndFaceAttributes) {
  TempDir dir;
  const TriMesh mesh = make_octahedron();
  FaceAttributes attributes;
  attributes.scale_id = {-1, 0, 7, 7, 123456, -1, 2, 3};
  attributes.proxy_id = {0, 1, 2, 255, 4, 5, 6, 7};
  const auto file = dir / "out.ply";
  write_mesh(file, mesh, attributes);

  const MeshData back = read_mesh(file);
  expect_same_mesh(mesh, back.mesh);
  ASSERT_EQ(back.face_properties.count("scale_id"), 1u);
  ASSERT_EQ(back.face_properties.count("proxy_id"), 1u);
  for (std::size_t f = 0; f < 8; ++f) {
    EXPECT_EQ(back.face_properties.at("scale_id")[f], attributes.scale_id[f]);
    EXPECT_EQ(back.face_properties.at("proxy_id")[f], attributes.proxy_id[f]);
  }
  // The header says what the issue promises.
  const std::string bytes = read_bytes(file);
  const std::string header = bytes.substr(0, bytes.find("end_header"));
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("property list uchar int vertex_indices"), std::string::npos);
  EXPECT_NE(header.find("property int scale_id"), std::string::npos);
  EXPECT_NE(header.find("property uchar proxy_id"), std::string::npos);
  // 6 vertices * 3 doubles + 8 faces * (1 + 3*4 + 4 + 1) bytes of data.
  EXPECT_EQ(bytes.size() - (bytes.find("end_header\n") + 11), 6u * 24 + 8u * 18);
}

//! The octahedron as flat arrays, vertex i and face f as in the mesh.
MeshArrays arrays_of(const TriMesh& mesh) {
  MeshArrays a;
  for (const VertexHandle v : mesh.vertices()) a.points.push_back(mesh.point(v));
  for (const FaceHandle f : mesh.faces()) {
    std::array<int, 3> t;
    int k = 0;
    for (const VertexHandle v : mesh.fv_range(f)) t[k++] = v.idx();
    a.triangles.push_back(t);
  }
  return a;
}

TEST(MeshIo, FlatArraysAreWrittenAsTheirMeshByteForByte) {
  TempDir dir;
  const TriMesh mesh = make_octahedron();
  FaceAttributes attributes;
  attributes.scale_id = {-1, 0, 7, 7, 123456, -1, 2, 3};
  attributes.proxy_id = {0, 1, 2, 255, 4, 5, 6, 7};
  attributes.scale_rand = {0, 0.5f, 0.25f, 0.25f, 1e-7f, 0, 0.75f, 0.125f};
  attributes.vertex_height = {0, 0.5f, 1, 0.25f, 0, 0.125f};
  attributes.face_uv.assign(8, CornerUvs{Vec2f(0.1f, 0.2f), Vec2f(0.3f, 0.4f), Vec2f(0.5f, 0.6f)});
  attributes.has_uv = {1, 0, 1, 1, 0, 0, 1, 0};
  for (const bool single : {false, true}) {
    MeshWriteOptions options;
    options.single_precision = single;
    for (const char* extension : {".ply", ".obj", ".off"}) {
      write_mesh(dir / (std::string("mesh") + extension), mesh, attributes, options);
      write_mesh(dir / (std::string("arrays") + extension), arrays_of(mesh), attributes, options);
      EXPECT_EQ(read_bytes(dir / (std::string("mesh") + extension)), read_bytes(dir / (std::string("arrays") + extension)))
          << extension << (single ? " float" : " double");
    }
  }
  MeshArrays bad = arrays_of(mesh);
  bad.triangles[3][1] = 6;
  expect_error<CannotWrite>([&] { write_mesh(dir / "bad.ply", bad); }, {"bad.ply", "vertex 6 of 6"});
  EXPECT_FALSE(fs::exists(dir / "bad.ply"));
}

TEST(MeshIo, SinglePrecisionPlyHasFloatCoordinatesThatReadBackAsFloats) {
  TempDir dir;
  const TriMesh mesh = make_octahedron();
  MeshWriteOptions options;
  options.single_precision = true;
  const auto file = dir / "float.ply";
  write_mesh(file, arrays_of(mesh), {}, options);
  const std::string bytes = read_bytes(file);
  const std::string header = bytes.substr(0, bytes.find("end_header"));
  EXPECT_NE(header.find("property float x\nproperty float y\nproperty float z\n"), std::string::npos) << header;
  EXPECT_EQ(header.find("double"), std::string::npos);
  // 6 vertices * 3 floats + 8 faces * (1 + 3*4) bytes of data.
  EXPECT_EQ(bytes.size() - (bytes.find("end_header\n") + 11), 6u * 12 + 8u * 13);
  const MeshData back = read_mesh(file);
  ASSERT_EQ(back.mesh.n_vertices(), 6u);
  for (const VertexHandle v : mesh.vertices())
    for (int k = 0; k < 3; ++k)  // each coordinate is the float nearest the double
      EXPECT_EQ(back.mesh.point(v)[k], static_cast<double>(static_cast<float>(mesh.point(v)[k]))) << v.idx();
  for (const FaceHandle f : mesh.faces()) EXPECT_EQ(face_cycle(back.mesh, f), face_cycle(mesh, f));
}

TEST(MeshIo, LargePlyIsWrittenInChunksWithEveryRecordInPlace) {
  // A grid of 760 x 760 vertices: 577,600 vertices and 1,150,722 faces, so
  // both elements span several of the writer's chunks (2^19 records each).
  const int n = 760;
  std::vector<Vec3d> points;
  std::vector<std::array<int, 3>> triangles;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) points.emplace_back(i / 3.0, j * M_PI, std::sqrt(1.0 + i * j));
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int v = j * n + i;
      triangles.push_back({v, v + 1, v + n + 1});
      triangles.push_back({v, v + n + 1, v + n});
    }
  TriMesh mesh;
  ASSERT_TRUE(build_trimesh(points, triangles, mesh));
  const std::size_t nf = triangles.size();
  FaceAttributes attributes;
  for (std::size_t f = 0; f < nf; ++f) {
    attributes.scale_id.push_back(static_cast<int>(f % 7919) - 1);
    attributes.proxy_id.push_back(static_cast<std::uint8_t>(f % 251));
    attributes.has_uv.push_back(f % 3 != 0);
    const float u = static_cast<float>(f) / static_cast<float>(nf);
    attributes.face_uv.push_back({Vec2f(u, 0.25f), Vec2f(0.5f, u), Vec2f(u, u)});
  }
  TempDir dir;
  const auto file = dir / "grid.ply";
  write_mesh(file, mesh, attributes);

  // Read the records back independently of the readers: every vertex and
  // face in order, at its place, with its attributes.
  const std::string bytes = read_bytes(file);
  std::size_t at = bytes.find("end_header\n");
  ASSERT_NE(at, std::string::npos);
  at += 11;
  auto take = [&](auto value) {
    EXPECT_LE(at + sizeof(value), bytes.size());
    std::memcpy(&value, bytes.data() + at, sizeof(value));
    at += sizeof(value);
    return value;
  };
  int mismatches = 0;
  for (const Vec3d& p : points)
    for (int k = 0; k < 3; ++k) mismatches += take(double()) != p[k];
  for (std::size_t f = 0; f < nf && at < bytes.size(); ++f) {
    mismatches += take(std::uint8_t()) != 3;
    for (int k = 0; k < 3; ++k) mismatches += take(std::int32_t()) != triangles[f][k];
    mismatches += take(std::int32_t()) != attributes.scale_id[f];
    mismatches += take(std::uint8_t()) != attributes.proxy_id[f];
    const int m = take(std::uint8_t());
    mismatches += m != (attributes.has_uv[f] ? 6 : 0);
    for (int k = 0; k < m; ++k) mismatches += take(float()) != attributes.face_uv[f][k / 2][k % 2];
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_EQ(at, bytes.size());

  // The same bytes at one thread, and through the readers the same mesh.
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    write_mesh(dir / "grid1.ply", mesh, attributes);
  }
  EXPECT_TRUE(read_bytes(dir / "grid1.ply") == bytes);
  const MeshData back = read_mesh(file);
  EXPECT_EQ(back.mesh.n_vertices(), points.size());
  EXPECT_EQ(back.mesh.n_faces(), nf);
  EXPECT_EQ(back.face_properties.at("scale_id")[nf - 1], attributes.scale_id[nf - 1]);
}

TEST(MeshIo, PlyWithoutAttributesHasNoFaceProperties) {
  TempDir dir;
  const auto file = dir / "plain.ply";
  write_mesh(file, make_octahedron());
  const MeshData back = read_mesh(file);
  expect_same_mesh(make_octahedron(), back.mesh);
  EXPECT_TRUE(back.face_properties.empty());
  EXPECT_EQ(read_bytes(file).find("scale_id"), std::string::npos);
}

TEST(MeshIo, ObjRoundTripIsExactAndGroupsEachScale) {
  TempDir dir;
  const TriMesh mesh = make_octahedron();
  FaceAttributes attributes;
  attributes.scale_id = {3, 3, -1, -1, 5, 3, 5, 5};
  const auto file = dir / "out.obj";
  write_mesh(file, mesh, attributes);
  const MeshData back = read_mesh(file);
  expect_same_mesh(mesh, back.mesh);
  EXPECT_EQ(back.face_groups.size(), 3u);
  EXPECT_EQ(back.face_groups.at("scale_3"), (std::vector<int>{0, 1, 5}));
  EXPECT_EQ(back.face_groups.at("scale_5"), (std::vector<int>{4, 6, 7}));
  EXPECT_EQ(back.face_groups.at("surface"), (std::vector<int>{2, 3}));
}

TEST(MeshIo, OffRoundTripIsExact) {
  TempDir dir;
  const auto file = dir / "out.off";
  write_mesh(file, make_octahedron());
  expect_same_mesh(make_octahedron(), read_mesh(file).mesh);
  EXPECT_EQ(read_bytes(file).substr(0, 10), "OFF\n6 8 0\n");
}

TEST(MeshIo, WritingIsDeterministicAndStableThroughARoundTrip) {
  TempDir dir;
  FaceAttributes attributes;
  attributes.scale_id = {0, 1, 2, 3, 4, 5, 6, 7};
  attributes.proxy_id = {1, 1, 1, 1, 0, 0, 0, 0};
  for (const std::string ext : {".ply", ".obj", ".off"}) {
    write_mesh(dir / ("a" + ext), make_octahedron(), attributes);
    write_mesh(dir / ("b" + ext), make_octahedron(), attributes);
    EXPECT_EQ(read_bytes(dir / ("a" + ext)), read_bytes(dir / ("b" + ext))) << ext;
    write_mesh(dir / ("c" + ext), read_mesh(dir / ("a" + ext)).mesh, attributes);
    EXPECT_EQ(read_bytes(dir / ("a" + ext)), read_bytes(dir / ("c" + ext))) << ext;
  }
}

TEST(MeshIo, RealMeshRoundTripsThroughEveryFormat) {
  TempDir dir;
  const MeshData fish = read_mesh(test::source_path("configs/meshes/fish.obj"));
  ASSERT_EQ(fish.mesh.n_vertices(), 5952u);
  ASSERT_EQ(fish.mesh.n_faces(), 11900u);
  for (const std::string ext : {".ply", ".obj", ".off"}) {
    write_mesh(dir / ("fish" + ext), fish.mesh);
    expect_same_mesh(fish.mesh, read_mesh(dir / ("fish" + ext)).mesh);
  }
}

// ---------------------------------------------------------------------------
// PLY attributes

const char* const kPlyHeaderTail =
    "element face 2\n"
    "property list uchar int vertex_indices\n"
    "property float quality\n"
    "end_header\n";

TEST(MeshIo, AsciiPlyReadsColoursAndExtraProperties) {
  TempDir dir;
  const auto file = dir.write("colour.ply",
                              "ply\nformat ascii 1.0\ncomment a quad and a triangle\n"
                              "element vertex 6\n"
                              "property float x\nproperty float y\nproperty float z\n"
                              "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                              "property float mask\nproperty int label\n" +
                                  std::string(kPlyHeaderTail) +
                                  "0 0 0 255 0 0 0.5 10\n"
                                  "1 0 0 0 255 0 1.5 11\n"
                                  "1 1 0 0 0 255 2.5 12\n"
                                  "0 1 0 1 2 3 3.5 13\n"
                                  "9 9 9 4 5 6 4.5 14\n"  // unreferenced: dropped
                                  "0 2 0 7 8 9 5.5 15\n"
                                  "4 0 1 2 3 0.25\n"
                                  "3 3 2 5 0.75\n");
  const MeshData data = read_mesh(file);
  EXPECT_EQ(data.mesh.n_vertices(), 5u);
  EXPECT_EQ(data.mesh.n_faces(), 3u);  // the quad makes two triangles
  ASSERT_EQ(data.vertex_colors.size(), 5u);
  EXPECT_EQ(data.vertex_colors[0], (std::array<std::uint8_t, 3>{255, 0, 0}));
  EXPECT_EQ(data.vertex_colors[3], (std::array<std::uint8_t, 3>{1, 2, 3}));
  EXPECT_EQ(data.vertex_colors[4], (std::array<std::uint8_t, 3>{7, 8, 9}));
  EXPECT_EQ(data.vertex_properties.at("mask"), (std::vector<double>{0.5, 1.5, 2.5, 3.5, 5.5}));
  EXPECT_EQ(data.vertex_properties.at("label"), (std::vector<double>{10, 11, 12, 13, 15}));
  EXPECT_EQ(data.vertex_properties.count("red"), 0u);
  EXPECT_EQ(data.face_properties.at("quality"), (std::vector<double>{0.25, 0.25, 0.75}));
  EXPECT_EQ(data.mesh.point(VertexHandle(4)), Vec3d(0, 2, 0));
}

std::string binary_ply(bool big) {
  Bytes b;
  b.big = big;
  b.text(std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
         " 1.0\n"
         "element vertex 5\n"
         "property double x\nproperty double y\nproperty double z\n"
         "property float red\nproperty float green\nproperty float blue\n"
         "property float mask\n"
         "property list uchar float normals_unused\n"
         "element edge 1\nproperty int vertex1\nproperty int vertex2\n"
         "element face 2\n"
         "property list int uint vertex_index\n"
         "property float quality\n"
         "end_header\n");
  const double xyz[5][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.1, 0.2, 1.0 / 3.0}};
  const float rgb[5][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.5f, 0.5f, 0.5f}, {0.2f, 0.4f, 0.6f}};
  for (int i = 0; i < 5; ++i) {
    for (int k = 0; k < 3; ++k) b.put<double>(xyz[i][k]);
    for (int k = 0; k < 3; ++k) b.put<float>(rgb[i][k]);
    b.put<float>(0.25f * static_cast<float>(i));
    b.put<std::uint8_t>(2).put<float>(1).put<float>(2);  // a list of another name: skipped
  }
  b.put<std::int32_t>(0).put<std::int32_t>(1);  // the edge element: skipped
  b.put<std::int32_t>(4).put<std::uint32_t>(0).put<std::uint32_t>(1).put<std::uint32_t>(2).put<std::uint32_t>(3);
  b.put<float>(1.5f);
  b.put<std::int32_t>(3).put<std::uint32_t>(3).put<std::uint32_t>(2).put<std::uint32_t>(4);
  b.put<float>(2.5f);
  return b.data;
}

TEST(MeshIo, BinaryPlyBothEndiannessesReadColoursAndProperties) {
  TempDir dir;
  for (const bool big : {false, true}) {
    SCOPED_TRACE(big ? "big endian" : "little endian");
    const auto file = dir.write(big ? "be.ply" : "le.ply", binary_ply(big));
    const MeshData data = read_mesh(file);
    ASSERT_EQ(data.mesh.n_vertices(), 5u);
    ASSERT_EQ(data.mesh.n_faces(), 3u);
    EXPECT_EQ(data.mesh.point(VertexHandle(4)), Vec3d(0.1, 0.2, 1.0 / 3.0));
    ASSERT_EQ(data.vertex_colors.size(), 5u);
    EXPECT_EQ(data.vertex_colors[0], (std::array<std::uint8_t, 3>{255, 0, 0}));
    EXPECT_EQ(data.vertex_colors[3], (std::array<std::uint8_t, 3>{128, 128, 128}));
    EXPECT_EQ(data.vertex_colors[4], (std::array<std::uint8_t, 3>{51, 102, 153}));
    EXPECT_EQ(data.vertex_properties.at("mask"), (std::vector<double>{0, 0.25, 0.5, 0.75, 1.0}));
    EXPECT_EQ(data.vertex_properties.count("normals_unused"), 0u);
    EXPECT_EQ(data.face_properties.at("quality"), (std::vector<double>{1.5, 1.5, 2.5}));
  }
}

TEST(MeshIo, TruncatedBinaryPlyIsAnErrorNamingTheElement) {
  TempDir dir;
  const std::string full = binary_ply(false);
  const std::size_t data_start = full.find("end_header\n") + 11;
  // Cut inside the vertices, and inside the faces.
  const auto in_vertices = dir.write("cut_vertices.ply", full.substr(0, data_start + 100));
  expect_error<InvalidInput>([&] { read_mesh(in_vertices); }, {"cut_vertices.ply", "element 'vertex' 2", "ends early"});
  const auto in_faces = dir.write("cut_faces.ply", full.substr(0, full.size() - 6));
  expect_error<InvalidInput>([&] { read_mesh(in_faces); }, {"cut_faces.ply", "element 'face' 1", "ends early"});
}

// ---------------------------------------------------------------------------
// OBJ groups, polygons, unreferenced vertices, degenerate faces

TEST(MeshIo, ObjGroupsMapToTheTrianglesOfTheirPolygons) {
  TempDir dir;
  const auto file = dir.write("groups.obj",
                              "# a strip: a quad, a triangle, a pentagon\n"
                              "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\nv 3 1 0\nv 3 2 0\n"
                              "vt 0 0\nvn 0 0 1\n"
                              "g left\n"
                              "f 1/1/1 2/1/1 6/1/1 5/1/1\n"
                              "g middle shared\n"
                              "f 2//1 3//1 7//1\n"
                              "f 2 7 6\n"
                              "o right_object\n"
                              "g shared\n"
                              "f -7 -6 -2 -1 -3\n");  // 3 4 8 9 7
  const MeshData data = read_mesh(file);
  EXPECT_EQ(data.mesh.n_faces(), 2u + 1 + 1 + 3);
  EXPECT_EQ(data.face_groups.at("left"), (std::vector<int>{0, 1}));
  EXPECT_EQ(data.face_groups.at("middle"), (std::vector<int>{2, 3}));
  EXPECT_EQ(data.face_groups.at("shared"), (std::vector<int>{2, 3, 4, 5, 6}));
  EXPECT_EQ(data.face_groups.at("right_object"), (std::vector<int>{4, 5, 6}));
  EXPECT_EQ(data.removed_degenerate_faces, 0);
}

TEST(MeshIo, PolygonsAreTriangulatedIntoNMinusTwoTrianglesCoveringThem) {
  // An L-shaped (non-convex) hexagon in a tilted plane, clockwise seen from +z.
  const std::vector<Vec2d> outline = {{0, 0}, {0, 2}, {1, 2}, {1, 1}, {2, 1}, {2, 0}};
  std::vector<Vec3d> corners;
  for (const Vec2d& p : outline) corners.emplace_back(p[0], p[1], 0.5 * p[0] + 0.25 * p[1]);
  const auto triangles = detail::triangulate_polygon(corners);
  ASSERT_EQ(triangles.size(), 4u);
  double area = 0;
  for (const auto& t : triangles) {
    const Vec2d a = outline[t[0]], b = outline[t[1]], c = outline[t[2]];
    const double signed_area = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
    EXPECT_LT(signed_area, 0) << "a triangle flipped or flat";  // same orientation as the polygon
    area += signed_area;
  }
  EXPECT_DOUBLE_EQ(area, -3.0);
  // A convex polygon becomes the fan around its first corner.
  const std::vector<Vec3d> hexagon = {{2, 0, 0}, {1, 1, 0}, {-1, 1, 0}, {-2, 0, 0}, {-1, -1, 0}, {1, -1, 0}};
  EXPECT_EQ(detail::triangulate_polygon(hexagon),
            (std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}}));
}

TEST(MeshIo, UnreferencedVerticesAreDroppedKeepingFileOrder) {
  TempDir dir;
  const auto file = dir.write("spare.obj", "v 9 9 9\nv 0 0 0\nv 8 8 8\nv 1 0 0\nv 0 1 0\nv 7 7 7\nf 2 4 5\n");
  const MeshData data = read_mesh(file);
  ASSERT_EQ(data.mesh.n_vertices(), 3u);
  EXPECT_EQ(data.mesh.point(VertexHandle(0)), Vec3d(0, 0, 0));
  EXPECT_EQ(data.mesh.point(VertexHandle(1)), Vec3d(1, 0, 0));
  EXPECT_EQ(data.mesh.point(VertexHandle(2)), Vec3d(0, 1, 0));
}

TEST(MeshIo, ObjVertexColoursAreRead) {
  TempDir dir;
  const auto file = dir.write("rgb.obj", "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 0.5\nf 1 2 3\n");
  const MeshData data = read_mesh(file);
  ASSERT_EQ(data.vertex_colors.size(), 3u);
  EXPECT_EQ(data.vertex_colors[0], (std::array<std::uint8_t, 3>{255, 0, 0}));
  EXPECT_EQ(data.vertex_colors[2], (std::array<std::uint8_t, 3>{0, 0, 128}));
}

TEST(MeshIo, DegenerateFacesAreRemovedAndCounted) {
  TempDir dir;
  const auto file = dir.write("degenerate.obj",
                              "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 1 1 0\n"
                              "f 1 2 3\n"
                              "f 1 2 4\n"     // collinear: zero area
                              "f 2 2 5\n"     // two distinct corners
                              "f 2 5 2 5\n"   // still only two
                              "f 3 2 5 5\n"   // a repeated corner: a triangle
                              "f 1 1 1\n");   // one corner
  const MeshData data = read_mesh(file);
  EXPECT_EQ(data.mesh.n_faces(), 2u);
  EXPECT_EQ(data.removed_degenerate_faces, 1 + 1 + 2 + 1);  // "f 2 5 2 5" makes two flat triangles
  EXPECT_EQ(data.mesh.n_vertices(), 4u);                    // vertex 4 was used by a flat face only
}

TEST(MeshIo, NeedlesAndSliversWithAreaAreKept) {
  TempDir dir;
  // A needle (one tiny angle, two right angles) and a thin sliver: not zero area.
  const auto file = dir.write("needle.obj", "v 0 0 0\nv 1e-9 0 0\nv 0 1e6 0\nv 0.5 -1e-6 0\n"
                                            "f 1 2 3\nf 2 1 4\n");
  const MeshData data = read_mesh(file);
  EXPECT_EQ(data.removed_degenerate_faces, 0);
  EXPECT_EQ(data.mesh.n_faces(), 2u);
}

TEST(MeshIo, OnlyDegenerateFacesIsAnError) {
  TempDir dir;
  const auto file = dir.write("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
  expect_error<InvalidInput>([&] { read_mesh(file); }, {"flat.obj", "degenerate"});
}

// ---------------------------------------------------------------------------
// OFF and STL

TEST(MeshIo, OffWithColoursCommentsAndPolygons) {
  TempDir dir;
  const auto file = dir.write("quad.off",
                              "COFF # a quad and a triangle\n"
                              "# counts\n"
                              "5 2 0\n"
                              "0 0 0 255 0 0 255\n"
                              "1 0 0 0 255 0 255\n"
                              "1 1 0 0 0 255 255\n"
                              "0 1 0 10 20 30 255\n"
                              "0 2 0 40 50 60 255\n"
                              "4 0 1 2 3\n"
                              "3 3 2 4 1.0 0.0 0.0\n");  // with a face colour
  const MeshData data = read_mesh(file);
  EXPECT_EQ(data.mesh.n_vertices(), 5u);
  EXPECT_EQ(data.mesh.n_faces(), 3u);
  ASSERT_EQ(data.vertex_colors.size(), 5u);
  EXPECT_EQ(data.vertex_colors[3], (std::array<std::uint8_t, 3>{10, 20, 30}));
}

const char* const kTetrahedronStl =
    "solid tet\n"
    "facet normal 0 0 -1\n outer loop\n  vertex -0 0 0\n  vertex 0 1 0\n  vertex 1 0 0\n endloop\nendfacet\n"
    "facet normal 0 -1 0\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 0 0 1\n endloop\nendfacet\n"
    "facet normal -1 0 0\n outer loop\n  vertex 0 0 0\n  vertex 0 0 1\n  vertex 0 1 0\n endloop\nendfacet\n"
    "facet normal 1 1 1\n outer loop\n  vertex 1 0 0\n  vertex 0 1 0\n  vertex 0 0 1\n endloop\nendfacet\n"
    "endsolid tet\n";

TEST(MeshIo, AsciiStlMergesCornersByPosition) {
  TempDir dir;
  const MeshData data = read_mesh(dir.write("tet.stl", kTetrahedronStl));  // -0 and 0 are one corner
  EXPECT_EQ(data.mesh.n_vertices(), 4u);
  EXPECT_EQ(data.mesh.n_faces(), 4u);
  for (const EdgeHandle eh : data.mesh.edges()) EXPECT_FALSE(data.mesh.is_boundary(eh));
}

std::string binary_stl(const std::vector<std::array<float, 9>>& facets, std::size_t announced) {
  Bytes b;
  b.text("solid this binary header starts with solid on purpose");
  b.data.resize(80, ' ');
  b.put<std::uint32_t>(static_cast<std::uint32_t>(announced));
  for (const auto& f : facets) {
    for (int k = 0; k < 3; ++k) b.put<float>(0);
    for (const float x : f) b.put<float>(x);
    b.put<std::uint16_t>(0);
  }
  return b.data;
}

const std::vector<std::array<float, 9>> kTetrahedron = {{0, 0, 0, 0, 1, 0, 1, 0, 0},
                                                        {0, 0, 0, 1, 0, 0, 0, 0, 1},
                                                        {0, 0, 0, 0, 0, 1, 0, 1, 0},
                                                        {1, 0, 0, 0, 1, 0, 0, 0, 1}};

TEST(MeshIo, BinaryStlIsReadEvenWhenItsHeaderSaysSolid) {
  TempDir dir;
  const MeshData data = read_mesh(dir.write("tet_binary.STL", binary_stl(kTetrahedron, 4)));
  EXPECT_EQ(data.mesh.n_vertices(), 4u);
  EXPECT_EQ(data.mesh.n_faces(), 4u);
}

TEST(MeshIo, TruncatedBinaryStlIsAnError) {
  TempDir dir;
  std::string bytes = binary_stl(kTetrahedron, 4);
  bytes[0] = 'x';  // not "solid": must be binary
  const auto file = dir.write("cut.stl", bytes.substr(0, bytes.size() - 20));
  expect_error<InvalidInput>([&] { read_mesh(file); }, {"cut.stl", "announces 4 triangles", "truncated"});
}

// ---------------------------------------------------------------------------
// Bad meshes: the error names the file and the element

TEST(MeshIo, MissingFileIsMissingFileWithExitCode66) {
  TempDir dir;
  const auto file = dir / "nowhere.obj";
  expect_error<MissingFile>([&] { read_mesh(file); }, {"nowhere.obj", "cannot open"});
  try {
    read_mesh(file);
  } catch (const Error& e) {
    EXPECT_EQ(e.exit_code(), 66);
  }
  expect_error<MissingFile>([&] { read_mesh(dir.path()); }, {dir.path().string(), "folder"});
}

TEST(MeshIo, UnknownExtensionIsInvalidInput) {
  TempDir dir;
  const auto file = dir.write("mesh.xyz", "v 0 0 0\n");
  expect_error<InvalidInput>([&] { read_mesh(file); }, {"mesh.xyz", "unknown mesh format '.xyz'", ".ply"});
  const auto bare = dir.write("mesh", "v 0 0 0\n");
  expect_error<InvalidInput>([&] { read_mesh(bare); }, {"mesh", "no extension"});
}

TEST(MeshIo, EmptyAndBlankFilesAreInvalidInput) {
  TempDir dir;
  for (const std::string name : {"empty.obj", "empty.ply", "empty.off", "empty.stl"}) {
    const auto file = dir.write(name, "");
    expect_error<InvalidInput>([&] { read_mesh(file); }, {name, "empty"});
    const auto blank = dir.write("blank_" + name, "  \n\t\r\n ");
    expect_error<InvalidInput>([&] { read_mesh(blank); }, {"blank_" + name, "empty"});
  }
}

TEST(MeshIo, NonFiniteCoordinateNamesTheVertexAndLine) {
  TempDir dir;
  const auto obj = dir.write("nan.obj", "v 0 0 0\n# comment\nv 1 nan 0\nv 0 1 inf\nf 1 2 3\n");
  expect_error<InvalidInput>([&] { read_mesh(obj); },
                             {"nan.obj", "2 vertices have a non-finite coordinate", "vertex 2 (line 3)",
                              "vertex 3 (line 4)", "(1, nan, 0)"});
  try {
    read_mesh(obj);
  } catch (const Error& e) {
    EXPECT_EQ(e.exit_code(), 65);
  }
  Bytes b;
  b.text("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
         "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n");
  b.put<float>(0).put<float>(0).put<float>(0);
  b.put<float>(1).put<float>(0).put<float>(0);
  b.put<float>(0).put<float>(std::numeric_limits<float>::infinity()).put<float>(0);
  b.put<std::uint8_t>(3).put<std::int32_t>(0).put<std::int32_t>(1).put<std::int32_t>(2);
  const auto ply = dir.write("inf.ply", b.data);
  expect_error<InvalidInput>([&] { read_mesh(ply); }, {"inf.ply", "1 vertex has", "vertex 2 at (0, inf, 0)"});
  std::string stl = kTetrahedronStl;
  stl.replace(stl.find("vertex 0 0 1"), 12, "vertex 0 0 NaN");
  const auto ascii_stl = dir.write("nan.stl", stl);
  expect_error<InvalidInput>([&] { read_mesh(ascii_stl); }, {"nan.stl", "line 13", "facet 2, corner 3"});
}

TEST(MeshIo, NoFacesIsInvalidInput) {
  TempDir dir;
  const auto obj = dir.write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  expect_error<InvalidInput>([&] { read_mesh(obj); }, {"points.obj", "no faces"});
  const auto off = dir.write("points.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n");
  expect_error<InvalidInput>([&] { read_mesh(off); }, {"points.off", "no faces", "3 vertices"});
  const auto ply = dir.write("points.ply",
                             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                             "property float z\nend_header\n0 0 0\n");
  expect_error<InvalidInput>([&] { read_mesh(ply); }, {"points.ply", "no faces"});
  const auto garbage = dir.write("garbage.obj", "hello world\nthis is not a mesh\n");
  expect_error<InvalidInput>([&] { read_mesh(garbage); }, {"garbage.obj", "no faces", "first: line 1"});
}

TEST(MeshIo, IndexOutOfRangeNamesTheFaceAndTheIndex) {
  TempDir dir;
  const auto obj = dir.write("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 9\n");
  expect_error<InvalidInput>([&] { read_mesh(obj); },
                             {"range.obj", "face 2 (line 6) refers to vertex 9", "4 vertices, numbered 1 to 4"});
  const auto relative = dir.write("relative.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\n");
  expect_error<InvalidInput>([&] { read_mesh(relative); }, {"relative.obj", "line 3", "-3", "before the first"});
  const auto zero = dir.write("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
  expect_error<InvalidInput>([&] { read_mesh(zero); }, {"zero.obj", "line 4", "index 0"});
  const auto off = dir.write("range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n");
  expect_error<InvalidInput>([&] { read_mesh(off); }, {"range.off", "face 0 (line 6) refers to vertex -1",
                                                       "numbered 0 to 2"});
  const auto ply = dir.write("range.ply",
                             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                             "property float z\nelement face 1\nproperty list uchar uint vertex_indices\n"
                             "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 4294967295\n");
  expect_error<InvalidInput>([&] { read_mesh(ply); }, {"range.ply", "face 0 (line 13) refers to vertex 4294967295"});
}

TEST(MeshIo, EdgeSharedByThreeFacesIsNonManifold) {
  TempDir dir;
  const auto file = dir.write("fin.obj",
                              "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\n"
                              "f 1 2 3\nf 2 1 4\nf 1 2 5\n");
  expect_error<InvalidInput>([&] { read_mesh(file); },
                             {"fin.obj", "1 non-manifold edge", "vertex 1 (line 1) at (0, 0, 0)",
                              "vertex 2 (line 2) at (1, 0, 0)", "shared by 3 faces",
                              "face 1 (line 6), face 2 (line 7), face 3 (line 8)"});
}

TEST(MeshIo, InconsistentOrientationIsANonManifoldEdge) {
  TempDir dir;
  // Both faces run along edge 1 -> 2.
  const auto same = dir.write("same.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 2 3\n");
  expect_error<InvalidInput>([&] { read_mesh(same); },
                             {"same.off", "1 non-manifold edge", "vertex 1 (line 4) at (1, 0, 0)",
                              "vertex 2 (line 5) at (0, 1, 0)", "same direction", "face 0", "face 1"});
}

TEST(MeshIo, TwoFansAtOneVertexIsANonManifoldVertex) {
  TempDir dir;
  // Two triangles touching only at vertex 1 (a bow tie), plus a closed fan elsewhere.
  const auto file = dir.write("bowtie.obj",
                              "v 0 0 0\nv 1 0 0\nv 1 1 0\nv -1 0 0\nv -1 -1 0\n"
                              "f 1 2 3\nf 1 4 5\n");
  expect_error<InvalidInput>([&] { read_mesh(file); },
                             {"bowtie.obj", "1 non-manifold vertex", "vertex 1 (line 1) at (0, 0, 0)", "2 separate fans"});
  // Two tetrahedra sharing one vertex: closed, edge-manifold, vertex not.
  const auto tets = dir.write("tets.off",
                              "OFF\n7 8 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n-1 0 0\n0 -1 0\n0 0 -1\n"
                              "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"
                              "3 0 4 5\n3 0 6 4\n3 0 5 6\n3 4 6 5\n");
  expect_error<InvalidInput>([&] { read_mesh(tets); }, {"tets.off", "1 non-manifold vertex", "vertex 0 (line 3)"});
}

TEST(MeshIo, ManyDefectsAreCountedAndTheFirstFewListed) {
  TempDir dir;
  std::string text;
  for (int i = 0; i < 8; ++i) text += "v " + std::to_string(i) + " nan 0\n";
  text += "f 1 2 3\n";
  expect_error<InvalidInput>([&] { read_mesh(dir.write("many.obj", text)); },
                             {"many.obj", "8 vertices have", "vertex 5 (line 5)", "and 3 more"});
}

TEST(MeshIo, MalformedTextIsInvalidInputNamingTheLine) {
  TempDir dir;
  struct Case {
    std::string name, text, expected;
  };
  const std::vector<Case> cases = {
      {"word.obj", "v 0 0 0\nv 1 abc 0\n", "line 2: 'abc' is not a number"},
      {"short.obj", "v 0 0\n", "line 1: a vertex needs three coordinates"},
      {"index.obj", "v 0 0 0\nf 1 x 2\n", "line 2: 'x' is not a vertex index"},
      {"header.off", "OF\n", "not an OFF file"},
      {"counts.off", "OFF\n3 x 0\n", "line 2: 'x' is not a face count"},
      {"shortoff.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n", "ends after 2 of 3 vertices"},
      {"corners.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "announces 4 corners but lists 3"},
      {"binary.off", "OFF BINARY\n", "binary OFF is not supported"},
      {"magic.ply", "plx\n", "not a PLY file"},
      {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\n", "no 'end_header'"},
      {"type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty real x\nend_header\n",
       "line 4: unknown property type 'real'"},
      {"noxyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n", "no x, y and z"},
      {"asciinum.ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
       "end_header\n0 zero 0\n",
       "line 8: 'zero' is not a number"},
      {"hugelist.ply",
       "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 1\nproperty list uchar int vertex_indices\nend_header\n-3 0 1 2\n",
       "invalid length -3"},
      {"stlword.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nbanana\n", "line 5: unexpected 'banana'"},
      {"stlopen.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n", "ends inside a facet"},
      {"tiny.stl", "abc", "not an STL file"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const auto file = dir.write(c.name, c.text);
    expect_error<InvalidInput>([&] { read_mesh(file); }, {c.name, c.expected});
  }
}

TEST(MeshIo, HugeCountsInAHeaderDoNotAllocateOrCrash) {
  TempDir dir;
  Bytes b;
  b.text("ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\nproperty float y\n"
         "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n");
  b.put<float>(0).put<float>(0).put<float>(0);
  expect_error<InvalidInput>([&] { read_mesh(dir.write("huge.ply", b.data)); }, {"huge.ply", "ends early"});
  Bytes l;
  l.text("ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
         "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n");
  l.put<std::uint32_t>(4000000000u);
  expect_error<InvalidInput>([&] { read_mesh(dir.write("hugelist.ply", l.data)); },
                             {"hugelist.ply", "announces 4000000000 values"});
  expect_error<InvalidInput>(
      [&] {
        read_mesh(dir.write("hugeascii.ply",
                            "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                            "property float z\nelement face 1\nproperty list uint int vertex_indices\n"
                            "end_header\n4000000000 0 1 2\n"));
      },
      {"hugeascii.ply", "element 'face' 0", "ends early"});
  expect_error<InvalidInput>(
      [&] { read_mesh(dir.write("hugeoff.off", "OFF\n2000000000 2000000000 0\n0 0 0\n")); },
      {"hugeoff.off", "ends after 1 of 2000000000 vertices"});
}

//! Every prefix and many corruptions of valid files: an InvalidInput or a
//! mesh, never a crash or another exception.
TEST(MeshIo, TruncatedAndCorruptedFilesNeverCrash) {
  TempDir dir;
  std::string obj, off, ascii_ply;
  {
    write_mesh(dir / "seed.obj", make_octahedron());
    write_mesh(dir / "seed.off", make_octahedron());
    obj = read_bytes(dir / "seed.obj");
    off = read_bytes(dir / "seed.off");
  }
  FaceAttributes attributes;
  attributes.scale_id = {0, 1, 2, 3, 4, 5, 6, 7};
  attributes.proxy_id = {0, 1, 2, 3, 4, 5, 6, 7};
  write_mesh(dir / "seed.ply", make_octahedron(), attributes);
  const std::vector<std::pair<std::string, std::string>> seeds = {
      {".obj", obj},
      {".off", off},
      {".ply", read_bytes(dir / "seed.ply")},
      {".ply", binary_ply(true)},
      {".stl", binary_stl(kTetrahedron, 4)},
      {".stl", kTetrahedronStl}};
  std::mt19937 random(12345);
  int n = 0;
  for (const auto& [ext, bytes] : seeds) {
    std::vector<std::string> variants;
    for (std::size_t cut = 0; cut < bytes.size(); cut += 1 + bytes.size() / 97) variants.push_back(bytes.substr(0, cut));
    for (int i = 0; i < 60; ++i) {
      std::string corrupt = bytes;
      for (int k = 0; k < 1 + i % 4; ++k)
        corrupt[random() % corrupt.size()] = static_cast<char>(random() % 256);
      variants.push_back(corrupt);
    }
    for (const std::string& variant : variants) {
      const auto file = dir.write("fuzz" + std::to_string(n++) + ext, variant);
      try {
        const MeshData data = read_mesh(file);
        EXPECT_GT(data.mesh.n_faces(), 0u);
      } catch (const InvalidInput& e) {
        EXPECT_NE(std::string(e.what()).find(file.filename().string()), std::string::npos) << e.what();
      } catch (const std::exception& e) {
        ADD_FAILURE() << file << ": unexpected exception " << e.what();
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Polylines

TEST(MeshIo, ObjPolylinesAreRead) {
  TempDir dir;
  const auto file = dir.write("line.obj", "v 0 0 0\nv 1 0 0\nv 2 0.5 0\nl 1 2 3\nl -1 -3\n");
  const auto lines = read_obj_polylines(file);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].size(), 3u);
  EXPECT_EQ(lines[0][2], Vec3d(2, 0.5, 0));
  EXPECT_EQ(lines[1], (std::vector<Vec3d>{{2, 0.5, 0}, {0, 0, 0}}));
  expect_error<InvalidInput>([&] { read_obj_polylines(dir.write("noline.obj", "v 0 0 0\nf 1 1 1\n")); },
                             {"noline.obj", "no polyline"});
  expect_error<InvalidInput>([&] { read_obj_polylines(dir.write("badline.obj", "v 0 0 0\nl 1 5\n")); },
                             {"badline.obj", "line 2", "vertex 5"});
  expect_error<MissingFile>([&] { read_obj_polylines(dir / "absent.obj"); }, {"absent.obj"});
}

// ---------------------------------------------------------------------------
// Atomic writes

std::vector<std::string> folder_listing(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(MeshIo, WriteIntoAMissingFolderIsCannotWriteAndCreatesNothing) {
  TempDir dir;
  const auto file = dir / "no_such_folder" / "out.ply";
  expect_error<CannotWrite>([&] { write_mesh(file, make_octahedron()); }, {"out.ply", "No such file"});
  try {
    write_mesh(file, make_octahedron());
  } catch (const Error& e) {
    EXPECT_EQ(e.exit_code(), 73);
  }
  EXPECT_TRUE(folder_listing(dir.path()).empty());
}

TEST(MeshIo, FailedWriteLeavesTheExistingTargetAndNoTemporary) {
  TempDir dir;
  // The target is a folder: the rename fails after the temporary was written.
  fs::create_directory(dir / "taken.ply");
  dir.write("taken.ply/keep", "precious");
  expect_error<CannotWrite>([&] { write_mesh(dir / "taken.ply", make_octahedron()); }, {"taken.ply", "rename"});
  EXPECT_EQ(folder_listing(dir.path()), (std::vector<std::string>{"taken.ply"}));
  EXPECT_EQ(read_bytes(dir / "taken.ply" / "keep"), "precious");

  // Attributes that do not match the mesh: nothing is written.
  const auto existing = dir.write("existing.ply", "old content");
  FaceAttributes wrong;
  wrong.scale_id = {1, 2, 3};
  expect_error<CannotWrite>([&] { write_mesh(existing, make_octahedron(), wrong); },
                            {"existing.ply", "scale_id has 3 values for 8 faces"});
  EXPECT_EQ(read_bytes(existing), "old content");
}

TEST(MeshIo, UnsupportedOutputExtensionIsCannotWrite) {
  TempDir dir;
  const auto existing = dir.write("out.stl", "old");
  expect_error<CannotWrite>([&] { write_mesh(existing, make_octahedron()); },
                            {"out.stl", "unsupported output format '.stl'", ".ply, .obj, .off"});
  EXPECT_EQ(read_bytes(existing), "old");
  expect_error<CannotWrite>([&] { write_mesh(dir / "noext", make_octahedron()); }, {"noext", "no extension"});
  EXPECT_EQ(folder_listing(dir.path()), (std::vector<std::string>{"out.stl"}));
}

TEST(MeshIo, SuccessfulWriteReplacesTheTargetAndLeavesNoTemporary) {
  TempDir dir;
  const auto file = dir.write("mesh.obj", "old content that is not a mesh");
  write_mesh(file, make_octahedron());
  EXPECT_EQ(folder_listing(dir.path()), (std::vector<std::string>{"mesh.obj"}));
  EXPECT_EQ(read_mesh(file).mesh.n_faces(), 8u);
  write_mesh(dir / "UPPER.PLY", make_octahedron());  // extensions in any case
  EXPECT_EQ(read_mesh(dir / "UPPER.PLY").mesh.n_faces(), 8u);
}

TEST(MeshIo, StagedFileIsInPlaceOnlyOnceCommitted) {
  TempDir dir;
  const auto file = dir.write("out.ply", "old content");
  {
    StagedFile staged = stage_mesh(file, make_octahedron());
    EXPECT_EQ(read_bytes(file), "old content");  // written beside it, not over it
    EXPECT_EQ(folder_listing(dir.path()).size(), 2u);
  }  // dropped uncommitted: the temporary goes, the target stays
  EXPECT_EQ(folder_listing(dir.path()), (std::vector<std::string>{"out.ply"}));
  EXPECT_EQ(read_bytes(file), "old content");

  StagedFile staged = stage_mesh(file, make_octahedron());
  StagedFile moved = std::move(staged);  // the temporary travels with the move
  moved.commit();
  EXPECT_EQ(folder_listing(dir.path()), (std::vector<std::string>{"out.ply"}));
  expect_same_mesh(make_octahedron(), read_mesh(file).mesh);
  expect_error<CannotWrite>([&] { moved.commit(); }, {"out.ply", "nothing staged"});
}

}  // namespace
}  // namespace scales
