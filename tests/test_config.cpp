// parse_config / load_config: defaults, every section, every error kind with
// its key path and exact line:column, missing files, path resolution, and the
// --set overrides.

#include "engine/config/config.h"

#include "engine/core/errors.h"
#include "helpers.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace scales {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

// A minimal valid config: a built-in mesh and one polyline lateral line.
const std::string kMinimal =
    "mesh: builtin:sphere\n"
    "lateral_line:\n"
    "  polyline: [[0, 0, 1], [0, 1, 1]]\n";

//! Every line of the ConfigError that parsing `text` must throw (one error each).
std::string config_errors(const std::string& text, const std::vector<std::string>& overrides = {},
                          const fs::path& base = "/nonexistent-base") {
  try {
    parse_config(text, base, overrides, "t.yaml");
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.exit_code(), 78);
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected ConfigError, got: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected ConfigError, parsed fine:\n" << text;
  return {};
}

//! The first error of the ConfigError that parsing `text` must throw: the
//! first in the file (errors about absent keys after those of present ones).
std::string config_error(const std::string& text, const std::vector<std::string>& overrides = {},
                         const fs::path& base = "/nonexistent-base") {
  const std::string all = config_errors(text, overrides, base);
  return all.substr(0, all.find('\n'));
}

std::string missing_file_error(const std::string& text, const fs::path& base) {
  try {
    parse_config(text, base, {}, "t.yaml");
  } catch (const MissingFile& e) {
    EXPECT_EQ(e.exit_code(), 66);
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected MissingFile, got: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected MissingFile, parsed fine:\n" << text;
  return {};
}

TEST(Config, DefaultsOfAMinimalConfig) {
  const Config c = parse_config(kMinimal, "/base");
  EXPECT_TRUE(c.mesh.is_builtin());
  EXPECT_EQ(c.mesh.builtin, "sphere");
  EXPECT_EQ(c.mesh.source, "builtin:sphere");
  EXPECT_TRUE(c.mesh.path.empty());
  EXPECT_TRUE(c.mesh.params.empty());
  EXPECT_EQ(c.growth_region.kind, GrowthRegionSpec::Kind::all);
  EXPECT_FALSE(c.growth_region.invert);
  ASSERT_EQ(c.lateral_lines.size(), 1u);
  EXPECT_EQ(c.lateral_lines[0].kind, LateralLineSpec::Kind::polyline);
  ASSERT_EQ(c.lateral_lines[0].points.size(), 2u);
  EXPECT_EQ(c.lateral_lines[0].points[1], (Vec3{0, 1, 1}));
  EXPECT_DOUBLE_EQ(c.gamma, 0.1);
  EXPECT_DOUBLE_EQ(c.alpha, 0.0);
  EXPECT_EQ(c.proxies.lateral.first().builtin, "plate");
  EXPECT_EQ(c.proxies.other.first().builtin, "plate");
  EXPECT_DOUBLE_EQ(c.proxies.safety_height, 0.05);
  EXPECT_EQ(c.proxies.fit_iterations, 20);
  EXPECT_DOUBLE_EQ(c.proxies.stitch_shrink, 0.97);
  EXPECT_EQ(c.field.site_iterations, 500);
  EXPECT_EQ(c.field.surface_iterations, 500);
  EXPECT_DOUBLE_EQ(c.field.tolerance, 1e-6);
  EXPECT_EQ(c.cvt.iterations, 30);
  EXPECT_DOUBLE_EQ(c.cvt.tolerance, 1e-4);
  EXPECT_DOUBLE_EQ(c.cvt.edge_length, 0.25);
  EXPECT_EQ(c.output.path, fs::path("/base/scales.ply"));
  EXPECT_EQ(c.output.subdivision_levels, 0);
  EXPECT_DOUBLE_EQ(c.max_failed_fraction, 0.05);
  EXPECT_EQ(c.threads, 0);
  EXPECT_EQ(c.seed, 1u);
  EXPECT_TRUE(c.file.empty());
}

TEST(Config, EverySectionIsParsed) {
  TempDir dir;
  dir.write("fish.obj", "v 0 0 0\n");
  dir.write("line.obj", "v 0 0 0\nv 1 0 0\nl 1 2\n");
  dir.write("paint.ply", "ply\n");
  dir.write("my_proxy.obj", "v 0 0 0\n");
  const std::string text = R"(mesh: fish.obj
growth_region:
  kind: vertex_color
  file: paint.ply
  color: [255, 0, 10]
  tolerance: 0.2
  invert: yes
lateral_lines:
  - file: line.obj
  - stroke: [[10, 20], [300, 400.5]]
    camera: {eye: [0, 0, 4], target: [0, 0, 0], up: [0, 1, 0], fov_y: 40, width: 640, height: 480}
scales: {gamma: 0.05, alpha: 0.3}
proxies:
  lateral: builtin:spine_long
  other: my_proxy.obj
  safety_height: 0.02
  fit_iterations: 7
  stitch_shrink: 0.9
field: {site_iterations: 50, surface_iterations: 60, tolerance: 1e-5}
cvt: {iterations: 12, tolerance: 1e-3, edge_length: 0.5}
output: {path: out/result.obj, subdivision_levels: 2}
max_failed_fraction: 0.5
threads: 3
seed: 18446744073709551615
)";
  const Config c = parse_config(text, dir.path());
  EXPECT_FALSE(c.mesh.is_builtin());
  EXPECT_EQ(c.mesh.path, dir / "fish.obj");
  const auto& g = c.growth_region;
  EXPECT_EQ(g.kind, GrowthRegionSpec::Kind::vertex_color);
  EXPECT_EQ(g.file, dir / "paint.ply");
  EXPECT_EQ(g.color, (std::array<int, 3>{255, 0, 10}));
  EXPECT_DOUBLE_EQ(g.color_tolerance, 0.2);
  EXPECT_TRUE(g.invert);
  ASSERT_EQ(c.lateral_lines.size(), 2u);
  EXPECT_EQ(c.lateral_lines[0].kind, LateralLineSpec::Kind::obj_file);
  EXPECT_EQ(c.lateral_lines[0].file, dir / "line.obj");
  const auto& s = c.lateral_lines[1];
  EXPECT_EQ(s.kind, LateralLineSpec::Kind::stroke);
  ASSERT_EQ(s.stroke.size(), 2u);
  EXPECT_DOUBLE_EQ(s.stroke[1][1], 400.5);
  EXPECT_EQ(s.camera.eye, (Vec3{0, 0, 4}));
  EXPECT_DOUBLE_EQ(s.camera.fov_y_deg, 40);
  EXPECT_EQ(s.camera.width, 640);
  EXPECT_EQ(s.camera.height, 480);
  EXPECT_DOUBLE_EQ(c.gamma, 0.05);
  EXPECT_DOUBLE_EQ(c.alpha, 0.3);
  EXPECT_EQ(c.proxies.lateral.first().builtin, "spine_long");
  EXPECT_TRUE(c.proxies.lateral.first().path.empty());
  EXPECT_FALSE(c.proxies.other.first().is_builtin());
  EXPECT_EQ(c.proxies.other.first().path, dir / "my_proxy.obj");
  EXPECT_EQ(c.proxies.other.first().source, "my_proxy.obj");
  EXPECT_DOUBLE_EQ(c.proxies.safety_height, 0.02);
  EXPECT_EQ(c.proxies.fit_iterations, 7);
  EXPECT_DOUBLE_EQ(c.proxies.stitch_shrink, 0.9);
  EXPECT_EQ(c.field.site_iterations, 50);
  EXPECT_EQ(c.field.surface_iterations, 60);
  EXPECT_DOUBLE_EQ(c.field.tolerance, 1e-5);
  EXPECT_EQ(c.cvt.iterations, 12);
  EXPECT_DOUBLE_EQ(c.cvt.tolerance, 1e-3);
  EXPECT_DOUBLE_EQ(c.cvt.edge_length, 0.5);
  EXPECT_EQ(c.output.path, dir / "out/result.obj");
  EXPECT_EQ(c.output.subdivision_levels, 2);
  EXPECT_DOUBLE_EQ(c.max_failed_fraction, 0.5);
  EXPECT_EQ(c.threads, 3);
  EXPECT_EQ(c.seed, 18446744073709551615ull);
}

