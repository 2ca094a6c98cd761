// The end-to-end run: the flow graph (barriers + region phase), then the
// post stages (PostStages): intersections, assembly, validation, Loop
// subdivision, write; the report; and the frame every command of a job
// runs in (run_job; the sharded commands are in graph/sharding.cpp).
// (Without subdivision the output is written while it is validated.) The
// output stays flat arrays unless subdivision needs OpenMesh's connectivity.

#include "graph/pipeline.h"
#include "graph/job.h"

#include "engine/core/errors.h"
#include "engine/core/scale_random.h"
#include "engine/io/instances.h"
#include "engine/io/mesh_io.h"
#include "engine/io/output_files.h"
#include "engine/mesh/mesh_builder.h"
#include "engine/mesh/subdivision.h"
#include "engine/mesh/validation.h"
#include "engine/system/interrupt.h"
#include "engine/system/memory.h"
#include "engine/system/side_by_side.h"
#include "graph/failure_summary.h"
#include "graph/flow_graph.h"
#include "graph/report.h"
#include "graph/resource_check.h"
#include "graph/resolve_intersections.h"
#include "graph/stage_table.h"

#include <spdlog/spdlog.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <optional>

namespace scales {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}



//! What the assembled mesh must be: closed where the input was, manifold, as
//! many components as the input, and chi = chi_input - 2 * sum of scale genera.
std::vector<std::string> validation_defects(const MeshValidation& v, const Topology& input, int genus_added) {
  std::vector<std::string> defects;
  if (input.closed && !v.closed) defects.push_back("the input is closed but the output is not");
  if (!v.manifold)
    defects.push_back("the output is not 2-manifold (" + std::to_string(v.non_manifold_edges) + " non-manifold edges, " +
                      std::to_string(v.non_manifold_vertices) + " non-manifold vertices, " +
                      std::to_string(v.invalid_faces) + " invalid faces)");
  if (v.components != input.components)
    defects.push_back("the output has " + std::to_string(v.components) + " components, the input " +
                      std::to_string(input.components));
  const int expected_euler = input.euler - 2 * genus_added;
  if (v.euler != expected_euler)
    defects.push_back("Euler characteristic " + std::to_string(v.euler) + ", expected " +
                      std::to_string(expected_euler));
  if (v.self_intersections > 0)
    defects.push_back(std::to_string(v.self_intersections) + " self-intersecting face pairs");
  return defects;
}

long peak_memory_kb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}


//! The post stages of a run, on what the flow graph leaves: the intersection
//! resolution (paper 5), the assembly, the validation, Loop subdivision and
//! the write, each a method that adds its figures to the report.
class PostStages {
public:
  PostStages(RunState& state, MeshAssembler& assembler, const RegionPhaseFigures& figures, Json& report)
      : state_(state), config_(state.config), assembler_(assembler), figures_(figures), report_(report) {}

  //! Leaves the output staged in state.outputs; the run commits it. With
  //! subdivision the scales stay in the assembler until the subdivided
  //! output is free of intersections (subdivide_and_resolve), and the bare
  //! regions are counted after it.
  void run() {
    resolve();
    const bool subdivided = config_.output.subdivision_levels > 0;
    if (!subdivided && state_.outputs.has(kInstancesRole)) stage_instances();
    WeldedMesh out = assemble(subdivided);
    if (subdivided) {
      subdivide_and_resolve(out);
      if (state_.outputs.has(kInstancesRole)) stage_instances();
      assembler_.release_scales();
      count_bare(out);
    } else {
      count_bare(out);
      validate_and_stage(out);
    }
    finish_output(out);
  }

private:
  //! Intersections between scales: detected per scale and resolved by
  //! lowering, before the assembly.
  void resolve() {
    state_.enter_stage("intersections");
    throw_if_interrupted("intersections");
    resolved_ = resolve_intersections(state_, assembler_);
    state_.timings.set("intersections", resolved_.seconds);
    report_.set("intersections", intersections_json(resolved_));
  }

  //! The welded mesh; the scales stay in the assembler with `keep_scales`.
  WeldedMesh assemble(bool keep_scales) {
    state_.enter_stage("assembly");
    throw_if_interrupted("assembly");
    const auto start = Clock::now();
    release_free_memory();  // what the region phase left free: the arrays then fit under the peak it set
    WeldedMesh out = assembler_.weld();
    // Welded: the scales' memory goes back to the system, since the validation
    // and the write allocate from other threads' heaps than the scales did.
    if (!keep_scales) {
      assembler_.release_scales();
      release_free_memory();
    }
    state_.timings.set("assemble", seconds_since(start));
    return out;
  }

