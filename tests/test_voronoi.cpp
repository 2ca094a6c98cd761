// Surface refinement and the discrete restricted Voronoi diagram (paper 3, TT97):
// refinement keeps the surface, colouring equals brute force, the normal guard
// on thin sheets, the dual site graph, the watertight subdivision.

#include "stages/barrier/refine.h"
#include "stages/barrier/voronoi.h"

#include "engine/core/errors.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/site_coloring.h"
#include "engine/mesh/surface_query.h"
#include "engine/mesh/topology.h"
#include "engine/mesh/validation.h"
#include "engine/proxies/builtin_shapes.h"
#include "tests/helpers.h"
#include "tests/squamation_fixtures.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <set>

namespace scales {
namespace {

using test::brute_force_coloring;
using test::fibonacci_sites;
using test::sphere_mesh;

double min_angle(const TriMesh& m, FaceHandle f) {
  std::array<Vec3d, 3> p;
  int k = 0;
  for (auto v : m.fv_range(f)) p[k++] = m.point(v);
  double best = M_PI;
  for (int i = 0; i < 3; ++i) {
    const Vec3d a = (p[(i + 1) % 3] - p[i]).normalized(), b = (p[(i + 2) % 3] - p[i]).normalized();
    best = std::min(best, std::acos(std::clamp(OpenMesh::dot(a, b), -1.0, 1.0)));
  }
  return best;
}

double face_area(const TriMesh& m, FaceHandle f) {
  auto h = m.halfedge_handle(f);
  const Vec3d a = m.point(m.from_vertex_handle(h)), b = m.point(m.to_vertex_handle(h));
  const Vec3d c = m.point(m.to_vertex_handle(m.next_halfedge_handle(h)));
  return 0.5 * OpenMesh::cross(b - a, c - a).norm();
}

std::vector<char> upper_region(const TriMesh& m, double z_min) {
  std::vector<char> in(m.n_faces(), 0);
  for (auto f : m.faces()) in[f.idx()] = m.calc_face_centroid(f)[2] > z_min;
  return in;
}

TEST(Refine, KeepsTheSurfaceAndBoundsEdgesInTheRegion) {
  const TriMesh input = sphere_mesh(2);  // 320 faces, edges ~0.3
  const auto in_region = upper_region(input, -0.3);
  const double target = 0.07;
  const RefineResult r = refine_surface(input, in_region, target);

  ASSERT_EQ(r.face_origin.size(), r.mesh.n_faces());
  ASSERT_EQ(r.growth_faces.size(), r.mesh.n_faces());
  EXPECT_GT(r.splits, 0);
  EXPECT_EQ(r.mesh.n_vertices(), input.n_vertices() + r.splits);
  // Input vertices keep their ids and positions.
  for (auto v : input.vertices()) ASSERT_EQ(r.mesh.point(v), input.point(v));
  // Every new vertex lies on the input surface.
  const SurfaceQuery query(input);
  for (int i = static_cast<int>(input.n_vertices()); i < static_cast<int>(r.mesh.n_vertices()); ++i)
    ASSERT_LT(query.closest_point(r.mesh.point(VertexHandle(i))).distance, 1e-12) << "vertex " << i;
  // Every refined face lies in its origin face, the areas add up, the flags carry over.
  std::vector<double> area(input.n_faces(), 0.0);
  double input_min_angle = M_PI, refined_min_angle = M_PI;
  for (auto f : input.faces()) input_min_angle = std::min(input_min_angle, min_angle(input, f));
  for (auto f : r.mesh.faces()) {
    const int o = r.face_origin[f.idx()];
    ASSERT_GE(o, 0);
    ASSERT_EQ(r.growth_faces[f.idx()], in_region[o]);
    area[o] += face_area(r.mesh, f);
    const Vec3d n_in = input.calc_face_normal(FaceHandle(o));
    const Vec3d p0 = input.point(input.from_vertex_handle(input.halfedge_handle(FaceHandle(o))));
    for (auto v : r.mesh.fv_range(f)) ASSERT_NEAR(OpenMesh::dot(r.mesh.point(v) - p0, n_in), 0.0, 1e-12);
    EXPECT_GT(OpenMesh::dot(r.mesh.calc_face_normal(f), n_in), 0.999);  // orientation kept
    refined_min_angle = std::min(refined_min_angle, min_angle(r.mesh, f));
    if (r.growth_faces[f.idx()]) {
      for (auto e : r.mesh.fe_range(f)) ASSERT_LE(r.mesh.calc_edge_length(e), target + 1e-12);
    }
  }
  for (auto f : input.faces()) EXPECT_NEAR(area[f.idx()], face_area(input, f), 1e-12);
  EXPECT_LE(r.max_edge_in_region, target + 1e-12);
  // Longest-edge bisection: angles at least half the input's smallest.
  EXPECT_GE(refined_min_angle, 0.5 * input_min_angle - 1e-9);
  // Refinement is local: faces far from the region (z < -0.8) are mostly not split
  // (Rivara's propagation splits a few outside ones, along their longest edge).
  std::vector<int> pieces(input.n_faces(), 0);
  for (int o : r.face_origin) ++pieces[o];
  int far = 0, far_unsplit = 0;
  for (auto f : input.faces())
    if (input.calc_face_centroid(f)[2] < -0.8) {
      ++far;
      far_unsplit += pieces[f.idx()] == 1;
    }
  EXPECT_GT(far, 10);
  EXPECT_GE(far_unsplit, far / 2);
  const Topology before = compute_topology(input), after = compute_topology(r.mesh);
  EXPECT_TRUE(after.closed);
  EXPECT_TRUE(after.manifold);
  EXPECT_EQ(after.euler, before.euler);
  EXPECT_EQ(after.components, 1);
}

TEST(Refine, RejectsBadArguments) {
  const TriMesh input = sphere_mesh(0);
  EXPECT_THROW(refine_surface(input, std::vector<char>(3, 1), 0.1), InvalidInput);
  EXPECT_THROW(refine_surface(input, std::vector<char>(input.n_faces(), 1), 0.0), InvalidInput);
}

TEST(Refine, FishAtThreeThousandScalesIsFastAndOpenMeshStaysOpen) {
  const MeshData fish = read_mesh(test::source_path("configs/meshes/fish.obj"));
  double area = 0;
  for (auto f : fish.mesh.faces()) area += face_area(fish.mesh, f);
  const double gamma = std::sqrt(area / (3300 * std::sqrt(3.0) / 2));
  const std::vector<char> all(fish.mesh.n_faces(), 1);
  const auto t0 = std::chrono::steady_clock::now();
  const RefineResult r = refine_surface(fish.mesh, all, 0.25 * gamma);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "fish: gamma " << gamma << ", refined to " << r.mesh.n_faces() << " faces in " << s
            << " s\n";
  EXPECT_LE(r.max_edge_in_region, 0.25 * gamma + 1e-12);
  const Topology t = compute_topology(r.mesh);
  EXPECT_TRUE(t.closed);
  EXPECT_EQ(t.euler, compute_topology(fish.mesh).euler);

  const MeshData alligator = read_mesh(test::source_path("configs/meshes/alligator.obj"));
  const std::vector<char> all_a(alligator.mesh.n_faces(), 1);
  const RefineResult ra = refine_surface(alligator.mesh, all_a, 0.02 * compute_topology(alligator.mesh).bbox_max[0]);
  const Topology ta = compute_topology(ra.mesh), ta0 = compute_topology(alligator.mesh);
  EXPECT_EQ(ta.boundary_loops, ta0.boundary_loops);
  EXPECT_EQ(ta.euler, ta0.euler);
  EXPECT_TRUE(ta.manifold);
}

TEST(Voronoi, ColoringEqualsBruteForce) {
  const TriMesh mesh = sphere_mesh(3);
  for (double alpha : {0.0, 0.2}) {
    std::vector<Site> sites = fibonacci_sites(60, 1.0, 0.5);
    const auto in_region = upper_region(mesh, -0.5);
    const VoronoiColoring c = color_vertices(mesh, in_region, sites, alpha);
    const std::vector<int> ref = brute_force_coloring(mesh, in_region, sites, alpha);
    ASSERT_EQ(c.site.size(), mesh.n_vertices());
    int uncoloured = 0;
    for (auto v : mesh.vertices()) {
      ASSERT_EQ(c.site[v.idx()], ref[v.idx()]) << "vertex " << v.idx() << " alpha " << alpha;
      if (ref[v.idx()] >= 0) {
        ASSERT_NEAR(c.distance[v.idx()], site_distance(mesh.point(v), sites[ref[v.idx()]], alpha), 1e-15);
      }
      uncoloured += ref[v.idx()] < 0;
    }
    EXPECT_GT(uncoloured, 0);  // the lower cap touches no growth face
    EXPECT_EQ(c.fallback_vertices, 0);
  }
}

TEST(Voronoi, AnisotropyChangesTheColoring) {
  const TriMesh mesh = sphere_mesh(3);
  const std::vector<Site> sites = fibonacci_sites(60, 1.0, 0.5);
  const std::vector<char> all(mesh.n_faces(), 1);
  const auto a = color_vertices(mesh, all, sites, 0.0), b = color_vertices(mesh, all, sites, 0.3);
  int differ = 0;
  for (std::size_t i = 0; i < a.site.size(); ++i) differ += a.site[i] != b.site[i];
  EXPECT_GT(differ, static_cast<int>(mesh.n_vertices() / 20));
}

//! A sphere squashed to a sheet 0.06 thick; lattice sites on the top face up,
//! sites on the bottom (offset by half a spacing) face down. The top sites
//! come first, half of `sites`.
void make_thin_sheet(TriMesh& sheet, std::vector<Site>& sites) {
  sheet = sphere_mesh(4);
  for (auto v : sheet.vertices()) {
    auto p = sheet.point(v);
    p[2] *= 0.03;
    sheet.set_point(v, p);
  }
  sites.clear();
  for (int side = 0; side < 2; ++side)
    for (const Site& s : test::lattice_sites(0.3, 0.6)) {
      Site t = s;
      t.position = Vec3d(s.position[0] + (side ? 0.15 : 0.0), s.position[1], side ? -0.03 : 0.03);
      t.frame.oz = Vec3d(0, 0, side ? -1 : 1);
      t.frame.oy = OpenMesh::cross(t.frame.oz, t.frame.ox);
      sites.push_back(t);
    }
}

TEST(Voronoi, NormalGuardKeepsThinSheetSidesApart) {
  // A sphere squashed to a sheet 0.06 thick; sites on the top face up, sites on
  // the bottom (offset by half a spacing) face down.
  TriMesh sheet;
  std::vector<Site> sites;
  make_thin_sheet(sheet, sites);
  const int n_top = static_cast<int>(sites.size() / 2);
  const std::vector<char> all(sheet.n_faces(), 1);
  const VoronoiColoring c = color_vertices(sheet, all, sites, 0.0);
  sheet.request_vertex_normals();
  sheet.request_face_normals();
  sheet.update_normals();
  int checked = 0, nearer_on_other_side = 0;
  for (auto v : sheet.vertices()) {
    const auto p = sheet.point(v);
    if (std::hypot(p[0], p[1]) > 0.5) continue;  // the rim, where the sides meet
    const bool bottom = sheet.normal(v)[2] < 0;
    ASSERT_EQ(c.site[v.idx()] >= n_top, bottom) << "vertex " << v.idx();
    ++checked;
    // The guard matters: the nearest site in 3D is often on the other side.
    int nearest = 0;
    for (int s = 1; s < static_cast<int>(sites.size()); ++s)
      if ((sites[s].position - p).norm() < (sites[nearest].position - p).norm()) nearest = s;
    nearer_on_other_side += (nearest >= n_top) != bottom;
  }
  EXPECT_GT(checked, 200);
  EXPECT_GT(nearer_on_other_side, checked / 10);
}

TEST(Voronoi, SiteGraphIsTheSortedDual) {
  const TriMesh mesh = sphere_mesh(4);
  const std::vector<Site> sites = fibonacci_sites(80);
  const std::vector<char> all(mesh.n_faces(), 1);
  const VoronoiColoring c = color_vertices(mesh, all, sites, 0.0);
  const SiteGraph g = site_graph(mesh, c);
  ASSERT_FALSE(g.edges.empty());
  ASSERT_FALSE(g.triangles.empty());
  EXPECT_TRUE(std::is_sorted(g.edges.begin(), g.edges.end()));
  EXPECT_TRUE(std::adjacent_find(g.edges.begin(), g.edges.end()) == g.edges.end());
  std::set<std::array<int, 2>> edge_set(g.edges.begin(), g.edges.end());
  // Every mesh edge between two colours is a graph edge, and nothing else is.
  std::set<std::array<int, 2>> expected;
  for (auto e : mesh.edges()) {
    const int a = c.site[mesh.from_vertex_handle(mesh.halfedge_handle(e, 0)).idx()];
    const int b = c.site[mesh.to_vertex_handle(mesh.halfedge_handle(e, 0)).idx()];
    if (a != b) expected.insert({std::min(a, b), std::max(a, b)});
  }
  EXPECT_EQ(edge_set, expected);
  for (const auto& t : g.triangles) {
    ASSERT_TRUE(t[0] < t[1] && t[1] < t[2]);
    EXPECT_TRUE(edge_set.count({t[0], t[1]}) && edge_set.count({t[1], t[2]}) && edge_set.count({t[0], t[2]}));
  }
  // A sphere's Delaunay triangulation: E = 3V - 6 when every Voronoi vertex is
  // met by one tricoloured face; the discrete dual stays close to that.
  EXPECT_NEAR(static_cast<double>(g.edges.size()), 3.0 * 80 - 6, 10.0);
}

TEST(Voronoi, SubdivisionIsWatertightAndEveryPieceHasOneSite) {
  const TriMesh mesh = sphere_mesh(3);
  const std::vector<Site> sites = fibonacci_sites(40, 1.0, 0.3);
  for (double alpha : {0.0, 0.15}) {
    const auto in_region = upper_region(mesh, -0.4);
    const VoronoiColoring c = color_vertices(mesh, in_region, sites, alpha);
    const RestrictedVoronoi rvd = subdivide_by_coloring(mesh, in_region, c, sites, alpha);
    ASSERT_EQ(rvd.face_region.size(), rvd.mesh.n_faces());
    ASSERT_EQ(rvd.vertex_site.size(), rvd.mesh.n_vertices());
    EXPECT_GT(rvd.split_edges, 0);
    EXPECT_GT(rvd.centre_vertices, 0);
    EXPECT_EQ(rvd.mesh.n_vertices(), mesh.n_vertices() + rvd.split_edges + rvd.centre_vertices);
    for (auto v : mesh.vertices()) ASSERT_EQ(rvd.mesh.point(v), mesh.point(v));

    const MeshValidation val = validate_mesh(rvd.mesh, true);
    EXPECT_TRUE(val.closed);
    EXPECT_TRUE(val.manifold);
    EXPECT_EQ(val.components, 1);
    EXPECT_EQ(val.euler, 2);
    EXPECT_EQ(val.self_intersections, 0);

    double area_in = 0, area_out = 0, growth_in = 0, growth_out = 0;
    for (auto f : mesh.faces()) {
      area_in += face_area(mesh, f);
      if (in_region[f.idx()]) growth_in += face_area(mesh, f);
    }
    for (auto f : rvd.mesh.faces()) {
      const int r = rvd.face_region[f.idx()];
      const double a = face_area(rvd.mesh, f);
      area_out += a;
      EXPECT_GT(a, 0.0);
      EXPECT_GT(OpenMesh::dot(rvd.mesh.calc_face_normal(f), rvd.mesh.calc_face_centroid(f)), 0.0);
      if (r < 0) continue;
      growth_out += a;
      // Original corners of a piece carry its site; split vertices separate it from another.
      for (auto v : rvd.mesh.fv_range(f)) {
        if (v.idx() < static_cast<int>(mesh.n_vertices())) {
          ASSERT_EQ(c.site[v.idx()], r);
        }
      }
    }
    EXPECT_NEAR(area_out, area_in, 1e-10);
    EXPECT_NEAR(growth_out, growth_in, 1e-10);
    // Each split vertex is (up to the clamp) equidistant from the sites it separates.
    int near_equal = 0, split = 0;
    for (auto e : rvd.mesh.edges()) {
      const auto h = rvd.mesh.halfedge_handle(e, 0);
      const auto f0 = rvd.mesh.face_handle(h), f1 = rvd.mesh.face_handle(rvd.mesh.opposite_halfedge_handle(h));
      const int r0 = rvd.face_region[f0.idx()], r1 = rvd.face_region[f1.idx()];
      if (r0 < 0 || r1 < 0 || r0 == r1) continue;
      for (auto v : {rvd.mesh.from_vertex_handle(h), rvd.mesh.to_vertex_handle(h)}) {
        if (v.idx() < static_cast<int>(mesh.n_vertices()) + rvd.split_edges &&
            v.idx() >= static_cast<int>(mesh.n_vertices())) {
          const Vec3d p = rvd.mesh.point(v);
          ++split;
          near_equal += std::abs(site_distance(p, sites[r0], alpha) - site_distance(p, sites[r1], alpha)) < 1e-6;
        }
      }
    }
    EXPECT_GT(split, 0);
    EXPECT_GT(near_equal, split * 7 / 10);
  }
}

TEST(Voronoi, SubdivisionPiecesFollowTheSplitEdges) {
  // The phases' contracts, face by face: an edge is split when it is
  // bicoloured and touches a growth face, at a point within [0.1, 0.9] of it
  // (split vertices in edge order, after the input's), a face with k split
  // edges gives 1, 2, 3 or 6 pieces in face order, a face with three gets a
  // centre vertex at the mean of its split points, and pieces of faces
  // outside the growth region have region -1.
  const TriMesh mesh = sphere_mesh(2);
  const std::vector<Site> sites = fibonacci_sites(12, 1.0, 0.2);
  const auto in_region = upper_region(mesh, -0.2);
  const VoronoiColoring c = color_vertices(mesh, in_region, sites, 0.1);
  const RestrictedVoronoi rvd = subdivide_by_coloring(mesh, in_region, c, sites, 0.1);
  const int nv = static_cast<int>(mesh.n_vertices());
  std::vector<int> edge_vertex(mesh.n_edges(), -1);
  int next = nv;
  for (auto e : mesh.edges()) {
    const auto h = mesh.halfedge_handle(e, 0);
    const auto f0 = mesh.face_handle(h), f1 = mesh.face_handle(mesh.opposite_halfedge_handle(h));
    const bool growth = (f0.is_valid() && in_region[f0.idx()]) || (f1.is_valid() && in_region[f1.idx()]);
    const int a = c.site[mesh.from_vertex_handle(h).idx()], b = c.site[mesh.to_vertex_handle(h).idx()];
    if (!growth || a < 0 || b < 0 || a == b) continue;
    edge_vertex[e.idx()] = next;
    const Vec3d p = mesh.point(mesh.from_vertex_handle(h)), q = mesh.point(mesh.to_vertex_handle(h));
    const Vec3d x = rvd.mesh.point(VertexHandle(next));
    const double t = OpenMesh::dot(x - p, q - p) / (q - p).sqrnorm();
    EXPECT_GE(t, 0.1 - 1e-12);
    EXPECT_LE(t, 0.9 + 1e-12);
    EXPECT_LT((p + t * (q - p) - x).norm(), 1e-12);
    EXPECT_EQ(rvd.vertex_site[next], std::min(a, b));
    ++next;
  }
  EXPECT_EQ(next - nv, rvd.split_edges);
  ASSERT_GT(rvd.split_edges, 0);
  static constexpr int kPieces[4] = {1, 2, 3, 6};
  int piece = 0, centres = 0, outside_split = 0;
  std::array<int, 4> by_splits{};
  for (auto f : mesh.faces()) {
    std::vector<int> m;
    for (auto h : mesh.fh_range(f))
      if (edge_vertex[mesh.edge_handle(h).idx()] >= 0) m.push_back(edge_vertex[mesh.edge_handle(h).idx()]);
    ++by_splits[m.size()];
    outside_split += !in_region[f.idx()] && !m.empty();
    if (m.size() == 3) {
      const int centre = nv + rvd.split_edges + centres++;
      const Vec3d mean = (rvd.mesh.point(VertexHandle(m[0])) + rvd.mesh.point(VertexHandle(m[1])) +
                          rvd.mesh.point(VertexHandle(m[2]))) / 3.0;
      EXPECT_LT((rvd.mesh.point(VertexHandle(centre)) - mean).norm(), 1e-15);
    }
    double area = 0;
    for (int k = 0; k < kPieces[m.size()]; ++k, ++piece) {
      ASSERT_LT(piece, static_cast<int>(rvd.mesh.n_faces()));
      area += face_area(rvd.mesh, FaceHandle(piece));
      if (!in_region[f.idx()]) {
        EXPECT_EQ(rvd.face_region[piece], -1);
      } else {
        EXPECT_GE(rvd.face_region[piece], 0);
      }
    }
    EXPECT_NEAR(area, face_area(mesh, f), 1e-12);
  }
  EXPECT_EQ(piece, static_cast<int>(rvd.mesh.n_faces()));
  EXPECT_EQ(centres, rvd.centre_vertices);
  for (int k = 0; k < 4; ++k) EXPECT_GT(by_splits[k], 0) << k << " split edges";
  EXPECT_GT(outside_split, 0);  // split conformingly along a growth neighbour's edge
}

//! The smallest angle (radians) of the 3D triangle (a, b, c).
double min_angle_of(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const std::array<Vec3d, 3> p = {a, b, c};
  double best = M_PI;
  for (int i = 0; i < 3; ++i) {
    const Vec3d u = (p[(i + 1) % 3] - p[i]).normalized(), v = (p[(i + 2) % 3] - p[i]).normalized();
    best = std::min(best, std::acos(std::clamp(OpenMesh::dot(u, v), -1.0, 1.0)));
  }
  return best;
}

//! The better smallest angle of the two triangulations of the convex quad (a, b, c, d).
double best_quad_split(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  return std::max(std::min(min_angle_of(a, b, c), min_angle_of(a, c, d)),
                  std::min(min_angle_of(a, b, d), min_angle_of(b, c, d)));
}

TEST(Voronoi, QuadPiecesTakeTheDiagonalWithTheLargerSmallestAngle) {
  // A face with two split edges leaves a quad (a triangle less a corner), a
  // face with three a quad at each corner (its vertex, its two splits and the
  // centre): each is cut along the diagonal whose two triangles have the
  // larger smallest angle (the surface patch of a bare region and the kept
  // surface are made of these pieces). The shorter diagonal, the rule before,
  // left a worse angle on some of them.
  const TriMesh mesh = sphere_mesh(2);
  const std::vector<Site> sites = fibonacci_sites(12, 1.0, 0.2);
  const auto in_region = upper_region(mesh, -0.2);
  const VoronoiColoring c = color_vertices(mesh, in_region, sites, 0.1);
  const RestrictedVoronoi rvd = subdivide_by_coloring(mesh, in_region, c, sites, 0.1);
  // Split point of each input edge: the split vertices follow the input's, in edge order.
  std::vector<int> edge_vertex(mesh.n_edges(), -1);
  int next = static_cast<int>(mesh.n_vertices());
  for (auto e : mesh.edges()) {
    const auto h = mesh.halfedge_handle(e, 0);
    const auto f0 = mesh.face_handle(h), f1 = mesh.face_handle(mesh.opposite_halfedge_handle(h));
    const bool growth = (f0.is_valid() && in_region[f0.idx()]) || (f1.is_valid() && in_region[f1.idx()]);
    const int a = c.site[mesh.from_vertex_handle(h).idx()], b = c.site[mesh.to_vertex_handle(h).idx()];
    if (growth && a >= 0 && b >= 0 && a != b) edge_vertex[e.idx()] = next++;
  }
  auto point = [&](int v) { return rvd.mesh.point(VertexHandle(v)); };
  auto piece_angle = [&](int piece) { return min_angle(rvd.mesh, FaceHandle(piece)); };
  static constexpr int kPieces[4] = {1, 2, 3, 6};
  int piece = 0, centres = 0, quads = 0, shorter_worse = 0;
  const int first_centre = static_cast<int>(mesh.n_vertices()) + rvd.split_edges;
  for (auto f : mesh.faces()) {
    std::array<int, 3> v{}, m{};
    int k = 0, splits = 0;
    for (auto h : mesh.fh_range(f)) {
      v[k] = mesh.from_vertex_handle(h).idx();
      m[k] = edge_vertex[mesh.edge_handle(h).idx()];
      splits += m[k++] >= 0;
    }
    if (splits == 2) {
      const int u = m[0] < 0 ? 0 : (m[1] < 0 ? 1 : 2);  // the unsplit edge v_u v_u+1
      const Vec3d a = point(v[u]), b = point(v[(u + 1) % 3]), mbc = point(m[(u + 1) % 3]), mca = point(m[(u + 2) % 3]);
      const double got = std::min(piece_angle(piece + 1), piece_angle(piece + 2));
      EXPECT_NEAR(got, best_quad_split(a, b, mbc, mca), 1e-12);
      const bool first_shorter = (a - mbc).sqrnorm() <= (b - mca).sqrnorm();
      const double shorter = first_shorter ? std::min(min_angle_of(a, b, mbc), min_angle_of(a, mbc, mca))
                                           : std::min(min_angle_of(a, b, mca), min_angle_of(b, mbc, mca));
      shorter_worse += shorter < got - 1e-12;
      ++quads;
    } else if (splits == 3) {
      const Vec3d centre = point(first_centre + centres++);
      for (int q = 0; q < 3; ++q) {
        const double got = std::min(piece_angle(piece + 2 * q), piece_angle(piece + 2 * q + 1));
        EXPECT_NEAR(got, best_quad_split(point(v[q]), point(m[q]), centre, point(m[(q + 2) % 3])), 1e-12);
        ++quads;
      }
    }
    piece += kPieces[splits];
  }
  EXPECT_EQ(piece, static_cast<int>(rvd.mesh.n_faces()));
  EXPECT_GT(quads, 100);
  EXPECT_GT(shorter_worse, 0) << "no face where the rule matters";
}

TEST(Voronoi, SubdivisionRejectsMismatchedInputs) {
  const TriMesh mesh = sphere_mesh(1);
  const std::vector<Site> sites = fibonacci_sites(5);
  const std::vector<char> all(mesh.n_faces(), 1);
  const VoronoiColoring c = color_vertices(mesh, all, sites, 0.0);
  EXPECT_THROW(subdivide_by_coloring(mesh, std::vector<char>(2, 1), c, sites, 0.0), InvalidInput);
  VoronoiColoring short_coloring = c;
  short_coloring.site.pop_back();
  EXPECT_THROW(subdivide_by_coloring(mesh, all, short_coloring, sites, 0.0), InvalidInput);
  VoronoiColoring unknown_site = c;
  unknown_site.site[0] = static_cast<int>(sites.size());
  EXPECT_THROW(subdivide_by_coloring(mesh, all, unknown_site, sites, 0.0), InvalidInput);
  VoronoiColoring uncoloured = c;
  uncoloured.site[0] = -1;
  EXPECT_THROW(subdivide_by_coloring(mesh, all, uncoloured, sites, 0.0), InternalError);
}

// --- Incremental recolouring (the CVT's Lloyd steps) -------------------------

//! Coloured vertices of a colouring.
long coloured(const VoronoiColoring& c) {
  return static_cast<long>(std::count_if(c.site.begin(), c.site.end(), [](int s) { return s >= 0; }));
}

//! The incremental colouring must be the full one, bit for bit, and both the brute force.
void expect_same_as_full(const IncrementalColoring& inc, const TriMesh& mesh,
                         const std::vector<char>& in_region, const std::vector<Site>& sites,
                         double alpha, const char* step) {
  const VoronoiColoring full = color_vertices(mesh, in_region, sites, alpha);
  const std::vector<int> ref = brute_force_coloring(mesh, in_region, sites, alpha);
  const VoronoiColoring& c = inc.coloring();
  ASSERT_EQ(c.site.size(), full.site.size());
  for (std::size_t i = 0; i < c.site.size(); ++i) {
    ASSERT_EQ(c.site[i], full.site[i]) << step << ": vertex " << i << " alpha " << alpha;
    ASSERT_EQ(c.distance[i], full.distance[i]) << step << ": vertex " << i << " alpha " << alpha;
    ASSERT_EQ(c.site[i], ref[i]) << step << ": vertex " << i << " alpha " << alpha;
  }
  EXPECT_EQ(c.fallback_vertices, full.fallback_vertices) << step;
}

//! A site moved by `offset` and put back on the unit sphere, frame along latitudes.
Site moved_on_sphere(const Site& s, const Vec3d& offset) {
  Site t = s;
  const Vec3d p = (s.position + offset).normalized();
  t.position = p;
  t.frame = test::tangent_frame(p, test::latitude(p) + Vec3d(0.3, 0, 0));
  return t;
}

TEST(IncrementalColoring, EqualsTheFullColoringThroughLloydLikeSteps) {
  const TriMesh mesh = sphere_mesh(5);  // 10,242 vertices
  const auto in_region = upper_region(mesh, -0.5);
  const int n = 200;
  const double spacing = std::sqrt(4 * M_PI / n);
  for (double alpha : {0.0, 0.3 * spacing}) {
    std::vector<Site> sites = fibonacci_sites(n, 1.0, 0.3);
    IncrementalColoring inc(mesh, in_region, alpha);
    inc.update(sites);
    expect_same_as_full(inc, mesh, in_region, sites, alpha, "first");
    EXPECT_EQ(inc.searched_vertices(), coloured(inc.coloring()));  // a full search

    unsigned state = 7u;
    auto rnd = [&] {
      state = state * 1664525u + 1013904223u;
      return (state >> 8) / double(1u << 24) - 0.5;
    };
    // Late Lloyd steps: every site moves a little; few vertices need a search.
    for (Site& s : sites) s = moved_on_sphere(s, 0.01 * spacing * Vec3d(rnd(), rnd(), rnd()));
    inc.update(sites);
    expect_same_as_full(inc, mesh, in_region, sites, alpha, "small moves");
    EXPECT_LT(inc.searched_vertices(), coloured(inc.coloring()) / 4);

    // Early Lloyd steps: a tenth moves up to half a spacing, two jump across the
    // sphere (many cells), the rest stay.
    for (int i = 0; i < n; i += 10) sites[i] = moved_on_sphere(sites[i], spacing * Vec3d(rnd(), rnd(), rnd()));
    sites[3] = moved_on_sphere(sites[3], Vec3d(0, 0, 2) - 2 * sites[3].position);
    sites[77].position = -sites[150].position + Vec3d(1e-3, 0, 0);
    sites[77] = moved_on_sphere(sites[77], Vec3d(0, 0, 0));
    inc.update(sites);
    expect_same_as_full(inc, mesh, in_region, sites, alpha, "large moves");

    // Frames turn in place (the segments rotate at alpha > 0), and a few sites
    // flip o_z so that the normal guard now rejects them.
    for (int i = 0; i < n; i += 3) {
      const Frame f = sites[i].frame;
      sites[i].frame.ox = f.oy;
      sites[i].frame.oy = -f.ox;
    }
    for (int i = 1; i < n; i += 17) sites[i].frame.oz = -sites[i].frame.oz;
    inc.update(sites);
    expect_same_as_full(inc, mesh, in_region, sites, alpha, "turned frames");

    // Nothing moves: the bound keeps almost every vertex.
    inc.update(sites);
    expect_same_as_full(inc, mesh, in_region, sites, alpha, "no move");
    EXPECT_LT(inc.searched_vertices(), coloured(inc.coloring()) / 10);
  }
}

TEST(IncrementalColoring, SeesASiteArrivingInAnEmptyPartFromAfar) {
  // Sites only on the northern cap: vertices near the south pole are many grid
  // cells from every site. One site then moves to two cells from the pole:
  // nothing moved in the cells around the pole, yet its vertices change colour.
  const TriMesh mesh = sphere_mesh(4);
  const std::vector<char> all(mesh.n_faces(), 1);
  std::vector<Site> sites;
  for (const Site& s : fibonacci_sites(400))
    if (s.position[2] > 0.3) sites.push_back(s);
  IncrementalColoring inc(mesh, all, 0.0);
  inc.update(sites);
  expect_same_as_full(inc, mesh, all, sites, 0.0, "cap");
  const double cell = std::sqrt(4 * M_PI / static_cast<double>(sites.size()));
  sites[5] = moved_on_sphere(sites[5], Vec3d(2 * cell, 0, -1) - sites[5].position);
  inc.update(sites);
  expect_same_as_full(inc, mesh, all, sites, 0.0, "arrival");
  int taken = 0;
  for (int s : inc.coloring().site) taken += s == 5;
  EXPECT_GT(taken, 50);
}

//! A flat square [-h, h]^2 in z = 0, an n x n grid of squares cut into triangles.
TriMesh flat_patch(int n, double h) {
  TriMesh m;
  std::vector<VertexHandle> v;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) v.push_back(m.add_vertex(Vec3d(-h + 2 * h * i / n, -h + 2 * h * j / n, 0)));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const auto a = v[j * (n + 1) + i], b = v[j * (n + 1) + i + 1];
      const auto c = v[(j + 1) * (n + 1) + i + 1], d = v[(j + 1) * (n + 1) + i];
      m.add_face(a, b, c);
      m.add_face(a, c, d);
    }
  return m;
}

