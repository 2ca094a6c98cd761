// The sizing field of paper section 6: the expression parser, the config keys
// and their errors, the PLY attribute, graded spawning (sites per area follow
// (gamma f)^-2), the weighted CVT (energy never rises, bit-identical to a
// plain weighted Lloyd, same for 1 and 2 threads), and the graded alligator
// of configs/graded_lizard.yaml: region area falls along the lateral line.

#include "engine/config/config.h"
#include "engine/config/expression.h"
#include "engine/core/errors.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/site_coloring.h"
#include "engine/mesh/surface_query.h"
#include "engine/proxies/builtin_shapes.h"
#include "graph/run_state.h"
#include "stages/barrier/cvt.h"
#include "stages/barrier/refine.h"
#include "stages/barrier/sizing.h"
#include "stages/barrier/spawn.h"
#include "stages/barrier/voronoi.h"
#include "tests/engine_fixtures.h"
#include "tests/squamation_fixtures.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <iostream>
#include <sstream>

namespace scales {
namespace {

using test::config_from_yaml;
using test::TempDir;

// ------------------------------------------------------------ expressions

double eval(const std::string& text, double x = 0, double y = 0, double z = 0, double t = 0) {
  return Expression(text).evaluate(x, y, z, t);
}

TEST(SizingExpression, ValuesAndPrecedence) {
  EXPECT_DOUBLE_EQ(eval("1 + 2 * 3"), 7);
  EXPECT_DOUBLE_EQ(eval("(1 + 2) * 3"), 9);
  EXPECT_DOUBLE_EQ(eval("8 / 4 / 2"), 1);           // left-associative
  EXPECT_DOUBLE_EQ(eval("10 - 4 - 3"), 3);
  EXPECT_DOUBLE_EQ(eval("2 ^ 3 ^ 2"), 512);         // right-associative
  EXPECT_DOUBLE_EQ(eval("-2 ^ 2"), -4);             // ^ binds tighter than unary minus
  EXPECT_DOUBLE_EQ(eval("2 ^ -1"), 0.5);
  EXPECT_DOUBLE_EQ(eval("--3"), 3);
  EXPECT_DOUBLE_EQ(eval("+3 * -2"), -6);
  EXPECT_DOUBLE_EQ(eval("1.5e1 + .5"), 15.5);
  EXPECT_DOUBLE_EQ(eval("1 + 0.5*x - y*y", 2, 3), 1 + 1 - 9);
  EXPECT_DOUBLE_EQ(eval("x + 10*y + 100*z + 1000*t", 1, 2, 3, 4), 4321);
  EXPECT_DOUBLE_EQ(eval("abs(-2) + sqrt(16) + exp(0) + log(1)"), 7);
  EXPECT_NEAR(eval("sin(pi / 2) + cos(pi)"), 0, 1e-15);
  EXPECT_DOUBLE_EQ(eval("min(3, 1, 2) + max(4, 7)"), 8);
  EXPECT_DOUBLE_EQ(eval("clamp(5, 0, 2) + clamp(-1, 0, 2) + clamp(1, 0, 2)"), 3);
  EXPECT_DOUBLE_EQ(eval("clamp(1 - 0.65 * t, 0.35, 1)", 0, 0, 0, 1), 0.35);
  EXPECT_TRUE(Expression("1 + t").uses_t());
  EXPECT_FALSE(Expression("1 + x").uses_t());
  EXPECT_TRUE(std::isnan(eval("sqrt(-1)")));
}

//! The position and message of the error `text` gives.
std::pair<int, std::string> error_of(const std::string& text) {
  try {
    Expression e(text);
  } catch (const ExpressionError& e) {
    return {e.position(), e.what()};
  }
  return {0, "no error"};
}

TEST(SizingExpression, ErrorsNameThePosition) {
  struct Case {
    const char* text;
    int position;
    const char* message;
  };
  const Case cases[] = {
      {"", 1, "empty expression"},
      {"1 +", 4, "unexpected end of expression"},
      {"2 * (3 + x", 11, "expected ')'"},
      {"1 $ 2", 3, "unexpected '$'"},
      {"1 + w", 5, "unknown name 'w'"},
      {"2 * foo(1)", 5, "unknown name 'foo'"},
      {"clamp(1, 2)", 1, "clamp takes 3 arguments (got 2)"},
      {"min(1)", 1, "min takes at least 2 arguments (got 1)"},
      {"sqrt(1, 2)", 1, "sqrt takes 1 argument (got 2)"},
      {"sqrt 2", 6, "expected '(' after function sqrt"},
      {"(1 + 2))", 8, "unexpected ')'"},
      {"1 2", 3, "unexpected '2'"},
      {"3 * ", 5, "unexpected end of expression"},
  };
  for (const Case& c : cases) {
    const auto [position, message] = error_of(c.text);
    EXPECT_EQ(position, c.position) << "'" << c.text << "': " << message;
    EXPECT_NE(message.find(c.message), std::string::npos) << "'" << c.text << "': " << message;
    EXPECT_NE(message.find("at character " + std::to_string(c.position)), std::string::npos) << message;
  }
}

// ------------------------------------------------------------ config

const char* kSphereHead = R"(mesh: builtin:sphere
lateral_line: {polyline: [[0, -1, 0], [1, 0, 0], [0, 1, 0]]}
scales:
  gamma: 0.2
)";

//! The ConfigError message (and exit code 78) of a sizing block.
std::string config_error(const std::string& sizing_yaml, const std::string& head = kSphereHead) {
  try {
    config_from_yaml(head + sizing_yaml);
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.exit_code(), 78);
    return e.what();
  }
  return "no error";
}

