// Built-in proxies (paper section 4): each passes the proxy checks and has the
// stated topology and shape; its footprint is large enough for the fit (4.1)
// of every region shape the CVT makes, its skirt graded; the committed OBJ
// files match the generator; and check_proxy rejects each kind of unusable
// proxy with a message naming it.

#include "engine/core/errors.h"
#include "engine/core/region_error.h"
#include "engine/mesh/cgal_point_map.h"
#include "engine/proxies/builtin_shapes.h"
#include "engine/proxies/proxy.h"
#include "graph/region_chain.h"
#include "helpers.h"
#include "region_fixtures.h"
#include "stages/region/fit.h"
#include "stages/region/flatten.h"
#include "stages/region/prepare_proxy.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/convex_hull_2.h>
#include <CGAL/boost/graph/graph_traits_TriMesh_ArrayKernelT.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

namespace scales {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
constexpr double kSafety = 0.05;

int boundary_loop_count(const TriMesh& mesh) {
  std::vector<char> seen(mesh.n_halfedges(), 0);
  int loops = 0;
  for (auto h : mesh.halfedges()) {
    if (!mesh.is_boundary(h) || seen[h.idx()]) continue;
    ++loops;
    for (auto c = h; !seen[c.idx()]; c = mesh.next_halfedge_handle(c)) seen[c.idx()] = 1;
  }
  return loops;
}

int component_count(const TriMesh& mesh) {
  std::vector<char> seen(mesh.n_faces(), 0);
  int n = 0;
  for (auto f : mesh.faces()) {
    if (seen[f.idx()]) continue;
    ++n;
    std::vector<FaceHandle> stack{f};
    seen[f.idx()] = 1;
    while (!stack.empty()) {
      auto g = stack.back();
      stack.pop_back();
      for (auto m : mesh.ff_range(g)) {
        if (!seen[m.idx()]) seen[m.idx()] = 1, stack.push_back(m);
      }
    }
  }
  return n;
}

std::array<Vec3d, 3> corners(const TriMesh& mesh, FaceHandle f) {
  std::array<Vec3d, 3> p;
  int k = 0;
  for (auto v : mesh.fv_range(f)) p[k++] = mesh.point(v);
  return p;
}

double min_angle_deg(const std::array<Vec3d, 3>& p) {
  double out = 180;
  for (int i = 0; i < 3; ++i) {
    const Vec3d a = (p[(i + 1) % 3] - p[i]).normalized(), b = (p[(i + 2) % 3] - p[i]).normalized();
    out = std::min(out, std::acos(std::clamp(OpenMesh::dot(a, b), -1.0, 1.0)) * 180 / M_PI);
  }
  return out;
}

//! The raised part of a proxy (its faces with a vertex above z = 0) in xy:
//! its vertices, its 3D-area centroid and the largest distance from it.
struct RaisedExtent {
  std::vector<Vec2d> points;
  Vec2d centroid{0, 0};
  double reach = 0;
};
RaisedExtent raised_extent(const TriMesh& mesh) {
  RaisedExtent out;
  double area = 0;
  for (auto f : mesh.faces()) {
    const auto p = corners(mesh, f);
    if (std::max({p[0][2], p[1][2], p[2][2]}) <= 0) continue;
    const double a = 0.5 * ((p[1] - p[0]) % (p[2] - p[0])).norm();
    const Vec3d m = (p[0] + p[1] + p[2]) / 3.0;
    out.centroid += a * Vec2d(m[0], m[1]);
    area += a;
    for (const Vec3d& q : p) out.points.emplace_back(q[0], q[1]);
  }
  out.centroid /= area;
  for (const Vec2d& q : out.points) out.reach = std::max(out.reach, (q - out.centroid).norm());
  return out;
}

//! The convex hull in xy of `points` (counter-clockwise), by CGAL.
std::vector<Vec2d> hull_of(const std::vector<Vec2d>& points) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  std::vector<K::Point_2> in, out;
  for (const Vec2d& q : points) in.emplace_back(q[0], q[1]);
  CGAL::convex_hull_2(in.begin(), in.end(), std::back_inserter(out));
  std::vector<Vec2d> loop;
  for (const auto& q : out) loop.emplace_back(q.x(), q.y());
  return loop;
}

