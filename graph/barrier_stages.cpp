// The barrier stages of the run (paper section 3): thin wrappers that call
// the stages in stages/barrier with the config's parameters, log their
// figures and keep them for the report. Each needs the whole surface.

#include "engine/core/errors.h"
#include "engine/core/region_error.h"
#include "engine/core/tangent.h"
#include "engine/io/dumps.h"
#include "engine/mesh/site_coloring.h"
#include "engine/proxies/builtin_shapes.h"
#include "engine/proxies/proxy.h"
#include "engine/system/interrupt.h"
#include "graph/region_chain.h"
#include "graph/resource_check.h"
#include "graph/report.h"
#include "graph/resolve_intersections.h"
#include "graph/run_state.h"
#include "stages/barrier/cvt.h"
#include "stages/barrier/direction_field.h"
#include "stages/barrier/growth_region.h"
#include "stages/barrier/input_mesh.h"
#include "stages/barrier/lateral_line.h"
#include "stages/barrier/proxy_choice.h"
#include "stages/barrier/refine.h"
#include "stages/barrier/regions.h"
#include "stages/barrier/sizing.h"
#include "stages/barrier/spawn.h"
#include "stages/barrier/voronoi.h"
#include "stages/region/pad_proxy.h"
#include "stages/region/prepare_proxy.h"

#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>

