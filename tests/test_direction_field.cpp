// The two-level direction field (paper 3.2): on the sites' Delaunay graph, then
// on the surface triangulation; held lateral directions, tangent unit vectors,
// decreasing Dirichlet energy, and the constant field on a flat patch.

#include "stages/barrier/direction_field.h"

#include "engine/core/errors.h"
#include "engine/mesh/surface_query.h"
#include "engine/proxies/builtin_shapes.h"
#include "stages/barrier/lateral_line.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <iostream>
#include <map>
#include <random>

namespace scales {
namespace {

Vec3d tangent(const Vec3d& v, const Vec3d& n) {
  Vec3d t = v - OpenMesh::dot(v, n) * n;
  return t / t.norm();
}

//! A random unit tangent at normal n (deterministic generator).
Vec3d random_tangent(std::mt19937& rng, const Vec3d& n) {
  std::uniform_real_distribution<double> u(-1, 1);
  for (;;) {
    const Vec3d v(u(rng), u(rng), u(rng));
    const Vec3d t = v - OpenMesh::dot(v, n) * n;
    if (t.norm() > 0.1) return t / t.norm();
  }
}

//! Sites at the vertices of a mesh, its faces as their Delaunay graph.
SiteGraph graph_of(const TriMesh& mesh) {
  SiteGraph g;
  for (auto f : mesh.faces()) {
    std::array<int, 3> t{};
    int i = 0;
    for (auto v : mesh.fv_range(f)) t[i++] = v.idx();
    g.triangles.push_back(t);
  }
  for (auto e : mesh.edges()) {
    const auto h = mesh.halfedge_handle(e, 0);
    const int a = mesh.from_vertex_handle(h).idx(), b = mesh.to_vertex_handle(h).idx();
    g.edges.push_back({std::min(a, b), std::max(a, b)});
  }
  return g;
}

//! The site nearest to `p` (brute force; the first on ties).
int nearest_site(const std::vector<Site>& sites, const Vec3d& p) {
  double best = 1e300;
  int nearest = 0;
  for (size_t s = 0; s < sites.size(); ++s) {
    const double d = (sites[s].position - p).sqrnorm();
    if (d < best) {
      best = d;
      nearest = static_cast<int>(s);
    }
  }
  return nearest;
}

//! Sites on a coarse unit sphere: the equator band is lateral, o_x along it.
std::vector<Site> sphere_sites(const TriMesh& mesh, std::mt19937& rng) {
  std::vector<Site> sites;
  for (auto v : mesh.vertices()) {
    Site s;
    s.position = mesh.point(v);
    s.frame.oz = s.position / s.position.norm();
    s.lateral = std::abs(s.frame.oz[2]) < 0.15;
    s.frame.ox = s.lateral ? tangent(OpenMesh::cross(Vec3d(0, 0, 1), s.frame.oz), s.frame.oz)
                           : random_tangent(rng, s.frame.oz);
    s.frame.oy = OpenMesh::cross(s.frame.oz, s.frame.ox);
    sites.push_back(s);
  }
  return sites;
}

TEST(SiteField, ConvergesTangentUnitAndHoldsLateralSites) {
  const TriMesh mesh = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 2.0}});
  std::mt19937 rng(7);
  std::vector<Site> sites = sphere_sites(mesh, rng);
  const std::vector<Site> before = sites;
  int lateral = 0;
  for (const auto& s : sites) lateral += s.lateral;
  ASSERT_GT(lateral, 10);
  FieldParams params;
  params.iterations = 5000;
  params.tolerance = 1e-9;
  const FieldResult r = smooth_site_directions(sites, graph_of(mesh), params);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(r.iterations, 5000);
  EXPECT_EQ(r.fallback_edges, 0);
  EXPECT_LT(r.energy_after, 0.1 * r.energy_before);
  std::cout << "[ figures  ] site field, " << sites.size() << " sites: " << r.iterations
            << " iterations, energy " << r.energy_before << " -> " << r.energy_after << "\n";
  for (size_t i = 0; i < sites.size(); ++i) {
    const Frame& f = sites[i].frame;
    EXPECT_NEAR(f.ox.norm(), 1.0, 1e-12);
    EXPECT_LT(std::abs(OpenMesh::dot(f.ox, f.oz)), 1e-9);
    EXPECT_LT((OpenMesh::cross(f.oz, f.ox) - f.oy).norm(), 1e-12);
    EXPECT_EQ(f.oz, before[i].frame.oz);
    EXPECT_EQ(sites[i].position, before[i].position);
    if (sites[i].lateral) {
      EXPECT_EQ(f.ox, before[i].frame.ox);
      EXPECT_EQ(f.oy, before[i].frame.oy);
    } else if (std::abs(f.oz[2]) < 0.5) {
      // Near the held band the field runs along the parallels as well.
      const Vec3d along = tangent(OpenMesh::cross(Vec3d(0, 0, 1), f.oz), f.oz);
      EXPECT_GT(OpenMesh::dot(f.ox, along), 0.95) << i;
    }
  }
}