//! xy distance from p to the boundary of the convex polygon `loop`, and whether p is inside it.
double to_boundary(const std::vector<Vec2d>& loop, const Vec2d& p, bool& inside) {
  inside = true;
  double d = 1e9;
  for (std::size_t i = 0; i < loop.size(); ++i) {
    const Vec2d a = loop[i], e = loop[(i + 1) % loop.size()] - a;
    inside = inside && e[0] * (p - a)[1] - e[1] * (p - a)[0] >= 0;
    const double t = std::clamp(((p - a) | e) / e.sqrnorm(), 0.0, 1.0);
    d = std::min(d, (p - a - t * e).norm());
  }
  return d;
}

//! The distance the skirt's grading follows (SkirtLayout::distance): from
//! the raised part, or for an overhanging proxy from the hull of what lies
//! at or below reach_above, and inside that hull, where the skirt is hidden
//! under the overhang, from its boundary or the base (where the raised part
//! leaves the skirt), whichever is nearer.
std::function<double(const Vec2d&)> grading_distance(const Proxy& proxy, const RaisedExtent& raised) {
  if (!std::isfinite(proxy.reach_above)) {
    return [points = raised.points](const Vec2d& m) {
      double d = 1e9;
      for (const Vec2d& q : points) d = std::min(d, (m - q).norm());
      return d;
    };
  }
  std::vector<Vec2d> kept, base;
  for (auto f : proxy.mesh.faces()) {
    const auto p = corners(proxy.mesh, f);
    if (std::max({p[0][2], p[1][2], p[2][2]}) <= 0) continue;
    for (const Vec3d& q : p) {
      if (q[2] <= proxy.reach_above) kept.emplace_back(q[0], q[1]);
      if (q[2] <= 0) base.emplace_back(q[0], q[1]);
    }
  }
  return [kept = hull_of(kept), base = hull_of(base)](const Vec2d& m) {
    bool inside = false, in_base = false;
    const double edge = to_boundary(kept, m, inside);
    if (!inside) return edge;
    const double to_base = to_boundary(base, m, in_base);
    return std::min(edge, in_base ? 0.0 : to_base);
  };
}

//! A copy of `mesh` through its face lists, every face reversed when `flip`.
TriMesh rebuilt(const TriMesh& mesh, bool flip) {
  TriMesh out;
  for (auto v : mesh.vertices()) out.add_vertex(mesh.point(v));
  for (auto f : mesh.faces()) {
    std::vector<VertexHandle> vs;
    for (auto v : mesh.fv_range(f)) vs.push_back(VertexHandle(v.idx()));
    if (flip) std::reverse(vs.begin(), vs.end());
    EXPECT_TRUE(out.add_face(vs).is_valid());
  }
  return out;
}

