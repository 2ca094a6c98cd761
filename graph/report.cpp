#include "graph/report.h"

#include <cstdio>
#include <map>
#include <fstream>
#include <sstream>

namespace scales {

Json report_header(const Config& config, int threads) {
  Json report = Json::object();
  report.set("program", Json::object().set("name", "scales").set("version", SCALES_VERSION));
  report.set("config", Json::object().set("file", config.file.string()).set("hash", config_hash(config)));
  report.set("threads", threads);
  return report;
}

std::string config_hash(const Config& config) {
  std::uint64_t hash = 1469598103934665603ull;
  auto mix = [&](const std::string& bytes) {
    for (unsigned char c : bytes) hash = (hash ^ c) * 1099511628211ull;
  };
  if (!config.file.empty()) {
    std::ifstream in(config.file, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    mix(bytes.str());
  }
  mix(config.output.path.string());
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(hash));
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

Json scales_json(const AssembledMesh& out, const ResolveOutcome& resolved, const RegionPhaseFigures& figures,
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
      .set("rounds", std::move(rounds))
      .set("adjusted", out.lowered)
      .set("min_height_factor", out.min_height_factor)
      .set("height_factors", std::move(factors))
      .set("skirt_pinned_rounds", std::move(pin_rounds))
      .set("skirt_pinned", out.skirt_pinned)
      .set("fallback_passes", out.fallback_passes)
      .set("flattened", out.flattened)
      .set("flattened_regions", std::move(flattened))
      .set("face_pairs_left", out.face_pairs_left)
      .set("face_tests", out.face_tests)
      .set("scales_certified_embedded", out.scales_certified_embedded)
      .set("first_detect_seconds", out.first_detect_seconds)
      .set("detect_seconds", out.detect_seconds)
      .set("synthesize_seconds", out.synthesize_seconds)
      .set("seconds", out.seconds);
}

}  // namespace scales