//! Each free site's direction is the cotan-weighted mean of its neighbours',
//! projected into its tangent plane and renormalised (paper 3.2's step), to
//! `tolerance`; returns the free sites. \pre acute triangles (no weight clamped).
int expect_fixed_point(const std::vector<Site>& sites, const SiteGraph& graph, double tolerance) {
  // Cotan weights, as [PP93]: each triangle adds cot(angle)/2 to the opposite side.
  std::map<std::pair<int, int>, double> w;
  for (const auto& t : graph.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
      const Vec3d u = sites[a].position - sites[c].position, v = sites[b].position - sites[c].position;
      const double cot = OpenMesh::dot(u, v) / OpenMesh::cross(u, v).norm();
      EXPECT_GT(cot, 0.0);  // acute triangles: no weight is clamped
      w[{std::min(a, b), std::max(a, b)}] += 0.5 * cot;
    }
  std::vector<Vec3d> mean(sites.size(), Vec3d(0, 0, 0));
  for (const auto& [e, we] : w) {
    mean[e.first] += we * sites[e.second].frame.ox;
    mean[e.second] += we * sites[e.first].frame.ox;
  }
  int free_sites = 0;
  for (size_t i = 0; i < sites.size(); ++i) {
    if (sites[i].lateral) continue;
    ++free_sites;
    const Vec3d step = tangent(mean[i], sites[i].frame.oz);
    EXPECT_LT((step - sites[i].frame.ox).norm(), tolerance) << i;
  }
  return free_sites;
}

TEST(SiteField, LimitIsAFixedPointOfThePapersSmoothingStep) {
  // The solver takes Newton steps, but what it computes is the limit of paper
  // 3.2's step: every free site's direction equals the cotan-weighted mean of
  // its neighbours', projected into its tangent plane and renormalised.
  const TriMesh mesh = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 2.0}});
  std::mt19937 rng(17);
  std::vector<Site> sites = sphere_sites(mesh, rng);
  const SiteGraph graph = graph_of(mesh);
  FieldParams params;
  params.tolerance = 1e-11;
  const FieldResult r = smooth_site_directions(sites, graph, params);
  ASSERT_TRUE(r.converged);
  EXPECT_GT(expect_fixed_point(sites, graph, 1e-8), 100);
}

TEST(SiteField, CoarseLevelsFirstOnALargeGraph) {
  // 2,562 sites of a sphere with random directions: singularities
  // everywhere, which Newton steps on the sites alone take many steps to
  // bring together. Solved coarse to fine (aggregates of ~7 sites, down to
  // 100), the sites' own steps are fewer, and the result is still the
  // limit of the paper's step, the same for any thread count.
  const TriMesh mesh = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 4.0}});
  std::mt19937 rng(41);
  const std::vector<Site> start = sphere_sites(mesh, rng);
  const SiteGraph graph = graph_of(mesh);
  FieldParams params;
  params.tolerance = 1e-10;
  params.coarsest_sites = 100;
  FieldParams one_level = params;
  one_level.coarsest_sites = 0;
  std::vector<Site> cascade = start, single = start, serial = start;
  const FieldResult r = smooth_site_directions(cascade, graph, params);
  const FieldResult r1 = smooth_site_directions(single, graph, one_level);
  std::cout << "[ figures  ] " << start.size() << " sites: coarse to fine " << r.coarse_levels << " levels, "
            << r.coarse_iterations << " coarse steps, " << r.iterations << " steps, energy " << r.energy_after
            << "; one level " << r1.iterations << " steps, energy " << r1.energy_after << "\n";
  ASSERT_TRUE(r.converged && r1.converged);
  EXPECT_GE(r.coarse_levels, 2);
  EXPECT_EQ(r1.coarse_levels, 0);
  EXPECT_LT(r.iterations, r1.iterations);
  EXPECT_GT(expect_fixed_point(cascade, graph, 1e-7), 2000);
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    const FieldResult rs = smooth_site_directions(serial, graph, params);
    EXPECT_EQ(rs.iterations, r.iterations);
    EXPECT_EQ(rs.energy_after, r.energy_after);
  }
  for (size_t i = 0; i < cascade.size(); ++i) ASSERT_EQ(cascade[i].frame.ox, serial[i].frame.ox) << i;
}