//! check_proxy on `mesh` must throw InvalidInput (exit 65) naming `where` and saying `what`.
void expect_rejected(const TriMesh& mesh, double safety, const std::string& what) {
  Proxy proxy;
  proxy.name = "bad";
  proxy.mesh = mesh;
  try {
    check_proxy(proxy, safety, "bad.obj");
    ADD_FAILURE() << "accepted; expected: " << what;
  } catch (const InvalidInput& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.exit_code(), 65);
    EXPECT_EQ(msg.rfind("bad.obj: ", 0), 0u) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

TEST(Proxies, NamesAreTheEight) {
  const std::vector<std::string> expected = {"plate",      "spike",          "four_prong", "ring",
                                             "spine_long", "spine_serrated", "shingle",    "keeled_shingle"};
  EXPECT_EQ(builtin_proxy_names(), expected);
  EXPECT_THROW(make_builtin_proxy("plait"), ConfigError);
}

TEST(Proxies, EveryBuiltinIsAUsableProxy) {
  for (const auto& name : builtin_proxy_names()) {
    SCOPED_TRACE(name);
    const Proxy proxy = make_builtin_proxy(name);
    const TriMesh& mesh = proxy.mesh;
    EXPECT_EQ(proxy.name, name);
    EXPECT_NO_THROW(check_proxy(proxy, kSafety, name));

    // Topology: one piece, one boundary loop, genus from V - E + F = 2 - 2g - b.
    const int chi = static_cast<int>(mesh.n_vertices() - mesh.n_edges() + mesh.n_faces());
    EXPECT_EQ(component_count(mesh), 1);
    EXPECT_EQ(boundary_loop_count(mesh), 1);
    const int genus = (2 - chi - 1) / 2;
    EXPECT_EQ(genus, name == "ring" ? 1 : 0);
    EXPECT_EQ(proxy.genus, genus);
    for (auto v : mesh.vertices()) EXPECT_TRUE(mesh.is_manifold(v));
    EXPECT_GE(mesh.n_faces(), 200u);
    EXPECT_LE(mesh.n_faces(), 2500u);
    if (name == "plate") {  // the default proxy: its size drives the output's and the deform's
      EXPECT_GE(mesh.n_faces(), 600u);
      EXPECT_LE(mesh.n_faces(), 900u);
    }

    // Geometry: rim exactly at z = 0 on a square [-R, R]^2, nothing below.
    double half = 0;
    for (auto v : mesh.vertices()) {
      if (mesh.is_boundary(v)) half = std::max({half, std::abs(mesh.point(v)[0]), std::abs(mesh.point(v)[1])});
    }
    double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9, zmax = 0;
    for (auto v : mesh.vertices()) {
      const Vec3d p = mesh.point(v);
      EXPECT_GE(p[2], 0.0);
      EXPECT_LE(std::max(std::abs(p[0]), std::abs(p[1])), half + 1e-12);
      if (mesh.is_boundary(v)) {
        EXPECT_EQ(p[2], 0.0);
        EXPECT_NEAR(std::max(std::abs(p[0]), std::abs(p[1])), half, 1e-12);
      }
      zmax = std::max(zmax, p[2]);
      if (p[2] > 1e-9) {
        xmin = std::min(xmin, p[0]), xmax = std::max(xmax, p[0]);
        ymin = std::min(ymin, p[1]), ymax = std::max(ymax, p[1]);
      }
    }
    // The footprint rule: with c the raised part's area centroid and r its
    // reach from c (in xy), R covers a 3:1 rhombus that encloses the disk of
    // radius r about c (which reaches sqrt(10) r from c), and is not much more.
    const RaisedExtent raised = raised_extent(mesh);
    const double offset = std::max(std::abs(raised.centroid[0]), std::abs(raised.centroid[1]));
    EXPECT_GE(half, offset + std::sqrt(10.0) * raised.reach);
    EXPECT_LE(half, offset + 4.0 * raised.reach);
    EXPECT_GT(zmax, 0.2);
    // The raised part is longer along y (the direction of greater anisotropy),
    // but for the imbricate scales, whose length runs along x (o_x, the flow)
    // so that each row's rears lie over the next row's fronts.
    if (name.find("shingle") != std::string::npos) {
      EXPECT_GT(xmax - xmin, 1.2 * (ymax - ymin));
    } else {
      EXPECT_GT(ymax - ymin, 1.2 * (xmax - xmin));
    }

    // Orientation: faces run the rim counter-clockwise from +z, and the region
    // between the surface and z = 0 has positive volume (sum of z * projected area).
    double volume = 0;
    int safe = 0, skirt = 0;
    double skirt_angle = 180, raised_angle = 180;
    for (auto f : mesh.faces()) {
      const auto p = corners(mesh, f);
      const double area_xy = 0.5 * ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]));
      volume += area_xy * (p[0][2] + p[1][2] + p[2][2]) / 3.0;
      const double top = std::max({p[0][2], p[1][2], p[2][2]});
      safe += top <= kSafety;
      if (top == 0.0) {
        ++skirt;
        EXPECT_GT(area_xy, 0.0) << "flat skirt face " << f.idx() << " faces down";
        skirt_angle = std::min(skirt_angle, min_angle_deg(p));
      } else {
        raised_angle = std::min(raised_angle, min_angle_deg(p));
      }
    }
    EXPECT_GT(volume, 0.01);
    EXPECT_GT(safe, 100);
    EXPECT_GT(skirt, 100);
    EXPECT_GT(skirt_angle, 20.5);   // Delaunay refinement guarantees ~20.7 deg
    EXPECT_GT(raised_angle, 12.0);  // the worst are the spine tips
    std::cout << name << ": V " << mesh.n_vertices() << " F " << mesh.n_faces() << ", footprint [-" << half << ", "
              << half << "]^2, skirt min angle " << skirt_angle << ", raised min angle " << raised_angle
              << ", height " << zmax << "\n";

    // A graded skirt: fine next to the raised part (edges at most h + 0.8 d
    // at distance d from it, see grading_distance, h = 0.15, or 0.3 under
    // an overhanging proxy's hidden skin; d is measured here up to one fine
    // edge, as the generator sizes the skirt by a first, unit-square pass's
    // raised part), several times coarser at the rim of the footprint.
    const double fine = std::isfinite(proxy.reach_above) ? 0.3 : 0.15;
    const auto distance_of = grading_distance(proxy, raised);
    double outer_sum = 0, near_sum = 0;
    int outer = 0, near = 0;
    for (auto f : mesh.faces()) {
      const auto p = corners(mesh, f);
      if (std::max({p[0][2], p[1][2], p[2][2]}) != 0.0) continue;
      const double longest = std::max({(p[1] - p[0]).norm(), (p[2] - p[1]).norm(), (p[0] - p[2]).norm()});
      const Vec3d m = (p[0] + p[1] + p[2]) / 3.0;
      const double d = distance_of(Vec2d(m[0], m[1]));
      EXPECT_LE(longest, fine + 0.8 * (d + fine) + 1e-9) << "skirt face " << f.idx() << " at distance " << d;
      if (d < 0.1) near_sum += longest, ++near;
      bool on_rim = false;
      for (auto v : mesh.fv_range(f)) on_rim = on_rim || mesh.is_boundary(v);
      if (on_rim) outer_sum += longest, ++outer;
    }
    ASSERT_GT(near, 0);
    ASSERT_GT(outer, 0);
    // (the hidden skin starts twice as coarse, up to the same bound at the rim)
    EXPECT_GT(outer_sum / outer, (std::isfinite(proxy.reach_above) ? 2.5 : 3.0) * near_sum / near);

    // UVs: planar, the footprint onto [0, 1]^2, one per corner.
    ASSERT_TRUE(proxy.has_uv);
    ASSERT_TRUE(mesh.has_halfedge_texcoords2D());
    for (auto f : mesh.faces()) {
      for (auto h : mesh.fh_range(f)) {
        const Vec3d p = mesh.point(mesh.to_vertex_handle(h));
        EXPECT_NEAR(mesh.texcoord2D(h)[0], 0.5 * (p[0] + 1), 1e-12);
        EXPECT_NEAR(mesh.texcoord2D(h)[1], 0.5 * (p[1] + 1), 1e-12);
      }
    }

    EXPECT_FALSE(CGAL::Polygon_mesh_processing::does_self_intersect(
        mesh, CGAL::parameters::vertex_point_map(CgalPointMap{&mesh}).geom_traits(Kernel())));

    // Deterministic.
    const Proxy again = make_builtin_proxy(name);
    ASSERT_EQ(again.mesh.n_vertices(), mesh.n_vertices());
    for (auto v : mesh.vertices()) ASSERT_EQ(again.mesh.point(VertexHandle(v.idx())), mesh.point(v));
  }
}

