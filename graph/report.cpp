#include "graph/report.h"

#include "engine/io/binary_io.h"

#include "engine/proxies/builtin_shapes.h"
#include "graph/pipeline.h"

#include <cstdio>
#include <map>
#include <fstream>
#include <sstream>
#include <string_view>
#include <system_error>

namespace scales {

namespace {

const char* const kGrowthKinds[] = {"all", "vertex_color", "vertex_mask", "face_list",
                                     "obj_group", "box", "sphere", "half_space"};
const char* const kSizingKinds[] = {"none", "vertex_attribute", "lateral_distance", "expression"};

Json vec3_json(const Vec3& v) { return Json(Json::Array{v[0], v[1], v[2]}); }

//! A uint64 as a JSON number where a double holds it exactly, else its digits
//! as a string (a reader's double would round it).
Json exact_json(std::uint64_t n) {
  if (n <= (std::uint64_t{1} << 53)) return Json(static_cast<double>(n));
  return Json(std::to_string(n));
}

//! A proxy in the config's own syntax: its name or file, or the map of a
//! built-in with parameters or of a proxy with reach_above.
Json proxy_json(const ProxySpec& proxy) {
  if (proxy.params.empty() && !proxy.reach_above) return Json(proxy.source);
  Json out = Json::object();
  if (proxy.is_builtin()) {
    out.set("builtin", proxy.builtin);
    if (!proxy.params.empty()) {
      Json params = Json::object();
      for (const auto& [key, value] : proxy.params) params.set(key, value);
      out.set("params", std::move(params));
    }
  } else {
    out.set("file", proxy.source);
  }
  if (proxy.reach_above) out.set("reach_above", *proxy.reach_above);
  return out;
}

//! A proxy mix in the config's own syntax (configs/README.md, proxies).
Json mix_json(const ProxyMix& mix) {
  if (mix.kind == ProxyMix::Kind::single) return proxy_json(mix.first());
  Json entries = Json::array();
  for (std::size_t i = 0; i < mix.choices.size(); ++i) {
    const ProxyChoice& choice = mix.choices[i];
    Json entry = Json::object().set("proxy", proxy_json(choice.proxy));
    if (mix.kind == ProxyMix::Kind::weighted) entry.set("weight", choice.weight);
    else if (i + 1 < mix.choices.size()) entry.set("below", choice.below);
    entries.push(std::move(entry));
  }
  if (mix.kind == ProxyMix::Kind::weighted) return entries;
  return Json::object().set("by_attribute", mix.attribute).set("proxies", std::move(entries));
}

Json growth_region_json(const GrowthRegionSpec& g) {
  Json out = Json::object().set("kind", kGrowthKinds[static_cast<int>(g.kind)]);
  using Kind = GrowthRegionSpec::Kind;
  const bool uses_file = g.kind == Kind::vertex_color || g.kind == Kind::vertex_mask || g.kind == Kind::face_list ||
                         g.kind == Kind::obj_group;
  if (uses_file) out.set("file", g.file.string());  // "" = the input mesh itself
  switch (g.kind) {
    case Kind::vertex_color:
      out.set("color", Json(Json::Array{g.color[0], g.color[1], g.color[2]})).set("tolerance", g.color_tolerance);
      break;
    case Kind::vertex_mask: out.set("property", g.property).set("threshold", g.threshold); break;
    case Kind::obj_group: {
      Json groups = Json::array();
      for (const auto& name : g.groups) groups.push(name);
      out.set("groups", std::move(groups));
      break;
    }
    case Kind::box: out.set("min", vec3_json(g.min)).set("max", vec3_json(g.max)); break;
    case Kind::sphere: out.set("center", vec3_json(g.center)).set("radius", g.radius); break;
    case Kind::half_space: out.set("point", vec3_json(g.point)).set("normal", vec3_json(g.normal)); break;
    case Kind::all:
    case Kind::face_list: break;
  }
  return out.set("invert", g.invert);
}

Json lateral_line_json(const LateralLineSpec& line) {
  Json out = Json::object();
  switch (line.kind) {
    case LateralLineSpec::Kind::polyline: {
      Json points = Json::array();
      for (const Vec3& p : line.points) points.push(vec3_json(p));
      return out.set("polyline", std::move(points));
    }
    case LateralLineSpec::Kind::obj_file: return out.set("file", line.file.string());
    case LateralLineSpec::Kind::stroke: {
      Json pixels = Json::array();
      for (const auto& uv : line.stroke) pixels.push(Json(Json::Array{uv[0], uv[1]}));
      const CameraSpec& c = line.camera;
      return out.set("stroke", std::move(pixels))
          .set("camera", Json::object()
                             .set("eye", vec3_json(c.eye))
                             .set("target", vec3_json(c.target))
                             .set("up", vec3_json(c.up))
                             .set("fov_y", c.fov_y_deg)
                             .set("width", c.width)
                             .set("height", c.height));
    }
  }
  return out;
}

Json sizing_spec_json(const SizingSpec& s) {
  Json out = Json::object().set("kind", kSizingKinds[static_cast<int>(s.kind)]);
  switch (s.kind) {
    case SizingSpec::Kind::vertex_attribute: out.set("file", s.file.string()).set("property", s.property); break;
    case SizingSpec::Kind::lateral_distance: out.set("from", s.from).set("to", s.to); break;
    case SizingSpec::Kind::expression: out.set("expression", s.expression); break;
    case SizingSpec::Kind::none: break;
  }
  return out.set("min", s.min).set("max", s.max);
}

//! FNV-1a 64, fed piece by piece.
struct Fnv1a {
  std::uint64_t hash = 1469598103934665603ull;  // not FNV's offset basis, but every report's hash so far
  void add(std::string_view bytes) { hash = fnv1a64(bytes, hash); }
  //! A length first, so that no two sequences of pieces feed the same bytes.
  void add_piece(std::string_view bytes) {
    add(std::to_string(bytes.size()) + ":");
    add(bytes);
  }
};

}  // namespace

Json config_section(const Config& config, const HeldInputs* held) {
  return Json::object()
      .set("file", config.file.string())
      .set("hash", config_hash(config, held))
      .set("effective", config_json(config));
}

Json report_header(const Config& config, int threads, const Json* given_config) {
  Json report = Json::object();
  report.set("program", Json::object().set("name", "scales").set("version", SCALES_VERSION));
  report.set("config", given_config ? *given_config : config_section(config));
  report.set("seed", exact_json(config.seed));
  report.set("threads", threads);
  return report;
}

Json config_json(const Config& c) {
  Json out = Json::object();
  out.set("mesh", c.mesh.is_builtin() ? c.mesh.source : c.mesh.path.string());
  if (c.mesh.is_builtin()) {
    // Every parameter of the shape, the defaults included.
    Json params = Json::object();
    for (const ShapeParam& p : builtin_shape_params(c.mesh.builtin)) {
      const auto given = c.mesh.params.find(p.name);
      params.set(p.name, given == c.mesh.params.end() ? p.default_value : given->second);
    }
    out.set("mesh_params", std::move(params));
  }
  out.set("growth_region", growth_region_json(c.growth_region));
  Json lines = Json::array();
  for (const auto& line : c.lateral_lines) lines.push(lateral_line_json(line));
  out.set("lateral_lines", std::move(lines));
  out.set("scales", Json::object().set("gamma", c.gamma).set("alpha", c.alpha).set("sizing", sizing_spec_json(c.sizing)));
  const ProxiesSpec& p = c.proxies;
  out.set("proxies", Json::object()
                         .set("lateral", mix_json(p.lateral))
                         .set("other", mix_json(p.other))
                         .set("variation", Json::object()
                                               .set("height", p.variation.height)
                                               .set("size", p.variation.size)
                                               .set("rotation_deg", p.variation.rotation_deg)
                                               .set("tilt_deg", p.variation.tilt_deg))
                         .set("safety_height", p.safety_height)
                         .set("fit_iterations", p.fit_iterations)
                         .set("stitch_shrink", p.stitch_shrink)
                         .set("rotate_deg", p.rotate_deg));
  out.set("field", Json::object()
                       .set("site_iterations", c.field.site_iterations)
                       .set("surface_iterations", c.field.surface_iterations)
                       .set("tolerance", c.field.tolerance));
  out.set("cvt", Json::object()
                     .set("iterations", c.cvt.iterations)
                     .set("tolerance", c.cvt.tolerance)
                     .set("edge_length", c.cvt.edge_length));
  out.set("output", Json::object()
                        .set("path", c.output.path.string())
                        .set("subdivision_levels", c.output.subdivision_levels)
                        .set("instances", c.output.instances.string())
                        .set("gltf_split", c.output.gltf_split == OutputSpec::GltfSplit::proxy ? "proxy" : "none")
                        .set("crease_angle_deg", c.output.crease_angle_deg)
                        .set("precision", c.output.precision == OutputSpec::Precision::single ? "float" : "double"));
  out.set("resolve", Json::object()
                         .set("enabled", c.resolve.enabled)
                         .set("max_rounds", c.resolve.max_rounds)
                         .set("height_factor", c.resolve.height_factor)
                         .set("max_lift", c.resolve.max_lift)
                         .set("lift_factor", c.resolve.lift_factor)
                         .set("shrink_rounds", c.resolve.shrink_rounds));
  const char* const self_intersections[] = {"neighbours", "full", "off"};
  out.set("validation", Json::object().set("self_intersections",
                                           self_intersections[static_cast<int>(c.validation.self_intersections)]));
  out.set("repair", Json::object()
                        .set("degenerate_faces",
                             c.repair.degenerate_faces == RepairSpec::DegenerateFaces::error ? "error" : "remove")
                        .set("inside_out", c.repair.inside_out == RepairSpec::InsideOut::flip ? "flip" : "error"));
  out.set("limits", Json::object().set("max_memory", exact_json(c.limits.max_memory)));
  out.set("max_failed_fraction", c.max_failed_fraction);
  out.set("threads", c.threads);
  out.set("seed", exact_json(c.seed));
  return out;
}

std::string config_hash(const Config& config, const HeldInputs* held) {
  Fnv1a fnv;
  // The effective config without its thread count: the result is the same
  // for any (engine tests pin identical bytes for 1 and 2 threads).
  const Json effective = config_json(config);
  Json settings = Json::object();
  for (const auto& [key, value] : std::get<Json::Object>(effective.raw()))
    if (key != "threads") settings.set(key, value);
  fnv.add_piece(settings.dump(0));
  // Every input's bytes; the config file's are in the settings above (its
  // comments and layout do not change the run).
  for (const NamedInput& input : run_inputs(config)) {
    if (!config.file.empty() && input.path == config.file) continue;
    fnv.add_piece(input.role);
    if (held) {
      if (const auto it = held->find(input.path.string()); it != held->end()) {
        fnv.add(it->second);
        fnv.add_piece(std::to_string(it->second.size()));
        continue;
      }
    }
    // An input that is not a regular file (a FIFO would block the open) or
    // cannot be opened is left out: the run's reader refuses it with its own
    // message (exit 66) before anything is made.
    std::error_code ec;
    if (!std::filesystem::is_regular_file(input.path, ec)) continue;
    std::ifstream in(input.path, std::ios::binary);
    if (!in) continue;
    std::string chunk(1 << 16, '\0');
    std::uint64_t size = 0;
    while (in.read(chunk.data(), static_cast<std::streamsize>(chunk.size())) || in.gcount() > 0) {
      fnv.add(std::string_view(chunk.data(), static_cast<std::size_t>(in.gcount())));
      size += static_cast<std::uint64_t>(in.gcount());
    }
    fnv.add_piece(std::to_string(size));
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv.hash));
  return buf;
}

