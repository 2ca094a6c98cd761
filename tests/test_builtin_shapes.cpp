// Built-in test shapes: topology, counts, orientation, shape quality, and the
// errors for bad names and parameters. CGAL validates independently.

#include "engine/core/errors.h"
#include "engine/mesh/cgal_point_map.h"
#include "engine/proxies/builtin_shapes.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/boost/graph/graph_traits_TriMesh_ArrayKernelT.h>
#include <CGAL/boost/graph/helpers.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>

namespace scales {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

bool cgal_self_intersects(const TriMesh& mesh) {
  return CGAL::Polygon_mesh_processing::does_self_intersect(
      mesh, CGAL::parameters::vertex_point_map(CgalPointMap{&mesh}).geom_traits(Kernel()));
}

struct Figures {
  int v = 0, e = 0, f = 0, boundary_loops = 0, boundary_edges = 0, components = 0;
  int chi = 0, genus = 0;
  bool vertex_manifold = true;
  double min_angle_deg = 180, volume = 0;
};

Figures figures(const TriMesh& mesh) {
  Figures out;
  out.v = static_cast<int>(mesh.n_vertices());
  out.e = static_cast<int>(mesh.n_edges());
  out.f = static_cast<int>(mesh.n_faces());
  out.chi = out.v - out.e + out.f;
  std::vector<char> seen(mesh.n_halfedges(), 0);
  for (auto h : mesh.halfedges()) {
    if (!mesh.is_boundary(h)) continue;
    ++out.boundary_edges;
    if (seen[h.idx()]) continue;
    ++out.boundary_loops;
    for (auto c = h; !seen[c.idx()]; c = mesh.next_halfedge_handle(c)) seen[c.idx()] = 1;
  }
  for (auto v : mesh.vertices()) out.vertex_manifold = out.vertex_manifold && mesh.is_manifold(v);
  // Components by flood fill over faces.
  std::vector<int> comp(mesh.n_faces(), -1);
  for (auto f : mesh.faces()) {
    if (comp[f.idx()] >= 0) continue;
    std::vector<FaceHandle> stack{f};
    comp[f.idx()] = out.components;
    while (!stack.empty()) {
      auto g = stack.back();
      stack.pop_back();
      for (auto n : mesh.ff_range(g)) {
        if (comp[n.idx()] < 0) comp[n.idx()] = out.components, stack.push_back(n);
      }
    }
    ++out.components;
  }
  if (out.components == 1) out.genus = (2 - out.chi - out.boundary_loops) / 2;
  for (auto f : mesh.faces()) {
    std::array<Vec3d, 3> p;
    int k = 0;
    for (auto v : mesh.fv_range(f)) p[k++] = mesh.point(v);
    out.volume += OpenMesh::dot(p[0], OpenMesh::cross(p[1], p[2])) / 6.0;
    for (int i = 0; i < 3; ++i) {
      const Vec3d a = (p[(i + 1) % 3] - p[i]).normalized(), b = (p[(i + 2) % 3] - p[i]).normalized();
      const double angle = std::acos(std::clamp(OpenMesh::dot(a, b), -1.0, 1.0)) * 180.0 / M_PI;
      out.min_angle_deg = std::min(out.min_angle_deg, angle);
    }
  }
  return out;
}

//! Every face normal agrees with `outward(point)` (dot > 0).
int faces_against(const TriMesh& mesh, const std::function<Vec3d(const Vec3d&)>& outward) {
  int bad = 0;
  for (auto f : mesh.faces()) {
    std::array<Vec3d, 3> p;
    int k = 0;
    for (auto v : mesh.fv_range(f)) p[k++] = mesh.point(v);
    const Vec3d n = OpenMesh::cross(p[1] - p[0], p[2] - p[0]);
    if (OpenMesh::dot(n, outward((p[0] + p[1] + p[2]) / 3.0)) <= 0) ++bad;
  }
  return bad;
}

void expect_closed(const TriMesh& mesh, const Figures& fig, int genus) {
  EXPECT_EQ(fig.boundary_edges, 0);
  EXPECT_EQ(fig.components, 1);
  EXPECT_TRUE(fig.vertex_manifold);
  EXPECT_EQ(fig.chi, 2 - 2 * genus);
  EXPECT_EQ(fig.genus, genus);
  EXPECT_GT(fig.volume, 0) << "outward orientation";
  EXPECT_TRUE(CGAL::is_closed(mesh));
  EXPECT_FALSE(cgal_self_intersects(mesh));
}

void expect_open_disk(const TriMesh& mesh, const Figures& fig) {
  EXPECT_EQ(fig.components, 1);
  EXPECT_EQ(fig.boundary_loops, 1);
  EXPECT_TRUE(fig.vertex_manifold);
  EXPECT_EQ(fig.chi, 1);
  EXPECT_EQ(fig.genus, 0);
  EXPECT_FALSE(CGAL::is_closed(mesh));
  EXPECT_FALSE(cgal_self_intersects(mesh));
}

TEST(BuiltinShapes, NamesAndParamsAreListed) {
  const std::vector<std::string> expected = {"sphere", "cylinder", "bent_cylinder", "torus", "saddle", "flat_patch"};
  EXPECT_EQ(builtin_shape_names(), expected);
  for (const auto& name : builtin_shape_names()) {
    const auto& params = builtin_shape_params(name);
    EXPECT_FALSE(params.empty()) << name;
    for (const auto& p : params) EXPECT_FALSE(p.doc.empty()) << name << "." << p.name;
  }
}

TEST(BuiltinShapes, SphereIsAnIcosphere) {
  for (int s = 0; s <= 4; ++s) {
    const TriMesh mesh = make_builtin_shape("sphere", {{"subdivisions", s}, {"radius", 2.0}});
    const Figures fig = figures(mesh);
    const int p = 1 << (2 * s);
    EXPECT_EQ(fig.v, 10 * p + 2);
    EXPECT_EQ(fig.f, 20 * p);
    expect_closed(mesh, fig, 0);
    for (auto v : mesh.vertices()) ASSERT_NEAR(mesh.point(v).norm(), 2.0, 1e-12);
  }
  // Default: 4 levels, radius 1. An inscribed polyhedron: volume just below 4/3 pi.
  const TriMesh mesh = make_builtin_shape("sphere", {});
  const Figures fig = figures(mesh);
  EXPECT_EQ(fig.f, 5120);
  const double exact = 4.0 / 3.0 * M_PI;
  EXPECT_LT(fig.volume, exact);
  EXPECT_GT(fig.volume, exact * (1 - 0.005));
  EXPECT_GT(fig.min_angle_deg, 50.0);
  EXPECT_EQ(faces_against(mesh, [](const Vec3d& c) { return c; }), 0);
}

TEST(BuiltinShapes, CylinderIsCappedAndClosed) {
  const double r = 0.5, h = 2.0;
  const int n = 64;
  const int rings = static_cast<int>(std::lround(h / (2 * M_PI * r / n * std::sqrt(3.0) / 2)));
  const TriMesh mesh = make_builtin_shape("cylinder", {});
  const Figures fig = figures(mesh);
  expect_closed(mesh, fig, 0);
  EXPECT_EQ(fig.f, 2 * fig.v - 4);
  int on_wall = 0, on_caps = 0;
  for (auto v : mesh.vertices()) {
    const Vec3d p = mesh.point(v);
    const double radial = std::hypot(p[0], p[1]);
    EXPECT_LE(radial, r + 1e-12);
    if (std::abs(radial - r) < 1e-12) ++on_wall;
    else if (std::abs(std::abs(p[2]) - h / 2) < 1e-12) ++on_caps;
    else ADD_FAILURE() << "vertex " << v.idx() << " neither on the wall nor on a cap";
  }
  EXPECT_EQ(on_wall, n * (rings + 1));
  EXPECT_GT(on_caps, 2 * n);  // caps are filled with concentric rings, not a bare fan
  const double prism = 0.5 * n * r * r * std::sin(2 * M_PI / n) * h;
  EXPECT_NEAR(fig.volume, prism, 0.002 * prism);
  EXPECT_GT(fig.min_angle_deg, 30.0);
  // Explicit rings and segments.
  const TriMesh coarse = make_builtin_shape("cylinder", {{"segments", 12}, {"rings", 5}, {"height", 1.0}});
  const Figures cf = figures(coarse);
  expect_closed(coarse, cf, 0);
  int wall = 0;
  for (auto v : coarse.vertices()) wall += std::abs(std::hypot(coarse.point(v)[0], coarse.point(v)[1]) - 0.5) < 1e-12;
  EXPECT_EQ(wall, 12 * 6);
  EXPECT_EQ(cf.f, 2 * cf.v - 4);
}

TEST(BuiltinShapes, BentCylinderFollowsItsArc) {
  const double r = 0.5, length = 4.0, angle = M_PI / 2;
  const TriMesh mesh = make_builtin_shape("bent_cylinder", {});
  const Figures fig = figures(mesh);
  expect_closed(mesh, fig, 0);
  EXPECT_EQ(fig.f, 2 * fig.v - 4);
  // Pappus: a tube swept along an arc keeps its straight volume.
  const int n = 64;
  const double swept = 0.5 * n * r * r * std::sin(2 * M_PI / n) * length;
  EXPECT_NEAR(fig.volume, swept, 0.003 * swept);
  // Wall vertices stay at distance r from the axis arc (centre (R, 0, 0), in the xz-plane).
  const double bend = length / angle;
  int wall = 0;
  for (auto v : mesh.vertices()) {
    const Vec3d p = mesh.point(v);
    const double to_axis = std::hypot(std::hypot(p[0] - bend, p[2]) - bend, p[1]);
    EXPECT_LE(to_axis, r + 1e-9);
    wall += std::abs(to_axis - r) < 1e-9;
  }
  const int rings = static_cast<int>(std::lround(length / (2 * M_PI * r / n * std::sqrt(3.0) / 2)));
  EXPECT_EQ(wall, n * (rings + 1));
  EXPECT_GT(fig.min_angle_deg, 25.0);
}

TEST(BuiltinShapes, TorusHasGenusOne) {
  const TriMesh mesh = make_builtin_shape("torus", {});
  const Figures fig = figures(mesh);
  expect_closed(mesh, fig, 1);
  const int nu = 64, nv = static_cast<int>(std::lround(64 * std::sqrt(3.0) / 2 * 0.35));
  EXPECT_EQ(fig.v, nu * nv);
  EXPECT_EQ(fig.f, 2 * nu * nv);
  EXPECT_EQ(faces_against(mesh, [](const Vec3d& c) {
              const Vec3d axis = Vec3d(c[0], c[1], 0).normalized() * 1.0;
              return c - axis;
            }),
            0);
  EXPECT_GT(fig.min_angle_deg, 35.0);
  const TriMesh coarse = make_builtin_shape("torus", {{"segments_u", 7}, {"segments_v", 5}, {"minor", 0.5}});
  const Figures cf = figures(coarse);
  expect_closed(coarse, cf, 1);
  EXPECT_EQ(cf.v, 35);
}

TEST(BuiltinShapes, SaddleAndFlatPatchAreOpenDisks) {
  for (const std::string name : {"saddle", "flat_patch"}) {
    const TriMesh mesh = make_builtin_shape(name, {{"resolution", 20}});
    const Figures fig = figures(mesh);
    expect_open_disk(mesh, fig);
    EXPECT_EQ(fig.v, 21 * 21);
    EXPECT_EQ(fig.f, 2 * 20 * 20);
    EXPECT_EQ(fig.boundary_edges, 4 * 20);
    EXPECT_EQ(faces_against(mesh, [](const Vec3d&) { return Vec3d(0, 0, 1); }), 0) << name;
    EXPECT_GT(fig.min_angle_deg, name == "flat_patch" ? 44.9 : 28.0) << name;
    for (auto v : mesh.vertices()) {
      const Vec3d p = mesh.point(v);
      const double z = name == "saddle" ? 0.5 * (p[0] * p[0] - p[1] * p[1]) : 0.0;
      ASSERT_NEAR(p[2], z, 1e-12);
      ASSERT_LE(std::max(std::abs(p[0]), std::abs(p[1])), 1.0 + 1e-12);
    }
  }
}

TEST(BuiltinShapes, AreDeterministic) {
  for (const auto& name : builtin_shape_names()) {
    const TriMesh a = make_builtin_shape(name, {}), b = make_builtin_shape(name, {});
    ASSERT_EQ(a.n_vertices(), b.n_vertices());
    for (auto v : a.vertices()) ASSERT_EQ(a.point(v), b.point(VertexHandle(v.idx()))) << name;
  }
}

//! The ConfigError of `make` must name `key` and contain `also`.
void expect_config_error(const std::function<void()>& make, const std::string& key, const std::string& also) {
  try {
    make();
    ADD_FAILURE() << "no error for " << key;
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.exit_code(), 78);
    EXPECT_NE(msg.find(key), std::string::npos) << msg;
    EXPECT_NE(msg.find(also), std::string::npos) << msg;
  }
}

