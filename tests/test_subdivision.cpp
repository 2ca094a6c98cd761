// Loop subdivision: watertight, 4x faces, attributes follow their parents,
// high valence handled.

#include "engine/subdivision.h"
#include "engine/validation.h"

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