//! A zig-zag cell: the rhombus with half-diagonals a (x) and b (y), each side
//! cut into `pieces`, its inner vertices pushed alternately out and in along
//! the side's normal, as the boundary of a discrete Voronoi cell runs along
//! the refined surface's edges.
FlatRegion zigzag_region(double a, double b, int pieces, double amplitude) {
  const Vec2d c[4] = {{0, -b}, {a, 0}, {0, b}, {-a, 0}};
  FlatRegion r;
  r.region_id = 3;
  for (int s = 0; s < 4; ++s) {
    const Vec2d e = c[(s + 1) % 4] - c[s];
    const Vec2d n = Vec2d(e[1], -e[0]).normalized();
    for (int i = 0; i < pieces; ++i) {
      const double push = i == 0 ? 0.0 : (i % 2 ? amplitude : -0.3 * amplitude) * e.norm() / pieces;
      r.boundary.push_back(static_cast<int>(r.uv.size()));
      r.uv.push_back(c[s] + e * (static_cast<double>(i) / pieces) + n * push);
    }
  }
  return r;
}

TEST(Proxies, FootprintFitsDiamondsAndZigZagCells) {
  // The region shapes of paper Figs. 5-6 and 4.1: alpha > 0 diamonds up to 3:1
  // (along y as the CVT makes them, and along x), a 3:1 hexagon, zig-zag cells.
  // Each fit must succeed, and so must the whole chain on the 3:1 diamond.
  const std::vector<std::pair<std::string, test::RegionCase>> cases = {
      {"3:1 diamond along y", test::diamond_case(0.4, 1.2, 8)},
      {"3:1 diamond along x", test::diamond_case(1.2, 0.4, 8)},
      {"2:1 diamond", test::diamond_case(0.5, 1.0, 8)},
      {"3:1 hexagon", test::hexagon_case(4, 1.0, Vec3d(0, 0, 0), 2.6)}};
  const std::vector<std::pair<std::string, FlatRegion>> cells = {
      {"3:1 zig-zag diamond", zigzag_region(0.3, 0.9, 6, 0.3)},
      {"2:1 zig-zag diamond", zigzag_region(0.4, 0.8, 5, 0.4)}};
  std::vector<std::pair<std::string, FlatRegion>> flats = cells;
  for (const auto& [what, c] : cases) flats.emplace_back(what, flatten(c.surface, c.region));
  for (const auto& name : builtin_proxy_names()) {
    const Proxy proxy = make_builtin_proxy(name);
    // The default safety height, and 0: the whole raised part must be enclosed.
    for (const double safety : {kSafety, 0.0}) {
      const PreparedProxy p = prepare_proxy(proxy, 0, safety);
      for (const auto& [what, flat] : flats) {
        SCOPED_TRACE(name + ", safety " + std::to_string(safety) + ", " + what);
        FitResult f;
        try {
          f = fit(p, flat);
        } catch (const RegionError& e) {
          ADD_FAILURE() << e.what();
          continue;
        }
        // The fitted boundary lies strictly inside the footprint.
        double reach = 0;
        for (int v : flat.boundary) {
          const Vec2d q = f.similarity.apply(flat.uv[v]);
          reach = std::max({reach, std::abs(q[0]), std::abs(q[1])});
        }
        EXPECT_LT(reach, p.bbox_max[0]);
        EXPECT_GT(f.clearance, 0.0);
      }
    }
    SCOPED_TRACE(name + ": the whole chain on the 3:1 diamond");
    const test::RegionCase& c = cases[0].second;
    const PreparedProxy p = prepare_proxy(proxy, 0, kSafety);
    ScalePatch s;
    try {
      s = synthesize_region(c.surface, c.region, p);
    } catch (const RegionError& e) {
      ADD_FAILURE() << e.what();
      continue;
    }
    const std::vector<int> loop = test::triangle_boundary_from(s.triangles, 0);
    ASSERT_EQ(loop.size(), c.region.boundary.size());
    for (std::size_t i = 0; i < loop.size(); ++i) EXPECT_EQ(s.global_id[loop[i]], c.region.boundary[i]);
  }
}