TEST(SizingConfig, ParsesEveryKind) {
  Config c = config_from_yaml(kSphereHead);
  EXPECT_EQ(c.sizing.kind, SizingSpec::Kind::none);
  EXPECT_FALSE(c.sizing.active());
  EXPECT_EQ(c.sizing.min, 0.1);
  EXPECT_EQ(c.sizing.max, 10);

  c = config_from_yaml(std::string(kSphereHead) + "  sizing: {kind: lateral_distance, from: 1, to: 0.35, min: 0.2}\n");
  EXPECT_EQ(c.sizing.kind, SizingSpec::Kind::lateral_distance);
  EXPECT_EQ(c.sizing.from, 1);
  EXPECT_EQ(c.sizing.to, 0.35);
  EXPECT_EQ(c.sizing.min, 0.2);

  c = config_from_yaml(std::string(kSphereHead) + "  sizing: {kind: expression, expression: \"1 + 0.5*x\"}\n");
  EXPECT_EQ(c.sizing.kind, SizingSpec::Kind::expression);
  EXPECT_EQ(c.sizing.expression, "1 + 0.5*x");

  c = config_from_yaml(std::string(kSphereHead), {"scales.sizing.kind=expression", "scales.sizing.expression=2*t"});
  EXPECT_EQ(c.sizing.expression, "2*t");

  // Kind none ignores the other kinds' keys: an override switches a graded config off.
  c = config_from_yaml(std::string(kSphereHead) + "  sizing: {kind: lateral_distance, from: 1, to: 0.35}\n",
                       {"scales.sizing.kind=none"});
  EXPECT_FALSE(c.sizing.active());
}

TEST(SizingConfig, ErrorsNameTheKeyLineAndColumn) {
  // Lines: the head has 4, so the sizing block starts on line 5.
  EXPECT_EQ(config_error("  sizing: {kind: lateral}\n"),
            "<test config>:5:18: scales.sizing.kind: unknown kind 'lateral' (valid: none, vertex_attribute, "
            "lateral_distance, expression)");
  EXPECT_EQ(config_error("  sizing: {kind: lateral_distanse, from: 1, to: 2}\n").find("did you mean 'lateral_distance'"),
            std::string("<test config>:5:18: scales.sizing.kind: unknown kind 'lateral_distanse' (").size());
  EXPECT_EQ(config_error("  sizing: {kind: lateral_distance, to: 0.5}\n"),
            "<test config>:5:11: scales.sizing.from: required with kind lateral_distance");
  EXPECT_EQ(config_error("  sizing: {kind: lateral_distance, from: 0, to: 0.5}\n"),
            "<test config>:5:42: scales.sizing.from: must be > 0 (got 0)");
  // Both errors, in the file's order.
  EXPECT_EQ(config_error("  sizing: {kind: expression, expression: \"1 +\", from: 2}\n"),
            "<test config>:5:42: scales.sizing.expression: at character 4: unexpected end of expression (expected a "
            "number, a name or '(') in '1 +'\n"
            "<test config>:5:49: scales.sizing.from: not used by kind expression");
  EXPECT_EQ(config_error("  sizing: {kind: expression, expression: \"1 + (x\"}\n"),
            "<test config>:5:42: scales.sizing.expression: at character 7: unexpected end of expression "
            "(expected ')') in '1 + (x'");
  EXPECT_EQ(config_error("  sizing: {kind: expression, expression: \"2 * q\"}\n"),
            "<test config>:5:42: scales.sizing.expression: at character 5: unknown name 'q' (variables x, y, z, t; "
            "constant pi; functions abs, sqrt, exp, log, sin, cos, min, max, clamp) in '2 * q'");
  EXPECT_EQ(config_error("  sizing: {kind: none, min: -1}\n"),
            "<test config>:5:29: scales.sizing.min: must be > 0 (got -1)");
  EXPECT_EQ(config_error("  sizing: {kind: none, min: 2, max: 1}\n"),
            "<test config>:5:37: scales.sizing.max: must be >= scales.sizing.min = 2 (got 1)");
  EXPECT_EQ(config_error("  sizing: {kind: none, min: 20}\n"),
            "<test config>:5:29: scales.sizing.min: must be <= scales.sizing.max = 10 (got 20)");
  EXPECT_EQ(config_error("  sizing: {kind: none, mni: 2}\n"),
            "<test config>:5:24: scales.sizing.mni: unknown key (did you mean 'min'?)");
  EXPECT_EQ(config_error("  sizing: {kind: vertex_attribute}\n"),
            "<test config>:5:11: scales.sizing.file: required with kind vertex_attribute and a built-in mesh");
  EXPECT_EQ(config_error("  sizing: {kind: vertex_attribute}\n", "mesh: configs/meshes/alligator.obj\n"
                                                                  "lateral_line: {polyline: [[0, 0, 0], [1, 0, 0]]}\n"
                                                                  "scales:\n  gamma: 20\n")
                .find("scales.sizing.file: kind vertex_attribute needs a PLY file with vertex properties (got "),
            std::string("<test config>:5:11: ").size());
  EXPECT_EQ(config_error("  sizing: 3\n"), "<test config>:5:11: scales.sizing: expected a map (got '3')");
}