TEST(Config, BuiltinMeshParameters) {
  const Config c = parse_config("mesh: builtin:torus\nmesh_params: {major: 2, minor: 0.5}\n"
                                "lateral_line: {polyline: [[0, 0, 1], [0, 1, 1]]}\n",
                                "/base");
  EXPECT_EQ(c.mesh.builtin, "torus");
  ASSERT_EQ(c.mesh.params.size(), 2u);
  EXPECT_DOUBLE_EQ(c.mesh.params.at("major"), 2);
  EXPECT_DOUBLE_EQ(c.mesh.params.at("minor"), 0.5);
  // Names and ranges come from the shape's parameter table.
  EXPECT_EQ(config_error(kMinimal + "mesh_params: {radus: 2}\n"),
            "t.yaml:4:15: mesh_params.radus: unknown parameter of shape sphere (did you mean 'radius'?)");
  EXPECT_EQ(config_error(kMinimal + "mesh_params:\n  radius: -2\n"),
            "t.yaml:5:11: mesh_params.radius: must be > 0 (got -2)");
  EXPECT_EQ(config_error(kMinimal + "mesh_params:\n  subdivisions: 2.5\n"),
            "t.yaml:5:17: mesh_params.subdivisions: must be a whole number >= 0 and <= 8 (got 2.5)");
  EXPECT_EQ(config_error(kMinimal + "mesh_params:\n  radius: big\n"),
            "t.yaml:5:11: mesh_params.radius: expected a number (got 'big')");
}