//! Vertices and faces (0-based) of a plain OBJ file.
struct ObjContent {
  std::vector<Vec3d> v;
  std::vector<std::array<int, 3>> f;
};
ObjContent read_obj(const std::filesystem::path& file) {
  ObjContent out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      Vec3d p;
      s >> p[0] >> p[1] >> p[2];
      out.v.push_back(p);
    } else if (tag == "f") {
      std::array<int, 3> t{};
      for (int& i : t) {
        std::string corner;
        s >> corner;
        i = std::stoi(corner.substr(0, corner.find('/'))) - 1;
      }
      out.f.push_back(t);
    }
  }
  return out;
}

TEST(Proxies, CommittedObjFilesMatchTheGenerator) {
  for (const auto& name : builtin_proxy_names()) {
    SCOPED_TRACE(name);
    const auto file = test::source_path("configs/proxies/" + name + ".obj");
    ASSERT_TRUE(std::filesystem::exists(file));
    EXPECT_LT(std::filesystem::file_size(file), 256u * 1024u);
    const ObjContent obj = read_obj(file);
    const TriMesh mesh = make_builtin_proxy(name).mesh;
    ASSERT_EQ(obj.v.size(), mesh.n_vertices());
    ASSERT_EQ(obj.f.size(), mesh.n_faces());
    for (auto v : mesh.vertices()) ASSERT_LE((obj.v[v.idx()] - mesh.point(v)).norm(), 1e-9) << "vertex " << v.idx();
    for (auto f : mesh.faces()) {
      std::array<int, 3> t{};
      int k = 0;
      for (auto v : mesh.fv_range(f)) t[k++] = v.idx();
      ASSERT_EQ(obj.f[f.idx()], t) << "face " << f.idx();
    }
    // And the file loads as a user's proxy would.
    const Proxy loaded = load_proxy(file, kSafety);
    EXPECT_EQ(loaded.name, name);
    EXPECT_EQ(loaded.genus, name == "ring" ? 1 : 0);
    EXPECT_EQ(loaded.mesh.n_faces(), mesh.n_faces());
  }
}