// ------------------------------------------------------------ vertex attribute

//! An ASCII PLY of a 2 x 2 quad grid in z = 0 (9 vertices, 8 triangles) with
//! the vertex property `size` (and `other`).
std::string grid_ply(const std::vector<double>& size) {
  std::ostringstream s;
  s << "ply\nformat ascii 1.0\nelement vertex 9\nproperty float x\nproperty float y\nproperty float z\n"
       "property float size\nproperty float other\nelement face 8\nproperty list uchar int vertex_indices\n"
       "end_header\n";
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) s << i << " " << j << " 0 " << size[j * 3 + i] << " 7\n";
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const int a = j * 3 + i, b = a + 1, c = a + 4, d = a + 3;
      s << "3 " << a << " " << b << " " << c << "\n3 " << a << " " << c << " " << d << "\n";
    }
  return s.str();
}

TEST(SizingAttribute, ReadFromPlyAndCarriedThroughTheRefinement) {
  const TempDir dir;
  const std::vector<double> size{1, 1, 1, 0.5, 0.5, 0.5, 0.25, 0.25, 0.25};
  const auto file = dir.write("grid.ply", grid_ply(size));
  const MeshData data = read_mesh(file);
  SizingSpec spec;
  spec.kind = SizingSpec::Kind::vertex_attribute;
  spec.property = "size";
  spec.min = 0.3;  // clamps the top row
  const std::vector<double> values = read_sizing_attribute(data, spec, file);
  ASSERT_EQ(values.size(), 9u);
  for (int v = 0; v < 9; ++v) {
    const Vec3d p = data.mesh.point(VertexHandle(v));
    EXPECT_DOUBLE_EQ(values[v], p[1] == 0 ? 1 : (p[1] == 1 ? 0.5 : 0.25)) << v;
  }
  // Refined: every new vertex is a midpoint, its value the mean of its edge's: linear in y.
  const std::vector<char> all(data.mesh.n_faces(), 1);
  const RefineResult refined = refine_surface(data.mesh, all, 0.3, &values);
  ASSERT_EQ(refined.vertex_scale.size(), refined.mesh.n_vertices());
  SizingInputs inputs;
  inputs.vertex_values = &refined.vertex_scale;
  const SizingField field = build_sizing_field(refined.mesh, refined.growth_faces, spec, inputs);
  EXPECT_DOUBLE_EQ(field.min_factor, 0.3);
  EXPECT_DOUBLE_EQ(field.max_factor, 1.0);
  for (auto v : refined.mesh.vertices()) {
    const double y = refined.mesh.point(v)[1];
    const double linear = y <= 1 ? 1 - 0.5 * y : 0.5 - 0.25 * (y - 1);
    ASSERT_NEAR(refined.vertex_scale[v.idx()], linear, 1e-12) << "y " << y;
    ASSERT_NEAR(field.factor[v.idx()], std::max(0.3, linear), 1e-12);
  }
  // Graded refinement: edges at most 0.3 f, so the small end is finer.
  for (auto e : refined.mesh.edges()) {
    const auto h = refined.mesh.halfedge_handle(e, 0);
    const double f = std::min(refined.vertex_scale[refined.mesh.from_vertex_handle(h).idx()],
                              refined.vertex_scale[refined.mesh.to_vertex_handle(h).idx()]);
    ASSERT_LE(refined.mesh.calc_edge_length(e), 0.3 * f * (1 + 1e-12));
  }
  // Without a scale the refinement is the uniform one.
  EXPECT_TRUE(refine_surface(data.mesh, all, 0.3).vertex_scale.empty());
  EXPECT_LT(refine_surface(data.mesh, all, 0.3).mesh.n_vertices(), refined.mesh.n_vertices());
}

