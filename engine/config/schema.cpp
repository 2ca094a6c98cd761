// The config's key table (schema.h) and the JSON Schema made from it. The
// descriptions are the one-line forms of configs/README.md's tables.

#include "engine/config/schema.h"

#include "engine/proxies/proxy.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

namespace scales {
namespace {

using T = KeyType;

//! A key with no range.
KeyInfo key(std::string path, KeyType type, std::string description, std::string default_json = "") {
  KeyInfo k;
  k.path = std::move(path);
  k.type = type;
  k.description = std::move(description);
  k.default_json = std::move(default_json);
  return k;
}

//! A numeric key in [lo, hi] (a missing bound: none); `open_lo` / `open_hi`
//! leave the bound out of the range.
KeyInfo ranged(std::string path, KeyType type, std::string description, std::string default_json,
               std::optional<double> lo, bool open_lo, std::optional<double> hi, bool open_hi,
               std::string note = "") {
  KeyInfo k = key(std::move(path), type, std::move(description), std::move(default_json));
  k.minimum = lo;
  k.exclusive_minimum = open_lo;
  k.maximum = hi;
  k.exclusive_maximum = open_hi;
  k.range_note = std::move(note);
  return k;
}

KeyInfo choice(std::string path, std::vector<std::string> choices, std::string description) {
  KeyInfo k = key(std::move(path), T::choice, std::move(description), "\"" + choices.front() + "\"");
  k.choices = std::move(choices);
  return k;
}

KeyInfo kind(std::string path, std::vector<KindKeys> kinds, std::string description) {
  std::vector<std::string> names;
  for (const auto& k : kinds) names.push_back(k.name);
  KeyInfo k = choice(std::move(path), std::move(names), std::move(description));
  k.kinds = std::move(kinds);
  return k;
}

KeyInfo required(KeyInfo k) {
  k.required = true;
  return k;
}

// The maxima of the counts (configs/README.md, "Limits"); config.cpp says why.
constexpr double kMaxFieldIterations = 100000;
constexpr double kMaxCvtIterations = 10000;
constexpr double kMaxFitIterations = 10000;
constexpr double kMaxResolveRounds = 64;
constexpr double kMaxSubdivisionLevels = 4;
constexpr double kMaxThreads = 4096;
constexpr double kMaxCameraPixels = 65536;

//! The keys that say what the run works on: the mesh, the growth region,
//! the lateral lines and the scales' spacing and sizing.
void add_input_keys(std::vector<KeyInfo>& t) {
  const std::optional<double> none;
  // The root.
  KeyInfo root = key("", T::map, "scales run configuration (configs/README.md)");
  root.one_of = {{"lateral_line"}, {"lateral_lines"}};
  t.push_back(root);
  t.push_back(required(key("mesh", T::mesh, "the input surface: a mesh file (OBJ, PLY, OFF, STL) or builtin:NAME")));
  t.push_back(key("mesh_params", T::numbers, "parameters of a built-in shape (configs/README.md); only with builtin:NAME"));

  t.push_back(key("growth_region", T::map, "where scales grow (paper Fig. 2); default: the whole mesh"));
  t.push_back(kind("growth_region.kind",
                   {{"all", {}, {}},
                    {"vertex_color", {"file", "color", "tolerance"}, {}},
                    {"vertex_mask", {"file", "property", "threshold"}, {}},
                    {"face_list", {"file"}, {"file"}},
                    {"obj_group", {"file", "groups"}, {"groups"}},
                    {"box", {"min", "max"}, {"min", "max"}},
                    {"sphere", {"center", "radius"}, {"center", "radius"}},
                    {"half_space", {"point", "normal"}, {"point", "normal"}}},
                   "how the faces are selected"));
  t.push_back(key("growth_region.file", T::file,
                  "vertex_color, vertex_mask, obj_group: the mesh with the colours / mask / groups (default the mesh "
                  "file); face_list: a text file of 0-based face indices"));
  t.push_back(key("growth_region.color", T::rgb, "vertex_color: the painted colour", "[0, 0, 255]"));
  t.push_back(ranged("growth_region.tolerance", T::number, "vertex_color: largest RGB distance (RGB in [0,1]) that counts as painted",
                     "0.1", 0, false, none, false));
  t.push_back(key("growth_region.property", T::string, "vertex_mask: the PLY vertex property", "\"mask\""));
  t.push_back(key("growth_region.threshold", T::number, "vertex_mask: vertices with value >= threshold are in", "0.5"));
  t.push_back(key("growth_region.groups", T::names, "obj_group: OBJ group names (g name)"));
  t.push_back(key("growth_region.min", T::vec3, "box: the low corner"));
  t.push_back(key("growth_region.max", T::vec3, "box: the high corner (greater than min in every coordinate)"));
  t.push_back(key("growth_region.center", T::vec3, "sphere: the centre"));
  t.push_back(ranged("growth_region.radius", T::number, "sphere: the radius", "", 0, true, none, false));
  t.push_back(key("growth_region.point", T::vec3, "half_space: a point on the plane"));
  t.push_back(key("growth_region.normal", T::vec3, "half_space: keeps the side the normal points to (not zero)"));
  t.push_back(key("growth_region.invert", T::boolean, "take the complement", "false"));

  KeyInfo line = key("lateral_line", T::map, "the lateral line (paper 3.1): a polyline, an OBJ file or a stroke");
  line.one_of = {{"polyline"}, {"file"}, {"stroke"}};
  t.push_back(line);
  t.push_back(key("lateral_line.polyline", T::points3, "a model-space polyline (>= 2 points, not all equal), snapped to the surface"));
  t.push_back(key("lateral_line.file", T::file, "an OBJ file whose l elements are the line"));
  t.push_back(key("lateral_line.stroke", T::points2,
                  "a screen-space stroke, pixels from the top-left corner, inside the image; needs camera"));
  t.push_back(key("lateral_line.camera", T::map, "the pinhole camera the stroke was drawn through; only with stroke"));
  t.push_back(required(key("lateral_line.camera.eye", T::vec3, "camera position")));
  t.push_back(required(key("lateral_line.camera.target", T::vec3, "point looked at (not the eye)")));
  t.push_back(key("lateral_line.camera.up", T::vec3, "up direction, not parallel to target - eye", "[0, 1, 0]"));
  t.push_back(ranged("lateral_line.camera.fov_y", T::number, "vertical field of view, degrees", "45", 0, true, 180, true,
                     "degrees"));
  t.push_back(ranged("lateral_line.camera.width", T::integer, "image width in pixels", "1920", 1, false,
                     kMaxCameraPixels, false));
  t.push_back(ranged("lateral_line.camera.height", T::integer, "image height in pixels", "1080", 1, false,
                     kMaxCameraPixels, false));
  KeyInfo lines = key("lateral_lines", T::list, "several lateral lines (paper 6), each a map as lateral_line");
  lines.items = "lateral_line";
  t.push_back(lines);

  t.push_back(key("scales", T::map, "spacing, anisotropy and sizing"));
  t.push_back(ranged("scales.gamma", T::number, "scale spacing in model units (paper 3.1)", "0.1", 0, true, none, false));
  t.push_back(ranged("scales.alpha", T::number, "anisotropy of the CVT metric in model units (paper 3.3); 0 = isotropic",
                     "0", 0, false, none, false));
  t.push_back(key("scales.sizing", T::map, "scales that change size over the surface (paper 6)"));
  t.push_back(kind("scales.sizing.kind",
                   {{"none", {}, {}, true},
                    {"vertex_attribute", {"file", "property"}, {}},
                    {"lateral_distance", {"from", "to"}, {"from", "to"}},
                    {"expression", {"expression"}, {"expression"}}},
                   "where the size factor f comes from; none: uniform spacing gamma"));
  t.push_back(key("scales.sizing.file", T::file, "vertex_attribute: a PLY with the mesh's vertices (default the mesh file)"));
  t.push_back(key("scales.sizing.property", T::string, "vertex_attribute: the PLY vertex property holding f", "\"size\""));
  t.push_back(ranged("scales.sizing.from", T::number, "lateral_distance: f at the start of the lateral line", "", 0, true,
                     none, false));
  t.push_back(ranged("scales.sizing.to", T::number, "lateral_distance: f at the end of the lateral line", "", 0, true,
                     none, false));
  t.push_back(key("scales.sizing.expression", T::string, "expression: f as a formula of x, y, z and t"));
  t.push_back(ranged("scales.sizing.min", T::number, "f is clamped to at least this", "0.1", 0, true, none, false));
  t.push_back(ranged("scales.sizing.max", T::number, "f is clamped to at most this (>= min)", "10", 0, true, none, false));
}

//! The keys of the stages' settings and of the run: proxies onwards.
void add_stage_keys(std::vector<KeyInfo>& t) {
  const std::optional<double> none;
  t.push_back(key("proxies", T::map, "proxy scale models (paper 4)"));
  t.push_back(key("proxies.lateral", T::proxy_mix, "what the lateral line's sites place", "\"builtin:plate\""));
  t.push_back(key("proxies.other", T::proxy_mix, "what every other site places", "\"builtin:plate\""));
  t.push_back(key("proxies.variation", T::map, "seeded per-scale variation; all 0 keeps every scale as fitted"));
  t.push_back(ranged("proxies.variation.height", T::number, "height times a factor uniform in [1 - h, 1 + h]", "0", 0,
                     false, 1, true));
  t.push_back(ranged("proxies.variation.size", T::number, "footprint times a factor uniform in [1 - s, 1]", "0", 0, false,
                     0.9, false, "(a scale's footprint can shrink, not grow past its cell)"));
  t.push_back(ranged("proxies.variation.rotation_deg", T::number, "turned about the normal by up to this, degrees", "0", 0,
                     false, 180, false));
  t.push_back(ranged("proxies.variation.tilt_deg", T::number, "leaned towards o_x by up to this, degrees", "0", 0, false,
                     60, false));
  t.push_back(ranged("proxies.safety_height", T::number, "faces with a vertex above this height are unsafe to cut (paper 4.1)",
                     "0.05", 0, true, none, false));
  t.push_back(ranged("proxies.fit_iterations", T::integer, "scale-and-move rounds of the fit (paper 4.1)", "20", 1, false,
                     kMaxFitIterations, false));
  t.push_back(ranged("proxies.stitch_shrink", T::number, "the stitch ring is (1 - this) x the region radius wide", "0.97",
                     0, true, 1, true));
  t.push_back(ranged("proxies.rotate_deg", T::number, "turns every proxy about its z axis before it is placed, degrees",
                     "0", -360, false, 360, false));

  t.push_back(key("field", T::map, "direction-field solver (paper 3.2)"));
  t.push_back(ranged("field.site_iterations", T::integer, "iteration limit on the Delaunay graph of the sites", "500", 1,
                     false, kMaxFieldIterations, false));
  t.push_back(ranged("field.surface_iterations", T::integer, "iteration limit on the surface triangulation", "500", 1,
                     false, kMaxFieldIterations, false));
  t.push_back(ranged("field.tolerance", T::number, "stop when no direction changes by more than this in a step", "1e-06",
                     0, true, none, false));

  t.push_back(key("cvt", T::map, "anisotropic CVT (paper 3, 3.3)"));
  t.push_back(ranged("cvt.iterations", T::integer, "Lloyd iteration limit", "30", 1, false, kMaxCvtIterations, false));
  t.push_back(ranged("cvt.tolerance", T::number, "stop when the energy changes by less than this fraction", "0.0001", 0,
                     true, none, false));
  t.push_back(ranged("cvt.edge_length", T::number, "target edge length of the refined surface, as a fraction of gamma",
                     "0.25", 0, true, 1, false));

  t.push_back(key("output", T::map, "the result files"));
  t.push_back(key("output.path", T::output, "result mesh: .ply, .obj, .off, .glb or .gltf (-o overrides)", "\"scales.ply\""));
  t.push_back(ranged("output.subdivision_levels", T::integer, "Loop subdivision of the result (paper Fig. 1)", "0", 0,
                     false, kMaxSubdivisionLevels, false));
  t.push_back(key("output.instances", T::output, "the instancing point set, a .ply: one vertex per placed scale"));
  t.push_back(choice("output.gltf_split", {"none", "proxy"}, "glTF: one primitive, or one per proxy id"));
  t.push_back(ranged("output.crease_angle_deg", T::number, "glTF normals split above this dihedral angle, degrees", "60",
                     0, false, 180, false));
  t.push_back(choice("output.precision", {"double", "float"},
                     "vertex coordinates of .ply, .obj, .off: 64-bit (exact) or 32-bit (as renderers and glTF take)"));

  t.push_back(key("resolve", T::map, "intersections between scales: detection and resolution (paper 5)"));
  t.push_back(key("resolve.enabled", T::boolean, "resolve the intersections found", "true"));
  t.push_back(ranged("resolve.max_rounds", T::integer, "lowering rounds before a scale keeps its surface patch", "8", 0,
                     false, kMaxResolveRounds, false));
  t.push_back(ranged("resolve.height_factor", T::number, "a lowered scale's height is multiplied by this each round",
                     "0.75", 0, true, 1, true));
  t.push_back(ranged("resolve.max_lift", T::number,
                     "largest factor on the height of an imbricate scale's overhang, lifted before any lowering (1: none)",
                     "3", 1, false, 8, false));
  t.push_back(ranged("resolve.lift_factor", T::number, "the overhang lift is multiplied by this each lifting round",
                     "1.75", 1, true, 8, false));
  t.push_back(ranged("resolve.shrink_rounds", T::integer,
                     "rounds that retry the scales still in a pair at full height, each 0.75 times smaller (0: none)",
                     "4", 0, false, 8, false));

  t.push_back(key("validation", T::map, "what the run's validation checks"));
  t.push_back(choice("validation.self_intersections", {"neighbours", "full", "off"},
                     "neighbours: per-scale count after resolution; full: CGAL on the whole mesh; off: not checked"));

  t.push_back(key("repair", T::map, "what the load does with an input mesh it cannot use as it is"));
  t.push_back(choice("repair.degenerate_faces", {"error", "remove"}, "a face of zero area: refuse the mesh, or remove it"));
  t.push_back(choice("repair.inside_out", {"flip", "error"}, "a closed mesh with inward normals: flip it, or refuse it"));

  t.push_back(key("limits", T::map, "the memory a run may take"));
  t.push_back(key("limits.max_memory", T::size,
                  "the most memory the estimated peak may reach: bytes or a number with K, M, G, T (default 75 % of "
                  "the machine's memory)"));

  t.push_back(ranged("max_failed_fraction", T::number, "the run fails when more regions than this fraction are bare",
                     "0.05", 0, false, 1, false));
  t.push_back(ranged("threads", T::integer, "worker threads; 0 = all cores (--threads overrides)", "0", 0, false,
                     kMaxThreads, false));
  t.push_back(key("seed", T::seed, "seed of every random choice", "1"));
}

std::vector<KeyInfo> make_table() {
  std::vector<KeyInfo> t;
  add_input_keys(t);
  add_stage_keys(t);
  return t;
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.15g", v);
  return buf;
}

// ---- JSON text --------------------------------------------------------------

std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
      continue;
    }
    out += c;
  }
  return out + "\"";
}