TEST(Proxies, CheckRejectsARimVertexAboveZero) {
  TriMesh mesh = make_builtin_proxy("plate").mesh;
  for (auto v : mesh.vertices()) {
    if (mesh.is_boundary(v)) {
      mesh.point(v)[2] = 0.01;
      break;
    }
  }
  expect_rejected(mesh, kSafety, "is not at z = 0");
}

TEST(Proxies, CheckRejectsAVertexBelowZero) {
  TriMesh mesh = make_builtin_proxy("spike").mesh;
  for (auto v : mesh.vertices()) {
    if (!mesh.is_boundary(v) && mesh.point(v)[2] == 0.0) {
      mesh.point(v)[2] = -0.01;
      break;
    }
  }
  expect_rejected(mesh, kSafety, "is below z = 0");
}

TEST(Proxies, CheckRejectsAnUpsideDownProxy) {
  const TriMesh& mesh = make_builtin_proxy("ring").mesh;
  Proxy same;
  same.mesh = rebuilt(mesh, false);
  EXPECT_NO_THROW(check_proxy(same, kSafety, "same.obj"));
  expect_rejected(rebuilt(mesh, true), kSafety, "upside down: its face normals point down");
}

TEST(Proxies, CheckRejectsAProxyWithoutSafeFaces) {
  // A pyramid standing on its rim: every face touches the apex, nothing to cut.
  TriMesh tent;
  const VertexHandle a = tent.add_vertex({-1, -1, 0}), b = tent.add_vertex({1, -1, 0}),
                     c = tent.add_vertex({1, 1, 0}), d = tent.add_vertex({-1, 1, 0}),
                     top = tent.add_vertex({0, 0, 1});
  tent.add_face(a, b, top);
  tent.add_face(b, c, top);
  tent.add_face(c, d, top);
  tent.add_face(d, a, top);
  expect_rejected(tent, kSafety, "has no safe face");
  // With a threshold above the apex the same mesh passes: the check is about safety alone.
  Proxy proxy;
  proxy.mesh = tent;
  EXPECT_NO_THROW(check_proxy(proxy, 1.5, "tent"));
  // A built-in proxy whose safety height is below its skirt has no safe face either.
  expect_rejected(make_builtin_proxy("plate").mesh, -0.01, "has no safe face");
}

TEST(Proxies, CheckRejectsTwoBoundaryLoops) {
  TriMesh mesh = make_builtin_proxy("plate").mesh;
  // Punch a hole in the skirt: remove one interior face at z = 0.
  for (auto f : mesh.faces()) {
    bool interior_flat = true;
    for (auto v : mesh.fv_range(f)) interior_flat = interior_flat && !mesh.is_boundary(v) && mesh.point(v)[2] == 0.0;
    if (interior_flat) {
      mesh.delete_face(f, false);
      break;
    }
  }
  mesh.garbage_collection();
  expect_rejected(mesh, kSafety, "has 2 boundary loops");
}

TEST(Proxies, CheckRejectsClosedAndFlatMeshes) {
  expect_rejected(make_builtin_shape("sphere", {{"subdivisions", 1}}), kSafety, "is closed");
  expect_rejected(make_builtin_shape("flat_patch", {{"resolution", 4}}), kSafety, "no vertex is above z = 0");
  expect_rejected(TriMesh(), kSafety, "has no faces");
}

TEST(Proxies, LoadProxyNamesTheFile) {
  test::TempDir dir;
  EXPECT_THROW(load_proxy(dir / "missing.obj", kSafety), MissingFile);
  // An upside-down proxy written as OBJ: the error names the file.
  const TriMesh flipped = rebuilt(make_builtin_proxy("spike").mesh, true);
  std::ostringstream obj;
  obj.precision(17);
  for (auto v : flipped.vertices()) obj << "v " << flipped.point(v)[0] << " " << flipped.point(v)[1] << " " << flipped.point(v)[2] << "\n";
  for (auto f : flipped.faces()) {
    obj << "f";
    for (auto v : flipped.fv_range(f)) obj << " " << v.idx() + 1;
    obj << "\n";
  }
  const auto file = dir.write("flipped.obj", obj.str());
  try {
    load_proxy(file, kSafety);
    ADD_FAILURE() << "accepted an upside-down proxy";
  } catch (const InvalidInput& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("upside down"), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace scales
