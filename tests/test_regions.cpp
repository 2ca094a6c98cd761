// Regions handed to section 4: every growth face in exactly one region, every
// region a disk with one counter-clockwise boundary loop, and the repairs of
// non-disk regions (two pieces, pinched at a vertex, annuli around a handle).

#include "engine/mesh/site_coloring.h"
#include "stages/barrier/regions.h"
#include "stages/barrier/voronoi.h"

#include "engine/core/errors.h"
#include "engine/io/dumps.h"
#include "engine/io/mesh_io.h"
#include "engine/proxies/builtin_shapes.h"
#include "tests/helpers.h"
#include "tests/squamation_fixtures.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>

namespace scales {
namespace {

//! Checks that region k is a disk whose boundary is one simple loop with the
//! region on its left, counter-clockwise against the region's normals.
void expect_disk(const Regions& regions, int k) {
  const TriMesh& m = regions.surface;
  const Region& reg = regions[k];
  SCOPED_TRACE("region " + std::to_string(k));
  ASSERT_FALSE(reg.faces.empty());
  std::set<int> verts;
  int boundary_halfedges = 0;
  Vec3d normal(0, 0, 0);
  for (int f : reg.faces) {
    ASSERT_EQ(regions.face_region[f], k);
    for (auto h : m.fh_range(FaceHandle(f))) {
      verts.insert(m.from_vertex_handle(h).idx());
      const auto g = m.face_handle(m.opposite_halfedge_handle(h));
      boundary_halfedges += !g.is_valid() || regions.face_region[g.idx()] != k;
    }
    auto h = m.halfedge_handle(FaceHandle(f));
    const Vec3d a = m.point(m.from_vertex_handle(h)), b = m.point(m.to_vertex_handle(h));
    const Vec3d c = m.point(m.to_vertex_handle(m.next_halfedge_handle(h)));
    normal += OpenMesh::cross(b - a, c - a);
  }
  const int F = static_cast<int>(reg.faces.size());
  const int E = (3 * F + boundary_halfedges) / 2;
  EXPECT_EQ(static_cast<int>(verts.size()) - E + F, 1) << "Euler characteristic";
  // One loop through every boundary halfedge, visiting no vertex twice.
  ASSERT_EQ(static_cast<int>(reg.boundary.size()), boundary_halfedges);
  ASSERT_GE(reg.boundary.size(), 3u);
  EXPECT_EQ(std::set<int>(reg.boundary.begin(), reg.boundary.end()).size(), reg.boundary.size());
  Vec3d loop_area(0, 0, 0);
  for (std::size_t i = 0; i < reg.boundary.size(); ++i) {
    const VertexHandle u(reg.boundary[i]), v(reg.boundary[(i + 1) % reg.boundary.size()]);
    const auto h = m.find_halfedge(u, v);
    ASSERT_TRUE(h.is_valid()) << "loop step " << u.idx() << " -> " << v.idx() << " is no mesh edge";
    ASSERT_TRUE(m.face_handle(h).is_valid());
    ASSERT_EQ(regions.face_region[m.face_handle(h).idx()], k) << "region not on the left";
    loop_area += OpenMesh::cross(m.point(u), m.point(v));
  }
  EXPECT_GT(OpenMesh::dot(loop_area, normal), 0.0) << "loop is not counter-clockwise";
}

void expect_all_disks(const RegionsResult& r, const std::vector<char>& growth) {
  const Regions& g = r.regions;
  ASSERT_EQ(g.face_region.size(), g.surface.n_faces());
  std::vector<int> owners(g.surface.n_faces(), 0);
  for (std::size_t k = 0; k < g.size(); ++k) {
    EXPECT_EQ(g[k].id, static_cast<int>(k));
    for (int f : g[k].faces) ++owners[f];
    expect_disk(g, static_cast<int>(k));
  }
  for (std::size_t f = 0; f < owners.size(); ++f) {
    ASSERT_EQ(owners[f], growth[f] ? 1 : 0) << "face " << f;
    ASSERT_EQ(g.face_region[f] >= 0, static_cast<bool>(growth[f])) << "face " << f;
  }
}

TEST(Regions, SphereRegionsAreDisksWithCounterClockwiseLoops) {
  const TriMesh mesh = test::sphere_mesh(4);
  std::vector<Site> sites = test::fibonacci_sites(150, 1.0, 0.4);
  for (int i = 0; i < 150; i += 10) sites[i].lateral = true;
  for (double alpha : {0.0, 0.12}) {
    std::vector<char> growth(mesh.n_faces());
    for (auto f : mesh.faces()) growth[f.idx()] = mesh.calc_face_centroid(f)[2] > -0.6;
    const VoronoiColoring c = color_vertices(mesh, growth, sites, alpha);
    const RestrictedVoronoi rvd = subdivide_by_coloring(mesh, growth, c, sites, alpha);
    std::vector<char> rvd_growth(rvd.face_region.size());
    for (std::size_t f = 0; f < rvd_growth.size(); ++f) rvd_growth[f] = rvd.face_region[f] >= 0;
    const RegionsResult r = extract_regions(rvd, sites);
    ASSERT_EQ(r.regions.surface.n_faces(), rvd.mesh.n_faces());
    expect_all_disks(r, rvd_growth);
    EXPECT_EQ(r.orphaned_faces, 0);
    EXPECT_LT(r.faces_reassigned, static_cast<int>(rvd.mesh.n_faces() / 100));
    // Dense ids in site order; lateral sites keep the lateral proxy.
    int dropped = 0;
    std::size_t k = 0;
    for (std::size_t s = 0; s < sites.size(); ++s) {
      bool has = false;
      for (int f : rvd.face_region) has = has || f == static_cast<int>(s);
      if (!has) {
        ++dropped;
        continue;
      }
      ASSERT_LT(k, r.regions.size());
      const Region& reg = r.regions[k++];
      EXPECT_EQ(reg.site.position, sites[s].position);
      EXPECT_EQ(reg.site.lateral, sites[s].lateral);
    }
    EXPECT_EQ(k, r.regions.size());
    EXPECT_EQ(dropped, r.empty_dropped);
    EXPECT_GT(dropped, 10);  // the sites below z = -0.6 have no growth faces

    // The regions' surface is the subdivided surface.
    ASSERT_EQ(r.regions.surface.n_faces(), rvd.mesh.n_faces());
    ASSERT_EQ(r.regions.surface.n_vertices(), rvd.mesh.n_vertices());
    for (auto v : rvd.mesh.vertices()) ASSERT_EQ(r.regions.surface.point(v), rvd.mesh.point(v));
  }
}

//! A flat patch split into regions by a function of the face centroid.
RestrictedVoronoi patch_regions(int resolution, const std::function<int(double, double)>& region_at) {
  RestrictedVoronoi rvd;
  rvd.mesh = make_builtin_shape("flat_patch", {{"size", 2.0}, {"resolution", double(resolution)}});
  for (auto f : rvd.mesh.faces()) {
    const auto c = rvd.mesh.calc_face_centroid(f);
    rvd.face_region.push_back(region_at(c[0], c[1]));
  }
  return rvd;
}

Site site_at(double x, double y) {
  Site s;
  s.position = Vec3d(x, y, 0);
  return s;
}

TEST(Regions, TwoPieceRegionHandsTheStrayPieceToItsNeighbour) {
  // Three columns; a 2x2-cell island of region 0 inside region 1.
  const double h = 2.0 / 12;
  auto region_at = [&](double x, double y) {
    if (x > -h && x < h && y > 0.2 && y < 0.2 + 2 * h) return 0;
    return std::min(2, static_cast<int>((x + 1) / (2.0 / 3)));
  };
  const RestrictedVoronoi rvd = patch_regions(12, region_at);
  const int island = static_cast<int>(std::count_if(rvd.mesh.faces().begin(), rvd.mesh.faces().end(), [&](FaceHandle f) {
    const auto c = rvd.mesh.calc_face_centroid(f);
    return c[0] > -h && c[0] < h && c[1] > 0.2 && c[1] < 0.2 + 2 * h;
  }));
  ASSERT_EQ(island, 8);
  const std::vector<Site> sites = {site_at(-2.0 / 3, 0), site_at(0, -0.5), site_at(2.0 / 3, 0)};
  const RegionsResult r = extract_regions(rvd, sites);
  EXPECT_EQ(r.split_components, 1);
  EXPECT_EQ(r.faces_reassigned, island);
  EXPECT_EQ(r.orphaned_faces, 0);
  ASSERT_EQ(r.regions.size(), 3u);
  expect_all_disks(r, std::vector<char>(rvd.mesh.n_faces(), 1));
  EXPECT_EQ(r.regions[1].faces.size(), 12u * 4 * 2);  // the whole middle column
}

TEST(Regions, PinchedRegionIsRepaired) {
  // Region 0: a ring of cells whose ends touch at one vertex; it encloses one
  // cell of region 1, which is thus in two pieces.
  const double h = 2.0 / 6;
  const std::set<std::pair<int, int>> ring = {{1, 2}, {1, 1}, {2, 1}, {3, 1}, {3, 2}, {3, 3}, {2, 3}};
  auto region_at = [&](double x, double y) {
    const int i = static_cast<int>((x + 1) / h), j = static_cast<int>((y + 1) / h);
    return ring.count({i, j}) ? 0 : 1;
  };
  const RestrictedVoronoi rvd = patch_regions(6, region_at);
  const std::vector<Site> sites = {site_at(-1 + 3.5 * h, -1 + 2.5 * h), site_at(0.9, -0.9)};
  const RegionsResult r = extract_regions(rvd, sites);
  EXPECT_GE(r.pinched, 1);
  EXPECT_GE(r.split_components, 1);
  EXPECT_GT(r.faces_reassigned, 0);
  ASSERT_EQ(r.regions.size(), 2u);
  expect_all_disks(r, std::vector<char>(rvd.mesh.n_faces(), 1));
}

TEST(Regions, AnnuliAroundTheTorusHandleAreCut) {
  // Six slices of a torus tube: each region is an annulus around the handle.
  RestrictedVoronoi rvd;
  rvd.mesh = make_builtin_shape("torus", {{"major", 1.0}, {"minor", 0.35}, {"segments_u", 48}});
  const int n = 6;
  std::vector<Site> sites;
  for (int k = 0; k < n; ++k) {
    const double u = 2 * M_PI * (k + 0.5) / n;
    sites.push_back(site_at(1.35 * std::cos(u), 1.35 * std::sin(u)));
  }
  for (auto f : rvd.mesh.faces()) {
    const auto c = rvd.mesh.calc_face_centroid(f);
    double u = std::atan2(c[1], c[0]);
    if (u < 0) u += 2 * M_PI;
    rvd.face_region.push_back(std::min(n - 1, static_cast<int>(u / (2 * M_PI / n))));
  }
  const RegionsResult r = extract_regions(rvd, sites);
  EXPECT_EQ(r.annuli + r.bad_euler, n);
  EXPECT_EQ(r.annuli, n);
  EXPECT_GT(r.faces_reassigned, 0);
  EXPECT_EQ(r.orphaned_faces, 0);
  ASSERT_EQ(r.regions.size(), static_cast<std::size_t>(n));
  expect_all_disks(r, std::vector<char>(rvd.mesh.n_faces(), 1));
}

TEST(Regions, RejectsBadIds) {
  RestrictedVoronoi rvd = patch_regions(2, [](double, double) { return 3; });
  EXPECT_THROW(extract_regions(rvd, {site_at(0, 0)}), InvalidInput);
  rvd.face_region.pop_back();
  EXPECT_THROW(extract_regions(rvd, {site_at(0, 0)}), InvalidInput);
}

TEST(Dumps, SitesAndRegionsPlyHaveTheDocumentedProperties) {
  test::TempDir dir;
  std::vector<Site> sites = test::fibonacci_sites(7);
  sites[3].lateral = true;
  write_sites_ply(dir / "sites.ply", sites);
  const std::string bytes = test::read_bytes(dir / "sites.ply");
  const auto end = bytes.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  const std::string header = bytes.substr(0, end);
  for (const char* p : {"element vertex 7", "property float ox_x", "property float oy_z", "property float oz_z",
                        "property uchar lateral", "binary_little_endian"})
    EXPECT_NE(header.find(p), std::string::npos) << p;
  const std::size_t record = 12 * 4 + 1;
  ASSERT_EQ(bytes.size(), end + 11 + 7 * record);
  const char* rec3 = bytes.data() + end + 11 + 3 * record;
  float oz[3];
  std::memcpy(oz, rec3 + 9 * 4, sizeof oz);
  EXPECT_NEAR(oz[2], sites[3].frame.oz[2], 1e-6);
  EXPECT_EQ(rec3[12 * 4], 1);
  EXPECT_EQ(bytes[end + 11 + 2 * record + 12 * 4], 0);

  const RestrictedVoronoi rvd = patch_regions(4, [](double x, double) { return x < 0 ? 0 : -1; });
  const RegionsResult r = extract_regions(rvd, {site_at(-0.5, 0)});
  write_regions_ply(dir / "regions.ply", r.regions);
  const std::string rb = test::read_bytes(dir / "regions.ply");
  const auto rend = rb.find("end_header\n");
  ASSERT_NE(rend, std::string::npos);
  EXPECT_NE(rb.find("property int region_id"), std::string::npos);
  const std::size_t nv = r.regions.surface.n_vertices(), nf = r.regions.surface.n_faces();
  ASSERT_EQ(rb.size(), rend + 11 + nv * 24 + nf * 17);
  int in_region = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    int id;
    std::memcpy(&id, rb.data() + rend + 11 + nv * 24 + f * 17 + 13, 4);
    ASSERT_EQ(id, r.regions.face_region[f]);
    in_region += id == 0;
  }
  EXPECT_EQ(in_region, 16);
  EXPECT_THROW(write_sites_ply(dir / "missing" / "x.ply", sites), CannotWrite);
}

}  // namespace
}  // namespace scales
