// Anisotropic CVT (paper 3.3): the energy never rises, CVT'd sites on a sphere
// are mostly hexagonal, lateral sites stay put, alpha > 0 elongates regions
// along o_y, and the result is the same for 1 and 2 threads.

#include "stages/barrier/cvt.h"
#include "stages/barrier/refine.h"
#include "stages/barrier/voronoi.h"

#include "engine/core/errors.h"
#include "engine/mesh/site_coloring.h"
#include "engine/mesh/surface_query.h"
#include "engine/proxies/builtin_shapes.h"
#include "tests/squamation_fixtures.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <iostream>

namespace scales {
namespace {

using test::fibonacci_sites;
using test::latitude;
using test::tangent_frame;

//! A refined surface with its query, and sites projected onto it.
struct Scene {
  TriMesh surface;
  std::vector<char> in_region;
  std::unique_ptr<SurfaceQuery> query;
  std::vector<Site> sites;
};

void make_scene(Scene& s, const TriMesh& input, std::vector<Site> sites, double edge) {
  const RefineResult r = refine_surface(input, std::vector<char>(input.n_faces(), 1), edge);
  s.surface = r.mesh;
  s.in_region = r.growth_faces;
  s.query = std::make_unique<SurfaceQuery>(s.surface);
  for (Site& site : sites) {
    const SurfacePoint p = s.query->closest_point(site.position);
    site.position = p.point;
    site.frame = tangent_frame(s.query->normal_at(p), site.frame.ox);
  }
  s.sites = std::move(sites);
}

void expect_non_increasing(const std::vector<double>& e) {
  ASSERT_GE(e.size(), 2u);
  for (std::size_t k = 1; k < e.size(); ++k)
    EXPECT_LE(e[k], e[k - 1] * (1 + 1e-9)) << "energy rose at step " << k;
}

const DirectionAt kLatitude = [](const SurfacePoint&, const Vec3d& n) { return latitude(n); };

TEST(Cvt, SphereEnergyFallsAndRegionsAreMostlyHexagonal) {
  const int n = 300;
  const double gamma = std::sqrt(4 * M_PI / (n * std::sqrt(3.0) / 2));
  Scene s;
  make_scene(s, test::sphere_mesh(3), fibonacci_sites(n, 1.0, 0.25), 0.25 * gamma);
  // Every 25th site is lateral: held fixed.
  for (int i = 0; i < n; i += 25) s.sites[i].lateral = true;
  const std::vector<Site> before = s.sites;

  CvtParams params;
  params.max_iterations = 60;
  params.tolerance = 1e-7;
  const CvtResult r = run_cvt(s.surface, s.in_region, s.sites, *s.query, kLatitude, params);
  std::cout << "sphere: " << s.surface.n_faces() << " faces, " << r.iterations << " steps, energy "
            << r.energy.front() << " -> " << r.energy.back() << ", rejected " << r.rejected_moves << "\n";
  EXPECT_EQ(static_cast<int>(r.energy.size()), r.iterations + 1);
  expect_non_increasing(r.energy);
  EXPECT_LT(r.energy.back(), 0.98 * r.energy.front());
  EXPECT_EQ(r.empty_sites, 0);

  for (int i = 0; i < n; ++i) {
    const Site& a = s.sites[i];
    ASSERT_NEAR(a.frame.ox.norm(), 1.0, 1e-12);
    ASSERT_NEAR(OpenMesh::dot(a.frame.ox, a.frame.oz), 0.0, 1e-12);
    ASSERT_NEAR((OpenMesh::cross(a.frame.oz, a.frame.ox) - a.frame.oy).norm(), 0.0, 1e-12);
    ASSERT_LT(s.query->closest_point(a.position).distance, 1e-9);  // on the surface
    if (a.lateral) {
      EXPECT_EQ(a.position, before[i].position);
      EXPECT_EQ(a.frame.ox, before[i].frame.ox);
      EXPECT_EQ(a.frame.oy, before[i].frame.oy);
      EXPECT_EQ(a.frame.oz, before[i].frame.oz);
    } else if (std::abs(a.position[2]) < 0.9) {
      // Non-lateral sites take o_x from the field.
      EXPECT_GT(OpenMesh::dot(a.frame.ox, latitude(a.frame.oz).normalized()), 0.999);
    }
  }
  int moved = 0;
  for (int i = 0; i < n; ++i) moved += (s.sites[i].position - before[i].position).norm() > 1e-3 * gamma;
  EXPECT_GT(moved, n / 2);

  const SiteGraph g = site_graph(s.surface, r.coloring);
  const std::vector<int> count = test::neighbour_counts(g, n);
  int six = 0;
  for (int c : count) six += c == 6;
  std::cout << "sphere: " << six << " of " << n << " sites have 6 neighbours; histogram";
  for (int k = 3; k < 10; ++k) std::cout << " " << k << ":" << std::count(count.begin(), count.end(), k);
  std::cout << "\n";
  EXPECT_GE(six, static_cast<int>(0.7 * n));
}

TEST(Cvt, AnisotropyElongatesRegionsAlongOy) {
  const TriMesh patch = make_builtin_shape("flat_patch", {{"size", 4.0}, {"resolution", 40}});
  const DirectionAt along_x = [](const SurfacePoint&, const Vec3d&) { return Vec3d(1, 0, 0); };
  const double spacing = 0.3;
  double ratio[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    const double alpha = k == 0 ? 0.0 : 0.15;
    Scene s;
    make_scene(s, patch, test::lattice_sites(spacing, 1.9), spacing / 5);
    CvtParams params;
    params.alpha = alpha;
    params.max_iterations = 20;
    params.tolerance = 1e-6;
    const CvtResult r = run_cvt(s.surface, s.in_region, s.sites, *s.query, along_x, params);
    expect_non_increasing(r.energy);
    for (const Site& site : s.sites) ASSERT_NEAR((site.frame.oy - Vec3d(0, 1, 0)).norm(), 0.0, 1e-9);
    const test::MomentRatio m = test::mean_moment_ratio(s.surface, r.coloring, s.sites, -1.2, 1.2, 1.2);
    EXPECT_GT(m.count, 20);
    ratio[k] = m.mean;
    std::cout << "alpha " << alpha << ": mean M_yy / M_xx " << ratio[k] << ", " << r.iterations
              << " steps, rejected " << r.rejected_moves << "\n";
  }
  EXPECT_GT(ratio[0], 0.8);
  EXPECT_LT(ratio[0], 1.25);
  EXPECT_GT(ratio[1], 1.3);
}

TEST(Cvt, SameResultForOneAndTwoThreads) {
  std::vector<Site> result[2];
  std::vector<double> energy[2];
  for (int t = 0; t < 2; ++t) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, t + 1);
    Scene s;
    make_scene(s, test::sphere_mesh(3), fibonacci_sites(150, 1.0, 0.6), 0.06);
    CvtParams params;
    params.max_iterations = 6;
    params.alpha = 0.05;
    energy[t] = run_cvt(s.surface, s.in_region, s.sites, *s.query, kLatitude, params).energy;
    result[t] = s.sites;
  }
  ASSERT_EQ(energy[0], energy[1]);
  ASSERT_EQ(result[0].size(), result[1].size());
  for (std::size_t i = 0; i < result[0].size(); ++i) {
    EXPECT_EQ(result[0][i].position, result[1][i].position);
    EXPECT_EQ(result[0][i].frame.ox, result[1][i].frame.ox);
  }
}