  //! The bare regions and the failure budget: every bare region counts,
  //! whatever the stage that left it bare.
  void count_bare(const WeldedMesh& out) {
    const std::vector<RegionFailure> failures = assembler_.failures();
    for (const RegionFailure& f : failures) {
      spdlog::warn("region {} fell back to its surface patch: {}: {} (likely fix: {})", f.region_id, f.stage, f.reason,
                   classify_failure(f).fix);
    }
    const int n_regions = static_cast<int>(state_.regions.size());
    std::vector<char> lateral(n_regions, 0);
    for (int r = 0; r < n_regions; ++r) lateral[r] = state_.regions[r].site.lateral;
    const FailureSummary bare = summarize_failures(failures, n_regions, lateral);
    report_.set("scales", scales_json(out, resolved_, figures_, bare, failures)
                              .set("variation", variation_json(config_.proxies.variation, config_.seed)));
    spdlog::info("scales: {} placed; {}; region phase {:.3f} s", out.scales_placed, bare.line(), figures_.seconds);
    const std::string budget = failure_budget_error(bare, config_.max_failed_fraction, state_.options.strict);
    if (!budget.empty()) throw InternalError(budget);
  }

  //! Validates the assembled mesh. Without subdivision it is the output: it
  //! is written to a temporary beside the target while it is validated (both
  //! only read it), and put in place only once the validation lets it; their
  //! wall times are reported each, and overlap.
  //! The validation's time includes the triangles' angle figures.
  void validate_and_stage(const WeldedMesh& out) {
    state_.enter_stage("validation");
    throw_if_interrupted("validation");
    using SelfIntersections = ValidationSpec::SelfIntersections;
    const SelfIntersections self_check = config_.validation.self_intersections;
    MeshValidation validation;
    AngleFigures angles;
    auto validate = [&] {
      const auto start = Clock::now();
      validation = validate_mesh_arrays(out.mesh, self_check == SelfIntersections::full);
      if (self_check == SelfIntersections::neighbours) validation.self_intersections = resolved_.face_pairs_left;
      angles = angle_figures(out.mesh);
      state_.timings.set("validate", seconds_since(start));
    };
    if (config_.output.subdivision_levels > 0) validate();
    else run_side_by_side(validate, [&] { stage_output(out); });  // a failed write leaves the validation whole
    const std::vector<std::string> defects = validation_defects(validation, state_.input_topology, out.genus_added);
    Json defect_list = Json::array();
    for (const auto& d : defects) {
      spdlog::warn("validation: {}", d);
      defect_list.push(d);
    }
    const char* check = self_check == SelfIntersections::full  ? "full"
                        : self_check == SelfIntersections::off ? "off"
                                                               : "neighbours";
    report_.set("validation", validation_json(validation)
                                  .set("self_intersections_check", check)
                                  .set("angles", angles_json(angles))
                                  .set("defects", std::move(defect_list)));
    state_.progress.update(kValidationDone);
    if (state_.options.strict && !defects.empty())  // the staged output is removed with the run's outputs
      throw InternalError("--strict: the output has defects: " + defects.front());
  }