TEST(Config, GrowthRegionKinds) {
  TempDir dir;
  dir.write("m.obj", "v 0 0 0\n");
  dir.write("faces.txt", "0 1 2\n");
  auto parse = [&](const std::string& region) {
    return parse_config("mesh: m.obj\nlateral_line: {polyline: [[0, 0, 1], [0, 1, 1]]}\ngrowth_region: " + region +
                            "\n",
                        dir.path())
        .growth_region;
  };
  using Kind = GrowthRegionSpec::Kind;
  auto g = parse("{kind: box, min: [-1, -2, -3], max: [1, 2, 3]}");
  EXPECT_EQ(g.kind, Kind::box);
  EXPECT_EQ(g.min, (Vec3{-1, -2, -3}));
  EXPECT_EQ(g.max, (Vec3{1, 2, 3}));
  g = parse("{kind: sphere, center: [0, 0, 1], radius: 0.5, invert: true}");
  EXPECT_EQ(g.kind, Kind::sphere);
  EXPECT_EQ(g.center, (Vec3{0, 0, 1}));
  EXPECT_DOUBLE_EQ(g.radius, 0.5);
  EXPECT_TRUE(g.invert);
  g = parse("{kind: half_space, point: [0, 0, 0], normal: [0, -1, 0]}");
  EXPECT_EQ(g.kind, Kind::half_space);
  EXPECT_EQ(g.normal, (Vec3{0, -1, 0}));
  g = parse("{kind: vertex_mask, property: paint, threshold: 0.25}");
  EXPECT_EQ(g.kind, Kind::vertex_mask);
  EXPECT_EQ(g.property, "paint");
  EXPECT_DOUBLE_EQ(g.threshold, 0.25);
  EXPECT_TRUE(g.file.empty());  // the mesh file itself
  g = parse("{kind: face_list, file: faces.txt}");
  EXPECT_EQ(g.kind, Kind::face_list);
  EXPECT_EQ(g.file, dir / "faces.txt");
  g = parse("{kind: obj_group, groups: body}");
  EXPECT_EQ(g.groups, (std::vector<std::string>{"body"}));
  g = parse("{kind: obj_group, groups: [body, tail]}");
  EXPECT_EQ(g.groups, (std::vector<std::string>{"body", "tail"}));
  g = parse("{kind: all}");
  EXPECT_EQ(g.kind, Kind::all);
}

// ---- errors: key path and exact line:column ---------------------------------

const std::string kHead =
    "mesh: builtin:sphere\n"
    "lateral_line:\n"
    "  polyline: [[0, 0, 1], [0, 1, 1]]\n";

TEST(ConfigErrors, OutOfRangeNamesKeyLineAndColumn) {
  EXPECT_EQ(config_error(kHead + "scales:\n  gamma: -1\n"), "t.yaml:5:10: scales.gamma: must be > 0 (got -1)");
  EXPECT_EQ(config_error(kHead + "scales:\n  gamma: 0\n"), "t.yaml:5:10: scales.gamma: must be > 0 (got 0)");
  EXPECT_EQ(config_error(kHead + "scales:\n  alpha: -0.5\n"), "t.yaml:5:10: scales.alpha: must be >= 0 (got -0.5)");
  EXPECT_EQ(config_error(kHead + "threads: -2\n"), "t.yaml:4:10: threads: must be in 0..4096 (got -2)");
  EXPECT_EQ(config_error(kHead + "output: {subdivision_levels: 5}\n"),
            "t.yaml:4:30: output.subdivision_levels: must be in 0..4 (got 5)");
  EXPECT_EQ(config_error(kHead + "proxies: {stitch_shrink: 1}\n"),
            "t.yaml:4:26: proxies.stitch_shrink: must be in (0, 1) (got 1)");
  EXPECT_EQ(config_error(kHead + "max_failed_fraction: 1.5\n"),
            "t.yaml:4:22: max_failed_fraction: must be in [0, 1] (got 1.5)");
  EXPECT_EQ(config_error(kHead + "proxies: {safety_height: -0.1}\n"),
            "t.yaml:4:26: proxies.safety_height: must be > 0 (got -0.1)");
  EXPECT_EQ(config_error(kHead + "cvt: {iterations: 0}\n"), "t.yaml:4:19: cvt.iterations: must be in 1..10000 (got 0)");
}