TEST(SizingAttribute, ErrorsNameTheFilePropertyAndVertex) {
  const TempDir dir;
  const auto file = dir.write("grid.ply", grid_ply({1, 1, 1, 1, -2, 1, 1, 1, 1}));
  const MeshData data = read_mesh(file);
  SizingSpec spec;
  spec.kind = SizingSpec::Kind::vertex_attribute;
  spec.property = "sise";
  try {
    read_sizing_attribute(data, spec, file);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "scales.sizing.property: '" + file.string() +
                                         "' has no vertex property 'sise' (present: other, size)");
  }
  spec.property = "size";
  try {
    read_sizing_attribute(data, spec, file);
    ADD_FAILURE() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.exit_code(), 65);
    EXPECT_EQ(std::string(e.what()), "scales.sizing: property 'size' of '" + file.string() +
                                         "' is -2 at vertex 4 (1, 1, 0); sizes must be > 0");
  }
  // A separate file must have the mesh's vertex count.
  const auto small = dir.write("small.ply",
                               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                               "property float z\nproperty float size\nelement face 1\n"
                               "property list uchar int vertex_indices\nend_header\n0 0 0 1\n1 0 0 1\n0 1 0 1\n"
                               "3 0 1 2\n");
  spec.file = small;
  try {
    read_sizing_attribute(data, spec, file);
    ADD_FAILURE() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(std::string(e.what()),
              "scales.sizing.file: '" + small.string() + "' has 3 vertices, the mesh 9");
  }
}

TEST(SizingAttribute, CliValidateFailsWithExitCode78OnAMissingProperty) {
  const TempDir dir;
  dir.write("grid.ply", grid_ply({1, 1, 1, 1, 1, 1, 1, 1, 1}));
  const auto config = dir.write("c.yaml", "mesh: grid.ply\n"
                                          "lateral_line: {polyline: [[0, 1, 0], [2, 1, 0]]}\n"
                                          "scales:\n  gamma: 0.5\n  sizing: {kind: vertex_attribute, property: width}\n"
                                          "output: {path: out.ply}\n");
  const auto result = test::run_scales({"validate", config.string()}, dir);
  EXPECT_EQ(result.exit_code, 78) << result.stderr_text;
  EXPECT_NE(result.stderr_text.find("scales.sizing.property: '" + (dir / "grid.ply").string() +
                                    "' has no vertex property 'width' (present: other, size)"),
            std::string::npos)
      << result.stderr_text;
}

// ------------------------------------------------------------ lateral and expression kinds

