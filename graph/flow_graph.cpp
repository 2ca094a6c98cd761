#include "graph/flow_graph.h"

#include "engine/errors.h"
#include "graph/interrupt.h"
#include "graph/region_job.h"
#include "stages/region/cut.h"
#include "stages/region/deform.h"
#include "stages/region/fit.h"
#include "stages/region/flatten.h"
#include "stages/region/region_error.h"
#include "stages/region/stitch.h"

#include <spdlog/spdlog.h>
#include <tbb/flow_graph.h>
#include <tbb/task_arena.h>

#include <array>
#include <atomic>
#include <chrono>

namespace scales {
namespace {

using tbb::flow::continue_msg;
using Clock = std::chrono::steady_clock;

enum Step { kFlatten, kFit, kCut, kStitch, kDeform, kSteps };
constexpr std::array<const char*, kSteps> kStepNames = {"flatten", "fit", "cut", "stitch", "deform"};

//! Shared, read-only inputs of the region nodes, plus per-step time counters.
struct RegionContext {
  const RunState& state;
  std::array<std::atomic<std::int64_t>, kSteps> step_nanoseconds{};
  std::atomic<int> fallback_flattenings{0};
};

//! Runs one step of a region's chain: skips it when an earlier step failed,
//! turns any exception into the region's failure (one bad region must not
//! cancel the graph), and times it.
template <typename Body>
RegionJobPtr run_step(RegionContext& context, Step step, RegionJobPtr job, Body&& body) {
  if (job->failure) return job;
  if (interrupted()) {
    job->failure = RegionFailure{job->region_id, kStepNames[step], "interrupted"};
    return job;
  }
  const auto start = Clock::now();
  try {
    if (context.state.hooks.before_region_stage) context.state.hooks.before_region_stage(job->region_id, kStepNames[step]);
    body(*job);
  } catch (const RegionError& e) {
    job->failure = e.to_failure();
  } catch (const std::exception& e) {
    job->failure = RegionFailure{job->region_id, kStepNames[step], e.what()};
  }
  context.step_nanoseconds[step].fetch_add(
      std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count(),
      std::memory_order_relaxed);
  return job;
}

//! The five region stages with the run's parameters: the bodies of the
//! graph's region nodes and of the serial baseline, so both run the same code.
class RegionSteps {
public:
  explicit RegionSteps(RegionContext& context) : context_(context), regions_(context.state.regions) {
    fit_params_.iterations = context.state.config.proxies.fit_iterations;
    stitch_params_.shrink = context.state.config.proxies.stitch_shrink;
  }

  RegionJobPtr flatten_step(RegionJobPtr job) const {
    return run_step(context_, kFlatten, job, [&](RegionJob& j) {
      j.flat = flatten(regions_.surface, regions_.regions[j.region_id]);
      if (j.flat.used_fallback) context_.fallback_flattenings.fetch_add(1, std::memory_order_relaxed);
    });
  }
  RegionJobPtr fit_step(RegionJobPtr job) const {
    return run_step(context_, kFit, job, [&](RegionJob& j) {
      j.fit = fit(proxy_of(j.region_id), j.flat, fit_params_).similarity;
    });
  }
  RegionJobPtr cut_step(RegionJobPtr job) const {
    return run_step(context_, kCut, job, [&](RegionJob& j) { j.cut = cut(proxy_of(j.region_id), j.flat, j.fit); });
  }
  RegionJobPtr stitch_step(RegionJobPtr job) const {
    return run_step(context_, kStitch, job, [&](RegionJob& j) {
      j.stitched = stitch(j.cut, j.flat, j.fit, stitch_params_);
      j.cut = ScaleMesh{};  // free early: memory stays flat however many regions there are
    });
  }
  RegionJobPtr deform_step(RegionJobPtr job) const {
    return run_step(context_, kDeform, job, [&](RegionJob& j) {
      j.patch = deform(j.stitched, j.flat, j.fit, proxy_of(j.region_id));
      j.patch.region_id = j.region_id;
      j.patch.proxy_id = static_cast<std::uint8_t>(proxy_of(j.region_id).id);
    });
  }
  //! Hands the finished job to the assembler (its scale, or its failure).
  static void store(MeshAssembler& assembler, RegionJob& job) {
    if (job.failure) {
      assembler.add_failure(*job.failure);
    } else {
      assembler.add(std::move(job.patch));
    }
  }

private:
  const PreparedProxy& proxy_of(int region) const {
    return context_.state.proxies[static_cast<int>(regions_.regions[region].proxy)];
  }

