// Issue 18, item 5: proxy mixes. A role (lateral or other) may list several
// proxies, chosen per region from the seed by weight, or by a vertex
// attribute of the input mesh. Checked here: the config forms and their
// errors, the choice rule itself, and whole runs whose output is read back
// and compared with the rule (proxy id per scale against its site).

#include "engine_fixtures.h"

#include "engine/core/errors.h"
#include "engine/core/scale_random.h"
#include "engine/proxies/builtin_shapes.h"
#include "stages/barrier/proxy_choice.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>

namespace scales {
namespace {

using test::TempDir;
namespace fs = std::filesystem;

const std::string kHead =
    "mesh: builtin:sphere\n"
    "lateral_line:\n"
    "  polyline: [[0, 0, 1], [0, 1, 1]]\n";

std::string config_error(const std::string& text, const fs::path& base = "/nonexistent-base") {
  try {
    parse_config(text, base, {}, "t.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a ConfigError:\n" << text;
  return {};
}

TEST(ProxyMixConfig, TheThreeForms) {
  const Config single = parse_config(kHead + "proxies: {other: builtin:spike}\n", ".", {}, "t.yaml");
  EXPECT_EQ(single.proxies.other.kind, ProxyMix::Kind::single);
  ASSERT_EQ(single.proxies.other.choices.size(), 1u);
  EXPECT_EQ(single.proxies.other.first().builtin, "spike");
  EXPECT_EQ(single.proxies.lateral.first().builtin, "plate");  // the default

  const Config weighted = parse_config(
      kHead + "proxies:\n  other:\n    - {proxy: builtin:plate, weight: 3}\n    - {proxy: builtin:spike}\n", ".", {},
      "t.yaml");
  const ProxyMix& mix = weighted.proxies.other;
  EXPECT_EQ(mix.kind, ProxyMix::Kind::weighted);
  ASSERT_EQ(mix.choices.size(), 2u);
  EXPECT_EQ(mix.choices[0].weight, 3);
  EXPECT_EQ(mix.choices[1].weight, 1);  // the default weight
  EXPECT_EQ(mix.choices[1].proxy.builtin, "spike");

  const Config by = parse_config(kHead +
                                     "proxies:\n  lateral:\n    by_attribute: scaliness\n    proxies:\n"
                                     "      - {proxy: builtin:plate, below: 0.3}\n"
                                     "      - {proxy: builtin:ring, below: 0.7}\n"
                                     "      - {proxy: builtin:spike}\n",
                                 ".", {}, "t.yaml");
  const ProxyMix& attribute = by.proxies.lateral;
  EXPECT_EQ(attribute.kind, ProxyMix::Kind::by_attribute);
  EXPECT_EQ(attribute.attribute, "scaliness");
  ASSERT_EQ(attribute.choices.size(), 3u);
  EXPECT_EQ(attribute.choices[0].below, 0.3);
  EXPECT_EQ(attribute.choices[1].below, 0.7);
  EXPECT_TRUE(std::isinf(attribute.choices[2].below));
  EXPECT_EQ(run_proxy_specs(by.proxies).size(), 4u);  // three lateral, then the other
}

TEST(ProxyMixConfig, ErrorsNameTheEntryLineAndColumn) {
  EXPECT_EQ(config_error(kHead + "proxies:\n  other: []\n"),
            "t.yaml:5:10: proxies.other: expected a non-empty list of {proxy: ...} entries (got a list of 0)");
  EXPECT_EQ(config_error(kHead + "proxies:\n  other:\n    - {proxy: builtin:plate, weight: 0}\n"),
            "t.yaml:6:38: proxies.other[0].weight: must be > 0 (got 0)");
  EXPECT_EQ(config_error(kHead + "proxies:\n  other:\n    - {proxy: builtin:plat}\n"),
            "t.yaml:6:15: proxies.other[0].proxy: unknown built-in proxy 'plat' (did you mean 'plate'?)");
  EXPECT_EQ(config_error(kHead + "proxies:\n  other:\n    - {weight: 2}\n"),
            "t.yaml:6:7: proxies.other[0].proxy: required");
  EXPECT_EQ(config_error(kHead + "proxies:\n  other:\n    - {proxy: builtin:plate, below: 2}\n"),
            "t.yaml:6:30: proxies.other[0].below: unknown key (valid: proxy, weight)");
  const std::string by = kHead + "proxies:\n  other:\n    by_attribute: a\n    proxies:\n";
  EXPECT_EQ(config_error(by + "      - {proxy: builtin:plate}\n      - {proxy: builtin:spike}\n"),
            "t.yaml:8:9: proxies.other.proxies[0].below: required on every entry but the last");
  EXPECT_EQ(config_error(by + "      - {proxy: builtin:plate, below: 1}\n      - {proxy: builtin:spike, below: 2}\n"),
            "t.yaml:9:39: proxies.other.proxies[1].below: the last entry takes every value above the others: "
            "leave 'below' out");
  EXPECT_EQ(config_error(by + "      - {proxy: builtin:plate, below: 1}\n      - {proxy: builtin:ring, below: 1}\n"
                              "      - {proxy: builtin:spike}\n"),
            "t.yaml:9:38: proxies.other.proxies[1].below: must be above the previous entry's (1) (got 1)");
  EXPECT_EQ(config_error(kHead + "proxies:\n  other: {proxies: [{proxy: builtin:plate}]}\n"),
            "t.yaml:5:10: proxies.other.by_attribute: required (the PLY vertex property that chooses the proxy)");
  // 255 proxies at most: proxy_id 255 is the kept surface.
  std::string many = kHead + "proxies:\n  other:\n";
  for (int i = 0; i < 255; ++i) many += "    - {proxy: builtin:plate}\n";
  EXPECT_EQ(config_error(many),
            "t.yaml:5:3: proxies: 256 proxies in all (lateral and other), more than the 255 a run may have");
}

TEST(ProxyChoice, WeightsShareTheRegionsAndDependOnlyOnSeedAndRegion) {
  ProxyMix mix;
  mix.kind = ProxyMix::Kind::weighted;
  mix.choices.assign(3, ProxyChoice{});
  mix.choices[0].weight = 1;
  mix.choices[1].weight = 2;
  mix.choices[2].weight = 5;
  std::vector<int> count(3, 0);
  const int n = 80000;
  for (int r = 0; r < n; ++r) {
    const int pick = choose_proxy(mix, 4, r, 7, 0.0) - 4;
    ASSERT_GE(pick, 0);
    ASSERT_LT(pick, 3);
    ++count[pick];
    EXPECT_EQ(choose_proxy(mix, 4, r, 7, 0.0), pick + 4);  // a pure function
  }
  // Shares 1/8, 2/8, 5/8 within 5 standard deviations.
  const double expected[3] = {n / 8.0, 2 * n / 8.0, 5 * n / 8.0};
  for (int i = 0; i < 3; ++i) {
    const double p = expected[i] / n;
    EXPECT_NEAR(count[i], expected[i], 5 * std::sqrt(n * p * (1 - p))) << i;
  }
  // Another seed, other picks.
  int differ = 0;
  for (int r = 0; r < 1000; ++r) differ += choose_proxy(mix, 0, r, 7, 0.0) != choose_proxy(mix, 0, r, 8, 0.0);
  EXPECT_GT(differ, 300);
}

TEST(ProxyChoice, AttributeBoundsAreHalfOpen) {
  ProxyMix mix;
  mix.kind = ProxyMix::Kind::by_attribute;
  mix.choices.assign(3, ProxyChoice{});
  mix.choices[0].below = 0.3;
  mix.choices[1].below = 0.7;
  EXPECT_EQ(choose_proxy(mix, 1, 0, 1, -5.0), 1);
  EXPECT_EQ(choose_proxy(mix, 1, 0, 1, 0.2999), 1);
  EXPECT_EQ(choose_proxy(mix, 1, 0, 1, 0.3), 2);
  EXPECT_EQ(choose_proxy(mix, 1, 0, 1, 0.6999), 2);
  EXPECT_EQ(choose_proxy(mix, 1, 0, 1, 0.7), 3);
  EXPECT_EQ(choose_proxy(mix, 1, 0, 1, 1e9), 3);
}

//! Per scale id of an output: its proxy id.
std::map<int, int> proxy_per_scale(const MeshData& data) {
  std::map<int, int> out;
  const auto& scale_id = data.face_properties.at("scale_id");
  const auto& proxy_id = data.face_properties.at("proxy_id");
  for (std::size_t f = 0; f < scale_id.size(); ++f) {
    if (scale_id[f] < 0) continue;
    const auto [it, inserted] = out.emplace(static_cast<int>(scale_id[f]), static_cast<int>(proxy_id[f]));
    EXPECT_EQ(it->second, static_cast<int>(proxy_id[f])) << "scale " << scale_id[f] << " has two proxy ids";
  }
  return out;
}

//! The input's topology, for expect_sound_output.
Topology sphere_topology() {
  return compute_topology(make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 4}}));
}

const std::string kSphereRun =
    "mesh_params: {radius: 1.0, subdivisions: 4}\n"
    "lateral_line:\n"
    "  polyline: [[0, -1, 0], [0.7071, -0.7071, 0], [1, 0, 0], [0.7071, 0.7071, 0], [0, 1, 0]]\n"
    "scales: {gamma: 0.22}\n";

TEST(ProxyMixRuns, AWeightedMixPlacesEachProxyAtItsShare) {
  TempDir dir;
  const Config config = test::config_from_yaml(
      "mesh: builtin:sphere\n" + kSphereRun +
      "proxies:\n  lateral: builtin:spine_long\n  other:\n    - {proxy: builtin:plate, weight: 1}\n"
      "    - {proxy: builtin:spike, weight: 1}\n");
  const test::EngineRun run = test::run_engine(config, dir, "weighted");
  test::expect_sound_output(run, sphere_topology());
  const MeshData data = read_mesh(run.output);
  const std::map<int, int> proxy = proxy_per_scale(data);
  // Ids: 0 the lateral proxy, 1 and 2 the other mix's entries; the report
  // lists all three proxies and how many regions each took.
  std::vector<int> placed(3, 0);
  for (const auto& [scale, id] : proxy) {
    ASSERT_GE(id, 0);
    ASSERT_LT(id, 3);
    ++placed[id];
    if (id > 0) {
      EXPECT_EQ(id, choose_proxy(config.proxies.other, 1, scale, config.seed, 0.0));
    }
  }
  const auto& per_proxy = run.report["regions"]["per_proxy"].array();
  ASSERT_EQ(per_proxy.size(), 3u);
  EXPECT_EQ(run.report["proxies"].array().size(), 3u);
  EXPECT_GT(placed[1], 0);
  EXPECT_GT(placed[2], 0);
  const int others = per_proxy[1].integer() + per_proxy[2].integer();
  EXPECT_NEAR(per_proxy[1].integer(), others / 2.0, 4 * std::sqrt(others / 4.0));
}

//! The unit sphere as a PLY with a vertex property `band` = z.
fs::path banded_sphere(const TempDir& dir) {
  const TriMesh mesh = make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 4}});
  const fs::path file = dir / "banded.ply";
  std::ofstream out(file);
  out << "ply\nformat ascii 1.0\nelement vertex " << mesh.n_vertices()
      << "\nproperty double x\nproperty double y\nproperty double z\nproperty float band\nelement face "
      << mesh.n_faces() << "\nproperty list uchar int vertex_indices\nend_header\n";
  out.precision(17);
  for (const VertexHandle v : mesh.vertices()) {
    const Vec3d p = mesh.point(v);
    out << p[0] << ' ' << p[1] << ' ' << p[2] << ' ' << p[2] << '\n';
  }
  for (const FaceHandle f : mesh.faces()) {
    out << 3;
    for (const VertexHandle v : mesh.fv_range(f)) out << ' ' << v.idx();
    out << '\n';
  }
  return file;
}