//! A JSON object built member by member, written compactly.
class Object {
public:
  Object& set(const std::string& name, const std::string& json) {
    if (!text_.empty()) text_ += ',';
    text_ += quoted(name);
    text_ += ':';
    text_ += json;
    return *this;
  }
  std::string str() const { return "{" + text_ + "}"; }

private:
  std::string text_;
};

std::string array(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) {
    if (!out.empty()) out += ',';
    out += item;
  }
  return "[" + out + "]";
}

std::string quoted_all(const std::vector<std::string>& names) {
  std::vector<std::string> items;
  for (const auto& name : names) items.push_back(quoted(name));
  return array(items);
}

//! Indents compact JSON, two spaces a level (strings are copied as they are).
std::string pretty(const std::string& compact) {
  std::string out;
  int depth = 0;
  bool in_string = false;
  auto newline = [&] {
    out += '\n';
    out.append(static_cast<std::size_t>(2 * depth), ' ');
  };
  for (std::size_t i = 0; i < compact.size(); ++i) {
    const char c = compact[i];
    if (in_string) {
      out += c;
      if (c == '\\') out += compact[++i];
      else if (c == '"') in_string = false;
      continue;
    }
    switch (c) {
      case '"': in_string = true; out += c; break;
      case '{':
      case '[':
        out += c;
        if (i + 1 < compact.size() && (compact[i + 1] == '}' || compact[i + 1] == ']')) {
          out += compact[++i];
          break;
        }
        ++depth;
        newline();
        break;
      case '}':
      case ']': --depth; newline(); out += c; break;
      case ',': out += c; newline(); break;
      case ':': out += ": "; break;
      default: out += c;
    }
  }
  return out + "\n";
}