TEST(SiteField, SmoothStartConvergesInFewSteps) {
  // Directions along the parallels, each turned by up to 0.3 rad: the case of
  // spawned sites, whose frames are already nearly smooth.
  const TriMesh mesh = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 3.0}});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> turn(-0.3, 0.3);
  std::vector<Site> sites;
  for (auto v : mesh.vertices()) {
    Site s;
    s.position = mesh.point(v);
    s.frame.oz = s.position / s.position.norm();
    s.lateral = std::abs(s.frame.oz[2]) < 0.1;
    if (std::abs(s.frame.oz[2]) > 0.95) continue;  // no sites at the poles (singularities)
    const Vec3d along = tangent(OpenMesh::cross(Vec3d(0, 0, 1), s.frame.oz), s.frame.oz);
    const double a = s.lateral ? 0.0 : turn(rng);
    s.frame.ox = std::cos(a) * along + std::sin(a) * OpenMesh::cross(s.frame.oz, along);
    s.frame.oy = OpenMesh::cross(s.frame.oz, s.frame.ox);
    sites.push_back(s);
  }
  // The graph: the mesh's triangles among the kept vertices.
  std::vector<int> id(mesh.n_vertices(), -1);
  int next = 0;
  for (auto v : mesh.vertices())
    if (std::abs(mesh.point(v)[2] / mesh.point(v).norm()) <= 0.95) id[v.idx()] = next++;
  SiteGraph graph;
  for (const auto& t : graph_of(mesh).triangles)
    if (id[t[0]] >= 0 && id[t[1]] >= 0 && id[t[2]] >= 0) graph.triangles.push_back({id[t[0]], id[t[1]], id[t[2]]});
  FieldParams params;
  params.tolerance = 1e-9;
  const FieldResult r = smooth_site_directions(sites, graph, params);
  std::cout << "[ figures  ] smooth start, " << sites.size() << " sites: " << r.iterations << " steps\n";
  EXPECT_TRUE(r.converged);
  EXPECT_LE(r.iterations, 12);  // Newton: a handful of steps (Jacobi needs hundreds)
  EXPECT_LT(r.energy_after, r.energy_before);
  for (const auto& s : sites) {
    const Vec3d along = tangent(OpenMesh::cross(Vec3d(0, 0, 1), s.frame.oz), s.frame.oz);
    EXPECT_GT(OpenMesh::dot(s.frame.ox, along), 0.99);  // near the parallels, not the 0.3 rad turns
  }
}

TEST(SiteField, SameResultForOneAndManyThreads) {
  const TriMesh mesh = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 3.0}});
  std::mt19937 rng(3);
  const std::vector<Site> input = sphere_sites(mesh, rng);
  const SiteGraph graph = graph_of(mesh);
  FieldParams params;
  params.iterations = 200;
  std::vector<Site> a = input, b = input;
  FieldResult ra, rb;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    ra = smooth_site_directions(a, graph, params);
  }
  rb = smooth_site_directions(b, graph, params);
  EXPECT_EQ(ra.iterations, rb.iterations);
  EXPECT_EQ(ra.energy_after, rb.energy_after);
  for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i].frame.ox, b[i].frame.ox);
}