  //! Loop subdivision of the whole output, checked and resolved (issue 13:
  //! subdivision keeps the guarantee). Loop's scheme approximates: it moves
  //! every vertex and pulls thin parts of the scales into each other, so the
  //! subdivided output is checked again, by the per-scale detection on it
  //! (detect_subdivided_intersections, the same pairs as CGAL's whole-mesh
  //! test on it), and while pairs are left (resolve.enabled) the scales in
  //! them are lowered once more before the assembly (resolve.max_rounds
  //! times), then the fallback's choice keeps its surface patch, and the
  //! output is welded and subdivided again. Each round validates the welded
  //! mesh before it is subdivided. With validation `full` the final output
  //! also gets CGAL's whole-mesh count; with `off` nothing is checked.
  void subdivide_and_resolve(WeldedMesh& out) {
    using SelfIntersections = ValidationSpec::SelfIntersections;
    const SelfIntersections self_check = config_.validation.self_intersections;
    const bool check = self_check != SelfIntersections::off;
    const int n_regions = static_cast<int>(state_.regions.size());
    Json rounds = Json::array();
    std::map<int, std::int64_t> lowered_pairs;  // scales lowered in the last round: their face pairs then
    std::int64_t first_pairs = -1, pairs = 0;
    double check_seconds = 0, resolve_seconds = 0, subdivide_seconds = 0;
    for (int round = 0;; ++round) {
      validate_and_stage(out);
      const auto subdivide_start = Clock::now();
      subdivide(out);
      subdivide_seconds += seconds_since(subdivide_start);
      if (!check) break;
      state_.enter_stage("subdivision");
      throw_if_interrupted("subdivision");
      const auto check_start = Clock::now();
      const IntersectionResult found =
          detect_subdivided_intersections(*subdivided_, out.attributes.scale_id, n_regions);
      check_seconds += seconds_since(check_start);
      pairs = found.face_pairs();
      if (first_pairs < 0) first_pairs = pairs;
      if (pairs == 0 || !config_.resolve.enabled) break;
      // Lower the scales in a pair; take back the fallback's choice among
      // those that the last lowering did not help (their face pairs did not
      // drop: the pair is not in the raised part, which Loop pulled into
      // the skin or into itself), and among all after max_rounds. Then
      // weld again from the scales.
      const bool last = round >= config_.resolve.max_rounds;
      std::map<int, std::int64_t> scale_pairs;
      for (const auto& rec : found.records) {
        scale_pairs[rec.scale] += rec.face_pairs;
        if (rec.other >= 0 && rec.other != rec.scale) scale_pairs[rec.other] += rec.face_pairs;
      }
      auto stuck = [&](int r) {
        const auto it = lowered_pairs.find(r);
        return last || (it != lowered_pairs.end() && scale_pairs[r] >= it->second);
      };
      std::vector<IntersectionRecord> to_take_back, to_lower;
      for (const auto& rec : found.records) {
        const bool either = stuck(rec.scale) || (rec.other >= 0 && stuck(rec.other));
        (either ? to_take_back : to_lower).push_back(rec);
      }
      const auto resolve_start = Clock::now();
      const int taken = to_take_back.empty() ? 0
                                             : resolve_after_subdivision(state_, assembler_, to_take_back, true, resolved_);
      std::vector<IntersectionRecord> lowerable;
      for (const auto& rec : to_lower) {
        if (!assembler_.patch(rec.scale) || (rec.other >= 0 && !assembler_.patch(rec.other))) continue;
        lowerable.push_back(rec);
      }
      const int lowered =
          lowerable.empty() ? 0 : resolve_after_subdivision(state_, assembler_, lowerable, false, resolved_);
      resolve_seconds += seconds_since(resolve_start);
      lowered_pairs.clear();
      for (const auto& rec : lowerable) {
        for (const int r : {rec.scale, rec.other})
          if (r >= 0 && assembler_.patch(r)) lowered_pairs[r] = scale_pairs[r];
      }
      rounds.push(Json::object()
                      .set("round", round + 1)
                      .set("face_pairs", pairs)
                      .set("scales", static_cast<int>(scale_pairs.size()))
                      .set("lowered", lowered)
                      .set("taken_back", taken));
      spdlog::info("subdivision: {} face pairs in {} scales after Loop; {} lowered, {} taken back", pairs,
                   scale_pairs.size(), lowered, taken);
      subdivided_.reset();
      out = assemble(true);
    }
    state_.timings.set("subdivide", subdivide_seconds);
    state_.timings.set("validate_subdivided", check_seconds);
    if (resolve_seconds > 0) state_.timings.set("resolve_subdivided", resolve_seconds);
    const TriMesh& mesh = *subdivided_;
    const MeshValidation after = validate_mesh(mesh, self_check == SelfIntersections::full);
    Json section = Json::object()
                       .set("levels", config_.output.subdivision_levels)
                       .set("closed", after.closed)
                       .set("manifold", after.manifold)
                       .set("euler", after.euler)
                       .set("angles", angles_json(angle_figures(mesh)));
    if (check) {
      const std::int64_t left = self_check == SelfIntersections::full ? after.self_intersections : pairs;
      section.set("self_intersections_check", self_check == SelfIntersections::full ? "full" : "neighbours")
          .set("face_pairs_before_resolution", first_pairs)
          .set("rounds", std::move(rounds))
          .set("self_intersections", left);
      if (left > 0) {
        const std::string defect = std::to_string(left) + " self-intersecting face pairs after subdivision";
        spdlog::warn("validation: {}", defect);
        if (state_.options.strict) throw InternalError("--strict: the output has defects: " + defect);
      }
    }
    report_.set("subdivision", std::move(section));
    if (state_.input_topology.closed && !after.closed) throw InternalError("Loop subdivision opened the mesh");
  }