namespace scales {

void run_barrier_stage(RunState& state, const char* name, const std::function<void()>& body) {
  if (state.stopped) return;
  state.enter_stage(name);
  throw_if_interrupted(name);
  const auto start = std::chrono::steady_clock::now();
  body();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  state.timings.set(name, seconds);
  spdlog::info("{}: done in {:.3f} s", name, seconds);
  if (state.options.stop_after == name) {
    state.stopped = true;
    spdlog::info("stopping after '{}' (--stop-after)", name);
  }
  const std::string stage = name;
  const bool sites_final = stage == "cvt" || (state.stopped && (stage == "sites" || stage == "field"));
  // Dumps are staged as soon as what they show is final for this run, and
  // put in place with the run's other outputs at the end.
  if (sites_final && state.options.dump_sites)
    state.outputs.stage(kDumpSitesRole, stage_sites_ply(state.outputs.target(kDumpSitesRole), state.sites));
  if (stage == "regions" && state.options.dump_regions)
    state.outputs.stage(kDumpRegionsRole, stage_regions_ply(state.outputs.target(kDumpRegionsRole), state.regions));
}

namespace {


Proxy load_role_proxy(const ProxySpec& spec, double safety_height, const std::string& key) {
  Proxy proxy = make_spec_proxy(spec, safety_height);
  try {
    check_proxy(proxy, safety_height, spec.source);
  } catch (const InvalidInput& e) {
    // A proxy that cannot be cut at this safety height is a config error, caught before the run.
    throw ConfigError(key + ": " + e.what());
  }
  return proxy;
}

//! The frame at a surface point with o_x taken from the field (falls back to
//! the previous o_x projected into the tangent plane where the field is empty).
Frame frame_from_field(const RunState& state, const SurfacePoint& at, const Vec3d& previous_ox) {
  Frame frame;
  frame.oz = state.query->normal_at(at);
  Vec3d ox = sample_field(state.surface, state.field, at, frame.oz);
  if (ox.sqrnorm() == 0) ox = tangent_unit(previous_ox, frame.oz);
  if (ox.sqrnorm() == 0) ox = any_tangent(frame.oz);  // the previous o_x is normal to the surface here
  frame.ox = ox;
  frame.oy = OpenMesh::cross(frame.oz, frame.ox);
  return frame;
}


//! The sizing factor per INPUT vertex (paper section 6), for the graded
//! refinement: the attribute itself, or the field evaluated on the input mesh
//! with the lateral lines traced on it (the refined surface has the same
//! geometry, so the lines and their parameter agree up to rounding).
std::vector<double> input_sizing(const RunState& state, const std::vector<char>& input_growth_faces) {
  const Config& config = state.config;
  const SizingSpec& spec = config.sizing;
  const TriMesh& mesh = state.input.mesh;
  std::vector<double> values;
  std::vector<LateralLine> lines;
  SizingInputs inputs;
  if (spec.kind == SizingSpec::Kind::vertex_attribute) {
    values = read_sizing_attribute(state.input, spec, config.mesh.path);
    inputs.vertex_values = &values;
  } else {
    const SurfaceQuery query(mesh);
    for (std::size_t i = 0; i < config.lateral_lines.size(); ++i) {
      int dropped = 0;
      for (const auto& polyline : lateral_polylines(config, i, query, &dropped))
        lines.push_back(trace_lateral_line(query, polyline, config.gamma / 8));
    }
    inputs.lines = &lines;
  }
  return build_sizing_field(mesh, input_growth_faces, spec, inputs).factor;
}

//! The input's UVs carried onto the refined, Voronoi-split surface: every
//! face lies inside one input face (the refinement and the splits only add
//! points on the input's faces), found by the closest point to the face's
//! centroid, and its corners take that face's UVs interpolated at their
//! barycentric coordinates. Seams stay seams: a face takes one input face's
//! UVs for all its corners. Nothing is done when the input has no UVs.
void input_uvs_onto_surface(const MeshData& input, Regions& regions) {
  regions.surface_uv.clear();
  regions.surface_has_uv.clear();
  if (std::none_of(input.has_uv.begin(), input.has_uv.end(), [](char c) { return c != 0; })) return;
  const TriMesh& from = input.mesh;
  const TriMesh& surface = regions.surface;
  const SurfaceQuery query(from);
  regions.surface_uv.assign(surface.n_faces(), CornerUvs{});
  regions.surface_has_uv.assign(surface.n_faces(), 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, static_cast<int>(surface.n_faces()), 1024), [&](const auto& range) {
    for (int f = range.begin(); f != range.end(); ++f) {
      std::array<Vec3d, 3> corner;
      int k = 0;
      for (const VertexHandle v : surface.fv_range(FaceHandle(f))) corner[k++] = surface.point(v);
      const SurfacePoint at = query.closest_point((corner[0] + corner[1] + corner[2]) / 3.0);
      if (!input.has_uv[at.face.idx()]) continue;
      std::array<Vec3d, 3> p;
      k = 0;
      for (const VertexHandle v : from.fv_range(at.face)) p[k++] = from.point(v);
      const CornerUvs& uv = input.face_uv[at.face.idx()];
      // Barycentric coordinates of each corner in the input triangle's plane.
      const Vec3d e0 = p[1] - p[0], e1 = p[2] - p[0];
      const double d00 = OpenMesh::dot(e0, e0), d01 = OpenMesh::dot(e0, e1), d11 = OpenMesh::dot(e1, e1);
      const double det = d00 * d11 - d01 * d01;
      if (!(det > 0)) continue;
      for (int c = 0; c < 3; ++c) {
        const Vec3d e2 = corner[c] - p[0];
        const double d20 = OpenMesh::dot(e2, e0), d21 = OpenMesh::dot(e2, e1);
        const double b1 = (d11 * d20 - d01 * d21) / det, b2 = (d00 * d21 - d01 * d20) / det, b0 = 1 - b1 - b2;
        regions.surface_uv[f][c] = uv[0] * static_cast<float>(b0) + uv[1] * static_cast<float>(b1) +
                                   uv[2] * static_cast<float>(b2);
      }
      regions.surface_has_uv[f] = 1;
    }
  });
}

//! Per region, the value of its role's by_attribute property at its site
//! (interpolated on the input mesh); empty when no mix chooses by one.
std::vector<double> site_attribute_values(const RunState& state) {
  const Config& config = state.config;
  const ProxyMix* mixes[2] = {&config.proxies.lateral, &config.proxies.other};
  if (mixes[0]->kind != ProxyMix::Kind::by_attribute && mixes[1]->kind != ProxyMix::Kind::by_attribute) return {};
  const std::string mesh_name = config.mesh.is_builtin() ? config.mesh.source : config.mesh.path.string();
  std::vector<double> values[2];
  for (int role = 0; role < 2; ++role)
    if (mixes[role]->kind == ProxyMix::Kind::by_attribute)
      values[role] = mix_attribute_values(state.input, *mixes[role], role == 0 ? "proxies.lateral" : "proxies.other",
                                          mesh_name);
  const SurfaceQuery input_query(state.input.mesh);
  const TriMesh& mesh = state.input.mesh;
  std::vector<double> out(state.regions.size(), 0.0);
  tbb::parallel_for(std::size_t(0), out.size(), [&](std::size_t r) {
    const Region& region = state.regions[r];
    const std::vector<double>& value = values[region.site.lateral ? 0 : 1];
    if (value.empty()) return;
    const SurfacePoint at = input_query.closest_point(region.site.position);
    int k = 0;
    for (const VertexHandle v : mesh.fv_range(at.face)) out[r] += at.barycentric[k++] * value[v.idx()];
  });
  return out;
}

FieldParams field_params(const Config& config, int iterations) {
  FieldParams params;
  params.iterations = iterations;
  params.tolerance = config.field.tolerance;
  return params;
}

//! Pads each proxy's skirt to what the fit of its most demanding region
//! needs (paper 4.1; see pad_proxy.h), once, before the region phase. The
//! regions are taken in decreasing order of their reach bound
//! (fit_reach_bound), a batch at a time, flattened and fitted without the
//! footprint check, until the next bound is within the farthest
//! placed vertex found or the footprint: the result is the largest reach of
//! all, whatever the order and the thread count. The skirt is padded to it
//! plus 2 %, over the smallest footprint the resolution's shrink rounds may
//! give a scale (smallest_shrink_footprint), which reaches that much
//! farther. The reach
//! is capped at kMaxReach safety-hull radii: a region beyond it fails at the
//! fit with a message saying so. Returns the figures of each proxy.
//! With the seeded variation the regions are flattened and fitted as the
//! region phase does it (run_region_step: the turned frame, the size
//! factor), and a region's bound is divided by its size factor, which
//! scales its reach about the safety centroid by exactly that much
//! (FitParams::footprint_factor); the turn leaves the bound as it is.
constexpr double kMaxReach = 64.0;

std::vector<ProxyPadding> pad_proxies(RunState& state) {
  const Regions& regions = state.regions;
  SynthesisParams params = synthesis_params(state.config);
  params.fit.check_footprint = false;
  std::vector<ProxyPadding> padding;
  for (PreparedProxy& proxy : state.proxies) {
    const double hull_radius = safety_hull_radius(proxy), clearance = footprint_clearance(proxy);
    std::vector<std::pair<double, int>> bounds;  // (bound, region), largest first
    for (const Region& region : regions) {
      if (region.proxy == proxy.id) bounds.emplace_back(0.0, region.id);
    }
    tbb::parallel_for(std::size_t(0), bounds.size(), [&](std::size_t i) {
      const int r = bounds[i].second;
      bounds[i].first = hull_radius * fit_reach_bound(state.regions.surface, regions[r]) /
                        scale_variation(params.variation, params.seed, r).size_factor;
    });
    std::sort(bounds.begin(), bounds.end(), std::greater<>());
    // The reach of a region as the region phase will fit it: flattened as
    // flatten does it (its projection, or a parameterization where that folds).
    auto placed_reach = [&](int r) {
      double reach = 0;
      try {
        RegionJob job;
        job.region_id = r;
        const RegionInputs in{state.regions.surface, regions[r], proxy, params};
        run_region_step(RegionStep::flatten, in, job);
        run_region_step(RegionStep::fit, in, job);
        for (const int v : job.flat.boundary) {
          reach = std::max(reach, (job.placement.apply(job.flat.uv[v]) - proxy.safety_centroid).norm());
        }
      } catch (const RegionError&) {
        // A region the chain cannot place: the region phase says why.
      }
      return reach;
    };
    constexpr std::size_t kBatch = 64;
    double reach = 0;
    std::size_t measured = 0;
    while (measured < bounds.size() && bounds[measured].first > std::max(reach, clearance)) {
      const std::size_t end = std::min(bounds.size(), measured + kBatch);
      reach = tbb::parallel_reduce(
          tbb::blocked_range<std::size_t>(measured, end), reach,
          [&](const tbb::blocked_range<std::size_t>& range, double acc) {
            for (std::size_t i = range.begin(); i != range.end(); ++i) acc = std::max(acc, placed_reach(bounds[i].second));
            return acc;
          },
          [](double x, double y) { return std::max(x, y); });
      measured = end;
    }
    // Padded for the smallest scale the resolution may make of that region.
    const double smallest = smallest_shrink_footprint(state.config.resolve);
    const double needed = std::min(1.02 * reach / smallest, kMaxReach * hull_radius);
    const PadResult pad = pad_proxy(proxy, needed);
    if (pad.padded) {
      spdlog::info("proxy '{}': skirt padded from clearance {:.3g} to radius {:.3g} ({} flat triangles added)",
                   proxy.name, clearance, pad.radius, pad.added_triangles);
    }
    padding.push_back(ProxyPadding{proxy.id, proxy.name, clearance, static_cast<int>(measured), needed, pad});
  }
  return padding;
}

}  // namespace