TEST(SiteField, FlatLatticeWithEqualHeldDirectionsBecomesConstant) {
  // A hexagonal lattice in z = 0; the middle row is lateral with o_x = +x.
  const double g = 1.0, h = std::sqrt(3.0) / 2;
  const int nx = 12, ny = 11;
  std::mt19937 rng(11);
  std::vector<Site> sites;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      Site s;
      s.position = Vec3d((i + 0.5 * (j % 2)) * g, j * h, 0);
      s.frame.oz = Vec3d(0, 0, 1);
      s.lateral = j == ny / 2;
      s.frame.ox = s.lateral ? Vec3d(1, 0, 0) : random_tangent(rng, s.frame.oz);
      s.frame.oy = OpenMesh::cross(s.frame.oz, s.frame.ox);
      sites.push_back(s);
    }
  SiteGraph graph;
  auto id = [&](int i, int j) { return j * nx + i; };
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      // Rows alternate their offset: even rows' up-neighbours are i-1+1/2 ... i+1/2.
      if (j % 2 == 0) {
        graph.triangles.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
        graph.triangles.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
      } else {
        graph.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        graph.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      }
    }
  // Every triangle is equilateral: check the construction itself.
  for (const auto& t : graph.triangles)
    for (int k = 0; k < 3; ++k)
      ASSERT_NEAR((sites[t[k]].position - sites[t[(k + 1) % 3]].position).norm(), g, 1e-12);
  FieldParams params;
  params.iterations = 20000;
  params.tolerance = 1e-12;
  const FieldResult r = smooth_site_directions(sites, graph, params);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(r.energy_after, 1e-12);
  EXPECT_GT(r.energy_before, 1.0);
  for (const auto& s : sites) EXPECT_LT((s.frame.ox - Vec3d(1, 0, 0)).norm(), 1e-6);
}

TEST(SiteField, NothingToSolveWhenEverySiteIsHeldOrIsolated) {
  // No unknowns (every site lateral, or no edges): converged in 0 steps, and
  // the held directions are kept bit for bit.
  const TriMesh mesh = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 1.0}});
  std::mt19937 rng(3);
  std::vector<Site> sites = sphere_sites(mesh, rng);
  for (Site& s : sites) s.lateral = true;
  const std::vector<Site> before = sites;
  const FieldResult held = smooth_site_directions(sites, graph_of(mesh), {});
  EXPECT_TRUE(held.converged);
  EXPECT_EQ(held.iterations, 0);
  EXPECT_EQ(held.energy_after, held.energy_before);
  for (size_t i = 0; i < sites.size(); ++i) EXPECT_EQ(sites[i].frame.ox, before[i].frame.ox);
  for (Site& s : sites) s.lateral = false;
  const FieldResult isolated = smooth_site_directions(sites, SiteGraph{}, {});
  EXPECT_TRUE(isolated.converged);
  EXPECT_EQ(isolated.iterations, 0);
}

TEST(SiteField, NoStepRaisesTheEnergy) {
  // Every accepted step (Newton, or Gauss-Newton with halving) lowers the
  // Dirichlet energy up to the rounding noise of its sum: the energy after k
  // steps does not rise with k, and a step limit is kept.
  const TriMesh mesh = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 2.0}});
  std::mt19937 rng(11);
  const std::vector<Site> start = sphere_sites(mesh, rng);
  const SiteGraph graph = graph_of(mesh);
  double previous = 0;
  for (int steps = 0; steps <= 6; ++steps) {
    std::vector<Site> sites = start;
    FieldParams params;
    params.iterations = steps;
    params.tolerance = 1e-14;
    const FieldResult r = smooth_site_directions(sites, graph, params);
    EXPECT_LE(r.iterations, steps);
    if (steps == 0) {
      EXPECT_EQ(r.energy_after, r.energy_before);
    } else {
      EXPECT_LE(r.energy_after, previous * (1 + 1e-12)) << steps << " steps";
    }
    previous = r.energy_after;
  }
}

TEST(SiteField, RejectsBadIds) {
  std::vector<Site> sites(3);
  SiteGraph graph;
  graph.edges.push_back({0, 3});
  EXPECT_THROW(smooth_site_directions(sites, graph, {}), InvalidInput);
}