// ---- the schema ---------------------------------------------------------------

std::string proxy_schema() {
  std::string names;
  for (const std::string& n : builtin_proxy_names()) names += (names.empty() ? "" : ", ") + n;
  const std::string by_name = Object().set("type", "\"string\"").set("minLength", "1")
      .set("description", quoted("builtin:NAME (" + names + ") or a proxy mesh file")).str();
  const std::string reach = Object().set("type", "\"number\"").set("exclusiveMinimum", "0")
      .set("description", quoted("the raised part above this height may reach past the cell, over the neighbours")).str();
  // A built-in with parameters: each built-in's own names and ranges.
  std::vector<std::string> with_params;
  for (const std::string& n : builtin_proxy_names()) {
    const auto& decl = builtin_proxy_params(n);
    if (decl.empty()) continue;
    Object params;
    for (const ShapeParam& p : decl) {
      Object q;
      q.set("type", "\"number\"").set("default", format_number(p.default_value));
      q.set(p.min_exclusive ? "exclusiveMinimum" : "minimum", format_number(p.min_value));
      q.set("maximum", format_number(p.max_value)).set("description", quoted(p.doc));
      params.set(p.name, q.str());
    }
    with_params.push_back(
        Object().set("type", "\"object\"").set("additionalProperties", "false").set("required", quoted_all({"builtin"}))
            .set("properties", Object().set("builtin", "{\"const\":" + quoted(n) + "}")
                                   .set("params", Object().set("type", "\"object\"").set("additionalProperties", "false")
                                                      .set("properties", params.str()).str())
                                   .set("reach_above", reach)
                                   .str())
            .str());
  }
  // Any built-in by name, or a file, with reach_above.
  with_params.push_back(Object().set("type", "\"object\"").set("additionalProperties", "false")
                            .set("required", quoted_all({"builtin"}))
                            .set("properties", Object().set("builtin", "{\"enum\":" + quoted_all(builtin_proxy_names()) + "}")
                                                   .set("reach_above", reach).str())
                            .str());
  with_params.push_back(Object().set("type", "\"object\"").set("additionalProperties", "false")
                            .set("required", quoted_all({"file"}))
                            .set("properties", Object().set("file", by_name).set("reach_above", reach).str())
                            .str());
  with_params.insert(with_params.begin(), by_name);
  return Object().set("description", quoted("a proxy: its name or file, or a built-in with parameters"))
      .set("anyOf", array(with_params)).str();  // a built-in with parameters also matches the plain form
}