TEST(ProxyMixRuns, AnAttributeMixFollowsTheBandsOfTheProperty) {
  TempDir dir;
  const fs::path mesh = banded_sphere(dir);
  const fs::path sites = dir / "sites.ply";
  const Config config = test::config_from_yaml(
      "mesh: " + mesh.string() + "\n" + kSphereRun.substr(kSphereRun.find("lateral_line")) +
      "proxies:\n  other:\n    by_attribute: band\n    proxies:\n"
      "      - {proxy: builtin:plate, below: -0.3}\n      - {proxy: builtin:spike, below: 0.3}\n"
      "      - {proxy: builtin:ring}\n");
  const test::EngineRun run = test::run_engine(config, dir, "out");
  test::expect_sound_output(run, sphere_topology());
  const MeshData data = read_mesh(run.output);
  // Each scale's proxy against the band of its base: the mean z of its
  // weld vertices (height 0) lies in the proxy's band, up to a region's
  // size (the site is inside its region, the rule uses the site's value).
  const auto& scale_id = data.face_properties.at("scale_id");
  const auto& proxy_id = data.face_properties.at("proxy_id");
  std::map<int, std::pair<double, int>> base_z;  // scale -> (sum z, count)
  std::map<int, int> proxy;
  for (const FaceHandle f : data.mesh.faces()) {
    const int id = static_cast<int>(scale_id[f.idx()]);
    if (id < 0) continue;
    proxy[id] = static_cast<int>(proxy_id[f.idx()]);
    for (const VertexHandle v : data.mesh.fv_range(f))
      if (data.vertex_properties.at("height")[v.idx()] == 0) {
        base_z[id].first += data.mesh.point(v)[2];
        base_z[id].second += 1;
      }
  }
  const double reach = 0.22;  // about a region's radius: gamma
  std::vector<int> used(4, 0);
  for (const auto& [id, p] : proxy) {
    ++used[p];
    if (p == 0) continue;  // the lateral plate
    const double z = base_z[id].first / base_z[id].second;
    const double lo = p == 1 ? -2 : p == 2 ? -0.3 : 0.3, hi = p == 1 ? -0.3 : p == 2 ? 0.3 : 2;
    EXPECT_GT(z, lo - reach) << "scale " << id << " proxy " << p;
    EXPECT_LT(z, hi + reach) << "scale " << id << " proxy " << p;
  }
  EXPECT_GT(used[1], 10);
  EXPECT_GT(used[2], 10);
  EXPECT_GT(used[3], 10);
}

TEST(ProxyMixRuns, AnAttributeTheMeshLacksIsAConfigError) {
  TempDir dir;
  const fs::path config_file = dir / "c.yaml";
  std::ofstream(config_file) << "mesh: builtin:sphere\n" << kSphereRun
                             << "proxies:\n  other: {by_attribute: band, proxies: [{proxy: builtin:plate}]}\n";
  const auto r = test::run_scales({"validate", config_file.string()}, dir);
  EXPECT_EQ(r.exit_code, 78) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("proxies.other.by_attribute: builtin:sphere has no vertex property 'band' (present: "
                               "none)"),
            std::string::npos)
      << r.stderr_text;
}

}  // namespace
}  // namespace scales