std::vector<std::vector<Vec3d>> lateral_polylines(const Config& config, std::size_t i, const SurfaceQuery& query,
                                                  int* dropped) {
  const LateralLineSpec& spec = config.lateral_lines[i];
  std::vector<std::vector<Vec3d>> polylines;
  *dropped = 0;
  if (spec.kind == LateralLineSpec::Kind::polyline) {
    std::vector<Vec3d> points;
    for (const auto& p : spec.points) points.emplace_back(p[0], p[1], p[2]);
    polylines.push_back(std::move(points));
  } else if (spec.kind == LateralLineSpec::Kind::obj_file) {
    polylines = read_obj_polylines(spec.file);
  } else {
    polylines.push_back(project_stroke(query, spec, dropped));
  }
  return polylines;
}

void load_stage(RunState& state) {
  const Config& config = state.config;
  if (config.mesh.is_builtin()) {
    state.input.mesh = make_builtin_shape(config.mesh.builtin, config.mesh.params);
  } else {
    state.input = read_mesh(config.mesh.path);
  }
  const InputMeshRepairs repairs =
      check_input_mesh(state.input, config.repair, config.mesh.is_builtin() ? config.mesh.source : config.mesh.path.string());
  state.input_topology = compute_topology(state.input.mesh);
  spdlog::info("mesh: {} vertices, {} faces, genus {}, {}", state.input_topology.vertices,
               state.input_topology.faces, state.input_topology.genus,
               state.input_topology.closed ? "closed" : "open");
  state.report.set("input", topology_json(state.input_topology)
                                .set("removed_degenerate_faces", repairs.removed_degenerate_faces)
                                .set("flipped_inside_out", repairs.flipped));

  // Every proxy of the two roles' mixes, in run_proxy_specs order: a
  // region's proxy index is its proxy_id.
  const double safety = config.proxies.safety_height;
  state.proxies.clear();
  for (const auto& [mix, key] : {std::pair{&config.proxies.lateral, "proxies.lateral"}, {&config.proxies.other, "proxies.other"}}) {
    for (std::size_t i = 0; i < mix->choices.size(); ++i) {
      Proxy proxy = load_role_proxy(mix->choices[i].proxy, safety, proxy_entry_key(*mix, key, i));
      if (config.proxies.rotate_deg != 0) rotate_proxy(proxy, config.proxies.rotate_deg);
      state.proxies.push_back(prepare_proxy(proxy, static_cast<int>(state.proxies.size()), safety));
    }
  }
  state.report.set("proxies", proxies_json(state.proxies));
}