TEST(SizingField, LateralDistanceAndExpressionPerVertex) {
  const TriMesh patch = make_builtin_shape("flat_patch", {{"size", 2.0}, {"resolution", 8}});
  const std::vector<char> all(patch.n_faces(), 1);
  // A straight line along x from -0.5 to 0.5 (two segments).
  LateralLine line;
  line.points = {Vec3d(-0.5, 0, 0), Vec3d(0, 0, 0), Vec3d(0.5, 0, 0)};
  line.arc_length = {0, 0.5, 1};
  line.tangents.assign(3, Vec3d(1, 0, 0));
  const std::vector<LateralLine> lines{line};
  const std::vector<double> t = lateral_parameter(patch, lines);
  for (auto v : patch.vertices())
    ASSERT_NEAR(t[v.idx()], std::clamp(patch.point(v)[0] + 0.5, 0.0, 1.0), 1e-12) << patch.point(v);

  SizingSpec spec;
  spec.kind = SizingSpec::Kind::lateral_distance;
  spec.from = 2;
  spec.to = 0.5;
  spec.min = 0.75;
  SizingInputs inputs;
  inputs.lines = &lines;
  SizingField field = build_sizing_field(patch, all, spec, inputs);
  for (auto v : patch.vertices())
    ASSERT_NEAR(field.factor[v.idx()], std::max(0.75, 2 - 1.5 * t[v.idx()]), 1e-12);
  EXPECT_DOUBLE_EQ(field.min_factor, 0.75);
  EXPECT_DOUBLE_EQ(field.max_factor, 2.0);
  // At a point: barycentric interpolation of the corners.
  const SurfaceQuery query(patch);
  const SurfacePoint p = query.closest_point(Vec3d(-0.6, 0.3, 0));
  EXPECT_NEAR(field.at(patch, p), 2.0, 1e-12);  // t = 0 at all corners around x = -0.6 ... -0.5
  // Without the line the kind cannot be evaluated.
  EXPECT_THROW(build_sizing_field(patch, all, spec, SizingInputs{}), InvalidInput);

  spec.kind = SizingSpec::Kind::expression;
  spec.expression = "1 + x*x + t";
  spec.min = 0.1;
  field = build_sizing_field(patch, all, spec, inputs);
  for (auto v : patch.vertices()) {
    const Vec3d q = patch.point(v);
    ASSERT_NEAR(field.factor[v.idx()], std::min(10.0, 1 + q[0] * q[0] + t[v.idx()]), 1e-12);
  }
  // Not finite: a config error naming the first such vertex.
  spec.expression = "1 / (x + 1)";
  try {
    build_sizing_field(patch, all, spec, inputs);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).find("scales.sizing.expression: '1 / (x + 1)' is not a finite number at vertex "),
              0u)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("(-1, "), std::string::npos) << e.what();
  }
  // Values <= 0 are clamped to min.
  spec.expression = "x";
  field = build_sizing_field(patch, all, spec, inputs);
  EXPECT_DOUBLE_EQ(field.min_factor, 0.1);
  EXPECT_DOUBLE_EQ(field.max_factor, 1.0);
  // Kind none: inactive, f = 1.
  spec.kind = SizingSpec::Kind::none;
  field = build_sizing_field(patch, all, spec, inputs);
  EXPECT_FALSE(field.active());
  EXPECT_EQ(field.at(patch, p), 1.0);
}

// ------------------------------------------------------------ spawning

//! Sites per unit area in the box |x - cx| <= hx, |y| <= hy.
double density(const std::vector<Site>& sites, double cx, double hx, double hy) {
  int n = 0;
  for (const Site& s : sites) n += std::abs(s.position[0] - cx) <= hx && std::abs(s.position[1]) <= hy;
  return n / (4 * hx * hy);
}

TEST(SizingSpawn, SitesPerAreaFollowTheFactor) {
  const TriMesh patch = make_builtin_shape("flat_patch", {{"size", 4.0}, {"resolution", 40}});
  const double gamma = 0.15;
  const RefineResult r = refine_surface(patch, std::vector<char>(patch.n_faces(), 1), 0.25 * gamma * 0.5);
  const SurfaceQuery query(r.mesh);
  // A step: f = 1 for x < 0, 0.5 for x > 0 (the step itself within one edge).
  std::vector<double> factor(r.mesh.n_vertices());
  for (auto v : r.mesh.vertices()) factor[v.idx()] = r.mesh.point(v)[0] < 0 ? 1.0 : 0.5;
  Site seed;
  seed.position = Vec3d(0, 0, 0);
  SpawnParams params;
  params.gamma = gamma;
  params.factor = &factor;
  const SpawnResult spawned = spawn_sites(query, r.growth_faces, {seed}, params);
  for (const Site& s : spawned.sites)
    ASSERT_NEAR(s.size, s.position[0] < -0.05 ? 1.0 : (s.position[0] > 0.05 ? 0.5 : s.size), 1e-12);
  // Away from the step and the rim: hexagonal densities 1 / (sqrt(3)/2 (gamma f)^2).
  const double left = density(spawned.sites, -1.0, 0.7, 1.6), right = density(spawned.sites, 1.0, 0.7, 1.6);
  const double hex = 1 / (std::sqrt(3.0) / 2 * gamma * gamma);
  std::cout << "spawn: " << spawned.sites.size() << " sites, density left " << left << " right " << right
            << " (hexagonal " << hex << ", " << 4 * hex << "), ratio " << right / left << "\n";
  EXPECT_NEAR(left / hex, 1.0, 0.1);
  EXPECT_NEAR(right / (4 * hex), 1.0, 0.1);
  EXPECT_NEAR(right / left, 4.0, 0.4);  // (factor ratio)^-2

  // A linear factor: the whole count follows the area integral of 1 / (gamma f)^2.
  for (auto v : r.mesh.vertices()) factor[v.idx()] = 0.75 - 0.125 * r.mesh.point(v)[0];  // 1 .. 0.5
  SizingField field;
  field.factor = factor;
  const double expected = hexagonal_site_count(r.mesh, r.growth_faces, field, gamma);
  const SpawnResult linear = spawn_sites(query, r.growth_faces, {seed}, params);
  std::cout << "spawn, linear factor: " << linear.sites.size() << " sites, hexagonal packing " << expected << "\n";
  EXPECT_NEAR(linear.sites.size() / expected, 0.95, 0.1);  // uniform spawning on a patch gives ~0.95 too (rim)
}

