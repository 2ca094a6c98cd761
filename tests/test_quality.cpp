// angle_figures (engine/mesh/quality.h) on triangles with known angles, and
// on a bundled mesh against the input figures issue 13 quotes (20-33 degrees
// at the 1st percentile).

#include "engine/io/mesh_io.h"
#include "engine/mesh/quality.h"
#include "tests/helpers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace scales {
namespace {

//! One triangle per entry, each (0,0,0), (1,0,0) and the given third corner,
//! as separate components.
TriMesh triangles(const std::vector<Vec3d>& third) {
  TriMesh m;
  for (const Vec3d& c : third) {
    const auto a = m.add_vertex(Vec3d(0, 0, 0)), b = m.add_vertex(Vec3d(1, 0, 0)), d = m.add_vertex(c);
    m.add_face(a, b, d);
  }
  return m;
}

TEST(Quality, KnownTrianglesGiveTheirSmallestAngles) {
  // Equilateral: 60; right isosceles: 45; a needle 1e-6 high: its apex
  // angle is near 180 and its base angles about 5.7e-5 degrees.
  const AngleFigures f = angle_figures(triangles({Vec3d(0.5, std::sqrt(3.0) / 2, 0), Vec3d(0, 1, 0),
                                                  Vec3d(0.5, 1e-6, 0)}));
  EXPECT_NEAR(f.min_degrees, std::atan(2e-6) * 180 / M_PI, 1e-9);
  EXPECT_NEAR(f.median_min_degrees, 45, 1e-9);
  EXPECT_EQ(f.below_1_degree, 1);
  EXPECT_EQ(f.below_10_degrees, 1);
  EXPECT_NEAR(f.p1_min_degrees, f.min_degrees, 1e-12);  // 1 % of 3 triangles: the smallest
}

TEST(Quality, PercentileCountsTheThinnestHundredth) {
  // 99 equilateral triangles and one of 5 degrees: below the 1st
  // percentile sits only the thin one; 199 + 1 puts the 1st percentile
  // among the equilateral ones.
  std::vector<Vec3d> corners(99, Vec3d(0.5, std::sqrt(3.0) / 2, 0));
  corners.push_back(Vec3d(0.5, 0.5 * std::tan(5 * M_PI / 180), 0));
  AngleFigures f = angle_figures(triangles(corners));
  EXPECT_NEAR(f.min_degrees, 5, 1e-9);
  EXPECT_NEAR(f.p1_min_degrees, 5, 1e-9);
  corners.insert(corners.end(), 100, Vec3d(0.5, std::sqrt(3.0) / 2, 0));
  f = angle_figures(triangles(corners));
  EXPECT_NEAR(f.p1_min_degrees, 60, 1e-9);
  EXPECT_EQ(f.below_10_degrees, 1);
}

TEST(Quality, ObtuseTrianglesAndTheThresholds) {
  // Angles 12, 20 and 148 degrees: the smallest is 12, at (0,0,0) opposite
  // the shortest edge; and isosceles ones of base angle just under and just
  // over 1 and 10 degrees count on the right side of each bound.
  const double a = 12 * M_PI / 180, b = 20 * M_PI / 180;
  const double r = std::sin(b) / std::sin(M_PI - a - b);  // law of sines, unit base
  auto isosceles = [](double degrees) { return Vec3d(0.5, 0.5 * std::tan(degrees * M_PI / 180), 0); };
  const AngleFigures f = angle_figures(triangles({Vec3d(r * std::cos(a), r * std::sin(a), 0), isosceles(0.999),
                                                  isosceles(1.001), isosceles(9.999), isosceles(10.001)}));
  EXPECT_NEAR(f.min_degrees, 0.999, 1e-9);
  EXPECT_NEAR(f.median_min_degrees, 9.999, 1e-9);
  EXPECT_EQ(f.below_1_degree, 1);
  EXPECT_EQ(f.below_10_degrees, 3);
  const AngleFigures obtuse = angle_figures(triangles({Vec3d(r * std::cos(a), r * std::sin(a), 0)}));
  EXPECT_NEAR(obtuse.min_degrees, 12, 1e-9);
}

TEST(Quality, DegenerateAndEmptyMeshes) {
  EXPECT_EQ(angle_figures(TriMesh()).min_degrees, 0);
  // A zero-length edge counts as 0 degrees.
  TriMesh m;
  const auto a = m.add_vertex(Vec3d(0, 0, 0)), b = m.add_vertex(Vec3d(0, 0, 0)), c = m.add_vertex(Vec3d(0, 1, 0));
  m.add_face(a, b, c);
  EXPECT_EQ(angle_figures(m).min_degrees, 0);
}

TEST(Quality, BundledFishIsWellShaped) {
  const MeshData fish = read_mesh(test::source_path("configs/meshes/fish.obj"));
  const AngleFigures f = angle_figures(fish.mesh);
  EXPECT_GT(f.p1_min_degrees, 15);
  EXPECT_GT(f.median_min_degrees, 40);
}

}  // namespace
}  // namespace scales