//! The three forms of a proxy mix (config.cpp, parse_proxy_mix).
std::string proxy_mix_schema(const KeyInfo& k) {
  const std::string weighted_entry =
      Object().set("type", "\"object\"").set("additionalProperties", "false").set("required", quoted_all({"proxy"}))
          .set("properties", Object().set("proxy", "{\"$ref\":\"#/$defs/proxy\"}")
                                 .set("weight", Object().set("type", "\"number\"").set("exclusiveMinimum", "0")
                                                    .set("default", "1").set("description", quoted("relative share of the regions")).str())
                                 .str())
          .str();
  const std::string threshold_entry =
      Object().set("type", "\"object\"").set("additionalProperties", "false").set("required", quoted_all({"proxy"}))
          .set("properties", Object().set("proxy", "{\"$ref\":\"#/$defs/proxy\"}")
                                 .set("below", Object().set("type", "\"number\"")
                                                   .set("description", quoted("taken where the attribute is below this; "
                                                                              "every entry but the last")).str())
                                 .str())
          .str();
  const std::string by_attribute =
      Object().set("type", "\"object\"").set("additionalProperties", "false")
          .set("required", quoted_all({"by_attribute", "proxies"}))
          .set("properties",
               Object().set("by_attribute", Object().set("type", "\"string\"").set("minLength", "1")
                                                .set("description", quoted("the PLY vertex property of the input mesh")).str())
                   .set("proxies", Object().set("type", "\"array\"").set("minItems", "1").set("items", threshold_entry).str())
                   .str())
          .str();
  Object mix;
  mix.set("description", quoted(k.description + ": a proxy, a list of {proxy, weight}, or {by_attribute, proxies}"));
  if (!k.default_json.empty()) mix.set("default", k.default_json);
  mix.set("oneOf", array({"{\"$ref\":\"#/$defs/proxy\"}",
                          Object().set("type", "\"array\"").set("minItems", "1").set("items", weighted_entry).str(),
                          by_attribute}));
  return mix.str();
}

