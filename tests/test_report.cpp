// The run report's header (graph/report.h): the config hash covers the
// effective config after --set and every input file's bytes, and not the
// thread count; the header records the program version, the seed and the
// effective config with every key resolved, defaults included.

#include "engine/config/config.h"
#include "engine_fixtures.h"
#include "graph/report.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace scales {
namespace {

using test::JsonValue;
using test::TempDir;

//! A config in `dir` reading a mesh, a lateral-line file and a proxy file
//! from there (parse_config checks only that they exist).
struct FileConfig {
  TempDir dir;
  FileConfig() {
    dir.write("mesh.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    dir.write("line.obj", "v 0 0 0\nv 1 0 0\nl 1 2\n");
    dir.write("proxy.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  }
  std::string yaml() const {
    return "mesh: mesh.obj\n"
           "lateral_line: {file: line.obj}\n"
           "proxies: {other: [{proxy: proxy.obj, weight: 2}, {proxy: builtin:plate}]}\n";
  }
  Config load(const std::vector<std::string>& sets = {}) const {
    return parse_config(yaml(), dir.path(), sets, "<report test>");
  }
};

TEST(ReportHash, SameInputsSameHashForAnyThreadCount) {
  const FileConfig f;
  const std::string hash = config_hash(f.load());
  EXPECT_EQ(hash.size(), 16u);
  EXPECT_EQ(config_hash(f.load()), hash);
  EXPECT_EQ(config_hash(f.load({"threads=1"})), hash);
  EXPECT_EQ(config_hash(f.load({"threads=7"})), hash);
}

TEST(ReportHash, ASetChangesIt) {
  const FileConfig f;
  const std::string hash = config_hash(f.load());
  EXPECT_NE(config_hash(f.load({"scales.gamma=0.2"})), hash);
  EXPECT_NE(config_hash(f.load({"seed=2"})), hash);
  EXPECT_NE(config_hash(f.load({"proxies.variation.height=0.1"})), hash);
  // A --set that gives a key its default value changes nothing.
  EXPECT_EQ(config_hash(f.load({"scales.gamma=0.1"})), hash);
}

TEST(ReportHash, EveryInputFilesBytesChangeIt) {
  for (const char* name : {"mesh.obj", "line.obj", "proxy.obj"}) {
    const FileConfig f;
    const std::string hash = config_hash(f.load());
    f.dir.write(name, "v 0 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\n");
    EXPECT_NE(config_hash(f.load()), hash) << name;
  }
}

TEST(ReportHash, TheSizingAndGrowthRegionFilesChangeIt) {
  TempDir dir;
  dir.write("mesh.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  dir.write("faces.txt", "0\n");
  dir.write("size.ply", "ply\nformat ascii 1.0\nend_header\n");
  const std::string yaml = "mesh: mesh.obj\n"
                           "growth_region: {kind: face_list, file: faces.txt}\n"
                           "lateral_line: {polyline: [[0, 0, 0], [1, 0, 0]]}\n"
                           "scales: {sizing: {kind: vertex_attribute, file: size.ply}}\n";
  const std::string hash = config_hash(parse_config(yaml, dir.path()));
  dir.write("faces.txt", "1\n");
  const std::string after_faces = config_hash(parse_config(yaml, dir.path()));
  EXPECT_NE(after_faces, hash);
  dir.write("size.ply", "ply\nformat ascii 1.0\ncomment x\nend_header\n");
  EXPECT_NE(config_hash(parse_config(yaml, dir.path())), after_faces);
}

TEST(ReportHeader, RecordsVersionSeedAndTheEffectiveConfig) {
  const FileConfig f;
  const Config config = f.load({"seed=42", "proxies.variation.size=0.25"});
  const JsonValue header = test::parse_json(report_header(config, 3).dump());
  EXPECT_EQ(header["program"]["version"].string(), SCALES_VERSION);
  EXPECT_EQ(header["seed"].integer(), 42);
  EXPECT_EQ(header["threads"].integer(), 3);
  EXPECT_EQ(header["config"]["hash"].string(), config_hash(config));
  const JsonValue& e = header["config"]["effective"];
  EXPECT_EQ(e["seed"].integer(), 42);
  EXPECT_EQ(e["proxies"]["variation"]["size"].number(), 0.25);
  // Defaults are there too, with their values.
  EXPECT_EQ(e["proxies"]["variation"]["height"].number(), 0.0);
  EXPECT_EQ(e["scales"]["gamma"].number(), 0.1);
  EXPECT_EQ(e["field"]["site_iterations"].integer(), 500);
  EXPECT_EQ(e["cvt"]["iterations"].integer(), 30);
  EXPECT_EQ(e["growth_region"]["kind"].string(), "all");
  EXPECT_EQ(e["proxies"]["lateral"].string(), "builtin:plate");
  EXPECT_EQ(e["validation"]["self_intersections"].string(), "neighbours");
  EXPECT_EQ(e["output"]["gltf_split"].string(), "none");
  // The mix in the config's own syntax.
  const auto& other = e["proxies"]["other"].array();
  ASSERT_EQ(other.size(), 2u);
  EXPECT_EQ(other[0]["weight"].number(), 2.0);
  EXPECT_EQ(other[1]["proxy"].string(), "builtin:plate");
  EXPECT_EQ(e["lateral_lines"].array().size(), 1u);
}

TEST(ReportHeader, BuiltinMeshParamsIncludeTheDefaults) {
  const Config config = test::config_from_yaml(
      "mesh: builtin:sphere\nmesh_params: {radius: 2}\nlateral_line: {polyline: [[0, 0, 0], [1, 0, 0]]}\n");
  const JsonValue e = test::parse_json(config_json(config).dump());
  EXPECT_EQ(e["mesh"].string(), "builtin:sphere");
  EXPECT_EQ(e["mesh_params"]["radius"].number(), 2.0);
  EXPECT_TRUE(e["mesh_params"].has("subdivisions"));
}

}  // namespace
}  // namespace scales