  RegionContext& context_;
  const Regions& regions_;
  FitParams fit_params_;
  StitchParams stitch_params_;
};

RegionPhaseFigures figures_of(const RegionContext& context, double seconds) {
  RegionPhaseFigures figures;
  figures.seconds = seconds;
  for (int s = 0; s < kSteps; ++s) figures.step_seconds.push_back(context.step_nanoseconds[s].load() * 1e-9);
  figures.fallback_flattenings = context.fallback_flattenings.load();
  return figures;
}

}  // namespace

RegionPhaseFigures build_and_run_graph(RunState& state, std::unique_ptr<MeshAssembler>& assembler, GraphStart start) {
  using namespace tbb::flow;
  graph g;
  RegionContext context{state};
  const RegionSteps steps(context);
  const int threads = tbb::this_task_arena::max_concurrency();
  Progress& progress = state.progress;

  // The barrier stages, one node each, run in order on the whole surface.
  auto barrier = [&](const char* name, void (*stage)(RunState&), double progress_at) {
    return continue_node<continue_msg>(g, [&state, &progress, name, stage, progress_at](const continue_msg&) {
      run_barrier_stage(state, name, [&] { stage(state); });
      progress.update(progress_at);
    });
  };
  continue_node<continue_msg> load = barrier("load", load_stage, 0.02);
  continue_node<continue_msg> growth = barrier("growth", growth_stage, 0.05);
  continue_node<continue_msg> sites = barrier("sites", sites_stage, 0.10);
  continue_node<continue_msg> field = barrier("field", field_stage, 0.15);
  continue_node<continue_msg> cvt = barrier("cvt", cvt_stage, 0.30);
  continue_node<continue_msg> regions = barrier("regions", regions_stage, 0.35);

  // The region phase: one message per region.
  int next_region = 0, n_regions = 0;
  input_node<RegionJobPtr> source(g, [&](tbb::flow_control& control) -> RegionJobPtr {
    if (next_region >= n_regions) {
      control.stop();
      return nullptr;
    }
    auto job = std::make_shared<RegionJob>();
    job->region_id = next_region++;
    return job;
  });
  limiter_node<RegionJobPtr> limiter(g, static_cast<std::size_t>(4 * threads));

  // One node per region stage (the bodies are RegionSteps, shared with the serial baseline).
  using RegionNode = function_node<RegionJobPtr, RegionJobPtr>;
  RegionNode flatten_node(g, unlimited, [&](RegionJobPtr job) { return steps.flatten_step(job); });
  RegionNode fit_node(g, unlimited, [&](RegionJobPtr job) { return steps.fit_step(job); });
  RegionNode cut_node(g, unlimited, [&](RegionJobPtr job) { return steps.cut_step(job); });
  RegionNode stitch_node(g, unlimited, [&](RegionJobPtr job) { return steps.stitch_step(job); });
  RegionNode deform_node(g, unlimited, [&](RegionJobPtr job) { return steps.deform_step(job); });
  std::atomic<int> done{0};
  Clock::time_point region_start;
  function_node<RegionJobPtr, continue_msg> assemble_node(g, unlimited, [&](RegionJobPtr job) {
    RegionSteps::store(*assembler, *job);
    const int finished = done.fetch_add(1, std::memory_order_relaxed) + 1;
    progress.update(0.35 + 0.55 * finished / std::max(1, n_regions));
    return continue_msg();
  });

  // After the last barrier: size the region phase and open the source.
  continue_node<continue_msg> start_regions(g, [&](const continue_msg&) {
    if (state.stopped) return;
    throw_if_interrupted("regions");
    n_regions = static_cast<int>(state.regions.regions.size());
    if (start == GraphStart::load) release_barrier_data(state);  // the caller's state otherwise
    region_start = Clock::now();
    assembler = std::make_unique<MeshAssembler>(state.regions);
    source.activate();
  });

  // Every edge of the graph, in one place.
  make_edge(load, growth);
  make_edge(growth, sites);
  make_edge(sites, field);
  make_edge(field, cvt);
  make_edge(cvt, regions);
  make_edge(regions, start_regions);
  make_edge(source, limiter);
  make_edge(limiter, flatten_node);
  make_edge(flatten_node, fit_node);
  make_edge(fit_node, cut_node);
  make_edge(cut_node, stitch_node);
  make_edge(stitch_node, deform_node);
  make_edge(deform_node, assemble_node);
  make_edge(assemble_node, limiter.decrementer());

  if (start == GraphStart::load) {
    load.try_put(continue_msg());
  } else {
    start_regions.try_put(continue_msg());  // the barriers' results are already in `state`
  }
  g.wait_for_all();  // rethrows the first exception of a barrier node
  const double seconds = assembler ? std::chrono::duration<double>(Clock::now() - region_start).count() : 0.0;
  throw_if_interrupted("the region phase");
  return figures_of(context, seconds);
}

RegionPhaseFigures run_region_phase_serial(const RunState& state, MeshAssembler& assembler) {
  RegionContext context{state};
  const RegionSteps steps(context);
  const auto start = Clock::now();
  const int n_regions = static_cast<int>(state.regions.regions.size());
  for (int region = 0; region < n_regions; ++region) {
    auto job = std::make_shared<RegionJob>();
    job->region_id = region;
    job = steps.deform_step(steps.stitch_step(steps.cut_step(steps.fit_step(steps.flatten_step(job)))));
    RegionSteps::store(assembler, *job);
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  throw_if_interrupted("the region phase");
  return figures_of(context, seconds);
}

}  // namespace scales