  //! Loop subdivision of the whole output, levels times, in subdivided_;
  //! LoopT runs on a TriMesh: built here from the arrays, which it replaces.
  //! Per-face attributes go to the children (out.attributes).
  void subdivide(WeldedMesh& out) {
    state_.enter_stage("subdivision");
    throw_if_interrupted("subdivision");
    subdivided_ = std::make_unique<TriMesh>();
    TriMesh& mesh = *subdivided_;
    if (const int f = fill_trimesh(out.mesh, mesh); f >= 0) {
      const int scale = out.attributes.scale_id.empty() ? -1 : out.attributes.scale_id[f];
      throw InternalError("subdivision: the output is not manifold at a face of " +
                          (scale >= 0 ? "the scale of region " + std::to_string(scale) : std::string("the kept surface")));
    }
    out.mesh = MeshArrays{};
    throw_if_interrupted("subdivision");
    loop_subdivide(mesh, out.attributes, config_.output.subdivision_levels);
  }

  //! The instancing point set: one point per scale placed after the
  //! resolution, in region order, its frame turned back by
  //! proxies.rotate_deg so that it places the proxy as its file has it.
  void stage_instances() {
    const double turn = config_.proxies.rotate_deg * M_PI / 180, c = std::cos(turn), s = std::sin(turn);
    std::vector<InstancePoint> points;
    for (int r = 0; r < static_cast<int>(state_.regions.size()); ++r) {
      const ScalePatch* patch = assembler_.patch(r);
      if (!patch) continue;
      InstancePoint point;
      point.instance = patch->instance;
      Frame& frame = point.instance.frame;
      const Vec3d ox = frame.ox, oy = frame.oy;
      frame.ox = c * ox + s * oy;
      frame.oy = -s * ox + c * oy;
      point.scale_id = r;
      point.proxy_id = patch->proxy_id;
      point.scale_rand = static_cast<float>(scale_uniform(config_.seed, r, ScaleDraw::shading));
      point.height_factor = patch->height_factor;
      points.push_back(point);
    }
    state_.outputs.stage(kInstancesRole, stage_instances_ply(state_.outputs.target(kInstancesRole), points));
    report_.set("instances", Json::object()
                                 .set("path", state_.outputs.target(kInstancesRole).string())
                                 .set("points", static_cast<int>(points.size())));
  }

  //! Writes the output to its temporary, unless validation already did.
  void finish_output(const WeldedMesh& out) {
    state_.enter_stage("writing");
    throw_if_interrupted("writing");
    if (!staged_) stage_output(out);
    state_.timings.set("write", write_seconds_);
    report_.set("output", Json::object()
                              .set("path", config_.output.path.string())
                              .set("vertices", subdivided_ ? subdivided_->n_vertices() : out.mesh.points.size())
                              .set("faces", subdivided_ ? subdivided_->n_faces() : out.mesh.triangles.size()));
  }

  //! Writes the subdivided mesh, or else the arrays.
  void stage_output(const WeldedMesh& out) {
    const auto start = Clock::now();
    MeshWriteOptions options;
    options.single_precision = config_.output.precision == OutputSpec::Precision::single;
    options.gltf_split_by_proxy = config_.output.gltf_split == OutputSpec::GltfSplit::proxy;
    options.crease_angle_deg = config_.output.crease_angle_deg;
    const std::filesystem::path& target = state_.outputs.target(kOutputRole);
    state_.outputs.stage(kOutputRole, subdivided_ ? stage_mesh(target, *subdivided_, out.attributes, options)
                                                  : stage_mesh(target, out.mesh, out.attributes, options));
    staged_ = true;
    write_seconds_ += seconds_since(start);
  }

  RunState& state_;
  const Config& config_;
  MeshAssembler& assembler_;
  const RegionPhaseFigures& figures_;
  Json& report_;
  ResolveOutcome resolved_;
  std::unique_ptr<TriMesh> subdivided_;  //!< the output once subdivided
  bool staged_ = false;
  double write_seconds_ = 0;
};

//! The threads a job runs with: config.threads (0: every core), at most the cores.
int job_threads(const Config& config) {
  if (config.threads < 0) throw UsageError("--threads: must be >= 0 (0 = all cores)");
  const int cores = tbb::info::default_concurrency();
  if (config.threads > cores) spdlog::warn("threads: {} is more than the {} cores here; using {}", config.threads, cores, cores);
  return config.threads > 0 ? std::min(config.threads, cores) : cores;
}

}  // namespace