std::string numbers_list(std::size_t count, const std::string& item) {
  const std::string n = std::to_string(count);
  return Object().set("type", "\"array\"").set("minItems", n).set("maxItems", n).set("items", item).str();
}

std::string key_schema(const KeyInfo& k);

//! A map's schema: its keys from the table, unknown ones refused, its
//! required keys and one-of sets, and for a `kind` key the keys each kind uses.
std::string map_schema(const std::string& path, const std::string& description) {
  Object properties;
  std::vector<std::string> required;
  const KeyInfo* kind_key = nullptr;
  for (const KeyInfo& child : config_keys()) {
    if (child.path.empty() || child.path == path) continue;
    const std::string prefix = path.empty() ? "" : path + ".";
    if (child.path.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string name = child.path.substr(prefix.size());
    if (name.find('.') != std::string::npos) continue;
    properties.set(name, key_schema(child));
    if (child.required) required.push_back(name);
    if (name == "kind" && !child.kinds.empty()) kind_key = &child;
  }
  Object out;
  if (!description.empty()) out.set("description", quoted(description));
  out.set("type", "\"object\"").set("properties", properties.str()).set("additionalProperties", "false");
  if (!required.empty()) out.set("required", quoted_all(required));
  const KeyInfo& self = config_key(path);
  if (!self.one_of.empty()) {
    std::vector<std::string> forms;
    for (const auto& keys : self.one_of) forms.push_back(Object().set("required", quoted_all(keys)).str());
    out.set("oneOf", array(forms));
  }
  if (kind_key) {
    // Kind-specific keys: each kind allows only its own (and those every
    // kind uses: the ones no kind lists); the first kind is also the one
    // taken when `kind` is absent.
    std::vector<std::string> specific;
    for (const auto& kind : kind_key->kinds)
      for (const auto& name : kind.keys)
        if (std::find(specific.begin(), specific.end(), name) == specific.end()) specific.push_back(name);
    std::vector<std::string> rules;
    for (std::size_t i = 0; i < kind_key->kinds.size(); ++i) {
      const KindKeys& kind = kind_key->kinds[i];
      Object condition;
      condition.set("properties", Object().set("kind", Object().set("const", quoted(kind.name)).str()).str());
      if (i > 0) condition.set("required", quoted_all({"kind"}));
      Object then;
      std::vector<std::string> unused;
      for (const auto& name : specific)
        if (std::find(kind.keys.begin(), kind.keys.end(), name) == kind.keys.end()) unused.push_back(name);
      if (!kind.ignores_others) {
        std::vector<std::string> forbidden;
        for (const auto& name : unused) forbidden.push_back(Object().set("required", quoted_all({name})).str());
        if (!forbidden.empty()) then.set("not", Object().set("anyOf", array(forbidden)).str());
      }
      if (!kind.required.empty()) then.set("required", quoted_all(kind.required));
      rules.push_back(Object().set("if", condition.str()).set("then", then.str()).str());
    }
    out.set("allOf", array(rules));
  }
  return out.str();
}

std::string key_schema(const KeyInfo& k) {
  Object out;
  switch (k.type) {
    case T::map: return map_schema(k.path, k.description);
    case T::list:
      return Object().set("description", quoted(k.description)).set("type", "\"array\"").set("minItems", "1")
          .set("items", "{\"$ref\":\"#/$defs/" + k.items + "\"}").str();
    case T::proxy_mix: return proxy_mix_schema(k);
    default: break;
  }
  out.set("description", quoted(k.description));
  switch (k.type) {
    case T::number:
    case T::integer:
      out.set("type", k.type == T::number ? "\"number\"" : "\"integer\"");
      if (k.minimum) out.set(k.exclusive_minimum ? "exclusiveMinimum" : "minimum", format_number(*k.minimum));
      if (k.maximum) out.set(k.exclusive_maximum ? "exclusiveMaximum" : "maximum", format_number(*k.maximum));
      break;
    case T::string:
    case T::file:
    case T::output:
    case T::mesh: out.set("type", "\"string\"").set("minLength", "1"); break;
    case T::boolean: out.set("type", "\"boolean\""); break;
    case T::choice: out.set("enum", quoted_all(k.choices)); break;
    case T::vec3: out.set("type", "\"array\"").set("minItems", "3").set("maxItems", "3").set("items", "{\"type\":\"number\"}"); break;
    case T::points3:
    case T::points2:
      out.set("type", "\"array\"").set("minItems", "2")
          .set("items", numbers_list(k.type == T::points3 ? 3 : 2, "{\"type\":\"number\"}"));
      break;
    case T::rgb:
      out.set("type", "\"array\"").set("minItems", "3").set("maxItems", "3")
          .set("items", "{\"type\":\"integer\",\"minimum\":0,\"maximum\":255}");
      break;
    case T::names:
      out.set("oneOf", array({"{\"type\":\"string\",\"minLength\":1}",
                              "{\"type\":\"array\",\"minItems\":1,\"items\":{\"type\":\"string\",\"minLength\":1}}"}));
      break;
    case T::size: out.set("type", "[\"string\",\"integer\"]"); break;
    case T::seed: out.set("type", "\"integer\"").set("minimum", "0").set("maximum", "18446744073709551615"); break;
    case T::numbers: out.set("type", "\"object\"").set("additionalProperties", "{\"type\":\"number\"}"); break;
    case T::map:
    case T::list:
    case T::proxy_mix: break;
  }
  if (!k.default_json.empty()) out.set("default", k.default_json);
  return out.str();
}

}  // namespace