TEST(ConfigErrors, UnknownKeySuggestsTheValidOne) {
  EXPECT_EQ(config_error(kHead + "scales:\n  gama: 0.1\n"),
            "t.yaml:5:3: scales.gama: unknown key (did you mean 'gamma'?)");
  EXPECT_EQ(config_error("lateral_lnie: {polyline: [[0, 0, 1], [0, 1, 1]]}\nmesh: builtin:sphere\n"),
            "t.yaml:1:1: lateral_lnie: unknown key (did you mean 'lateral_line'?)");
  EXPECT_EQ(config_error(kHead + "proxies:\n  safty_height: 0.1\n"),
            "t.yaml:5:3: proxies.safty_height: unknown key (did you mean 'safety_height'?)");
  // Nothing close: the valid keys are listed.
  const auto far = config_error(kHead + "field: {zzzzzzzz: 1}\n");
  EXPECT_NE(far.find("t.yaml:4:9: field.zzzzzzzz: unknown key (valid: site_iterations, surface_iterations, tolerance)"),
            std::string::npos)
      << far;
  EXPECT_EQ(config_error(kHead + "scales: {gamma: 0.1, gamma: 0.2}\n"),
            "t.yaml:4:22: scales.gamma: duplicate key (first given at 4:10)");
}

TEST(Config, OutputPrecisionIsDoubleUnlessFloatIsAsked) {
  EXPECT_EQ(parse_config(kMinimal, "/base").output.precision, OutputSpec::Precision::double_);
  EXPECT_EQ(parse_config(kMinimal + "output: {precision: double}\n", "/base").output.precision,
            OutputSpec::Precision::double_);
  EXPECT_EQ(parse_config(kMinimal + "output: {precision: float}\n", "/base").output.precision,
            OutputSpec::Precision::single);
  EXPECT_EQ(parse_config(kMinimal, "/base", {"output.precision=float"}).output.precision,
            OutputSpec::Precision::single);
}

TEST(ConfigErrors, OutputPrecisionNamesTheChoices) {
  const std::string e = config_error(kHead + "output: {precision: half}\n");
  EXPECT_NE(e.find("t.yaml:4:21: output.precision: unknown choice 'half' (valid: double, float)"), std::string::npos) << e;
  EXPECT_NE(config_error(kHead + "output: {precision: floot}\n").find("did you mean 'float'?"), std::string::npos);
}

TEST(ConfigErrors, WrongTypes) {
  EXPECT_EQ(config_error(kHead + "scales:\n  gamma: abc\n"),
            "t.yaml:5:10: scales.gamma: expected a number (got 'abc')");
  EXPECT_EQ(config_error(kHead + "scales:\n  gamma: [1, 2]\n"),
            "t.yaml:5:10: scales.gamma: expected a number (got a list of 2)");
  EXPECT_EQ(config_error(kHead + "threads: 1.5\n"), "t.yaml:4:10: threads: expected an integer (got '1.5')");
  EXPECT_EQ(config_error("mesh: [a, b]\n"), "t.yaml:1:7: mesh: expected a string (got a list of 2)");
  EXPECT_EQ(config_error("mesh: builtin:sphere\nlateral_line:\n  polyline: [[0, 0, 1], [0, 1]]\n"),
            "t.yaml:3:25: lateral_line.polyline[1]: expected a list of 3 numbers (got a list of 2)");
  EXPECT_EQ(config_error("mesh: builtin:sphere\nlateral_line:\n  polyline: 3\n"),
            "t.yaml:3:13: lateral_line.polyline: expected a list of at least 2 points [x, y, z] (got '3')");
  EXPECT_EQ(config_error("mesh: builtin:sphere\nlateral_line:\n  polyline: [[0, 0, 1]]\n"),
            "t.yaml:3:13: lateral_line.polyline: expected a list of at least 2 points [x, y, z] (got a list of 1)");
  EXPECT_EQ(config_error(kHead + "scales: 0.1\n"), "t.yaml:4:9: scales: expected a map (got '0.1')");
  EXPECT_EQ(config_error(kHead + "growth_region: {kind: sphere, center: [0, 0, 0], radius: 1, invert: maybe}\n"),
            "t.yaml:4:69: growth_region.invert: expected true or false (got 'maybe')");
  EXPECT_EQ(config_error(kHead + "seed: -1\n"), "t.yaml:4:7: seed: expected an integer in 0..2^64-1 (got '-1')");
  EXPECT_EQ(config_error("- a\n- b\n"), "t.yaml:1:1: the config must be a map of keys (got a list of 2)");
}