void run_job(const Config& config, const RunOptions& options, const PipelineHooks& hooks, OutputFiles outputs,
             const char* what, const JobBody& body, const Json* config_section) {
  install_interrupt_handlers();
  const auto run_start = Clock::now();
  if (const int stale = outputs.remove_stale_temporaries(); stale > 0)
    spdlog::info("removed {} stale temporar{} of killed runs", stale, stale == 1 ? "y" : "ies");
  const int threads = job_threads(config);
  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  spdlog::info("scales {}: {} {} with {} threads", SCALES_VERSION, what, config.file.string(), threads);

  RunState state(config, options, hooks);
  state.outputs = std::move(outputs);
  state.enter_stage("setup");
  // The watchdog's report, should it end the run (engine/system/interrupt.h);
  // cleared when the run returns or throws.
  struct WatchdogReport {
    explicit WatchdogReport(const std::string& path) { set_interrupt_report(path); }
    ~WatchdogReport() { set_interrupt_report(""); }
  } watchdog_report(options.report ? state.outputs.target(kReportRole).string() : std::string());
  Json report = report_header(config, threads, config_section);
  // The report is staged like every output; a failed run commits it alone.
  auto stage_report = [&](const char* status, const std::string& error, int exit_code) {
    if (!options.report) return;
    for (auto& [key, value] : std::get<Json::Object>(state.report.raw())) report.set(key, value);
    state.timings.set("total", seconds_since(run_start));
    report.set("status", status);
    if (!error.empty())
      report.set("error", Json::object()
                              .set("stage", state.current_stage)
                              .set("reason", error)
                              .set("exit_code", exit_code));
    report.set("stage_seconds", state.timings);
    report.set("peak_memory_kb", static_cast<std::int64_t>(peak_memory_kb()));
    if (state.estimate.valid) report.set("estimate", estimate_json(state.estimate, memory_limit(config), report, peak_memory_kb()));
    state.outputs.stage(kReportRole, stage_bytes(state.outputs.target(kReportRole), report.dump()));
  };
  auto fail = [&](const char* status, const std::string& error, int exit_code) {
    try {
      stage_report(status, error, exit_code);
      if (options.report) state.outputs.commit(kReportRole);
    } catch (const std::exception& e) {
      spdlog::warn("the report of the failed run was not written: {}", e.what());
    }
  };
  try {
    body(state, report);
    state.enter_stage("writing");
    throw_if_interrupted("writing");
    stage_report("ok", "", 0);
    for (const auto& path : state.outputs.commit_all())  // everything in place together, or nothing
      spdlog::info("wrote {}", path.string());
  } catch (const Error& e) {
    const bool signal = e.code() == ExitCode::interrupted || interrupted();
    fail(signal ? "interrupted" : "failed", e.what(), signal ? static_cast<int>(ExitCode::interrupted) : e.exit_code());
    throw;
  } catch (const std::bad_alloc&) {
    fail("failed", "out of memory", static_cast<int>(ExitCode::internal));
    throw;
  } catch (const std::exception& e) {
    fail("failed", e.what(), static_cast<int>(ExitCode::internal));
    throw;
  }
  state.progress.finish();  // 100% only once the run has completed
}

Config with_options(Config config, const RunOptions& options) {
  if (options.output) config.output.path = *options.output;
  if (options.threads) config.threads = *options.threads;
  return config;
}

void run_post_stages(RunState& state, MeshAssembler& assembler, const RegionPhaseFigures& figures, Json& report) {
  PostStages(state, assembler, figures, report).run();
}

void run_pipeline(const Config& config_in, const RunOptions& options, const PipelineHooks& hooks) {
  const Config config = with_options(config_in, options);
  if (config.threads < 0) throw UsageError("--threads: must be >= 0 (0 = all cores)");
  check_run_options(options);
  OutputFiles outputs = plan_outputs(config, options);
  run_job(config, options, hooks, std::move(outputs), "run", [&](RunState& state, Json& report) {
    // prepare (the barrier nodes), one shard of every region (the region
    // nodes), then merge's post stages.
    std::unique_ptr<MeshAssembler> assembler;
    const RegionPhaseFigures figures = build_and_run_graph(state, assembler);
    if (assembler) run_post_stages(state, *assembler, figures, report);
  });
}

}  // namespace scales