void growth_stage(RunState& state) {
  const Config& config = state.config;
  const std::vector<char> input_growth_faces = select_growth_faces(state.input, config.growth_region, config.mesh.path);
  const int input_growth_count = static_cast<int>(std::count(input_growth_faces.begin(), input_growth_faces.end(), 1));
  state.estimate = check_resources(config, state.input, input_growth_faces);  // 78 beyond limits.max_memory

  // Refine so that every region has enough resolution for a clean boundary;
  // with a sizing field, graded: the target edge follows the local spacing.
  std::vector<double> input_factor;
  if (config.sizing.active()) input_factor = input_sizing(state, input_growth_faces);
  RefineResult refined = refine_surface(state.input.mesh, input_growth_faces, config.cvt.edge_length * config.gamma,
                                        config.sizing.active() ? &input_factor : nullptr);
  state.refined_scale = std::move(refined.vertex_scale);
  state.surface = std::move(refined.mesh);
  state.growth_faces = std::move(refined.growth_faces);
  state.query = std::make_unique<SurfaceQuery>(state.surface);
  spdlog::info("growth region: {} of {} input faces; refined surface {} vertices, {} faces",
               input_growth_count, state.input.mesh.n_faces(), state.surface.n_vertices(),
               state.surface.n_faces());
  state.report.set("growth", growth_json(input_growth_count, state.surface, refined));
}

