// Lateral line (paper 3.1): stroke projection through the camera, the curve
// resolved onto the surface, lateral sites every gamma of arc length.

#include "stages/barrier/lateral_line.h"

#include "engine/core/errors.h"
#include "engine/mesh/surface_query.h"
#include "engine/proxies/builtin_shapes.h"

#include <gtest/gtest.h>

#include <cmath>

namespace scales {
namespace {

TriMesh unit_sphere(int subdivisions) {
  return make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", double(subdivisions)}});
}

LateralLineSpec camera_spec() {
  LateralLineSpec spec;
  spec.kind = LateralLineSpec::Kind::stroke;
  spec.camera.eye = {0, 0, 5};
  spec.camera.target = {0, 0, 0};
  spec.camera.up = {0, 1, 0};
  spec.camera.fov_y_deg = 45;
  spec.camera.width = 200;
  spec.camera.height = 100;
  return spec;
}

//! Where the ray from e along d first meets the unit sphere (analytic).
Vec3d ray_unit_sphere(const Vec3d& e, const Vec3d& d) {
  const double a = d.sqrnorm(), b = 2 * OpenMesh::dot(e, d), c = e.sqrnorm() - 1;
  const double t = (-b - std::sqrt(b * b - 4 * a * c)) / (2 * a);
  return e + t * d;
}

TEST(ProjectStroke, HitsTheSphereWhereTheCameraLooks) {
  const TriMesh mesh = unit_sphere(5);
  const SurfaceQuery surface(mesh);
  LateralLineSpec spec = camera_spec();
  // The centre pixel, one to its right, one above, and a corner pixel that misses.
  spec.stroke = {{100, 50}, {115, 50}, {100, 30}, {0, 0}};
  int dropped = -1;
  const auto points = project_stroke(surface, spec, &dropped);
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(dropped, 1);
  // Facets of a 5-times subdivided icosahedron lie within 1e-3 of the sphere.
  for (const auto& p : points) EXPECT_NEAR(p.norm(), 1.0, 1.5e-3);
  EXPECT_LT((points[0] - Vec3d(0, 0, 1)).norm(), 1.5e-3);

  const double t = std::tan(22.5 * M_PI / 180);
  const Vec3d right_hit = ray_unit_sphere({0, 0, 5}, {(2 * 115.0 / 200 - 1) * t * 2, 0, -1});
  const Vec3d up_hit = ray_unit_sphere({0, 0, 5}, {0, (1 - 2 * 30.0 / 100) * t, -1});
  EXPECT_LT((points[1] - right_hit).norm(), 3e-3);
  EXPECT_LT((points[2] - up_hit).norm(), 3e-3);
  EXPECT_GT(points[1][0], 0.1);  // image right is +x
  EXPECT_GT(points[2][1], 0.1);  // image up (smaller row) is +y
}

TEST(ProjectStroke, StrokeThatMissesIsAConfigError) {
  const TriMesh mesh = unit_sphere(3);
  const SurfaceQuery surface(mesh);
  LateralLineSpec spec = camera_spec();
  spec.stroke = {{0, 0}, {5, 95}, {199, 2}};
  try {
    project_stroke(surface, spec, nullptr);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("lateral_line.stroke"), std::string::npos) << e.what();
  }
  spec.stroke.clear();
  EXPECT_THROW(project_stroke(surface, spec, nullptr), ConfigError);
  spec.stroke = {{100, 50}};
  spec.camera.up = {0, 0, 1};  // parallel to the view direction
  EXPECT_THROW(project_stroke(surface, spec, nullptr), ConfigError);
}

TEST(TraceLateralLine, FollowsTheSurfaceBetweenFarApartPoints) {
  const TriMesh mesh = unit_sphere(5);
  const SurfaceQuery surface(mesh);
  const double step = 0.02;
  // Half the equator from three points 90 degrees apart.
  const LateralLine line = trace_lateral_line(surface, {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}}, step);
  ASSERT_GT(line.points.size(), 100u);
  ASSERT_EQ(line.arc_length.size(), line.points.size());
  ASSERT_EQ(line.tangents.size(), line.points.size());
  EXPECT_EQ(line.arc_length[0], 0.0);
  for (size_t i = 0; i < line.points.size(); ++i) {
    EXPECT_NEAR(line.points[i].norm(), 1.0, 1.5e-3) << i;
    EXPECT_NEAR(line.points[i][2], 0.0, 2e-3) << i;  // on the equator, up to the facets
    EXPECT_NEAR(line.tangents[i].norm(), 1.0, 1e-12);
    if (i > 0) {
      EXPECT_LE((line.points[i] - line.points[i - 1]).norm(), step + 1e-12);
      EXPECT_GE(line.arc_length[i], line.arc_length[i - 1]);
    }
  }
  EXPECT_NEAR(line.length(), M_PI, 0.01 * M_PI);
}