// ------------------------------------------------------------ weighted CVT

struct Scene {
  TriMesh surface;
  std::vector<char> in_region;
  std::unique_ptr<SurfaceQuery> query;
  std::vector<Site> sites;
  std::vector<double> factor;
};

//! A flat patch refined, its factor linear in x (1 at x = -2 .. 0.4 at x = 2),
//! and sites from the graded spawning.
void make_graded_patch(Scene& s, double gamma, double jitter) {
  const TriMesh patch = make_builtin_shape("flat_patch", {{"size", 4.0}, {"resolution", 24}});
  const RefineResult r = refine_surface(patch, std::vector<char>(patch.n_faces(), 1), 0.25 * gamma * 0.4);
  s.surface = r.mesh;
  s.in_region = r.growth_faces;
  s.query = std::make_unique<SurfaceQuery>(s.surface);
  s.factor.resize(s.surface.n_vertices());
  for (auto v : s.surface.vertices()) s.factor[v.idx()] = 0.7 - 0.15 * s.surface.point(v)[0];
  Site seed;
  seed.position = Vec3d(-2, 0, 0);
  SpawnParams params;
  params.gamma = gamma;
  params.factor = &s.factor;
  s.sites = spawn_sites(*s.query, s.in_region, {seed}, params).sites;
  // Shake the lattice so that Lloyd has work to do (deterministic).
  unsigned state = 99u;
  for (Site& site : s.sites) {
    state = state * 1664525u + 1013904223u;
    const double a = (state >> 8) / double(1u << 24) * 2 * M_PI;
    const Vec3d p = site.position + jitter * gamma * site.size * Vec3d(std::cos(a), std::sin(a), 0);
    site.position = s.query->closest_point(p).point;
  }
}

const DirectionAt kAlongX = [](const SurfacePoint&, const Vec3d&) { return Vec3d(1, 0, 0); };

//! Mean region area (vertex-lumped) of the sites whose x lies in [lo, hi].
double mean_area(const Scene& s, const VoronoiColoring& c, double lo, double hi) {
  std::vector<double> area(s.sites.size(), 0.0);
  for (auto f : s.surface.faces()) {
    const double a = s.surface.calc_face_area(f) / 3;
    for (auto v : s.surface.fv_range(f)) area[c.site[v.idx()]] += a;
  }
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < s.sites.size(); ++i) {
    const Vec3d& p = s.sites[i].position;
    if (p[0] < lo || p[0] > hi || std::abs(p[1]) > 1.5) continue;
    sum += area[i];
    ++n;
  }
  EXPECT_GT(n, 5);
  return sum / n;
}

TEST(SizingCvt, WeightedEnergyNeverRisesAndCellsGradeLikeTheFactor) {
  for (double alpha : {0.0, 0.06}) {
    Scene s;
    make_graded_patch(s, 0.25, 0.3);
    CvtParams params;
    params.alpha = alpha;
    params.max_iterations = 40;
    params.tolerance = 1e-7;
    params.factor = &s.factor;
    const CvtResult r = run_cvt(s.surface, s.in_region, s.sites, *s.query, kAlongX, params);
    ASSERT_GE(r.energy.size(), 2u);
    for (std::size_t k = 1; k < r.energy.size(); ++k)
      EXPECT_LE(r.energy[k], r.energy[k - 1] * (1 + 1e-9)) << "alpha " << alpha << ": energy rose at step " << k;
    EXPECT_LT(r.energy.back(), 0.9 * r.energy.front());
    EXPECT_EQ(r.empty_sites, 0);
    // A moved site's size is f at its point; f(x) = 0.7 - 0.15 x.
    for (const Site& site : s.sites) ASSERT_NEAR(site.size, 0.7 - 0.15 * site.position[0], 1e-9);
    // Cells near x = -1.5 (f 0.925) vs x = 1.5 (f 0.475): area ratio ~ (0.925 / 0.475)^2 = 3.79.
    const double big = mean_area(s, r.coloring, -1.8, -1.2), small = mean_area(s, r.coloring, 1.2, 1.8);
    std::cout << "weighted cvt, alpha " << alpha << ": " << s.sites.size() << " sites, " << r.iterations
              << " steps, energy " << r.energy.front() << " -> " << r.energy.back() << ", rejected "
              << r.rejected_moves << "; mean area " << big << " / " << small << " = " << big / small << "\n";
    EXPECT_NEAR(big / small, std::pow(0.925 / 0.475, 2), 0.2 * std::pow(0.925 / 0.475, 2));
  }
}

