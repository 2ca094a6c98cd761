// Hexagonal spawning of scale-sites (paper 3.1): spacing, coverage, the exact
// lattice on a flat patch, re-seeding of unreached parts, open meshes, genus > 0.

#include "stages/barrier/spawn.h"

#include "engine/core/errors.h"
#include "engine/mesh/surface_query.h"
#include "engine/proxies/builtin_shapes.h"
#include "stages/barrier/lateral_line.h"
#include "tests/helpers.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <iostream>

namespace scales {
namespace {

constexpr double kEps = 0.15;  // SpawnParams::epsilon default

TriMesh unit_sphere(int subdivisions) {
  return make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", double(subdivisions)}});
}

double nearest_site(const std::vector<Site>& sites, const Vec3d& p, int skip = -1) {
  double best = 1e300;
  for (size_t i = 0; i < sites.size(); ++i)
    if (static_cast<int>(i) != skip) best = std::min(best, (sites[i].position - p).norm());
  return best;
}

void expect_unit_frames(const SurfaceQuery& surface, const std::vector<Site>& sites) {
  for (const auto& s : sites) {
    const Frame& f = s.frame;
    ASSERT_NEAR(f.ox.norm(), 1.0, 1e-9);
    ASSERT_NEAR(f.oz.norm(), 1.0, 1e-9);
    ASSERT_LT(std::abs(OpenMesh::dot(f.ox, f.oz)), 1e-9);
    ASSERT_LT((OpenMesh::cross(f.oz, f.ox) - f.oy).norm(), 1e-9);
    const SurfacePoint sp = surface.closest_point(s.position);
    ASSERT_LT(sp.distance, 1e-9);  // on the surface
    ASSERT_GT(OpenMesh::dot(surface.normal_at(sp), f.oz), 0.999);
  }
}

std::vector<Site> equator_seeds(const SurfaceQuery& surface, double gamma) {
  const LateralLine line =
      trace_lateral_line(surface, {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}}, gamma / 8);
  return place_lateral_sites(surface, line, std::vector<char>(surface.mesh().n_faces(), 1), gamma, 0);
}

TEST(Spawn, UnitSphereIsCoveredAtSpacingGamma) {
  const TriMesh mesh = unit_sphere(5);
  const SurfaceQuery surface(mesh);
  const double gamma = 0.2;
  auto seeds = equator_seeds(surface, gamma);
  const size_t n_seeds = seeds.size();
  SpawnParams params;
  params.gamma = gamma;
  const SpawnResult r = spawn_sites(surface, std::vector<char>(mesh.n_faces(), 1), seeds, params);
  const auto& sites = r.sites;
  EXPECT_EQ(r.lateral_seeds, static_cast<int>(n_seeds));
  EXPECT_EQ(r.components, 1);
  EXPECT_EQ(r.reseeded_components, 0);
  EXPECT_EQ(static_cast<int>(sites.size()), r.lateral_seeds + r.spawned + r.reseeds);
  for (size_t i = 0; i < n_seeds; ++i) EXPECT_TRUE(sites[i].lateral);
  expect_unit_frames(surface, sites);

  // Spacing: no pair closer than gamma (1 - eps); mean nearest neighbour within 10% of gamma.
  double mean_nn = 0;
  for (size_t i = 0; i < sites.size(); ++i) {
    const double d = nearest_site(sites, sites[i].position, static_cast<int>(i));
    if (i >= n_seeds) {
      EXPECT_GE(d, gamma * (1 - kEps)) << "site " << i;
    }
    mean_nn += d;
  }
  mean_nn /= sites.size();
  EXPECT_NEAR(mean_nn, gamma, 0.1 * gamma);

  // Coverage: every vertex within gamma plus the longest edge of a site (the
  // re-seeding guarantees it for face centroids).
  double longest = 0;
  for (auto e : mesh.edges()) longest = std::max(longest, mesh.calc_edge_length(e));
  double worst = 0;
  for (auto v : mesh.vertices()) worst = std::max(worst, nearest_site(sites, mesh.point(v)));
  EXPECT_LE(worst, gamma + longest);

  // Count against the hexagonal packing estimate, area / (sqrt(3)/2 gamma^2):
  // the lattice grown from the equator compresses towards the poles and loses
  // sites where it does (measured: 94% of the estimate); within 10%.
  const double estimate = r.region_area / (std::sqrt(3.0) / 2 * gamma * gamma);
  EXPECT_NEAR(static_cast<double>(sites.size()), estimate, 0.1 * estimate);
  std::cout << "[ figures  ] sphere gamma 0.2: " << sites.size() << " sites (estimate " << estimate
            << "), " << r.spawned << " spawned, " << r.reseeds << " re-seeded, mean nn "
            << mean_nn << ", worst vertex distance " << worst << "\n";
}

TEST(Spawn, FlatPatchFromOneSeedIsAnExactHexagonalLattice) {
  // Side 4.1 so that no lattice point falls on the border.
  const TriMesh mesh = make_builtin_shape("flat_patch", {{"size", 4.1}, {"resolution", 41}});
  const SurfaceQuery surface(mesh);
  const double gamma = 0.25;
  Site seed;
  seed.position = Vec3d(0, 0, 0);
  seed.lateral = true;
  SpawnParams params;
  params.gamma = gamma;
  const SpawnResult r = spawn_sites(surface, std::vector<char>(mesh.n_faces(), 1), {seed}, params);
  EXPECT_EQ(r.reseeds, 0);
  // Every lattice point i a + j b (a = gamma x, b = gamma (1/2, sqrt(3)/2)) inside the square.
  const double h = std::sqrt(3.0) / 2 * gamma;
  int expected = 0;
  for (int j = -20; j <= 20; ++j)
    for (int i = -30; i <= 30; ++i) {
      const double x = (i + 0.5 * j) * gamma, y = j * h;
      if (std::abs(x) < 2.05 && std::abs(y) < 2.05) ++expected;
    }
  ASSERT_EQ(static_cast<int>(r.sites.size()), expected);
  for (const auto& s : r.sites) {
    const double j = s.position[1] / h;
    const double i = s.position[0] / gamma - 0.5 * std::round(j);
    EXPECT_NEAR(j, std::round(j), 1e-9);
    EXPECT_NEAR(i, std::round(i), 1e-9);
    EXPECT_NEAR(s.position[2], 0.0, 1e-12);
    EXPECT_LT((s.frame.ox - Vec3d(1, 0, 0)).norm(), 1e-12);
  }
  // Interior sites have exactly six neighbours, all at distance gamma.
  int interior = 0;
  for (size_t i = 0; i < r.sites.size(); ++i) {
    const Vec3d& p = r.sites[i].position;
    if (std::abs(p[0]) > 2.05 - 1.1 * gamma || std::abs(p[1]) > 2.05 - 1.1 * gamma) continue;
    ++interior;
    int neighbours = 0;
    for (size_t k = 0; k < r.sites.size(); ++k) {
      if (k == i) continue;
      const double d = (r.sites[k].position - p).norm();
      EXPECT_GT(d, gamma * (1 - 1e-9));
      if (d < gamma * (1 + 1e-9)) ++neighbours;
    }
    EXPECT_EQ(neighbours, 6) << "site at " << p;
  }
  EXPECT_GT(interior, 150);
}

//! Two unit spheres 3 apart, as one mesh with two components.
TriMesh two_spheres() {
  TriMesh a = unit_sphere(4);
  const TriMesh b = unit_sphere(4);
  std::vector<VertexHandle> map;
  for (auto v : b.vertices()) map.push_back(a.add_vertex(b.point(v) + Vec3d(3, 0, 0)));
  for (auto f : b.faces()) {
    std::vector<VertexHandle> vs;
    for (auto v : b.fv_range(f)) vs.push_back(map[v.idx()]);
    a.add_face(vs);
  }
  return a;
}

TEST(Spawn, ComponentsTheLateralLineMissesAreReseeded) {
  const TriMesh mesh = two_spheres();
  const SurfaceQuery surface(mesh);
  const double gamma = 0.25;
  auto seeds = equator_seeds(surface, gamma);  // on the first sphere only
  for (const auto& s : seeds) ASSERT_LT(s.position[0], 1.5);
  SpawnParams params;
  params.gamma = gamma;
  const SpawnResult r = spawn_sites(surface, std::vector<char>(mesh.n_faces(), 1), seeds, params);
  EXPECT_EQ(r.components, 2);
  EXPECT_EQ(r.reseeded_components, 1);
  EXPECT_GE(r.reseeds, 1);
  int on_a = 0, on_b = 0;
  for (const auto& s : r.sites) (s.position[0] < 1.5 ? on_a : on_b)++;
  EXPECT_GT(on_a, 100);
  EXPECT_GT(on_b, 100);
  // Both spheres get about the same number of sites and are covered.
  EXPECT_NEAR(on_a, on_b, 0.15 * on_a);
  double longest = 0;
  for (auto e : mesh.edges()) longest = std::max(longest, mesh.calc_edge_length(e));
  for (auto v : mesh.vertices()) ASSERT_LE(nearest_site(r.sites, mesh.point(v)), gamma + longest);
}

TEST(Spawn, StaysInsideTheGrowthRegion) {
  const TriMesh mesh = unit_sphere(4);
  const SurfaceQuery surface(mesh);
  std::vector<char> in(mesh.n_faces(), 0);
  for (auto f : mesh.faces()) in[f.idx()] = mesh.calc_face_centroid(f)[2] > 0.2 ? 1 : 0;
  SpawnParams params;
  params.gamma = 0.15;
  const SpawnResult r = spawn_sites(surface, in, {}, params);  // no lateral line: re-seeded
  EXPECT_EQ(r.reseeded_components, 1);
  ASSERT_GT(r.sites.size(), 50u);
  for (const auto& s : r.sites) EXPECT_TRUE(in[surface.closest_point(s.position).face.idx()]);
}

//! Spawns on a mesh file, gamma = bounding box diagonal / divisions, and checks
//! frames, spacing (pairs with opposed normals excepted: the two sides of a
//! thin part) and coverage of every growth vertex.
void check_mesh_file(const std::string& name, double divisions, int expected_components) {
  TriMesh mesh;
  ASSERT_TRUE(OpenMesh::IO::read_mesh(mesh, test::source_path("configs/meshes/" + name).string()));
  const SurfaceQuery surface(mesh);
  Vec3d lo(1e300, 1e300, 1e300), hi(-1e300, -1e300, -1e300);
  for (auto v : mesh.vertices()) {
    lo.minimize(mesh.point(v));
    hi.maximize(mesh.point(v));
  }
  const double gamma = (hi - lo).norm() / divisions;
  SpawnParams params;
  params.gamma = gamma;
  const auto t0 = std::chrono::steady_clock::now();
  const SpawnResult r = spawn_sites(surface, std::vector<char>(mesh.n_faces(), 1), {}, params);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.components, expected_components);
  EXPECT_EQ(r.reseeded_components, expected_components);
  expect_unit_frames(surface, r.sites);
  for (size_t i = 0; i < r.sites.size(); ++i)
    for (size_t k = i + 1; k < r.sites.size(); ++k) {
      const double d = (r.sites[i].position - r.sites[k].position).norm();
      if (d < gamma * (1 - kEps)) {
        ASSERT_LT(OpenMesh::dot(r.sites[i].frame.oz, r.sites[k].frame.oz), -0.5) << i << " " << k;
      }
    }
  double longest = 0;
  for (auto e : mesh.edges()) longest = std::max(longest, mesh.calc_edge_length(e));
  double worst = 0;
  for (auto v : mesh.vertices()) worst = std::max(worst, nearest_site(r.sites, mesh.point(v)));
  EXPECT_LE(worst, gamma + longest);
  const double estimate = r.region_area / (std::sqrt(3.0) / 2 * gamma * gamma);
  std::cout << "[ figures  ] " << name << ": gamma " << gamma << ", " << r.sites.size()
            << " sites (estimate " << estimate << "), " << r.reseeds << " re-seeded, " << ms
            << " ms\n";
  EXPECT_NEAR(static_cast<double>(r.sites.size()), estimate, 0.3 * estimate);
}

