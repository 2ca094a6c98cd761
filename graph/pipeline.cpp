// The end-to-end run: the flow graph (barriers + region phase), then the
// post stages on the assembled mesh: validation, Loop subdivision, write, report.
// (Without subdivision the output is written while it is validated.)

#include "graph/pipeline.h"

#include "engine/errors.h"
#include "engine/mesh_io.h"
#include "engine/subdivision.h"
#include "engine/validation.h"
#include "graph/failure_summary.h"
#include "graph/flow_graph.h"
#include "graph/interrupt.h"
#include "graph/resolve_intersections.h"

#include <spdlog/spdlog.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_invoke.h>

#include <sys/resource.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <sstream>

namespace scales {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

//! FNV-1a of the config file's bytes and the overrides: identifies the run's settings.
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

Json validation_json(const MeshValidation& v) {
  return Json::object()
      .set("closed", v.closed).set("manifold", v.manifold).set("components", v.components)
      .set("euler", v.euler).set("boundary_edges", v.boundary_edges)
      .set("self_intersections", v.self_intersections);
}

//! What the assembled mesh must be: closed where the input was, manifold, as
//! many components as the input, and chi = chi_input - 2 * sum of scale genera.
std::vector<std::string> validation_defects(const MeshValidation& v, const Topology& input, int genus_added) {
  std::vector<std::string> defects;
  if (input.closed && !v.closed) defects.push_back("the input is closed but the output is not");
  if (!v.manifold) defects.push_back("the output is not 2-manifold");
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

//! The report's "scales" section: counts, the bare regions (summary and
//! list, each with its cause and likely fix), the region phase's figures.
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
  const char* names[] = {"flatten", "fit", "cut", "stitch", "deform"};
  for (size_t s = 0; s < figures.step_seconds.size(); ++s) steps.set(names[s], figures.step_seconds[s]);
  return Json::object()
      .set("regions", bare.regions)
      .set("placed", out.scales_placed)
      .set("failed", out.scales_failed)
      .set("failed_by_resolve", resolved.flattened)
      .set("bare", bare.json())
      .set("genus_added", out.genus_added)
      .set("fallback_flattenings", figures.fallback_flattenings)
      .set("region_phase_seconds", figures.seconds)
      .set("scales_per_second", figures.seconds > 0 ? bare.regions / figures.seconds : 0.0)
      .set("step_cpu_seconds", std::move(steps))
      .set("failures", std::move(failure_list));
}

}  // namespace