TEST(PlaceLateralSites, SpacedGammaApartWithTangentFrames) {
  const TriMesh mesh = unit_sphere(5);
  const SurfaceQuery surface(mesh);
  const LateralLine line = trace_lateral_line(surface, {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}}, 0.02);
  const std::vector<char> all(mesh.n_faces(), 1);
  const double gamma = 0.2;
  const auto sites = place_lateral_sites(surface, line, all, gamma, 3);
  ASSERT_EQ(sites.size(), static_cast<size_t>(std::floor(line.length() / gamma)) + 1);
  for (size_t i = 0; i < sites.size(); ++i) {
    const Site& s = sites[i];
    EXPECT_TRUE(s.lateral);
    EXPECT_EQ(s.line, 3);
    EXPECT_NEAR(s.position.norm(), 1.0, 1.5e-3);
    const Frame& f = s.frame;
    EXPECT_NEAR(f.ox.norm(), 1.0, 1e-12);
    EXPECT_NEAR(f.oy.norm(), 1.0, 1e-12);
    EXPECT_NEAR(f.oz.norm(), 1.0, 1e-12);
    EXPECT_LT(std::abs(OpenMesh::dot(f.ox, f.oz)), 1e-9);
    EXPECT_LT(std::abs(OpenMesh::dot(f.ox, f.oy)), 1e-9);
    EXPECT_LT((OpenMesh::cross(f.oz, f.ox) - f.oy).norm(), 1e-12);
    // o_z is the sphere's normal, o_x runs along the equator in drawing order.
    EXPECT_LT((f.oz - s.position / s.position.norm()).norm(), 0.02);
    EXPECT_LT(std::abs(f.ox[2]), 0.02);
    EXPECT_GT(OpenMesh::dot(f.ox, OpenMesh::cross(Vec3d(0, 0, 1), s.position)), 0.99);
    if (i > 0) {
      // Chord of an arc of gamma on the unit sphere: 2 sin(gamma / 2).
      EXPECT_NEAR((s.position - sites[i - 1].position).norm(), 2 * std::sin(gamma / 2), 0.01 * gamma);
    }
  }
  // Centred: the leftover length is split between both ends.
  const double first = std::atan2(sites.front().position[1], sites.front().position[0]);
  const double last = M_PI - std::atan2(sites.back().position[1], sites.back().position[0]);
  EXPECT_NEAR(first, last, 0.01);
}

TEST(PlaceLateralSites, OnlyInsideTheGrowthRegion) {
  const TriMesh mesh = unit_sphere(4);
  const SurfaceQuery surface(mesh);
  const LateralLine line = trace_lateral_line(surface, {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}}, 0.02);
  std::vector<char> in(mesh.n_faces(), 0);
  for (auto f : mesh.faces()) in[f.idx()] = mesh.calc_face_centroid(f)[0] > 0 ? 1 : 0;
  const double gamma = 0.2;
  const auto all = place_lateral_sites(surface, line, std::vector<char>(mesh.n_faces(), 1), gamma, 0);
  const auto some = place_lateral_sites(surface, line, in, gamma, 0);
  ASSERT_FALSE(some.empty());
  EXPECT_LT(some.size(), all.size());
  for (const auto& s : some) EXPECT_GT(s.position[0], -0.05);
  EXPECT_THROW(place_lateral_sites(surface, line, in, 0.0, 0), ConfigError);
}

TEST(NearestVertices, UniqueVerticesNextToTheLine) {
  const TriMesh mesh = unit_sphere(3);
  const SurfaceQuery surface(mesh);
  const LateralLine line = trace_lateral_line(surface, {{1, 0, 0}, {0, 1, 0}}, 0.01);
  std::vector<Vec3d> dirs;
  const auto held = nearest_vertices(surface, line, &dirs);
  ASSERT_EQ(held.size(), dirs.size());
  ASSERT_GT(held.size(), 3u);
  std::vector<char> seen(mesh.n_vertices(), 0);
  double edge = 0;
  for (auto e : mesh.edges()) edge = std::max(edge, mesh.calc_edge_length(e));
  for (size_t i = 0; i < held.size(); ++i) {
    EXPECT_FALSE(seen[held[i]]);
    seen[held[i]] = 1;
    const Vec3d& p = mesh.point(VertexHandle(held[i]));
    EXPECT_LT(std::abs(p[2]), edge);  // next to the equator
    EXPECT_NEAR(dirs[i].norm(), 1.0, 1e-12);
  }
}

}  // namespace
}  // namespace scales