TEST(IncrementalColoring, EqualsTheFullColoringOnExactTiesOfAFlatLattice) {
  // Grid vertices at multiples of 1/32 and lattice sites at multiples of 1/8
  // in x: many vertices are exactly equidistant from two sites (ties go to the
  // lower id), and moves by multiples of 1/32 create new exact ties.
  const TriMesh patch = flat_patch(64, 1.0);
  const std::vector<char> all(patch.n_faces(), 1);
  for (double alpha : {0.0, 0.125}) {
    std::vector<Site> sites = test::lattice_sites(0.25, 1.0);
    IncrementalColoring inc(patch, all, alpha);
    inc.update(sites);
    expect_same_as_full(inc, patch, all, sites, alpha, "lattice");
    int ties = 0;
    for (auto v : patch.vertices()) {
      const int own = inc.coloring().site[v.idx()];
      for (int s = 0; s < static_cast<int>(sites.size()); ++s)
        if (s != own && site_distance(patch.point(v), sites[s], alpha) == inc.coloring().distance[v.idx()]) {
          ++ties;
          break;
        }
    }
    EXPECT_GT(ties, 100) << "alpha " << alpha;
    for (int step = 0; step < 4; ++step) {
      for (int i = step % 2; i < static_cast<int>(sites.size()); i += 2)
        sites[i].position[0] += (step < 2 ? 1 : -1) * 0.03125;
      inc.update(sites);
      expect_same_as_full(inc, patch, all, sites, alpha, "shifted lattice");
    }
  }
}