void sites_stage(RunState& state) {
  const Config& config = state.config;
  for (size_t i = 0; i < config.lateral_lines.size(); ++i) {
    int dropped = 0;
    const std::vector<std::vector<Vec3d>> polylines = lateral_polylines(config, i, *state.query, &dropped);
    if (dropped > 0) spdlog::warn("lateral line {}: {} stroke points miss the mesh and were dropped", i, dropped);
    for (const auto& polyline : polylines)
      state.lines.push_back(trace_lateral_line(*state.query, polyline, config.gamma / 8));
  }

  // The sizing field (section 6) on the refined surface, from the traced lines.
  if (config.sizing.active()) {
    SizingInputs inputs;
    inputs.vertex_values = &state.refined_scale;  // vertex_attribute: carried through the refinement
    inputs.lines = &state.lines;
    state.sizing = build_sizing_field(state.surface, state.growth_faces, config.sizing, inputs);
  }
  const std::vector<double>* factor = state.sizing.active() ? &state.sizing.factor : nullptr;

  std::vector<Site> seeds;
  for (size_t index = 0; index < state.lines.size(); ++index) {
    const LateralLine& line = state.lines[index];
    std::vector<Site> sites =
        place_lateral_sites(*state.query, line, state.growth_faces, config.gamma, static_cast<int>(index), factor);
    spdlog::info("lateral line {}: length {:.4g}, {} sites", index, line.length(), sites.size());
    seeds.insert(seeds.end(), sites.begin(), sites.end());
  }
  if (seeds.empty())
    throw ConfigError("lateral_line: no point of the lateral line lies in the growth region");

  SpawnParams params;
  params.gamma = config.gamma;
  params.factor = factor;
  SpawnResult spawned = spawn_sites(*state.query, state.growth_faces, std::move(seeds), params);
  state.sites = std::move(spawned.sites);
  spdlog::info("sites: {} lateral, {} spawned, {} re-seeded ({} of {} growth components re-seeded)",
               spawned.lateral_seeds, spawned.spawned, spawned.reseeds, spawned.reseeded_components,
               spawned.components);
  state.report.set("sites", sites_json(spawned, state.sites.size()));
  if (state.sizing.active()) {
    static const char* kKinds[] = {"none", "vertex_attribute", "lateral_distance", "expression"};
    const double expected = hexagonal_site_count(state.surface, state.growth_faces, state.sizing, config.gamma);
    spdlog::info("sizing: {}, factor {:.4g} .. {:.4g} over the growth region, {} sites (hexagonal packing {:.0f})",
                 kKinds[static_cast<int>(config.sizing.kind)], state.sizing.min_factor, state.sizing.max_factor,
                 state.sites.size(), expected);
    state.report.set("sizing", sizing_json(kKinds[static_cast<int>(config.sizing.kind)], state.sizing,
                                           state.sites.size(), expected));
  }
}

HeldVertices lateral_held_vertices(const RunState& state) {
  HeldVertices held;
  for (const LateralLine& line : state.lines) {
    std::vector<Vec3d> directions;
    const std::vector<int> vertices = nearest_vertices(*state.query, line, &directions);
    held.vertices.insert(held.vertices.end(), vertices.begin(), vertices.end());
    held.directions.insert(held.directions.end(), directions.begin(), directions.end());
  }
  return held;
}