TEST(ConfigErrors, YamlSyntaxErrorCarriesLineAndColumn) {
  const auto message = config_error(kHead + "scales: {gamma: 0.1\nseed: 2\n");
  EXPECT_EQ(message.rfind("t.yaml:", 0), 0u) << message;
  EXPECT_NE(message.find("YAML syntax error"), std::string::npos) << message;
  // yaml-cpp reports the unclosed flow map where it notices it: line 5.
  EXPECT_NE(message.find("t.yaml:5:"), std::string::npos) << message;
  const auto tab = config_error("mesh: builtin:sphere\n  bad: indent: here\n");
  EXPECT_NE(tab.find("t.yaml:2:"), std::string::npos) << tab;
}

TEST(ConfigErrors, BuiltinNamesAreChecked) {
  EXPECT_EQ(config_error("mesh: builtin:spehre\n"),
            "t.yaml:1:7: mesh: unknown built-in shape 'spehre' (did you mean 'sphere'?)");
  EXPECT_EQ(config_error(kHead + "proxies: {other: builtin:spikes}\n"),
            "t.yaml:4:18: proxies.other: unknown built-in proxy 'spikes' (did you mean 'spike'?)");
  const auto far = config_error(kHead + "proxies: {lateral: 'builtin:xxxxxxxxxxxx'}\n");
  EXPECT_NE(far.find("(valid: plate, spike, four_prong, ring, spine_long, spine_serrated, shingle, keeled_shingle)"), std::string::npos)
      << far;
}

TEST(ConfigErrors, StructuralRules) {
  // Missing required keys point at the enclosing map.
  EXPECT_EQ(config_error("lateral_line: {polyline: [[0, 0, 1], [0, 1, 1]]}\n"),
            "t.yaml:1:1: mesh: required: a mesh file or builtin:NAME");
  EXPECT_EQ(config_error("mesh: builtin:sphere\n"),
            "t.yaml:1:1: lateral_line: required: give lateral_line (a map) or lateral_lines (a list of maps)");
  EXPECT_EQ(config_error(kHead + "lateral_lines: []\n"),
            "t.yaml:4:1: lateral_lines: give either lateral_line or lateral_lines, not both");
  EXPECT_EQ(config_error("mesh: builtin:sphere\nlateral_line:\n  polyline: [[0, 0, 1], [0, 1, 1]]\n  file: x.obj\n"),
            "t.yaml:4:3: lateral_line.file: give only one of polyline, file or stroke");
  EXPECT_EQ(config_error("mesh: builtin:sphere\nlateral_line:\n  polyline: [[0, 0, 1], [0, 1, 1]]\n  camera: {}\n"),
            "t.yaml:4:3: lateral_line.camera: only valid with stroke");
  EXPECT_EQ(config_error("mesh: builtin:sphere\nlateral_line:\n  stroke: [[0, 0], [5, 5]]\n"),
            "t.yaml:3:3: lateral_line.camera: required with stroke");
  EXPECT_EQ(config_error("mesh: builtin:sphere\nlateral_line:\n  stroke: [[0, 0], [50, 5]]\n"
                         "  camera: {eye: [0, 0, 1], target: [0, 0, 0], width: 40, height: 30}\n"),
            "t.yaml:3:20: lateral_line.stroke[1]: lies outside the 40x30 image (got [50, 5])");
  EXPECT_EQ(config_error("mesh: builtin:sphere\nlateral_line:\n  stroke: [[0, 0], [5, 5]]\n"
                         "  camera: {eye: [0, 0, 1], target: [0, 0, 0], up: [0, 0, 2]}\n"),
            "t.yaml:4:51: lateral_line.camera.up: must not be zero or parallel to the view direction (target - eye)");
  EXPECT_EQ(config_error("mesh: builtin:sphere\nlateral_line:\n  polyline: [[0, 0, 1], [0, 0, 1]]\n"),
            "t.yaml:3:13: lateral_line.polyline: has zero length (all points are the same)");
  EXPECT_EQ(config_error("mesh: builtin:sphere\nlateral_lines:\n  - polyline: [[0, 0, 1], [0, 1, 1]]\n  - {}\n"),
            "t.yaml:4:5: lateral_lines[1]: give one of polyline, file or stroke");
  EXPECT_EQ(config_error("mesh: builtin:sphere\nlateral_line: [[0, 0, 1], [0, 1, 1]]\n"),
            "t.yaml:2:15: lateral_line: expected a map (got a list of 2); for several lines use lateral_lines, "
            "a list of maps");
  // Growth region.
  EXPECT_EQ(config_error(kHead + "growth_region: {kind: boxx}\n"),
            "t.yaml:4:23: growth_region.kind: unknown kind 'boxx' (did you mean 'box'?)");
  EXPECT_EQ(config_error(kHead + "growth_region: {kind: box, min: [0, 0, 0], max: [1, 1, 1], color: [1, 2, 3]}\n"),
            "t.yaml:4:60: growth_region.color: not used by kind box");
  EXPECT_EQ(config_error(kHead + "growth_region: {kind: box, min: [0, 0, 0]}\n"),
            "t.yaml:4:16: growth_region.max: required with kind box");
  EXPECT_EQ(config_error(kHead + "growth_region: {kind: box, min: [0, 0, 0], max: [1, 0, 1]}\n"),
            "t.yaml:4:49: growth_region.max: must be greater than min in every coordinate (y: 0 <= 0)");
  EXPECT_EQ(config_error(kHead + "growth_region: {kind: sphere, center: [0, 0, 0], radius: -1}\n"),
            "t.yaml:4:58: growth_region.radius: must be > 0 (got -1)");
  EXPECT_EQ(config_error(kHead + "growth_region: {kind: half_space, point: [0, 0, 0], normal: [0, 0, 0]}\n"),
            "t.yaml:4:61: growth_region.normal: must not be the zero vector");
  EXPECT_EQ(config_error(kHead + "growth_region: {kind: vertex_color, color: [0, 300, 0]}\n"),
            "t.yaml:4:48: growth_region.color[1]: must be in 0..255 (got 300)");
  EXPECT_EQ(config_error(kHead + "growth_region: {kind: vertex_mask}\n"),
            "t.yaml:4:16: growth_region.file: required with kind vertex_mask and a built-in mesh");
  // mesh_params with a mesh file, output formats.
  TempDir dir;
  dir.write("m.obj", "v 0 0 0\n");
  EXPECT_EQ(config_error("mesh: m.obj\nmesh_params: {radius: 2}\n", {}, dir.path()),
            "t.yaml:2:1: mesh_params: only valid with a built-in mesh (mesh: builtin:NAME)");
  EXPECT_EQ(config_error(kHead + "output: {path: out.stl}\n"),
            "t.yaml:4:16: output.path: unsupported format '.stl' (use .ply, .obj, .off, .glb or .gltf)");
}

