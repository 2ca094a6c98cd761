// The config's key table and the JSON Schema made from it (engine/config/
// schema.h): the schema is valid JSON with every key of the table; a small
// structural validator (the JSON Schema keywords the schema uses) accepts
// every shipped config and refuses what the loader refuses; the table's
// defaults and ranges are the loader's; `scales schema` prints it.

#include "engine/config/config.h"
#include "engine/config/schema.h"
#include "engine/core/errors.h"
#include "helpers.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

namespace scales {
namespace {

namespace fs = std::filesystem;

const std::string kMinimal =
    "mesh: builtin:sphere\n"
    "lateral_line:\n"
    "  polyline: [[0, 0, 1], [0, 1, 1]]\n";

const YAML::Node& schema() {
  static const YAML::Node node = YAML::Load(config_json_schema());  // JSON is YAML
  return node;
}

// ---- a structural JSON Schema validator ----------------------------------------

//! The JSON type of a YAML node as a config gives it: a quoted scalar is a
//! string; a plain one an integer, a number, a boolean or a string.
std::string type_of(const YAML::Node& n) {
  if (n.IsMap()) return "object";
  if (n.IsSequence()) return "array";
  if (n.IsNull()) return "null";
  if (n.Tag() == "!") return "string";
  const std::string& s = n.Scalar();
  char* end = nullptr;
  (void)std::strtoll(s.c_str(), &end, 10);
  if (!s.empty() && *end == '\0') return "integer";
  (void)std::strtod(s.c_str(), &end);
  if (!s.empty() && *end == '\0') return "number";
  if (s == "true" || s == "false") return "boolean";
  return "string";
}

bool has_type(const YAML::Node& n, const std::string& type) {
  const std::string t = type_of(n);
  return t == type || (type == "number" && t == "integer");
}

//! Appends to `errors` what in `value` the `rule` (a schema) refuses.
void check(const YAML::Node& rule, const YAML::Node& value, const std::string& at, std::vector<std::string>& errors) {
  if (rule.IsScalar()) {  // true / false schemas
    if (rule.as<bool>() == false) errors.push_back(at + ": not allowed");
    return;
  }
  if (rule["$ref"]) {
    const std::string ref = rule["$ref"].as<std::string>();
    const std::string prefix = "#/$defs/";
    ASSERT_EQ(ref.compare(0, prefix.size(), prefix), 0) << ref;
    const YAML::Node target = schema()["$defs"][ref.substr(prefix.size())];
    ASSERT_TRUE(target.IsDefined()) << ref;
    check(target, value, at, errors);
    return;
  }
  if (const YAML::Node type = rule["type"]) {
    bool ok = false;
    if (type.IsSequence())
      for (const auto& t : type) ok = ok || has_type(value, t.as<std::string>());
    else
      ok = has_type(value, type.as<std::string>());
    if (!ok) {
      errors.push_back(at + ": not of type " + YAML::Dump(type));
      return;
    }
  }
  if (const YAML::Node choices = rule["enum"]) {
    bool ok = false;
    for (const auto& c : choices) ok = ok || (value.IsScalar() && c.Scalar() == value.Scalar());
    if (!ok) errors.push_back(at + ": not one of the choices");
  }
  if (const YAML::Node c = rule["const"])
    if (!value.IsScalar() || c.Scalar() != value.Scalar()) errors.push_back(at + ": not " + c.Scalar());
  if (value.IsScalar() && (type_of(value) == "number" || type_of(value) == "integer")) {
    const double v = value.as<double>();
    if (rule["minimum"] && !(v >= rule["minimum"].as<double>())) errors.push_back(at + ": below minimum");
    if (rule["maximum"] && !(v <= rule["maximum"].as<double>())) errors.push_back(at + ": above maximum");
    if (rule["exclusiveMinimum"] && !(v > rule["exclusiveMinimum"].as<double>())) errors.push_back(at + ": not above exclusiveMinimum");
    if (rule["exclusiveMaximum"] && !(v < rule["exclusiveMaximum"].as<double>())) errors.push_back(at + ": not below exclusiveMaximum");
  }
  if (rule["minLength"] && value.IsScalar() && value.Scalar().size() < rule["minLength"].as<std::size_t>())
    errors.push_back(at + ": too short");
  if (value.IsSequence()) {
    if (rule["minItems"] && value.size() < rule["minItems"].as<std::size_t>()) errors.push_back(at + ": too few items");
    if (rule["maxItems"] && value.size() > rule["maxItems"].as<std::size_t>()) errors.push_back(at + ": too many items");
    if (const YAML::Node items = rule["items"])
      for (std::size_t i = 0; i < value.size(); ++i) check(items, value[i], at + "[" + std::to_string(i) + "]", errors);
  }
  if (value.IsMap()) {
    const YAML::Node properties = rule["properties"];
    for (auto it = value.begin(); it != value.end(); ++it) {
      const std::string name = it->first.Scalar();
      const std::string path = at.empty() ? name : at + "." + name;
      if (properties && properties[name]) check(properties[name], it->second, path, errors);
      else if (const YAML::Node extra = rule["additionalProperties"]) check(extra, it->second, path, errors);
    }
    if (const YAML::Node required = rule["required"])
      for (const auto& name : required)
        if (!value[name.Scalar()]) errors.push_back(at + ": lacks " + name.Scalar());
  }
  auto passes = [&](const YAML::Node& sub) {
    std::vector<std::string> sub_errors;
    check(sub, value, at, sub_errors);
    return sub_errors.empty();
  };
  if (const YAML::Node all = rule["allOf"])
    for (const auto& sub : all) check(sub, value, at, errors);
  if (const YAML::Node any = rule["anyOf"]) {
    bool ok = false;
    for (const auto& sub : any) ok = ok || passes(sub);
    if (!ok) errors.push_back(at + ": matches none of anyOf");
  }
  if (const YAML::Node one = rule["oneOf"]) {
    int matched = 0;
    for (const auto& sub : one) matched += passes(sub) ? 1 : 0;
    if (matched != 1) errors.push_back(at + ": matches " + std::to_string(matched) + " of oneOf");
  }
  if (const YAML::Node negated = rule["not"])
    if (passes(negated)) errors.push_back(at + ": matches what 'not' forbids");
  if (const YAML::Node condition = rule["if"])
    if (passes(condition) && rule["then"]) check(rule["then"], value, at, errors);
}

std::vector<std::string> schema_errors(const std::string& yaml) {
  std::vector<std::string> errors;
  check(schema(), YAML::Load(yaml), "", errors);
  return errors;
}

bool loader_accepts(const std::string& yaml, const std::vector<std::string>& sets = {}) {
  try {
    parse_config(yaml, "/nonexistent-base", sets, "t.yaml");
    return true;
  } catch (const ConfigError&) {
    return false;
  }
}

// ---- the tests --------------------------------------------------------------------

TEST(ConfigSchema, IsJsonSchemaWithEveryKeyOfTheTable) {
  const YAML::Node& s = schema();
  ASSERT_TRUE(s.IsMap());
  EXPECT_EQ(s["$schema"].as<std::string>(), "https://json-schema.org/draft/2020-12/schema");
  EXPECT_FALSE(s["additionalProperties"].as<bool>());
  for (const KeyInfo& key : config_keys()) {
    if (key.path.empty()) continue;
    // Walk the path through the properties (lateral_line's keys also lie in $defs).
    YAML::Node node = YAML::Clone(s);  // reset() moves this handle; `=` would write into the tree
    std::size_t start = 0;
    while (true) {
      const auto dot = key.path.find('.', start);
      const std::string name = key.path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
      const YAML::Node child = node["properties"][name];
      node.reset(child);
      ASSERT_TRUE(node.IsDefined()) << key.path;
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    EXPECT_TRUE(node["description"] || node["oneOf"]) << key.path;
    if (!key.default_json.empty()) {
      ASSERT_TRUE(node["default"].IsDefined()) << key.path;
      EXPECT_EQ(YAML::Dump(node["default"]), YAML::Dump(YAML::Load(key.default_json))) << key.path;
    }
    if (key.minimum) {
      EXPECT_EQ(node[key.exclusive_minimum ? "exclusiveMinimum" : "minimum"].as<double>(), *key.minimum) << key.path;
    }
    if (key.maximum) {
      EXPECT_EQ(node[key.exclusive_maximum ? "exclusiveMaximum" : "maximum"].as<double>(), *key.maximum) << key.path;
    }
    if (key.type == KeyType::choice) {
      EXPECT_EQ(node["enum"].size(), key.choices.size()) << key.path;
    }
  }
  // And no key of the schema is missing from the table (the root's and the sections').
  for (auto it = s["properties"].begin(); it != s["properties"].end(); ++it)
    EXPECT_NO_THROW(config_key(it->first.Scalar())) << it->first.Scalar();
  for (auto it = s["properties"]["proxies"]["properties"].begin(); it != s["properties"]["proxies"]["properties"].end(); ++it)
    EXPECT_NO_THROW(config_key("proxies." + it->first.Scalar())) << it->first.Scalar();
}

TEST(ConfigSchema, EveryShippedConfigLoadsAndValidates) {
  int configs = 0;
  for (const auto& entry : fs::directory_iterator(test::source_path("configs"))) {
    if (entry.path().extension() != ".yaml") continue;
    ++configs;
    EXPECT_NO_THROW(load_config(entry.path())) << entry.path();
    const auto errors = schema_errors(test::read_bytes(entry.path()));
    EXPECT_TRUE(errors.empty()) << entry.path() << ": " << (errors.empty() ? "" : errors.front());
  }
  EXPECT_GE(configs, 9);
}

TEST(ConfigSchema, AcceptsAndRefusesWhatTheLoaderDoes) {
  // Each: a config body after kMinimal, and whether it is valid.
  const std::vector<std::pair<std::string, bool>> cases{
      {"", true},
      {"scales: {gamma: 0.2, alpha: 0.1}\n", true},
      {"scales: {gamma: 0}\n", false},
      {"scales: {gama: 1}\n", false},
      {"proxies: {other: [{proxy: builtin:plate, weight: 2}, {proxy: builtin:spike}]}\n", true},
      {"proxies: {other: [{proxy: builtin:plate, weight: 0}]}\n", false},
      {"proxies: {other: [{proxy: builtin:plate, below: 1}]}\n", false},
      {"proxies: {lateral: builtin:spike, variation: {height: 0.2, tilt_deg: 10}}\n", true},
      {"proxies: {variation: {size: 0.95}}\n", false},
      {"proxies: {variation: {rotation: 5}}\n", false},
      {"growth_region: {kind: box, min: [0, 0, 0], max: [1, 1, 1]}\n", true},
      {"growth_region: {kind: box, min: [0, 0, 0]}\n", false},
      {"growth_region: {kind: sphere, center: [0, 0, 0], radius: 1, normal: [0, 0, 1]}\n", false},
      {"growth_region: {center: [0, 0, 0]}\n", false},
      {"growth_region: {kind: cube}\n", false},
      {"growth_region: {kind: half_space, point: [0, 0, 0], normal: [0, 0, 1], invert: true}\n", true},
      {"scales: {sizing: {kind: lateral_distance, from: 1, to: 0.5, min: 0.2}}\n", true},
      {"scales: {sizing: {kind: lateral_distance, from: 1}}\n", false},
      {"scales: {sizing: {kind: expression, expression: '1 + x', from: 1}}\n", false},
      {"scales: {sizing: {kind: none, from: 1}}\n", true},
      {"field: {site_iterations: 0}\n", false},
      {"cvt: {iterations: 30, edge_length: 1}\n", true},
      {"cvt: {edge_length: 1.5}\n", false},
      {"output: {subdivision_levels: 5}\n", false},
      {"output: {gltf_split: proxy, crease_angle_deg: 30}\n", true},
      {"output: {gltf_split: mesh}\n", false},
      {"validation: {self_intersections: full}\n", true},
      {"repair: {degenerate_faces: fix}\n", false},
      {"limits: {max_memory: 8G}\n", true},
      {"threads: 4097\n", false},
      {"max_failed_fraction: 1\n", true},
      {"seed: 12345678901234\n", true},
      {"seed: -1\n", false},
      {"resolve: {enabled: false, max_rounds: 64, height_factor: 0.5}\n", true},
      {"resolve: {height_factor: 1}\n", false},
  };
  for (const auto& [body, valid] : cases) {
    const std::string yaml = kMinimal + body;
    EXPECT_EQ(loader_accepts(yaml), valid) << body;
    const auto errors = schema_errors(yaml);
    EXPECT_EQ(errors.empty(), valid) << body << (errors.empty() ? "" : errors.front());
  }
  // The root's forms: exactly one of lateral_line and lateral_lines; the
  // line's: exactly one of polyline, file and stroke.
  const std::string two_lines = "mesh: builtin:sphere\nlateral_lines:\n  - polyline: [[0, 0, 1], [0, 1, 1]]\n"
                                "  - polyline: [[1, 0, 1], [1, 1, 1]]\n";
  EXPECT_TRUE(loader_accepts(two_lines));
  EXPECT_TRUE(schema_errors(two_lines).empty());
  const std::string both = kMinimal + "lateral_lines:\n  - polyline: [[0, 0, 1], [0, 1, 1]]\n";
  EXPECT_FALSE(loader_accepts(both));
  EXPECT_FALSE(schema_errors(both).empty());
  EXPECT_FALSE(schema_errors("mesh: builtin:sphere\n").empty());
  const std::string line_and_file = "mesh: builtin:sphere\nlateral_line: {polyline: [[0, 0, 1], [0, 1, 1]], file: l.obj}\n";
  EXPECT_FALSE(loader_accepts(line_and_file));
  EXPECT_FALSE(schema_errors(line_and_file).empty());
}

TEST(ConfigSchema, TheTablesDefaultsAndRangesAreTheLoaders) {
  // Keys the minimal config can set alone: not below a kind or a line.
  auto settable = [](const KeyInfo& k) {
    return !k.path.empty() && k.path.rfind("growth_region.", 0) != 0 && k.path.rfind("scales.sizing.", 0) != 0 &&
           k.path.rfind("lateral_line", 0) != 0 && k.path.rfind("mesh", 0) != 0;
  };
  int defaults = 0, ranges = 0;
  for (const KeyInfo& k : config_keys()) {
    if (!settable(k)) continue;
    if (!k.default_json.empty()) {
      ++defaults;
      EXPECT_TRUE(loader_accepts(kMinimal, {k.path + "=" + k.default_json})) << k.path;
    }
    if (k.type != KeyType::number && k.type != KeyType::integer) continue;
    ++ranges;
    const std::string phrase = range_phrase(k);
    auto text = [](double v) {
      std::ostringstream out;
      out << v;
      return out.str();
    };
    auto refused_with_range = [&](double v) {
      try {
        parse_config(kMinimal, "/base", {k.path + "=" + text(v)}, "t.yaml");
      } catch (const ConfigError& e) {
        return std::string(e.what()).find(phrase) != std::string::npos;
      }
      return false;
    };
    if (k.minimum) {
      EXPECT_EQ(loader_accepts(kMinimal, {k.path + "=" + text(*k.minimum)}), !k.exclusive_minimum) << k.path;
      EXPECT_TRUE(refused_with_range(*k.minimum - 1)) << k.path << ": " << phrase;
    }
    if (k.maximum) {
      EXPECT_EQ(loader_accepts(kMinimal, {k.path + "=" + text(*k.maximum)}), !k.exclusive_maximum) << k.path;
      EXPECT_TRUE(refused_with_range(*k.maximum + 1)) << k.path << ": " << phrase;
    }
  }
  EXPECT_GE(defaults, 20);
  EXPECT_GE(ranges, 20);
  // The defaults the table gives are those of Config.
  const Config c = parse_config(kMinimal, "/base");
  EXPECT_EQ(YAML::Load(config_key("scales.gamma").default_json).as<double>(), c.gamma);
  EXPECT_EQ(YAML::Load(config_key("cvt.iterations").default_json).as<int>(), c.cvt.iterations);
  EXPECT_EQ(YAML::Load(config_key("field.tolerance").default_json).as<double>(), c.field.tolerance);
  EXPECT_EQ(YAML::Load(config_key("proxies.stitch_shrink").default_json).as<double>(), c.proxies.stitch_shrink);
  EXPECT_EQ(YAML::Load(config_key("output.crease_angle_deg").default_json).as<double>(), c.output.crease_angle_deg);
  EXPECT_EQ(YAML::Load(config_key("seed").default_json).as<std::uint64_t>(), c.seed);
}

TEST(ConfigSchema, TheCommandPrintsIt) {
  test::TempDir dir;
  const fs::path out = dir / "schema.json";
  const std::string command = "'" + std::string(SCALES_BINARY) + "' schema > '" + out.string() + "'";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(test::read_bytes(out), config_json_schema());
}

}  // namespace
}  // namespace scales