TEST(SurfaceFieldTest, SmoothsOnTheSurfaceWithHeldLateralVertices) {
  const TriMesh coarse = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 2.0}});
  std::mt19937 rng(5);
  std::vector<Site> sites = sphere_sites(coarse, rng);
  FieldParams site_params;
  site_params.iterations = 300;
  smooth_site_directions(sites, graph_of(coarse), site_params);

  const TriMesh surface = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 4.0}});
  const SurfaceQuery query(surface);
  // Voronoi colouring by nearest site; the cap z < -0.6 is outside the growth region.
  std::vector<int> vertex_site(surface.n_vertices(), -1);
  for (auto v : surface.vertices()) {
    const Vec3d& p = surface.point(v);
    if (p[2] < -0.6) continue;
    vertex_site[v.idx()] = nearest_site(sites, p);
  }
  const LateralLine line = trace_lateral_line(query, {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}}, 0.02);
  std::vector<Vec3d> held_dirs;
  const std::vector<int> held = nearest_vertices(query, line, &held_dirs);
  ASSERT_GT(held.size(), 20u);
  FieldParams params;
  params.iterations = 3000;
  params.tolerance = 1e-7;
  const SurfaceField field =
      smooth_surface_field(surface, query.vertex_normals(), vertex_site, sites, held, params, held_dirs);
  EXPECT_TRUE(field.converged);
  EXPECT_LT(field.energy_after, field.energy_before);
  std::cout << "[ figures  ] surface field, " << surface.n_vertices() << " vertices: "
            << field.iterations << " iterations, energy " << field.energy_before << " -> "
            << field.energy_after << "\n";
  ASSERT_EQ(field.directions.size(), surface.n_vertices());

  std::vector<char> is_held(surface.n_vertices(), 0);
  for (int v : held) is_held[v] = 1;
  for (auto v : surface.vertices()) {
    const Vec3d& d = field.directions[v.idx()];
    if (vertex_site[v.idx()] < 0) {
      EXPECT_EQ(d, Vec3d(0, 0, 0));
      continue;
    }
    SurfacePoint at;  // the vertex normal, as the query computes it
    at.face = *surface.vf_range(v).begin();
    int k = 0;
    for (auto fv : surface.fv_range(at.face)) at.barycentric[k++] = fv == v ? 1.0 : 0.0;
    const Vec3d n = query.normal_at(at);
    EXPECT_NEAR(d.norm(), 1.0, 1e-12);
    EXPECT_LT(std::abs(OpenMesh::dot(d, n)), 1e-9);
  }
  for (size_t i = 0; i < held.size(); ++i) {
    const Vec3d& d = field.directions[held[i]];
    SurfacePoint at;
    at.face = *surface.vf_range(VertexHandle(held[i])).begin();
    int k = 0;
    for (auto fv : surface.fv_range(at.face)) at.barycentric[k++] = fv.idx() == held[i] ? 1.0 : 0.0;
    EXPECT_LT((d - tangent(held_dirs[i], query.normal_at(at))).norm(), 1e-12);
  }

  // Sampling: unit and tangent inside; zero where no corner has a direction.
  std::uniform_real_distribution<double> u(-1, 1);
  int sampled = 0;
  for (int i = 0; i < 200; ++i) {
    Vec3d q(u(rng), u(rng), u(rng));
    if (q.norm() < 0.1) continue;
    const SurfacePoint sp = query.closest_point(q / q.norm());
    const Vec3d n = query.normal_at(sp);
    const Vec3d d = sample_field(surface, field, sp, n);
    bool any = false, all = true;
    for (auto fv : surface.fv_range(sp.face)) {
      any |= vertex_site[fv.idx()] >= 0;
      all &= vertex_site[fv.idx()] >= 0;
    }
    if (!any) {
      EXPECT_EQ(d, Vec3d(0, 0, 0));
    } else {
      EXPECT_NEAR(d.norm(), 1.0, 1e-12);
      EXPECT_LT(std::abs(OpenMesh::dot(d, n)), 1e-9);
      ++sampled;
    }
  }
  EXPECT_GT(sampled, 100);
}

TEST(SurfaceFieldTest, SameResultForOneAndManyThreads) {
  const TriMesh coarse = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 2.0}});
  std::mt19937 rng(21);
  const std::vector<Site> sites = sphere_sites(coarse, rng);
  const TriMesh surface = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 5.0}});
  const SurfaceQuery query(surface);
  std::vector<int> vertex_site(surface.n_vertices());
  for (auto v : surface.vertices()) vertex_site[v.idx()] = nearest_site(sites, surface.point(v));
  const LateralLine line = trace_lateral_line(query, {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}}, 0.02);
  std::vector<Vec3d> held_dirs;
  const std::vector<int> held = nearest_vertices(query, line, &held_dirs);
  FieldParams params;
  SurfaceField one;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = smooth_surface_field(surface, query.vertex_normals(), vertex_site, sites, held, params, held_dirs);
  }
  const SurfaceField many =
      smooth_surface_field(surface, query.vertex_normals(), vertex_site, sites, held, params, held_dirs);
  EXPECT_TRUE(many.converged);
  EXPECT_EQ(one.iterations, many.iterations);
  EXPECT_EQ(one.energy_after, many.energy_after);
  ASSERT_EQ(one.directions.size(), many.directions.size());
  for (size_t v = 0; v < one.directions.size(); ++v) ASSERT_EQ(one.directions[v], many.directions[v]) << v;
}

