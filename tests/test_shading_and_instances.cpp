// Issue 18, items 2 and 3: the shading attributes of the mesh output (per
// vertex `height`, per face `scale_rand`, proxy_id 255 on the kept surface)
// and the instancing point set (`--instances`). Every figure is read back
// from the written files and checked against what it must be independently:
// the seeded draw, the mesh's own scale ids, the proxy mapped by the instance.

#include "engine_fixtures.h"

#include "engine/core/scale_random.h"
#include "engine/io/instances.h"
#include "engine/proxies/proxy.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cstring>
#include <fstream>
#include <map>

namespace scales {
namespace {

using test::TempDir;
namespace fs = std::filesystem;

//! The sphere with its lower half kept as surface (a half_space growth region).
std::string half_sphere_yaml(double gamma, const std::string& extra = "") {
  return "mesh: builtin:sphere\n"
         "mesh_params: {radius: 1.0, subdivisions: 4}\n"
         "growth_region: {kind: half_space, point: [0, 0, -0.2], normal: [0, 0, 1]}\n"
         "lateral_line:\n"
         "  polyline: [[0, -1, 0], [0.7071, -0.7071, 0], [1, 0, 0], [0.7071, 0.7071, 0], [0, 1, 0]]\n"
         "scales: {gamma: " + std::to_string(gamma) + "}\n" + extra;
}

struct ShadedOutput {
  MeshData data;
  std::vector<int> scale_id;
  std::vector<int> proxy_id;
  std::vector<double> scale_rand;
  std::vector<double> height;
};

ShadedOutput read_shaded(const fs::path& file) {
  ShadedOutput out;
  out.data = read_mesh(file);
  const auto& faces = out.data.face_properties;
  for (const double v : faces.at("scale_id")) out.scale_id.push_back(static_cast<int>(v));
  for (const double v : faces.at("proxy_id")) out.proxy_id.push_back(static_cast<int>(v));
  out.scale_rand = faces.at("scale_rand");
  out.height = out.data.vertex_properties.at("height");
  return out;
}

//! Checks the attribute rules on an output: heights in [0, 1], 0 on every
//! vertex of the kept surface, 1 at each scale's top; one scale_rand per
//! scale, the seeded draw; the kept surface proxy 255 and scale_rand 0.
void expect_shading_rules(const ShadedOutput& out, std::uint64_t seed, bool top_is_exactly_one) {
  const TriMesh& mesh = out.data.mesh;
  ASSERT_EQ(out.height.size(), mesh.n_vertices());
  ASSERT_EQ(out.scale_rand.size(), mesh.n_faces());
  std::map<int, double> top;
  int kept_faces = 0;
  for (const FaceHandle f : mesh.faces()) {
    const int id = out.scale_id[f.idx()];
    if (id < 0) {
      ++kept_faces;
      EXPECT_EQ(out.proxy_id[f.idx()], kSurfaceProxyId);
      EXPECT_EQ(out.scale_rand[f.idx()], 0.0);
      for (const VertexHandle v : mesh.fv_range(f)) EXPECT_EQ(out.height[v.idx()], 0.0) << "kept vertex " << v.idx();
      continue;
    }
    EXPECT_LT(out.proxy_id[f.idx()], kSurfaceProxyId);
    EXPECT_EQ(out.scale_rand[f.idx()], static_cast<float>(scale_uniform(seed, id, ScaleDraw::shading)));
    EXPECT_GE(out.scale_rand[f.idx()], 0.0);
    EXPECT_LT(out.scale_rand[f.idx()], 1.0);
    for (const VertexHandle v : mesh.fv_range(f)) {
      const double h = out.height[v.idx()];
      EXPECT_GE(h, 0.0);
      EXPECT_LE(h, 1.0);
      top[id] = std::max(top[id], h);
    }
  }
  EXPECT_GT(kept_faces, 0);
  ASSERT_FALSE(top.empty());
  for (const auto& [id, h] : top) {
    if (top_is_exactly_one) {
      EXPECT_EQ(h, 1.0) << "scale " << id;
    } else {
      EXPECT_GT(h, 0.5) << "scale " << id;
    }
  }
}

TEST(ShadingAttributes, HeightScaleRandAndTheKeptSurface) {
  TempDir dir;
  const test::EngineRun run = test::run_engine(test::config_from_yaml(half_sphere_yaml(0.3)), dir, "shaded");
  const ShadedOutput out = read_shaded(run.output);
  expect_shading_rules(out, 1, true);
  // The weld: a vertex shared by a scale face and a kept-surface face is 0.
  EXPECT_EQ(static_cast<int>(test::scale_ids(out.data).size()), run.report["scales"]["placed"].integer());
}

TEST(ShadingAttributes, AnotherSeedDrawsOtherValues) {
  TempDir dir;
  const ShadedOutput one = read_shaded(
      test::run_engine(test::config_from_yaml(half_sphere_yaml(0.3)), dir, "seed1").output);
  const ShadedOutput two = read_shaded(
      test::run_engine(test::config_from_yaml(half_sphere_yaml(0.3, "seed: 2\n")), dir, "seed2").output);
  expect_shading_rules(two, 2, true);
  // Same squamation? Not necessarily (the seed also drives the spawning);
  // the draw of a given scale id differs between the seeds.
  std::map<int, double> first, second;
  for (std::size_t f = 0; f < one.scale_id.size(); ++f)
    if (one.scale_id[f] >= 0) first[one.scale_id[f]] = one.scale_rand[f];
  for (std::size_t f = 0; f < two.scale_id.size(); ++f)
    if (two.scale_id[f] >= 0) second[two.scale_id[f]] = two.scale_rand[f];
  int differ = 0, common = 0;
  for (const auto& [id, value] : first)
    if (second.count(id)) ++common, differ += second[id] != value;
  ASSERT_GT(common, 10);
  EXPECT_GT(differ, common * 9 / 10);
}

TEST(ShadingAttributes, LoopSubdivisionCarriesThem) {
  TempDir dir;
  const test::EngineRun run = test::run_engine(
      test::config_from_yaml(half_sphere_yaml(0.4, "output: {subdivision_levels: 1}\n")), dir, "subdivided");
  const ShadedOutput out = read_shaded(run.output);
  // Heights are interpolated along the parent edges: still in [0, 1], 0 on
  // the kept surface, and every scale keeps its top vertex at 1.
  expect_shading_rules(out, 1, true);
}

TEST(ShadingAttributes, TheReaderSeesThePropertiesInThePlyHeader) {
  TempDir dir;
  const test::EngineRun run = test::run_engine(test::config_from_yaml(half_sphere_yaml(0.4)), dir, "header");
  const std::string bytes = test::read_bytes(run.output);
  const std::string header = bytes.substr(0, bytes.find("end_header"));
  EXPECT_NE(header.find("property double z\nproperty float height\nelement face"), std::string::npos) << header;
  EXPECT_NE(header.find("property uchar proxy_id\nproperty float scale_rand\n"), std::string::npos) << header;
}

// ------------------------------------------------------------ instances

TEST(InstancePoints, TheQuaternionTurnsTheAxesOntoTheFrame) {
  EXPECT_EQ(frame_quaternion(Frame{}), (std::array<double, 4>{0, 0, 0, 1}));
  // A frame turned about an oblique axis: the quaternion must take each
  // proxy axis onto the frame's, and have w >= 0.
  const Eigen::Matrix3d r = Eigen::AngleAxisd(2.5, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  Frame frame;
  frame.ox = Vec3d(r(0, 0), r(1, 0), r(2, 0));
  frame.oy = Vec3d(r(0, 1), r(1, 1), r(2, 1));
  frame.oz = Vec3d(r(0, 2), r(1, 2), r(2, 2));
  const auto q = frame_quaternion(frame);
  EXPECT_GE(q[3], 0.0);
  const Eigen::Quaterniond quaternion(q[3], q[0], q[1], q[2]);
  EXPECT_NEAR(quaternion.norm(), 1.0, 1e-12);
  EXPECT_TRUE((quaternion * Eigen::Vector3d::UnitX()).isApprox(r.col(0), 1e-12));
  EXPECT_TRUE((quaternion * Eigen::Vector3d::UnitY()).isApprox(r.col(1), 1e-12));
  EXPECT_TRUE((quaternion * Eigen::Vector3d::UnitZ()).isApprox(r.col(2), 1e-12));
}

//! One point of the instancing PLY.
struct Instance {
  Eigen::Vector3d position, normal;
  Eigen::Quaterniond orient;
  double pscale = 0;
  Eigen::Vector3d scale{0, 0, 0};
  int scale_id = -1, proxy_id = -1;
  float scale_rand = 0;
};

//! Reads the instancing point set with its documented layout (the mesh
//! reader wants faces), checking the header line by line.
std::vector<Instance> read_instances(const fs::path& file) {
  const std::string bytes = test::read_bytes(file);
  const std::size_t end = bytes.find("end_header\n");
  EXPECT_NE(end, std::string::npos);
  const std::string header = bytes.substr(0, end);
  const std::string properties =
      "property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n"
      "property float nz\nproperty list uchar float orient\nproperty float pscale\nproperty list uchar float scale\n"
      "property int scale_id\n"
      "property uchar proxy_id\nproperty float scale_rand\n";
  EXPECT_NE(header.find("format binary_little_endian 1.0\n"), std::string::npos);
  EXPECT_NE(header.find(properties), std::string::npos) << header;
  const std::size_t count_at = header.find("element vertex ") + 15;
  const int count = std::stoi(header.substr(count_at));
  const char* at = bytes.data() + end + 11;
  auto take_float = [&] {
    float v;
    std::memcpy(&v, at, 4);
    at += 4;
    return v;
  };
  std::vector<Instance> out(count);
  for (Instance& p : out) {
    for (int k = 0; k < 3; ++k) p.position[k] = take_float();
    for (int k = 0; k < 3; ++k) p.normal[k] = take_float();
    EXPECT_EQ(*at, 4);
    ++at;
    const float x = take_float(), y = take_float(), z = take_float(), w = take_float();
    p.orient = Eigen::Quaterniond(w, x, y, z);
    p.pscale = take_float();
    EXPECT_EQ(*at, 3);
    ++at;
    for (int k = 0; k < 3; ++k) p.scale[k] = take_float();
    std::int32_t id;
    std::memcpy(&id, at, 4);
    at += 4;
    p.scale_id = id;
    p.proxy_id = static_cast<unsigned char>(*at++);
    p.scale_rand = take_float();
  }
  EXPECT_EQ(at, bytes.data() + bytes.size());
  return out;
}

constexpr const char* kProxy = "spine_long";

//! The instancing set of a run, with the output it came with: every point
//! maps the proxy onto its scale.
void check_instances_map_the_proxy_onto_its_scale(double rotate_deg, const std::string& variation = "") {
  TempDir dir;
  RunOptions options;
  options.instances = dir / "instances.ply";
  const std::string proxies = std::string("proxies: {lateral: builtin:") + kProxy + ", other: builtin:" + kProxy +
                              ", rotate_deg: " +
                              std::to_string(rotate_deg) + variation + "}\n";
  const test::EngineRun run = test::run_engine(test::config_from_yaml(half_sphere_yaml(0.3, proxies)), dir, "inst",
                                               2, {}, options);
  const std::vector<Instance> points = read_instances(*options.instances);
  const ShadedOutput out = read_shaded(run.output);
  ASSERT_EQ(static_cast<int>(points.size()), run.report["scales"]["placed"].integer());
  EXPECT_EQ(run.report["instances"]["points"].integer(), static_cast<int>(points.size()));

  // The mesh's scales: their proxy, scale_rand and raised vertices.
  std::map<int, int> proxy_of;
  std::map<int, double> rand_of;
  std::map<int, std::vector<Eigen::Vector3d>> raised_of;
  const TriMesh& mesh = out.data.mesh;
  for (const FaceHandle f : mesh.faces()) {
    const int id = out.scale_id[f.idx()];
    if (id < 0) continue;
    proxy_of[id] = out.proxy_id[f.idx()];
    rand_of[id] = out.scale_rand[f.idx()];
    for (const VertexHandle v : mesh.fv_range(f))
      if (out.height[v.idx()] > 0.3) {
        const Vec3d& q = mesh.point(v);
        raised_of[id].emplace_back(q[0], q[1], q[2]);
      }
  }
  // The raised part of the proxy, in the proxy file's axes: spine_long is
  // long along its x axis, so a turn of the frame shows.
  const Proxy spine = make_builtin_proxy(kProxy);
  double top = 0;
  for (const VertexHandle v : spine.mesh.vertices()) top = std::max(top, spine.mesh.point(v)[2]);
  std::vector<Eigen::Vector3d> raised;
  for (const VertexHandle v : spine.mesh.vertices()) {
    const Vec3d& q = spine.mesh.point(v);
    if (q[2] > 0.5 * top) raised.emplace_back(q[0], q[1], q[2]);
  }
  ASSERT_GT(raised.size(), 10u);

  const double gamma = 0.3;
  int previous = -1, fitting = 0;
  for (const Instance& p : points) {
    EXPECT_GT(p.scale_id, previous);  // region order, one point per scale
    previous = p.scale_id;
    ASSERT_TRUE(proxy_of.count(p.scale_id)) << p.scale_id;
    EXPECT_EQ(p.proxy_id, proxy_of[p.scale_id]);
    EXPECT_EQ(p.scale_rand, static_cast<float>(rand_of[p.scale_id]));
    EXPECT_NEAR(p.orient.norm(), 1.0, 1e-6);
    EXPECT_EQ(p.scale[0], 1.0);
    EXPECT_EQ(p.scale[1], 1.0);
    if (variation.empty()) {
      EXPECT_EQ(p.scale[2], 1.0);
    } else {
      EXPECT_NE(p.scale[2], 1.0);
    }
    // The normal is the instance's +z, and points out of the unit sphere.
    EXPECT_TRUE((p.orient * Eigen::Vector3d::UnitZ()).isApprox(p.normal, 1e-5));
    EXPECT_NEAR(p.normal.dot(p.position.normalized()), 1.0, 0.05);
    // The instance sits near the sphere (on the site's tangent plane).
    EXPECT_NEAR(p.position.norm(), 1.0, 0.1 * gamma);
    // The raised part of the proxy, mapped by the instance, lies on the
    // scale's raised part: the median distance to the nearest raised output
    // vertex, less what the bending explains. The instance is rigid on the
    // site's tangent plane while the scale bends with the unit sphere, so a
    // point at distance rho from the site and height h misses by about
    // rho^2 / 2 + h rho (up to 0.15 gamma here).
    const std::vector<Eigen::Vector3d>& scale = raised_of[p.scale_id];
    if (scale.empty()) continue;
    std::vector<double> miss;
    for (const Eigen::Vector3d& q : raised) {
      const Eigen::Vector3d mapped = p.position + p.pscale * (p.orient * p.scale.cwiseProduct(q));
      double best = 1e30;
      for (const Eigen::Vector3d& s : scale) best = std::min(best, (mapped - s).norm());
      const double rho = p.pscale * std::hypot(q[0], q[1]), h = p.pscale * q[2];
      miss.push_back(best - (0.5 * rho * rho + h * rho));
    }
    std::nth_element(miss.begin(), miss.begin() + miss.size() / 2, miss.end());
    fitting += miss[miss.size() / 2] < 0.05 * gamma;
  }
  // The few scales lowered by the resolution of intersections stand lower
  // than their instance.
  EXPECT_GE(fitting, static_cast<int>(points.size()) * 9 / 10) << "of " << points.size();
}

TEST(InstancePoints, OnePerPlacedScaleMappingTheProxyOntoItsScale) { check_instances_map_the_proxy_onto_its_scale(0); }

TEST(InstancePoints, ARotatedProxyIsInstancedAsItsFileHasIt) { check_instances_map_the_proxy_onto_its_scale(90); }

TEST(InstancePoints, TheyFollowTheSeededVariation) {
  // Turn, size and height per scale: the instances carry all three.
  check_instances_map_the_proxy_onto_its_scale(
      0, ", variation: {rotation_deg: 60, size: 0.3, height: 0.4}");
}

TEST(InstancePoints, TheCommandLineRefusesWhatCannotBeWritten) {
  TempDir dir;
  const fs::path config = dir / "c.yaml";
  {
    std::ofstream(config) << half_sphere_yaml(0.4);
  }
  const auto stopped = test::run_scales({"run", config.string(), "-o", (dir / "o.ply").string(), "--instances",
                                         (dir / "i.ply").string(), "--stop-after", "cvt"},
                                        dir);
  EXPECT_EQ(stopped.exit_code, 64) << stopped.stderr_text;
  EXPECT_NE(stopped.stderr_text.find("--instances"), std::string::npos) << stopped.stderr_text;
  const auto obj = test::run_scales(
      {"run", config.string(), "-o", (dir / "o.ply").string(), "--instances", (dir / "i.obj").string()}, dir);
  EXPECT_EQ(obj.exit_code, 78) << obj.stderr_text;
  EXPECT_NE(obj.stderr_text.find("the instancing point set is a PLY file"), std::string::npos) << obj.stderr_text;
  const auto same = test::run_scales(
      {"run", config.string(), "-o", (dir / "o.ply").string(), "--instances", (dir / "o.ply").string()}, dir);
  EXPECT_EQ(same.exit_code, 78) << same.stderr_text;
  EXPECT_FALSE(fs::exists(dir / "o.ply"));
  EXPECT_FALSE(fs::exists(dir / "i.obj"));
}

TEST(InstancePoints, TheRaisedPartOfABuiltInProxyIsWrittenWithoutItsSkirt) {
  TempDir dir;
  const auto raised = test::run_scales({"proxy", "plate", "--raised-only", "-o", (dir / "raised.ply").string()}, dir);
  ASSERT_EQ(raised.exit_code, 0) << raised.stderr_text;
  const MeshData data = read_mesh(dir / "raised.ply");
  const Proxy whole = make_builtin_proxy("plate");
  int whole_raised = 0;
  for (const FaceHandle f : whole.mesh.faces()) {
    bool up = false;
    for (const VertexHandle v : whole.mesh.fv_range(f)) up = up || whole.mesh.point(v)[2] > 0;
    whole_raised += up;
  }
  // Exactly the faces of the proxy that rise above z = 0, with their UVs.
  EXPECT_EQ(static_cast<int>(data.mesh.n_faces()), whole_raised);
  EXPECT_LT(whole_raised, static_cast<int>(whole.mesh.n_faces()));
  for (const FaceHandle f : data.mesh.faces()) {
    bool up = false;
    for (const VertexHandle v : data.mesh.fv_range(f)) up = up || data.mesh.point(v)[2] > 0;
    EXPECT_TRUE(up);
  }
  const Topology t = compute_topology(data.mesh);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.boundary_loops, 1);
}

}  // namespace
}  // namespace scales