const std::vector<KeyInfo>& config_keys() {
  static const std::vector<KeyInfo> table = make_table();
  return table;
}

const KeyInfo& config_key(std::string_view path) {
  for (const KeyInfo& k : config_keys())
    if (k.path == path) return k;
  throw std::logic_error("config key table: no key '" + std::string(path) + "'");
}

std::vector<std::string> config_child_keys(std::string_view parent) {
  std::vector<std::string> names;
  const std::string prefix = parent.empty() ? "" : std::string(parent) + ".";
  for (const KeyInfo& k : config_keys()) {
    if (k.path.empty() || k.path.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string name = k.path.substr(prefix.size());
    if (!name.empty() && name.find('.') == std::string::npos) names.push_back(name);
  }
  return names;
}

std::string range_phrase(const KeyInfo& k) {
  std::string phrase;
  if (k.type == T::integer && k.minimum && k.maximum) {
    phrase = "must be in " + format_number(*k.minimum) + ".." + format_number(*k.maximum);
  } else if (k.minimum && k.maximum) {
    phrase = std::string("must be in ") + (k.exclusive_minimum ? "(" : "[") + format_number(*k.minimum) + ", " +
             format_number(*k.maximum) + (k.exclusive_maximum ? ")" : "]");
  } else if (k.minimum) {
    phrase = std::string("must be ") + (k.exclusive_minimum ? "> " : ">= ") + format_number(*k.minimum);
  } else if (k.maximum) {
    phrase = std::string("must be ") + (k.exclusive_maximum ? "< " : "<= ") + format_number(*k.maximum);
  }
  if (!phrase.empty() && !k.range_note.empty()) phrase += " " + k.range_note;
  return phrase;
}

bool in_range(const KeyInfo& k, double v) {
  if (k.minimum && (k.exclusive_minimum ? !(v > *k.minimum) : !(v >= *k.minimum))) return false;
  if (k.maximum && (k.exclusive_maximum ? !(v < *k.maximum) : !(v <= *k.maximum))) return false;
  return true;
}

std::string config_json_schema() {
  Object schema;
  schema.set("$schema", quoted("https://json-schema.org/draft/2020-12/schema"))
      .set("title", quoted("scales run configuration"));
  // The root map's members, spelled out (not a $ref) so editors show them.
  const std::string root = map_schema("", config_key("").description);
  // Splice the root's members in after the header: drop root's braces.
  std::string members = root.substr(1, root.size() - 2);
  Object defs;
  defs.set("proxy", proxy_schema()).set("lateral_line", map_schema("lateral_line", config_key("lateral_line").description));
  std::string text = schema.str();
  text.pop_back();  // its closing brace
  text += "," + members + ",\"$defs\":" + defs.str() + "}";
  return pretty(text);
}

}  // namespace scales