Json topology_json(const Topology& t) {
  return Json::object()
      .set("vertices", t.vertices).set("faces", t.faces).set("edges", t.edges)
      .set("boundary_loops", t.boundary_loops).set("components", t.components)
      .set("euler", t.euler).set("genus", t.genus).set("closed", t.closed).set("manifold", t.manifold);
}

Json proxies_json(const std::vector<PreparedProxy>& proxies) {
  Json list = Json::array();
  for (const auto& p : proxies)
    list.push(Json::object().set("id", p.id).set("name", p.name).set("triangles", p.triangles.size())
                  .set("genus", p.genus));
  return list;
}

Json growth_json(int input_growth_faces, const TriMesh& surface, const RefineResult& refined) {
  return Json::object()
      .set("input_faces", input_growth_faces)
      .set("refined_vertices", surface.n_vertices())
      .set("refined_faces", surface.n_faces())
      .set("edge_splits", refined.splits)
      .set("max_edge_in_region", refined.max_edge_in_region);
}

Json sites_json(const SpawnResult& spawned, std::size_t total_sites) {
  return Json::object()
      .set("lateral", spawned.lateral_seeds)
      .set("spawned", spawned.spawned)
      .set("reseeded", spawned.reseeds)
      .set("growth_components", spawned.components)
      .set("reseeded_components", spawned.reseeded_components)
      .set("total", total_sites);
}