TEST(Cvt, IncrementalStepsGiveExactlyThePlainLloydResult) {
  for (double alpha : {0.0, 0.08}) {
    Scene s;
    make_scene(s, test::sphere_mesh(3), fibonacci_sites(120, 1.0, 0.5), 0.05);
    for (int i = 0; i < 120; i += 30) s.sites[i].lateral = true;
    std::vector<Site> reference = s.sites;
    CvtParams params;
    params.alpha = alpha;
    params.max_iterations = 25;
    params.tolerance = 1e-9;
    const CvtResult r = run_cvt(s.surface, s.in_region, s.sites, *s.query, kLatitude, params);
    const std::vector<double> e = test::reference_lloyd(s.surface, s.in_region, *s.query, reference, kLatitude, params);
    ASSERT_EQ(r.energy, e) << "alpha " << alpha;
    for (std::size_t i = 0; i < reference.size(); ++i) {
      ASSERT_EQ(s.sites[i].position, reference[i].position) << "site " << i;
      ASSERT_EQ(s.sites[i].frame.ox, reference[i].frame.ox) << "site " << i;
      ASSERT_EQ(s.sites[i].frame.oz, reference[i].frame.oz) << "site " << i;
    }
    const VoronoiColoring full = color_vertices(s.surface, s.in_region, s.sites, alpha);
    EXPECT_EQ(r.coloring.site, full.site);
    EXPECT_EQ(r.coloring.distance, full.distance);
    // The savings are real: most vertices kept their site without a search,
    // and sites whose region did not change were not projected again.
    std::cout << "alpha " << alpha << ": " << r.iterations << " steps, " << r.searched_vertices << " of "
              << r.recolored_vertices << " recoloured vertices searched, " << r.projections << " of "
              << r.iterations * 116 << " projections\n";
    EXPECT_LT(r.searched_vertices, r.recolored_vertices / 2);
    EXPECT_LT(r.projections, static_cast<long>(r.iterations) * 116);
  }
}

TEST(Cvt, RejectsEmptyInputs) {
  const TriMesh mesh = test::sphere_mesh(1);
  const SurfaceQuery q(mesh);
  std::vector<Site> none;
  EXPECT_THROW(run_cvt(mesh, std::vector<char>(mesh.n_faces(), 1), none, q, kLatitude, {}), InvalidInput);
  std::vector<Site> some = fibonacci_sites(4);
  EXPECT_THROW(run_cvt(mesh, std::vector<char>(1, 1), some, q, kLatitude, {}), InvalidInput);
}

}  // namespace
}  // namespace scales