void run_pipeline(const Config& config_in, const RunOptions& options, const PipelineHooks& hooks) {
  install_interrupt_handlers();
  const auto run_start = Clock::now();
  Config config = config_in;
  if (options.output) config.output.path = *options.output;
  if (options.threads) config.threads = *options.threads;
  if (config.threads < 0) throw UsageError("--threads: must be >= 0 (0 = all cores)");
  check_output_path(config);

  const int threads = config.threads > 0 ? config.threads : tbb::info::default_concurrency();
  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  spdlog::info("scales {}: {} with {} threads", SCALES_VERSION, config.file.string(), threads);

  RunState state(config, options, hooks);
  std::unique_ptr<MeshAssembler> assembler;
  const RegionPhaseFigures figures = build_and_run_graph(state, assembler);

  Json report = Json::object();
  report.set("program", Json::object().set("name", "scales").set("version", SCALES_VERSION));
  report.set("config", Json::object().set("file", config.file.string()).set("hash", config_hash(config)));
  report.set("threads", threads);
  for (auto& [key, value] : std::get<Json::Object>(state.report.raw())) report.set(key, value);

  // The report is written at the end of a run, and also when the run fails
  // because too many regions failed (so the farm can see which and why).
  auto finish_report = [&](const char* status, const std::string& error) {
    state.timings.set("total", seconds_since(run_start));
    report.set("status", status);
    if (!error.empty()) report.set("error", error);
    report.set("stage_seconds", state.timings);
    report.set("peak_memory_kb", static_cast<std::int64_t>(peak_memory_kb()));
    if (options.report) write_file_atomically(*options.report, report.dump());
  };

  if (assembler) {
    // Intersections between scales (paper section 5): detected per scale and
    // resolved by lowering, before the assembly.
    throw_if_interrupted("intersections");
    const ResolveOutcome resolved = resolve_intersections(state, *assembler);
    state.timings.set("intersections", resolved.seconds);
    report.set("intersections", resolved.report);

    // Post stages on the assembled mesh.
    auto assemble_start = Clock::now();
    AssembledMesh out = assembler->assemble();
    const std::vector<RegionFailure> failures = assembler->failures();
    for (const RegionFailure& f : failures) {
      spdlog::warn("region {} fell back to its surface patch: {}: {} (likely fix: {})", f.region_id, f.stage, f.reason,
                   classify_failure(f).fix);
    }
    state.timings.set("assemble", seconds_since(assemble_start));
    const int n_regions = static_cast<int>(state.regions.regions.size());
    std::vector<char> lateral(n_regions, 0);
    for (int r = 0; r < n_regions; ++r) lateral[r] = state.regions.regions[r].proxy == ProxyRole::lateral;
    const FailureSummary bare = summarize_failures(failures, n_regions, lateral);
    report.set("scales", scales_json(out, resolved, figures, bare, failures));
    spdlog::info("scales: {} placed; {}; region phase {:.3f} s", out.scales_placed, bare.line(), figures.seconds);
    // Every bare region counts, whatever the stage that left it bare.
    const std::string budget = failure_budget_error(bare, config.max_failed_fraction, options.strict);
    if (!budget.empty()) {
      finish_report("failed", budget);
      throw InternalError(budget);
    }

    throw_if_interrupted("validation");
    // Without subdivision the assembled mesh is the output: it is written (to
    // a temporary beside the target) while it is validated, since both only
    // read it, and put in place only once the validation lets it. Their wall
    // times are reported each, and overlap.
    using SelfIntersections = ValidationSpec::SelfIntersections;
    const SelfIntersections self_check = config.validation.self_intersections;
    const bool subdivide = config.output.subdivision_levels > 0;
    MeshValidation validation;
    std::optional<StagedFile> staged;
    double write_seconds = 0;
    auto validate = [&] {
      const auto start = Clock::now();
      validation = validate_mesh(out.mesh, self_check == SelfIntersections::full);
      if (self_check == SelfIntersections::neighbours) validation.self_intersections = resolved.face_pairs_left;
      state.timings.set("validate", seconds_since(start));
    };
    auto stage_output = [&] {
      const auto start = Clock::now();
      staged.emplace(stage_mesh(config.output.path, out.mesh, out.attributes));
      write_seconds += seconds_since(start);
    };
    if (subdivide) validate();
    else tbb::parallel_invoke(validate, stage_output);
    const std::vector<std::string> defects = validation_defects(validation, state.input_topology, out.genus_added);
    Json defect_list = Json::array();
    for (const auto& d : defects) {
      spdlog::warn("validation: {}", d);
      defect_list.push(d);
    }
    report.set("validation", validation_json(validation)
                                 .set("self_intersections_check", self_check == SelfIntersections::full ? "full"
                                                                  : self_check == SelfIntersections::off
                                                                      ? "off"
                                                                      : "neighbours")
                                 .set("defects", std::move(defect_list)));
    state.progress.update(0.95);
    if (options.strict && !defects.empty())  // the staged output is removed with `staged`
      throw InternalError("--strict: the output has defects: " + defects.front());

    if (subdivide) {
      throw_if_interrupted("subdivision");
      auto subdivide_start = Clock::now();
      loop_subdivide(out.mesh, out.attributes, config.output.subdivision_levels);
      const MeshValidation after = validate_mesh(out.mesh, false);
      state.timings.set("subdivide", seconds_since(subdivide_start));
      report.set("subdivision", Json::object()
                                    .set("levels", config.output.subdivision_levels)
                                    .set("closed", after.closed)
                                    .set("manifold", after.manifold)
                                    .set("euler", after.euler));
      if (state.input_topology.closed && !after.closed)
        throw InternalError("Loop subdivision opened the mesh");
    }

    throw_if_interrupted("writing");
    if (!staged) stage_output();
    const auto commit_start = Clock::now();
    staged->commit();
    state.timings.set("write", write_seconds + seconds_since(commit_start));
    report.set("output", Json::object()
                             .set("path", config.output.path.string())
                             .set("vertices", out.mesh.n_vertices())
                             .set("faces", out.mesh.n_faces()));
    spdlog::info("wrote {} ({} vertices, {} faces)", config.output.path.string(), out.mesh.n_vertices(),
                 out.mesh.n_faces());
  }

  finish_report("ok", "");
  state.progress.finish();  // 100% only once the run has completed
}

}  // namespace scales