// ---- files -------------------------------------------------------------------

TEST(ConfigFiles, MissingReferencedFileNamesKeyAndResolvedPath) {
  TempDir dir;
  dir.write("m.obj", "v 0 0 0\n");
  const std::string line = "lateral_line: {polyline: [[0, 0, 1], [0, 1, 1]]}\n";
  EXPECT_EQ(missing_file_error("mesh: nothere.obj\n" + line, dir.path()),
            "t.yaml:1:7: mesh: file not found: " + (dir / "nothere.obj").string());
  EXPECT_EQ(missing_file_error("mesh: m.obj\nlateral_line: {file: lines/l.obj}\n", dir.path()),
            "t.yaml:2:22: lateral_line.file: file not found: " + (dir / "lines/l.obj").string());
  EXPECT_EQ(missing_file_error("mesh: m.obj\n" + line + "proxies: {other: p.obj}\n", dir.path()),
            "t.yaml:3:18: proxies.other: file not found: " + (dir / "p.obj").string());
  EXPECT_EQ(missing_file_error("mesh: m.obj\n" + line + "growth_region: {kind: face_list, file: f.txt}\n", dir.path()),
            "t.yaml:3:40: growth_region.file: file not found: " + (dir / "f.txt").string());
  // A folder is not a mesh file.
  fs::create_directory(dir / "sub");
  EXPECT_EQ(missing_file_error("mesh: sub\n" + line, dir.path()),
            "t.yaml:1:7: mesh: is a folder, not a file: " + (dir / "sub").string());
  // The output need not exist yet.
  EXPECT_NO_THROW(parse_config("mesh: m.obj\n" + line + "output: {path: new/out.ply}\n", dir.path()));
}