void field_stage(RunState& state) {
  const Config& config = state.config;
  // Level 1: on the Delaunay graph of the sites (dual of the restricted Voronoi diagram).
  const VoronoiColoring coloring = color_vertices(state.surface, state.growth_faces, state.sites, config.alpha);
  const SiteGraph graph = site_graph(state.surface, coloring);
  const FieldResult level1 = smooth_site_directions(state.sites, graph, field_params(config, config.field.site_iterations));

  // Level 2: propagated to the surface vertices by region, lateral-line vertices held.
  const HeldVertices held = lateral_held_vertices(state);
  state.field = smooth_surface_field(state.surface, state.query->vertex_normals(), coloring.site, state.sites,
                                     held.vertices, field_params(config, config.field.surface_iterations),
                                     held.directions);

  // Every site's o_x now comes from the field (lateral sites keep theirs);
  // each site reads only the surface and the field: in parallel.
  tbb::parallel_for(std::size_t(0), state.sites.size(), [&](std::size_t i) {
    Site& site = state.sites[i];
    if (site.lateral) return;
    site.frame = frame_from_field(state, state.query->closest_point(site.position), site.frame.ox);
  });
  spdlog::info("field: sites {} steps (energy {:.4g} -> {:.4g}), surface {} steps (energy {:.4g} -> {:.4g})",
               level1.iterations, level1.energy_before, level1.energy_after, state.field.iterations,
               state.field.energy_before, state.field.energy_after);
  state.report.set("field", field_json(graph, level1, state.field, held.vertices.size()));
}

void cvt_stage(RunState& state) {
  const Config& config = state.config;
  CvtParams params;
  params.max_iterations = config.cvt.iterations;
  params.tolerance = config.cvt.tolerance;
  params.alpha = config.alpha;
  if (state.sizing.active()) params.factor = &state.sizing.factor;  // the weighted CVT of section 6
  const DirectionAt direction_at = [&state](const SurfacePoint& at, const Vec3d& normal) {
    return sample_field(state.surface, state.field, at, normal);
  };
  CvtResult cvt = run_cvt(state.surface, state.growth_faces, state.sites, *state.query, direction_at, params);
  spdlog::info("cvt: {} Lloyd steps, energy {:.6g} -> {:.6g}{}", cvt.iterations,
               cvt.energy.empty() ? 0.0 : cvt.energy.front(), cvt.energy.empty() ? 0.0 : cvt.energy.back(),
               cvt.converged ? " (converged)" : "");
  state.report.set("cvt", cvt_json(cvt));
  state.coloring = std::move(cvt.coloring);
}

void regions_stage(RunState& state) {
  const Config& config = state.config;
  // The CVT's last colouring is the colouring of the final sites.
  RestrictedVoronoi rvd = subdivide_by_coloring(state.surface, state.growth_faces, state.coloring, state.sites, config.alpha);
  const int split_edges = rvd.split_edges, centre_vertices = rvd.centre_vertices;
  RegionsResult result = extract_regions(rvd, state.sites);
  state.regions = std::move(result.regions);
  input_uvs_onto_surface(state.input, state.regions);
  const std::vector<int> per_proxy =
      assign_proxies(state.regions, config.proxies, config.seed, site_attribute_values(state));
  const int repaired = result.split_components + result.annuli + result.pinched + result.bad_euler;
  spdlog::info("regions: {} disks on {} faces ({} repaired, {} empty sites dropped)", state.regions.size(),
               state.regions.surface.n_faces(), repaired, result.empty_dropped);
  Json regions_report = regions_json(state.regions, result, split_edges, centre_vertices);
  Json per_proxy_json = Json::array();
  for (const int count : per_proxy) per_proxy_json.push(count);
  regions_report.set("per_proxy", std::move(per_proxy_json));
  state.report.set("regions", std::move(regions_report));
  state.report.set("proxy_padding", padding_json(pad_proxies(state)));
}

void release_barrier_data(RunState& state) {
  state.query.reset();  // first: it points into the surface
  state.input = MeshData();
  state.surface = TriMesh();
  state.growth_faces = {};
  state.refined_scale = {};
  state.lines = {};
  state.sites = {};
  state.sizing = SizingField();
  state.field = SurfaceField();
  state.coloring = VoronoiColoring();
}

const std::array<BarrierStage, kBarrierStageCount> kBarrierStages = {{
    {"load", load_stage, 0.02},
    {"growth", growth_stage, 0.05},
    {"sites", sites_stage, 0.10},
    {"field", field_stage, 0.15},
    {"cvt", cvt_stage, 0.30},
    {"regions", regions_stage, 0.35},
}};

bool is_barrier_stage(std::string_view name) {
  return std::any_of(kBarrierStages.begin(), kBarrierStages.end(),
                     [&](const BarrierStage& stage) { return name == stage.name; });
}

void run_squamation(RunState& state) {
  for (const BarrierStage& stage : kBarrierStages) stage.run(state);
}

}  // namespace scales