//! The surface level of a sphere whose sites are the vertices of subdivision
//! `level` and whose surface is two subdivisions finer (~16 vertices per
//! region, as a run's refined surface), the equator held along its tangent.
SurfaceField sphere_surface_field(int level, const FieldParams& params) {
  const TriMesh coarse = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", double(level)}});
  std::mt19937 rng(33);
  std::vector<Site> sites = sphere_sites(coarse, rng);
  FieldParams site_params;
  site_params.iterations = 300;
  site_params.coarsest_sites = 0;  // the sites' singularities as one level leaves them: much to do below
  smooth_site_directions(sites, graph_of(coarse), site_params);
  const TriMesh surface = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", double(level + 2)}});
  const SurfaceQuery query(surface);
  // Each surface vertex of the finer sphere lies on its coarse vertex's
  // region: the nearest site, found through the coarse mesh's closest face.
  const SurfaceQuery coarse_query(coarse);
  std::vector<int> vertex_site(surface.n_vertices());
  for (auto v : surface.vertices()) {
    const SurfacePoint at = coarse_query.closest_point(surface.point(v));
    int best = -1;
    double best_d = 1e300;
    for (auto fv : coarse.fv_range(at.face))
      for (auto nv : coarse.vv_range(fv))
        for (auto c : {fv, nv}) {
          const double d = (coarse.point(c) - surface.point(v)).sqrnorm();
          if (d < best_d || (d == best_d && c.idx() < best)) best_d = d, best = c.idx();
        }
    vertex_site[v.idx()] = best;
  }
  const LateralLine line = trace_lateral_line(query, {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}}, 0.02);
  std::vector<Vec3d> held_dirs;
  const std::vector<int> held = nearest_vertices(query, line, &held_dirs);
  return smooth_surface_field(surface, query.vertex_normals(), vertex_site, sites, held, params, held_dirs);
}

TEST(SurfaceFieldTest, TheCoarseCorrectionKeepsTheStepsFromGrowingWithTheMesh) {
  // Paper 3.2: "similar to a multi-grid method". Jacobi-preconditioned CG
  // moves a correction a few edges per iteration, so a field that must turn
  // as a whole takes more steps on a finer mesh; with the sites' regions as
  // the coarse level the steps stay nearly flat and reach a lower energy
  // (here 25 and 26 steps, against 26 and 57).
  FieldParams params;
  params.energy_tolerance = 1e-5;  // run on, where the methods differ
  FieldParams jacobi = params;
  jacobi.coarse_correction = false;
  const SurfaceField coarse_small = sphere_surface_field(2, params), coarse_large = sphere_surface_field(4, params);
  const SurfaceField jacobi_small = sphere_surface_field(2, jacobi), jacobi_large = sphere_surface_field(4, jacobi);
  std::cout << "[ figures  ] surface field steps (energy), 2,562 and 40,962 vertices: two-level "
            << coarse_small.iterations << " (" << coarse_small.energy_after << "), " << coarse_large.iterations
            << " (" << coarse_large.energy_after << "); Jacobi " << jacobi_small.iterations << " ("
            << jacobi_small.energy_after << "), " << jacobi_large.iterations << " (" << jacobi_large.energy_after
            << ")\n";
  EXPECT_TRUE(coarse_small.converged && coarse_large.converged);
  EXPECT_LE(coarse_large.iterations, coarse_small.iterations + 2);
  EXPECT_LT(coarse_large.iterations, jacobi_large.iterations);
  EXPECT_LT(coarse_large.energy_after, jacobi_large.energy_after);
}