TEST(ConfigFiles, RelativePathsResolveAgainstTheConfigFolder) {
  TempDir dir;
  fs::create_directories(dir / "cfg");
  fs::create_directories(dir / "meshes");
  dir.write("meshes/m.obj", "v 0 0 0\n");
  dir.write("cfg/line.obj", "l 1 2\n");
  const auto file = dir.write("cfg/run.yaml",
                              "mesh: ../meshes/m.obj\n"
                              "lateral_line: {file: line.obj}\n"
                              "output: {path: out.ply}\n");
  const Config c = load_config(file);
  EXPECT_EQ(c.file, file);
  EXPECT_EQ(c.mesh.path, dir / "meshes/m.obj");
  EXPECT_EQ(c.lateral_lines.at(0).file, dir / "cfg/line.obj");
  EXPECT_EQ(c.output.path, dir / "cfg/out.ply");
  // Absolute paths are kept.
  const Config a = parse_config("mesh: " + (dir / "meshes/m.obj").string() +
                                    "\nlateral_line: {polyline: [[0, 0, 1], [0, 1, 1]]}\n",
                                "/elsewhere");
  EXPECT_EQ(a.mesh.path, dir / "meshes/m.obj");
  // Errors of a loaded file name the file as given.
  const auto bad = dir.write("cfg/bad.yaml", "mesh: ../meshes/m.obj\nlateral_line: {file: line.obj}\nseed: x\n");
  try {
    load_config(bad);
    ADD_FAILURE() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), bad.string() + ":3:7: seed: expected an integer in 0..2^64-1 (got 'x')");
  }
}

TEST(ConfigErrors, EveryIndependentErrorAtOnceInDocumentOrder) {
  // Three independent errors, given out of the order the loader reads the
  // sections in: all three, in the file's order, each with line:column.
  EXPECT_EQ(config_errors(kMinimal +
                          "seed: x\n"
                          "scales: {gamma: -1, alhpa: 0}\n"
                          "proxies:\n"
                          "  variation: {height: 2}\n"),
            "t.yaml:4:7: seed: expected an integer in 0..2^64-1 (got 'x')\n"
            "t.yaml:5:17: scales.gamma: must be > 0 (got -1)\n"
            "t.yaml:5:21: scales.alhpa: unknown key (did you mean 'alpha'?)\n"
            "t.yaml:7:23: proxies.variation.height: must be in [0, 1) (got 2)");
  // An absent required key comes after the errors of the keys given, and a
  // --set's error before the file's.
  EXPECT_EQ(config_errors("mesh: builtin:spehre\ncvt: {iterations: 0}\n", {"threads=-2"}),
            "--set threads=-2: threads: must be in 0..4096 (got -2)\n"
            "t.yaml:1:7: mesh: unknown built-in shape 'spehre' (did you mean 'sphere'?)\n"
            "t.yaml:2:19: cvt.iterations: must be in 1..10000 (got 0)\n"
            "t.yaml:1:1: lateral_line: required: give lateral_line (a map) or lateral_lines (a list of maps)");
  // Within a kind: each key the kind does not use, and its wrong values.
  EXPECT_EQ(config_errors(kMinimal + "growth_region: {kind: sphere, center: [0, 0], radius: 0, normal: [0, 0, 1]}\n"),
            "t.yaml:4:39: growth_region.center: expected a list of 3 numbers (got a list of 2)\n"
            "t.yaml:4:55: growth_region.radius: must be > 0 (got 0)\n"
            "t.yaml:4:58: growth_region.normal: not used by kind sphere");
  // A YAML syntax error still stops at once: nothing after it is meaningful.
  const std::string syntax = config_errors(kMinimal + "seed: x\nscales: {gamma: [\n");
  EXPECT_EQ(syntax.find('\n'), std::string::npos) << syntax;
  EXPECT_NE(syntax.find("YAML syntax error"), std::string::npos) << syntax;
}

TEST(ConfigFiles, MissingConfigFileIsMissingFile) {
  TempDir dir;
  try {
    load_config(dir / "nope.yaml");
    ADD_FAILURE() << "expected MissingFile";
  } catch (const MissingFile& e) {
    EXPECT_EQ(std::string(e.what()), "config file not found: " + (dir / "nope.yaml").string());
    EXPECT_EQ(e.exit_code(), 66);
  }
}

// ---- --set overrides -----------------------------------------------------------

