#include "graph/flow_graph.h"

#include "engine/core/errors.h"
#include "engine/core/region_error.h"
#include "engine/system/interrupt.h"
#include "graph/region_chain.h"

#include <spdlog/spdlog.h>
#include <tbb/flow_graph.h>
#include <tbb/task_arena.h>

#include <array>
#include <atomic>
#include <chrono>
#include <memory>
#include <vector>

namespace scales {
namespace {

using tbb::flow::continue_msg;
using Clock = std::chrono::steady_clock;

//! Jobs travel by pointer: the graph copies messages between nodes.
using RegionJobPtr = std::shared_ptr<RegionJob>;

//! Shared, read-only inputs of the region nodes, plus per-step time counters.
struct RegionContext {
  const RunState& state;
  const SynthesisParams params;
  std::array<std::atomic<std::int64_t>, kRegionSteps> step_nanoseconds{};
  std::atomic<int> fallback_flattenings{0};
};

//! Runs one step of a region's chain (run_region_step): skips it when an
//! earlier step failed, turns any exception into the region's failure (one
//! bad region must not cancel the graph), and times it. The body of the
//! graph's region nodes and of the serial baseline, so both run the same code.
RegionJobPtr run_step(RegionContext& context, RegionStep step, RegionJobPtr job) {
  if (job->failure) return job;
  const char* name = step_name(step);
  if (interrupted()) {
    job->failure = RegionFailure{job->region_id, name, "interrupted"};
    return job;
  }
  const Regions& regions = context.state.regions;
  const Region& region = regions[job->region_id];
  const RegionInputs in{regions.surface, region, context.state.proxies[region.proxy],
                        context.params};
  const auto start = Clock::now();
  try {
    if (context.state.hooks.before_region_stage) context.state.hooks.before_region_stage(job->region_id, name);
    run_region_step(step, in, *job);
    if (step == RegionStep::flatten && job->flat.used_fallback)
      context.fallback_flattenings.fetch_add(1, std::memory_order_relaxed);
  } catch (const RegionError& e) {
    job->failure = e.to_failure();
  } catch (const std::exception& e) {
    job->failure = RegionFailure{job->region_id, name, e.what()};
  }
  context.step_nanoseconds[static_cast<int>(step)].fetch_add(
      std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count(),
      std::memory_order_relaxed);
  return job;
}

//! Hands the finished job to the assembler (its scale, or its failure).
void store(MeshAssembler& assembler, RegionJob& job) {
  if (job.failure) {
    assembler.add_failure(*job.failure);
  } else {
    assembler.add(std::move(job.patch));
  }
}

RegionPhaseFigures figures_of(const RegionContext& context, double seconds) {
  RegionPhaseFigures figures;
  figures.seconds = seconds;
  for (int s = 0; s < kRegionSteps; ++s) figures.step_seconds.seconds[s] = context.step_nanoseconds[s].load() * 1e-9;
  figures.fallback_flattenings = context.fallback_flattenings.load();
  return figures;
}

}  // namespace

RegionPhaseFigures build_and_run_graph(RunState& state, std::unique_ptr<MeshAssembler>& assembler, GraphStart start) {
  using namespace tbb::flow;
  graph g;
  RegionContext context{state, synthesis_params(state.config)};
  const int threads = tbb::this_task_arena::max_concurrency();
  Progress& progress = state.progress;

  // The barrier stages (kBarrierStages), one node each, run in order on the whole surface.
  std::vector<std::unique_ptr<continue_node<continue_msg>>> barriers;
  for (const BarrierStage& stage : kBarrierStages) {
    barriers.push_back(std::make_unique<continue_node<continue_msg>>(g, [&state, &progress, &stage](const continue_msg&) {
      run_barrier_stage(state, stage.name, [&] { stage.run(state); });
      progress.update(stage.progress_at);
    }));
  }
  const double region_progress = kBarrierStages.back().progress_at;

  // The region phase: one message per region.
  int next_region = 0, n_regions = 0;
  input_node<RegionJobPtr> source(g, [&](tbb::flow_control& control) -> RegionJobPtr {
    if (next_region >= n_regions) {
      control.stop();
      return nullptr;
    }
    auto job = std::make_shared<RegionJob>();
    job->region_id = state.shard.empty() ? next_region : state.shard[next_region];
    ++next_region;
    return job;
  });
  limiter_node<RegionJobPtr> limiter(g, static_cast<std::size_t>(4 * threads));

  // One node per region step (the body is run_step, shared with the serial baseline).
  using RegionNode = function_node<RegionJobPtr, RegionJobPtr>;
  auto step_node = [&](RegionStep step) {
    return RegionNode(g, unlimited, [&context, step](RegionJobPtr job) { return run_step(context, step, job); });
  };
  RegionNode flatten_node = step_node(RegionStep::flatten);
  RegionNode fit_node = step_node(RegionStep::fit);
  RegionNode cut_node = step_node(RegionStep::cut);
  RegionNode stitch_node = step_node(RegionStep::stitch);
  RegionNode deform_node = step_node(RegionStep::deform);
  std::atomic<int> done{0};
  Clock::time_point region_start;
  function_node<RegionJobPtr, continue_msg> assemble_node(g, unlimited, [&](RegionJobPtr job) {
    store(*assembler, *job);
    const int finished = done.fetch_add(1, std::memory_order_relaxed) + 1;
    progress.update(region_progress + (kRegionPhaseDone - region_progress) * finished / std::max(1, n_regions));
    return continue_msg();
  });

  // After the last barrier: size the region phase and open the source.
  continue_node<continue_msg> start_regions(g, [&](const continue_msg&) {
    if (state.stopped || state.barriers_only) return;
    throw_if_interrupted("regions");
    state.enter_stage("region phase");
    n_regions = static_cast<int>(state.shard.empty() ? state.regions.size() : state.shard.size());
    if (start == GraphStart::load) release_barrier_data(state);  // the caller's state otherwise
    region_start = Clock::now();
    assembler = std::make_unique<MeshAssembler>(state.regions, state.config.seed);
    source.activate();
  });

  // Every edge of the graph, in one place.
  for (std::size_t i = 1; i < barriers.size(); ++i) make_edge(*barriers[i - 1], *barriers[i]);
  make_edge(*barriers.back(), start_regions);
  make_edge(source, limiter);
  make_edge(limiter, flatten_node);
  make_edge(flatten_node, fit_node);
  make_edge(fit_node, cut_node);
  make_edge(cut_node, stitch_node);
  make_edge(stitch_node, deform_node);
  make_edge(deform_node, assemble_node);
  make_edge(assemble_node, limiter.decrementer());

  if (start == GraphStart::load) {
    barriers.front()->try_put(continue_msg());
  } else {
    start_regions.try_put(continue_msg());  // the barriers' results are already in `state`
  }
  g.wait_for_all();  // rethrows the first exception of a barrier node
  const double seconds = assembler ? std::chrono::duration<double>(Clock::now() - region_start).count() : 0.0;
  throw_if_interrupted("the region phase");
  return figures_of(context, seconds);
}

RegionPhaseFigures run_region_phase_serial(const RunState& state, MeshAssembler& assembler) {
  RegionContext context{state, synthesis_params(state.config)};
  const auto start = Clock::now();
  const int n_regions = static_cast<int>(state.regions.size());
  for (int region = 0; region < n_regions; ++region) {
    auto job = std::make_shared<RegionJob>();
    job->region_id = region;
    for (RegionStep step : kRegionStepOrder) job = run_step(context, step, job);
    store(assembler, *job);
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  throw_if_interrupted("the region phase");
  return figures_of(context, seconds);
}

}  // namespace scales