Json sizing_json(const char* kind, const SizingField& sizing, std::size_t sites, double hexagonal_sites) {
  return Json::object()
      .set("kind", kind)
      .set("min_factor", sizing.min_factor)
      .set("max_factor", sizing.max_factor)
      .set("sites", sites)
      .set("hexagonal_sites", hexagonal_sites);
}

Json field_json(const SiteGraph& graph, const FieldResult& site_level, const SurfaceField& surface_level,
                std::size_t held_vertices) {
  return Json::object()
      .set("site_graph_edges", graph.edges.size())
      .set("site_graph_triangles", graph.triangles.size())
      .set("site_iterations", site_level.iterations)
      .set("site_converged", site_level.converged)
      .set("site_coarse_levels", site_level.coarse_levels)
      .set("site_coarse_iterations", site_level.coarse_iterations)
      .set("site_energy_before", site_level.energy_before)
      .set("site_energy_after", site_level.energy_after)
      .set("surface_iterations", surface_level.iterations)
      .set("surface_converged", surface_level.converged)
      .set("surface_energy_before", surface_level.energy_before)
      .set("surface_energy_after", surface_level.energy_after)
      .set("held_vertices", held_vertices);
}

Json cvt_json(const CvtResult& cvt) {
  Json energy = Json::array();
  for (double e : cvt.energy) energy.push(e);
  return Json::object()
      .set("iterations", cvt.iterations)
      .set("converged", cvt.converged)
      .set("rejected_moves", cvt.rejected_moves)
      .set("empty_sites", cvt.empty_sites)
      .set("energy", std::move(energy));
}