TEST(Spawn, OpenMeshAlligator) { check_mesh_file("alligator.obj", 60, 1); }
TEST(Spawn, GenusFourFertility) { check_mesh_file("fertility.obj", 60, 1); }

TEST(Spawn, TorusGenusOne) {
  const TriMesh mesh = make_builtin_shape("torus", {});
  const SurfaceQuery surface(mesh);
  SpawnParams params;
  params.gamma = 0.1;
  const SpawnResult r = spawn_sites(surface, std::vector<char>(mesh.n_faces(), 1), {}, params);
  expect_unit_frames(surface, r.sites);
  for (size_t i = 0; i < r.sites.size(); ++i)
    EXPECT_GE(nearest_site(r.sites, r.sites[i].position, static_cast<int>(i)), 0.1 * (1 - kEps));
  // Measured 87% of the hexagonal estimate (negative curvature inside the hole
  // stretches the lattice as positive curvature compresses it); within 20%.
  const double estimate = r.region_area / (std::sqrt(3.0) / 2 * 0.01);
  EXPECT_NEAR(static_cast<double>(r.sites.size()), estimate, 0.2 * estimate);
}

TEST(Spawn, DeterministicAndChecksGamma) {
  const TriMesh mesh = unit_sphere(3);
  const SurfaceQuery surface(mesh);
  SpawnParams params;
  params.gamma = 0.3;
  const std::vector<char> all(mesh.n_faces(), 1);
  const auto a = spawn_sites(surface, all, {}, params);
  const auto b = spawn_sites(surface, all, {}, params);
  ASSERT_EQ(a.sites.size(), b.sites.size());
  for (size_t i = 0; i < a.sites.size(); ++i) EXPECT_EQ(a.sites[i].position, b.sites[i].position);
  params.gamma = 0;
  EXPECT_THROW(spawn_sites(surface, all, {}, params), ConfigError);
  params.gamma = 1e-4;  // would need ~1.4e9 sites
  EXPECT_THROW(spawn_sites(surface, all, {}, params), ConfigError);
}

}  // namespace
}  // namespace scales