TEST(SizingCvt, IncrementalWeightedStepsGiveExactlyThePlainWeightedLloyd) {
  for (double alpha : {0.0, 0.08}) {
    Scene s;
    make_graded_patch(s, 0.35, 0.4);
    for (std::size_t i = 0; i < s.sites.size(); i += 17) s.sites[i].lateral = true;
    std::vector<Site> reference = s.sites;
    CvtParams params;
    params.alpha = alpha;
    params.max_iterations = 12;
    params.tolerance = 1e-12;
    params.factor = &s.factor;
    const std::vector<double> expected = test::reference_lloyd(s.surface, s.in_region, *s.query, reference, kAlongX, params, &s.factor);
    const CvtResult r = run_cvt(s.surface, s.in_region, s.sites, *s.query, kAlongX, params);
    ASSERT_EQ(r.energy, expected) << "alpha " << alpha;
    ASSERT_EQ(s.sites.size(), reference.size());
    for (std::size_t i = 0; i < s.sites.size(); ++i) {
      ASSERT_EQ(s.sites[i].position, reference[i].position) << i;
      ASSERT_EQ(s.sites[i].frame.oy, reference[i].frame.oy) << i;
      ASSERT_EQ(s.sites[i].size, reference[i].size) << i;
    }
    EXPECT_LT(r.searched_vertices, r.recolored_vertices);  // the incremental path was taken
  }
}

// Why the segments are alpha * f long: with a fixed alpha the small cells of
// a graded CVT are far more elongated than the large ones (alpha is a larger
// fraction of their size); scaled, both keep about the same aspect ratio.
TEST(SizingCvt, ScaledSegmentsKeepTheAspectRatioAcrossSizes) {
  double big[2], small[2];
  for (int scaled = 0; scaled < 2; ++scaled) {
    Scene s;
    make_graded_patch(s, 0.3, 0.2);
    if (!scaled)
      for (Site& site : s.sites) site.size = 1;
    CvtParams params;
    params.alpha = 0.09;
    params.max_iterations = 15;
    params.tolerance = 1e-6;
    params.factor = &s.factor;
    const std::vector<double> energy = test::reference_lloyd(s.surface, s.in_region, *s.query, s.sites, kAlongX, params, &s.factor, scaled == 1);
    const VoronoiColoring c = color_vertices(s.surface, s.in_region, s.sites, params.alpha);
    const test::MomentRatio large = test::mean_moment_ratio(s.surface, c, s.sites, -1.8, -0.9, 1.5);  // f 0.84 .. 0.97
    const test::MomentRatio little = test::mean_moment_ratio(s.surface, c, s.sites, 0.9, 1.8, 1.5);   // f 0.43 .. 0.57
    EXPECT_GT(large.count, 5);
    EXPECT_GT(little.count, 5);
    big[scaled] = large.mean;
    small[scaled] = little.mean;
    std::cout << (scaled ? "alpha * f" : "fixed alpha") << ": M_yy / M_xx large cells " << big[scaled]
              << ", small cells " << small[scaled] << " (" << energy.size() - 1 << " steps)\n";
  }
  EXPECT_GT(big[1], 1.2);                            // anisotropic at all
  EXPECT_NEAR(small[1] / big[1], 1.0, 0.3);          // scaled: about the same shape (measured 0.82)
  EXPECT_GT(small[0] / big[0], 2.0);                 // fixed: small cells far more elongated (measured 2.9)
}

// ------------------------------------------------------------ graded alligator

