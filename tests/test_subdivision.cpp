// Loop subdivision: watertight, 4x faces, attributes follow their parents,
// high valence handled.

#include "engine/mesh/subdivision.h"
#include "engine/mesh/validation.h"

#include <gtest/gtest.h>

#include <cmath>

namespace scales {
namespace {

//! A closed double cone: two apexes of valence `n` joined by an n-gon ring.
TriMesh make_bicone(int n) {
  TriMesh m;
  auto top = m.add_vertex(Vec3d(0, 0, 1)), bottom = m.add_vertex(Vec3d(0, 0, -1));
  std::vector<VertexHandle> ring;
  for (int i = 0; i < n; ++i)
    ring.push_back(m.add_vertex(Vec3d(std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n), 0)));
  for (int i = 0; i < n; ++i) {
    m.add_face(top, ring[i], ring[(i + 1) % n]);
    m.add_face(bottom, ring[(i + 1) % n], ring[i]);
  }
  return m;
}

Vec3d centroid(const TriMesh& m, FaceHandle f) {
  Vec3d c(0, 0, 0);
  for (auto v : m.fv_range(f)) c += m.point(v);
  return c / 3;
}

TEST(Subdivision, StaysWatertightWithFourTimesTheFaces) {
  TriMesh m = make_bicone(8);
  FaceAttributes attributes;
  loop_subdivide(m, attributes, 2);
  EXPECT_EQ(m.n_faces(), 16u * 16u);
  const MeshValidation v = validate_mesh(m);
  EXPECT_TRUE(v.closed);
  EXPECT_TRUE(v.manifold);
  EXPECT_EQ(v.euler, 2);
  EXPECT_EQ(v.self_intersections, 0);
}

TEST(Subdivision, HandlesValenceAboveFortyNine) {
  TriMesh m = make_bicone(120);  // apexes of valence 120
  FaceAttributes attributes;
  loop_subdivide(m, attributes, 1);
  EXPECT_EQ(m.n_faces(), 4u * 240u);
  for (auto v : m.vertices()) EXPECT_TRUE(std::isfinite(m.point(v)[2]));
  EXPECT_TRUE(validate_mesh(m, false).closed);
}

TEST(Subdivision, FaceAttributesFollowTheirParents) {
  TriMesh m = make_bicone(6);
  FaceAttributes attributes;
  // Upper faces are scale 1 (proxy 2), lower faces scale -1.
  for (auto f : m.faces()) {
    const bool upper = centroid(m, f)[2] > 0;
    attributes.scale_id.push_back(upper ? 1 : -1);
    attributes.proxy_id.push_back(upper ? 2 : 0);
  }
  loop_subdivide(m, attributes, 1);
  ASSERT_EQ(attributes.scale_id.size(), m.n_faces());
  for (auto f : m.faces()) {
    const bool upper = centroid(m, f)[2] > 0;
    EXPECT_EQ(attributes.scale_id[f.idx()], upper ? 1 : -1) << "face " << f.idx();
    EXPECT_EQ(attributes.proxy_id[f.idx()], upper ? 2 : 0);
  }
}

}  // namespace
}  // namespace scales

namespace scales {
namespace {

TEST(Subdivision, UvsFollowCornersAndEdgeMidpoints) {
  TriMesh m = make_bicone(6);
  std::vector<Vec3d> original;
  for (auto v : m.vertices()) original.push_back(m.point(v));
  // UV = the original xy of each corner, on the upper faces only.
  FaceAttributes attributes;
  for (auto f : m.faces()) {
    CornerUvs uv;
    int i = 0;
    for (auto v : m.fv_range(f)) uv[i++] = Vec2f(static_cast<float>(m.point(v)[0]), static_cast<float>(m.point(v)[1]));
    attributes.face_uv.push_back(uv);
    attributes.has_uv.push_back(centroid(m, f)[2] > 0);
  }
  const int n_old_vertices = static_cast<int>(m.n_vertices());
  const int n_old_edges = static_cast<int>(m.n_edges());
  std::vector<std::array<int, 2>> edge_ends;
  for (auto e : m.edges())
    edge_ends.push_back({m.from_vertex_handle(m.halfedge_handle(e, 0)).idx(),
                         m.to_vertex_handle(m.halfedge_handle(e, 0)).idx()});
  loop_subdivide(m, attributes, 1);
  ASSERT_EQ(attributes.face_uv.size(), m.n_faces());
  ASSERT_EQ(static_cast<int>(m.n_vertices()), n_old_vertices + n_old_edges);
  int checked = 0;
  for (auto f : m.faces()) {
    if (!attributes.has_uv[f.idx()]) continue;
    int i = 0;
    for (auto v : m.fv_range(f)) {
      const int id = v.idx();
      const Vec3d expected = id < n_old_vertices ? original[id]
                                                 : (original[edge_ends[id - n_old_vertices][0]] +
                                                    original[edge_ends[id - n_old_vertices][1]]) * 0.5;
      // Single precision: exact for corners, within a float's rounding for midpoints.
      EXPECT_NEAR(attributes.face_uv[f.idx()][i][0], expected[0], 1e-6);
      EXPECT_NEAR(attributes.face_uv[f.idx()][i][1], expected[1], 1e-6);
      ++i;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 3 * 4 * 6);  // the 6 upper faces, 4 children each
}

}  // namespace
}  // namespace scales