TEST(IncrementalColoring, FollowsTheNormalGuardWhenSitesFlip) {
  // The thin sheet of NormalGuardKeepsThinSheetSidesApart: the top sites turn
  // to face down (every site then opposes the top: the fallback), and back.
  TriMesh sheet;
  std::vector<Site> sites;
  make_thin_sheet(sheet, sites);
  const int n_top = static_cast<int>(sites.size() / 2);
  const std::vector<char> all(sheet.n_faces(), 1);
  IncrementalColoring inc(sheet, all, 0.0);
  inc.update(sites);
  expect_same_as_full(inc, sheet, all, sites, 0.0, "sheet");
  const int fallback_before = inc.coloring().fallback_vertices;
  for (int i = 0; i < n_top; ++i) sites[i].frame.oz = Vec3d(0, 0, -1);
  inc.update(sites);
  expect_same_as_full(inc, sheet, all, sites, 0.0, "top flipped");
  EXPECT_GT(inc.coloring().fallback_vertices, fallback_before + 100);
  for (int i = 0; i < n_top; ++i) sites[i].frame.oz = Vec3d(0, 0, 1);
  inc.update(sites);
  expect_same_as_full(inc, sheet, all, sites, 0.0, "top back");
  EXPECT_EQ(inc.coloring().fallback_vertices, fallback_before);
}

TEST(Voronoi, RejectsMismatchedInputs) {
  const TriMesh mesh = sphere_mesh(1);
  const std::vector<Site> sites = fibonacci_sites(5);
  EXPECT_THROW(color_vertices(mesh, std::vector<char>(2, 1), sites, 0.0), InvalidInput);
  EXPECT_THROW(color_vertices(mesh, std::vector<char>(mesh.n_faces(), 1), {}, 0.0), InvalidInput);
  VoronoiColoring bad;
  bad.site.assign(3, 0);
  EXPECT_THROW(site_graph(mesh, bad), InvalidInput);
}

}  // namespace
}  // namespace scales