Json regions_json(const Regions& regions, const RegionsResult& result, int split_edges, int centre_vertices) {
  return Json::object()
      .set("count", regions.size())
      .set("surface_vertices", regions.surface.n_vertices())
      .set("surface_faces", regions.surface.n_faces())
      .set("split_edges", split_edges)
      .set("centre_vertices", centre_vertices)
      .set("repaired_split", result.split_components)
      .set("repaired_annuli", result.annuli)
      .set("repaired_pinched", result.pinched)
      .set("repaired_handles", result.bad_euler)
      .set("faces_reassigned", result.faces_reassigned)
      .set("empty_sites_dropped", result.empty_dropped);
}

Json padding_json(const std::vector<ProxyPadding>& padding) {
  Json list = Json::array();
  for (const ProxyPadding& p : padding)
    list.push(Json::object()
                  .set("id", p.id)
                  .set("name", p.name)
                  .set("clearance", p.clearance)
                  .set("regions_measured", p.regions_measured)
                  .set("needed_radius", p.needed_radius)
                  .set("padded", p.pad.padded)
                  .set("radius", p.pad.radius)
                  .set("added_triangles", p.pad.added_triangles));
  return list;
}

Json bare_json(const FailureSummary& summary) {
  Json by_stage = Json::object();
  std::map<std::string, int> stages;
  for (const auto& g : summary.groups) stages[g.cause.stage] += g.count;
  for (const auto& g : summary.groups) {
    if (stages.count(g.cause.stage)) {
      by_stage.set(g.cause.stage, stages[g.cause.stage]);
      stages.erase(g.cause.stage);
    }
  }
  Json causes = Json::array();
  for (const auto& g : summary.groups) {
    causes.push(Json::object()
                    .set("stage", g.cause.stage)
                    .set("cause", g.cause.cause)
                    .set("fix", g.cause.fix)
                    .set("regions", g.count));
  }
  return Json::object()
      .set("bare", summary.bare)
      .set("fraction", summary.regions > 0 ? static_cast<double>(summary.bare) / summary.regions : 0.0)
      .set("by_stage", std::move(by_stage))
      .set("causes", std::move(causes))
      .set("lateral", Json::object().set("regions", summary.lateral_regions).set("bare", summary.lateral_bare));
}