TEST(BuiltinShapes, BadNamesAndParametersNameTheKey) {
  expect_config_error([] { make_builtin_shape("sphear", {}); }, "mesh:", "sphere, cylinder, bent_cylinder");
  expect_config_error([] { builtin_shape_params("cube"); }, "mesh:", "flat_patch");
  expect_config_error([] { make_builtin_shape("sphere", {{"radus", 1}}); }, "mesh_params.radus",
                      "valid: radius, subdivisions");
  expect_config_error([] { make_builtin_shape("sphere", {{"radius", 0}}); }, "mesh_params.radius", "> 0");
  expect_config_error([] { make_builtin_shape("sphere", {{"subdivisions", 2.5}}); }, "mesh_params.subdivisions",
                      "whole number");
  expect_config_error([] { make_builtin_shape("sphere", {{"subdivisions", 9}}); }, "mesh_params.subdivisions",
                      "<= 8");
  expect_config_error([] { make_builtin_shape("cylinder", {{"segments", 2}}); }, "mesh_params.segments", ">= 3");
  expect_config_error([] { make_builtin_shape("cylinder", {{"height", -1}}); }, "mesh_params.height", "> 0");
  expect_config_error([] { make_builtin_shape("cylinder", {{"radius", NAN}}); }, "mesh_params.radius", "> 0");
  expect_config_error([] { make_builtin_shape("torus", {{"minor", 1.5}}); }, "mesh_params.minor", "< major");
  expect_config_error([] { make_builtin_shape("torus", {{"segments_v", 2}}); }, "mesh_params.segments_v", ">= 3");
  expect_config_error([] { make_builtin_shape("bent_cylinder", {{"bend_angle_deg", 180}, {"length", 1}}); },
                      "mesh_params.bend_angle_deg", "must exceed radius");
  expect_config_error([] { make_builtin_shape("flat_patch", {{"curvature", 1}}); }, "mesh_params.curvature",
                      "valid: size, resolution");
}

}  // namespace
}  // namespace scales