TEST(ConfigOverrides, SetExistingAndNestedNewKeys) {
  const Config c = parse_config(kHead + "scales: {gamma: 0.1}\n", "/base",
                                {"scales.gamma=0.25", "scales.alpha=2", "proxies.other=builtin:spike",
                                 "growth_region.kind=sphere", "growth_region.center=[0, 0, 1]",
                                 "growth_region.radius=0.5", "lateral_line.polyline=[[0,0,1],[0,1,1],[1,1,1]]",
                                 "output.subdivision_levels=3", "seed=42"});
  EXPECT_DOUBLE_EQ(c.gamma, 0.25);
  EXPECT_DOUBLE_EQ(c.alpha, 2);
  EXPECT_EQ(c.proxies.other.first().builtin, "spike");
  EXPECT_EQ(c.proxies.lateral.first().builtin, "plate");
  EXPECT_EQ(c.growth_region.kind, GrowthRegionSpec::Kind::sphere);
  EXPECT_EQ(c.growth_region.center, (Vec3{0, 0, 1}));
  EXPECT_DOUBLE_EQ(c.growth_region.radius, 0.5);
  ASSERT_EQ(c.lateral_lines.at(0).points.size(), 3u);
  EXPECT_EQ(c.lateral_lines[0].points[2], (Vec3{1, 1, 1}));
  EXPECT_EQ(c.output.subdivision_levels, 3);
  EXPECT_EQ(c.seed, 42u);
  // The last override of a key wins; an index selects a list element.
  const Config d = parse_config("mesh: builtin:sphere\nlateral_lines:\n  - polyline: [[0, 0, 1], [0, 1, 1]]\n"
                                "  - polyline: [[1, 0, 1], [1, 1, 1]]\n",
                                "/base",
                                {"scales.gamma=1", "scales.gamma=2", "lateral_lines.1.polyline=[[5,5,5],[6,6,6]]"});
  EXPECT_DOUBLE_EQ(d.gamma, 2);
  EXPECT_EQ(d.lateral_lines.at(1).points.at(0), (Vec3{5, 5, 5}));
  EXPECT_EQ(d.lateral_lines.at(0).points.at(0), (Vec3{0, 0, 1}));
  // An override can make a config complete.
  const Config e = parse_config("", "/base", {"mesh=builtin:cylinder", "lateral_line.polyline=[[0,0,1],[0,1,1]]"});
  EXPECT_EQ(e.mesh.builtin, "cylinder");
  // `~` removes a key (null = absent).
  const Config f = parse_config(kHead + "scales: {gamma: 0.3}\n", "/base", {"scales.gamma=~"});
  EXPECT_DOUBLE_EQ(f.gamma, 0.1);
}

TEST(ConfigOverrides, BadOverridesNameTheOverride) {
  EXPECT_EQ(config_error(kHead, {"scales.gamma=abc"}), "--set scales.gamma=abc: scales.gamma: expected a number (got 'abc')");
  EXPECT_EQ(config_error(kHead + "scales: {gamma: 0.1}\n", {"scales.gamma=-3"}),
            "--set scales.gamma=-3: scales.gamma: must be > 0 (got -3)");
  EXPECT_EQ(config_error(kHead, {"scales.gama=1"}), "--set scales.gama=1: scales.gama: unknown key (did you mean 'gamma'?)");
  EXPECT_EQ(config_error(kHead, {"scalse.gamma=1"}), "--set scalse.gamma=1: scalse: unknown key (did you mean 'scales'?)");
  EXPECT_EQ(config_error(kHead, {"growth_region.kind=box"}),
            "--set growth_region.kind=box: growth_region.min: required with kind box");
  EXPECT_EQ(config_error(kHead, {"scales.gamma"}), "--set scales.gamma: expected key.sub=value");
  EXPECT_EQ(config_error(kHead, {"scales..gamma=1"}), "--set scales..gamma=1: empty name in key 'scales..gamma'");
  EXPECT_EQ(config_error(kHead, {"mesh.radius=1"}), "--set mesh.radius=1: mesh holds a value, not a map");
  EXPECT_EQ(config_error(kHead, {"lateral_line.polyline.2=[1, 1, 1]"}),
            "--set lateral_line.polyline.2=[1, 1, 1]: lateral_line.polyline is a list of 2; '2' is not an index of "
            "it (0..1)");
  const auto syntax = config_error(kHead, {"lateral_line.polyline=[[0,0,1],[0,1,1]"});
  EXPECT_EQ(syntax.rfind("--set lateral_line.polyline=[[0,0,1],[0,1,1]: cannot parse the value as YAML: ", 0), 0u)
      << syntax;
  EXPECT_EQ(config_error(kHead, {"lateral_line.polyline=[[0,0,1],[0,1]]"}),
            "--set lateral_line.polyline=[[0,0,1],[0,1]]: lateral_line.polyline[1]: expected a list of 3 numbers "
            "(got a list of 2)");
  // Errors elsewhere still point into the file.
  EXPECT_EQ(config_error(kHead + "threads: -1\n", {"scales.gamma=0.2"}), "t.yaml:4:10: threads: must be in 0..4096 (got -1)");
}

}  // namespace
}  // namespace scales