Json scales_json(const AssemblyFigures& out, const ResolveOutcome& resolved, const RegionPhaseFigures& figures,
                 const FailureSummary& bare, const std::vector<RegionFailure>& failures) {
  Json failure_list = Json::array();
  for (const RegionFailure& f : failures) {
    const FailureCause cause = classify_failure(f);
    failure_list.push(Json::object()
                          .set("region", f.region_id)
                          .set("stage", f.stage)
                          .set("reason", f.reason)
                          .set("cause", cause.cause)
                          .set("fix", cause.fix));
  }
  Json steps = Json::object();
  for (RegionStep step : kRegionStepOrder) steps.set(step_name(step), figures.step_seconds[step]);
  return Json::object()
      .set("regions", bare.regions)
      .set("placed", out.scales_placed)
      .set("failed", out.scales_failed)
      .set("failed_by_resolve", resolved.flattened)
      .set("bare", bare_json(bare))
      .set("genus_added", out.genus_added)
      .set("fallback_flattenings", figures.fallback_flattenings)
      .set("region_phase_seconds", figures.seconds)
      .set("scales_per_second", figures.seconds > 0 ? bare.regions / figures.seconds : 0.0)
      .set("step_cpu_seconds", std::move(steps))
      .set("failures", std::move(failure_list));
}

Json variation_json(const VariationSpec& variation, std::uint64_t seed) {
  return Json::object()
      .set("height", variation.height)
      .set("size", variation.size)
      .set("rotation_deg", variation.rotation_deg)
      .set("tilt_deg", variation.tilt_deg)
      .set("seed", std::to_string(seed));  // a string: exact for any 64-bit seed
}

Json validation_json(const MeshValidation& v) {
  return Json::object()
      .set("closed", v.closed).set("manifold", v.manifold).set("components", v.components)
      .set("euler", v.euler).set("boundary_edges", v.boundary_edges)
      .set("non_manifold_edges", v.non_manifold_edges).set("non_manifold_vertices", v.non_manifold_vertices)
      .set("self_intersections", v.self_intersections);
}

Json angles_json(const AngleFigures& a) {
  return Json::object()
      .set("min_degrees", a.min_degrees).set("p1_min_degrees", a.p1_min_degrees)
      .set("median_min_degrees", a.median_min_degrees)
      .set("below_1_degree", static_cast<std::int64_t>(a.below_1_degree))
      .set("below_10_degrees", static_cast<std::int64_t>(a.below_10_degrees));
}