//! The lateral-line parameter of a point: arc length of the nearest point of
//! the line over its length (brute force, independent of lateral_parameter).
double line_parameter(const LateralLine& line, const Vec3d& p) {
  double best = 1e300, at = 0;
  for (std::size_t i = 0; i + 1 < line.points.size(); ++i) {
    const Vec3d a = line.points[i], d = line.points[i + 1] - a;
    const double len2 = d.sqrnorm();
    const double u = len2 > 0 ? std::clamp(OpenMesh::dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
    const double dist = (a + u * d - p).norm();
    if (dist < best) {
      best = dist;
      at = line.arc_length[i] + u * std::sqrt(len2);
    }
  }
  return at / line.length();
}

//! The barrier stages of graded_lizard.yaml at a coarser gamma.
struct GradedRun {
  RunOptions options;
  PipelineHooks hooks;
  Config config;
  std::unique_ptr<RunState> state;
};
void run_graded(GradedRun& run, int threads) {
  run.config = load_config(test::source_path("configs/graded_lizard.yaml"), {"scales.gamma=22"});
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  run.state = std::make_unique<RunState>(run.config, run.options, run.hooks);
  run_squamation(*run.state);
}

TEST(SizingGradedLizard, RegionAreaFallsAlongTheLateralLine) {
  GradedRun run;
  run_graded(run, 2);
  const RunState& state = *run.state;
  ASSERT_EQ(state.lines.size(), 1u);
  ASSERT_TRUE(state.sizing.active());
  EXPECT_NEAR(state.sizing.min_factor, 0.35, 1e-9);
  EXPECT_NEAR(state.sizing.max_factor, 1.0, 1e-9);
  const Regions& regions = state.regions;
  const TriMesh& m = regions.surface;
  // Interior regions only: those cut by the outline are partial cells.
  constexpr int kBins = 4;
  double sum[kBins] = {0}, t_sum[kBins] = {0};
  int count[kBins] = {0};
  for (const Region& r : regions) {
    bool rim = false;
    for (int v : r.boundary) rim = rim || m.is_boundary(VertexHandle(v));
    if (rim) continue;
    double area = 0;
    for (int f : r.faces) area += m.calc_face_area(FaceHandle(f));
    const double t = line_parameter(state.lines[0], r.site.position);
    const int bin = std::min(kBins - 1, static_cast<int>(t * kBins));
    sum[bin] += area;
    t_sum[bin] += t;
    ++count[bin];
  }
  std::cout << "graded lizard: " << regions.size() << " regions; interior mean area by t bin:";
  double mean[kBins];
  for (int b = 0; b < kBins; ++b) {
    ASSERT_GT(count[b], 10) << "bin " << b;
    mean[b] = sum[b] / count[b];
    std::cout << " [" << b << ": " << count[b] << " regions, t " << t_sum[b] / count[b] << ", area " << mean[b] << "]";
  }
  std::cout << "\n";
  for (int b = 1; b < kBins; ++b) EXPECT_LT(mean[b], mean[b - 1]) << "bin " << b;
  // The first/last ratio against f^2 at the bins' mean parameters (f = 1 - 0.65 t).
  auto f = [](double t) { return 1.0 - 0.65 * t; };
  const double expected = std::pow(f(t_sum[0] / count[0]) / f(t_sum[kBins - 1] / count[kBins - 1]), 2);
  const double ratio = mean[0] / mean[kBins - 1];
  std::cout << "graded lizard: first/last mean area " << ratio << ", expected (f ratio)^2 " << expected << "\n";
  EXPECT_NEAR(ratio, expected, 0.25 * expected);
  // The report's sizing figures.
  const test::JsonValue report = test::parse_json(state.report.dump());
  const test::JsonValue& sizing = report["sizing"];
  EXPECT_EQ(sizing["kind"].string(), "lateral_distance");
  EXPECT_DOUBLE_EQ(sizing["min_factor"].number(), state.sizing.min_factor);
  EXPECT_DOUBLE_EQ(sizing["max_factor"].number(), state.sizing.max_factor);
  EXPECT_EQ(sizing["sites"].integer(), report["sites"]["total"].integer());
  // The spawning fills ~the hexagonal packing of the local spacing.
  EXPECT_NEAR(sizing["sites"].number() / sizing["hexagonal_sites"].number(), 1.0, 0.1);
}

TEST(SizingGradedLizard, WholeRunWritesASoundMesh) {
  const TempDir dir;
  const Config config = load_config(test::source_path("configs/graded_lizard.yaml"), {"scales.gamma=30"});
  const test::EngineRun run = test::run_engine(config, dir, "graded");
  const Topology input = compute_topology(read_mesh(config.mesh.path).mesh);
  test::expect_sound_output(run, input);
  EXPECT_EQ(run.report["sizing"]["kind"].string(), "lateral_distance");
  EXPECT_EQ(run.report["sizing"]["sites"].integer(), run.report["regions"]["count"].integer());
  EXPECT_EQ(run.report["scales"]["failed"].integer(), 0);
}

TEST(SizingGradedLizard, SameSitesAndRegionsForOneAndTwoThreads) {
  GradedRun a, b;
  run_graded(a, 1);
  run_graded(b, 2);
  ASSERT_EQ(a.state->sites.size(), b.state->sites.size());
  for (std::size_t i = 0; i < a.state->sites.size(); ++i) {
    ASSERT_EQ(a.state->sites[i].position, b.state->sites[i].position) << i;
    ASSERT_EQ(a.state->sites[i].size, b.state->sites[i].size) << i;
  }
  ASSERT_EQ(a.state->sizing.factor, b.state->sizing.factor);
  ASSERT_EQ(a.state->regions.face_region, b.state->regions.face_region);
}

}  // namespace
}  // namespace scales