TEST(SurfaceFieldTest, FlatPatchWithEqualHeldDirectionsBecomesConstant) {
  const TriMesh surface = make_builtin_shape("flat_patch", {{"size", 2.0}, {"resolution", 16}});
  const SurfaceQuery query(surface);
  std::mt19937 rng(9);
  std::vector<Site> sites(5);
  for (auto& s : sites) {
    s.frame.oz = Vec3d(0, 0, 1);
    s.frame.ox = random_tangent(rng, s.frame.oz);
    s.frame.oy = OpenMesh::cross(s.frame.oz, s.frame.ox);
  }
  std::vector<int> vertex_site(surface.n_vertices());
  std::uniform_int_distribution<int> pick(0, 4);
  for (auto& vs : vertex_site) vs = pick(rng);
  // Held: the vertices along y = 0, all at +x.
  const LateralLine line = trace_lateral_line(query, {{-1, 0, 0}, {1, 0, 0}}, 0.05);
  const std::vector<int> held = nearest_vertices(query, line);
  for (int v : held) ASSERT_NEAR(surface.point(VertexHandle(v))[1], 0.0, 1e-12);
  const std::vector<Vec3d> dirs(held.size(), Vec3d(1, 0, 0));
  FieldParams params;
  params.iterations = 20000;
  params.tolerance = 1e-12;
  const SurfaceField field =
      smooth_surface_field(surface, query.vertex_normals(), vertex_site, sites, held, params, dirs);
  EXPECT_TRUE(field.converged);
  EXPECT_LT(field.energy_after, 1e-12);
  for (const auto& d : field.directions) EXPECT_LT((d - Vec3d(1, 0, 0)).norm(), 1e-6);
  // A vertex point samples to its own direction.
  SurfacePoint at;
  at.face = *surface.faces().begin();
  at.barycentric = Vec3d(0.2, 0.3, 0.5);
  EXPECT_LT((sample_field(surface, field, at, Vec3d(0, 0, 1)) - Vec3d(1, 0, 0)).norm(), 1e-6);
}

TEST(SurfaceFieldTest, NormalsOfAnotherMeshAreRefusedAndMissingOnesAreUp) {
  const TriMesh surface = make_builtin_shape("flat_patch", {{"size", 2.0}, {"resolution", 4}});
  const SurfaceQuery query(surface);
  std::vector<Site> sites(1);
  const std::vector<int> vertex_site(surface.n_vertices(), 0);
  std::vector<Vec3d> normals = query.vertex_normals();
  normals.pop_back();
  try {
    smooth_surface_field(surface, normals, vertex_site, sites, {}, FieldParams{});
    FAIL() << "no throw";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("24 vertex normals for 25 vertices"), std::string::npos) << e.what();
  }
  // Zero normals (a vertex without a face of any area) read as +z: on this
  // flat patch, the same field as with the surface's own normals.
  const std::vector<Vec3d> zeros(surface.n_vertices(), Vec3d(0, 0, 0));
  const SurfaceField up = smooth_surface_field(surface, zeros, vertex_site, sites, {}, FieldParams{});
  const SurfaceField own = smooth_surface_field(surface, query.vertex_normals(), vertex_site, sites, {}, FieldParams{});
  EXPECT_EQ(up.directions, own.directions);
}

TEST(SampleField, FallsBackToTheHeaviestCornerWhenCornersCancel) {
  TriMesh mesh;
  const auto a = mesh.add_vertex({0, 0, 0}), b = mesh.add_vertex({1, 0, 0}), c = mesh.add_vertex({0, 1, 0});
  const auto f = mesh.add_face(a, b, c);
  SurfaceField field;
  field.directions = {Vec3d(1, 0, 0), Vec3d(-1, 0, 0), Vec3d(0, 1, 0)};
  SurfacePoint at;
  at.face = f;
  int k = 0;
  std::array<Vec3d, 3> corner{};
  for (auto v : mesh.fv_range(f)) corner[k++] = field.directions[v.idx()];
  // Weights 0.48 / 0.47 / 0.05 on corners pointing +x, -x, +y: the blend nearly cancels.
  k = 0;
  int plus_x = -1, minus_x = -1, plus_y = -1;
  for (int i = 0; i < 3; ++i) {
    if (corner[i][0] > 0.5) plus_x = i;
    if (corner[i][0] < -0.5) minus_x = i;
    if (corner[i][1] > 0.5) plus_y = i;
  }
  at.barycentric[plus_x] = 0.48;
  at.barycentric[minus_x] = 0.47;
  at.barycentric[plus_y] = 0.05;
  EXPECT_LT((sample_field(mesh, field, at, Vec3d(0, 0, 1)) - Vec3d(1, 0, 0)).norm(), 1e-12);
  // Agreeing corners blend.
  at.barycentric[plus_x] = 0.5;
  at.barycentric[minus_x] = 0.0;
  at.barycentric[plus_y] = 0.5;
  EXPECT_LT((sample_field(mesh, field, at, Vec3d(0, 0, 1)) - Vec3d(1, 1, 0) / std::sqrt(2.0)).norm(), 1e-12);
}

}  // namespace
}  // namespace scales