Json intersections_json(const ResolveOutcome& out) {
  if (!out.detected) return Json::object().set("resolve", false).set("detection", "off");
  const PairFigures& found = out.found;
  // Each round's line ends with what it left and what it cost.
  auto with_outcome = [](Json line, const RoundOutcome& o) {
    line.set("face_pairs_left", o.face_pairs_left)
        .set("scales_left", o.scales_left)
        .set("synthesize_seconds", o.synthesize_seconds)
        .set("detect_seconds", o.detect_seconds);
    return line;
  };
  Json lift_rounds = Json::array();
  for (const LiftRound& r : out.lift_rounds)
    lift_rounds.push(with_outcome(Json::object()
                                      .set("round", r.round)
                                      .set("overhang_lift", r.overhang_lift)
                                      .set("lifted", r.lifted)
                                      .set("failed", r.failed),
                                  r.outcome));
  Json rounds = Json::array();
  for (const LoweringRound& r : out.rounds)
    rounds.push(with_outcome(Json::object()
                                 .set("round", r.round)
                                 .set("height_factor", r.height_factor)
                                 .set("lowered", r.lowered)
                                 .set("failed", r.failed),
                             r.outcome));
  Json factors = Json::array();
  for (const auto& [factor, scales] : out.height_factors)
    factors.push(Json::object().set("height_factor", factor).set("scales", scales));
  Json pin_rounds = Json::array();
  for (const SkirtPinRound& r : out.pin_rounds)
    pin_rounds.push(with_outcome(
        Json::object().set("height", r.full_height ? "full" : "lowered").set("pinned", r.pinned), r.outcome));
  Json shrink_rounds = Json::array();
  for (const ShrinkRound& r : out.shrink_rounds)
    shrink_rounds.push(with_outcome(
        Json::object().set("footprint_factor", r.footprint_factor).set("shrunk", r.shrunk), r.outcome));
  Json shrunk = Json::array();
  for (int r : out.shrunk_regions) shrunk.push(r);
  Json flattened = Json::array();
  for (int r : out.flattened_regions) flattened.push(r);
  return Json::object()
      .set("detection", "per scale: itself, the scales whose boxes overlap it, the kept surface near it")
      .set("resolve", out.resolve)
      .set("found", Json::object()
                        .set("face_pairs", found.face_pairs)
                        .set("scales", found.scales)
                        .set("scale_pairs", found.scale_pairs)
                        .set("scales_self_intersecting", found.scales_self_intersecting)
                        .set("face_pairs_within_scales", found.face_pairs_within_scales)
                        .set("scales_against_surface", found.scales_against_surface)
                        .set("face_pairs_with_surface", found.face_pairs_with_surface))
      .set("lift_rounds", std::move(lift_rounds))
      .set("lifted", out.lifted)
      .set("max_overhang_lift", out.max_overhang_lift)
      .set("rounds", std::move(rounds))
      .set("adjusted", out.lowered)
      .set("min_height_factor", out.min_height_factor)
      .set("height_factors", std::move(factors))
      .set("skirt_pinned_rounds", std::move(pin_rounds))
      .set("skirt_pinned", out.skirt_pinned)
      .set("footprint_shrunk_rounds", std::move(shrink_rounds))
      .set("footprint_shrunk", out.footprint_shrunk)
      .set("footprint_shrunk_regions", std::move(shrunk))
      .set("fallback_passes", out.fallback_passes)
      .set("flattened", out.flattened)
      .set("flattened_regions", std::move(flattened))
      .set("face_pairs_left", out.face_pairs_left)
      .set("face_tests", out.face_tests)
      .set("scales_certified_embedded", out.scales_certified_embedded)
      .set("scales_certified_by_sheets", out.scales_certified_by_sheets)
      .set("pairs_certified_embedded", out.pairs_certified_embedded)
      .set("pairs_certified_by_skins", out.pairs_certified_by_skins)
      .set("first_detect_seconds", out.first_detect_seconds)
      .set("detect_seconds", out.detect_seconds)
      .set("synthesize_seconds", out.synthesize_seconds)
      .set("seconds", out.seconds);
}

}  // namespace scales
