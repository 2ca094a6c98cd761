// The commands of a job split across farm nodes (graph/checkpoint.h):
// prepare, grow --shard I/N and merge, each inside run_job's frame and on the
// same stages as `scales run`.

#include "graph/job.h"

#include "engine/core/errors.h"
#include "engine/io/input_files.h"
#include "engine/system/interrupt.h"
#include "graph/checkpoint.h"
#include "graph/flow_graph.h"
#include "graph/report.h"
#include "graph/stage_table.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>

namespace scales {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

//! A job file given on the command line, read whole.
std::string read_job_file(const std::filesystem::path& file) { return read_input_file(file); }

//! The state a checkpoint hands on: what the region phase and the post
//! stages read, as prepare left it; with `barrier_figures`, also the barrier
//! stages' report and timings (merge's report is that of the whole job).
void load_checkpoint_state(RunState& state, Checkpoint& checkpoint, bool barrier_figures) {
  state.input_topology = checkpoint.input_topology;
  state.proxies = std::move(checkpoint.proxies);
  state.regions = std::move(checkpoint.regions);
  if (!barrier_figures) return;
  for (auto& [key, value] : std::get<Json::Object>(checkpoint.report.raw())) state.report.set(key, value);
  for (auto& [key, value] : std::get<Json::Object>(checkpoint.timings.raw())) state.timings.set(key, value);
}

//! The report of a command that failed before its job could start (its
//! checkpoint or a part is refused): status, stage and reason, as run_job
//! writes them, so that the farm sees why. Best effort: a report that cannot
//! be written is logged.
void report_early_failure(const RunOptions& options, const std::vector<NamedInput>& inputs, const char* stage,
                          const Error& error) {
  if (!options.report) return;
  try {
    OutputFiles outputs;
    outputs.add(kReportRole, *options.report);
    outputs.check(inputs);
    Json report = Json::object();
    report.set("program", Json::object().set("name", "scales").set("version", SCALES_VERSION));
    report.set("status", "failed");
    report.set("error", Json::object().set("stage", stage).set("reason", error.what()).set("exit_code", error.exit_code()));
    outputs.stage(kReportRole, stage_bytes(outputs.target(kReportRole), report.dump()));
    outputs.commit(kReportRole);
  } catch (const std::exception& e) {
    spdlog::warn("the report of the failed run was not written: {}", e.what());
  }
}

//! The checkpoint of a grow or merge. \throw as parse_checkpoint, after the
//! failure report.
Checkpoint load_checkpoint(const std::filesystem::path& file, const RunOptions& options,
                           const std::vector<NamedInput>& inputs) {
  try {
    return parse_checkpoint(read_job_file(file), file.string());
  } catch (const Error& e) {
    report_early_failure(options, inputs, "checkpoint", e);
    throw;
  }
}

//! The report's `config` of a grow or merge: as run's, the input files'
//! bytes taken from the checkpoint (they need not be on this node).
Json checkpoint_config_section(const Config& config, const Checkpoint& checkpoint) {
  HeldInputs held;
  for (const InputBytes& in : checkpoint.inputs) held[in.path] = in.bytes;
  return config_section(config, &held);
}

//! The roles of the job files among a command's outputs.
constexpr const char* kCheckpointRole = "the checkpoint (-o)";
constexpr const char* kPartRole = "the part (-o)";

//! Checks the parts of a merge against the checkpoint and each other: one
//! part for each of the N shards, all of this checkpoint, each with the
//! regions of its shard and a scale or failure for every one of them.
//! \throw InvalidInput naming the part (or the missing shard).
std::vector<ShardPart> read_parts(const std::vector<std::filesystem::path>& files, const Checkpoint& checkpoint,
                                  const std::string& checkpoint_name) {
  if (files.empty()) throw UsageError("merge: no parts given");
  std::vector<ShardPart> parts;
  std::map<int, std::string> seen;  // shard index -> the file that holds it
  std::vector<std::vector<int>> plan;  // the shards of the parts' count, once
  for (const auto& file : files) {
    throw_if_interrupted("merge");
    const std::string name = file.string();
    ShardPart part = parse_part(read_job_file(file), name);
    if (part.checkpoint_hash != checkpoint.content_hash)
      throw InvalidInput(name + ": a part of another checkpoint (not " + checkpoint_name + "); grow it again from this one");
    if (!parts.empty() && part.count != parts.front().count)
      throw InvalidInput(name + ": shard " + std::to_string(part.index) + " of " + std::to_string(part.count) + ", but " +
                         files.front().string() + " is of " + std::to_string(parts.front().count));
    if (const auto it = seen.find(part.index); it != seen.end())
      throw InvalidInput(name + ": shard " + std::to_string(part.index) + "/" + std::to_string(part.count) +
                         " is given twice (also " + it->second + ")");
    if (part.count < 1 || part.index < 0 || part.index >= part.count)
      throw InvalidInput(name + ": damaged (shard " + std::to_string(part.index) + " of " + std::to_string(part.count) + ")");
    if (plan.empty()) plan = shard_plan(checkpoint.regions, part.count);
    if (part.region_ids != plan[part.index])
      throw InvalidInput(name + ": damaged (its regions are not those of shard " + std::to_string(part.index) + "/" +
                         std::to_string(part.count) + ")");
    // A scale or a failure for each of its regions, once; each scale welded
    // to vertices of the surface and placing a proxy of the job.
    const auto n_vertices = static_cast<int>(checkpoint.regions.surface.n_vertices());
    std::vector<int> done;
    for (const ScalePatch& p : part.scales) {
      // Welded by id to exactly its region's boundary (the assembler and the
      // resolution's replace() rely on it), placing its region's proxy.
      std::vector<int> welded;
      for (const int g : p.global_id)
        if (g >= 0) welded.push_back(g);
      std::sort(welded.begin(), welded.end());
      bool fits = p.region_id >= 0 && p.region_id < static_cast<int>(checkpoint.regions.size()) &&
                  std::all_of(p.global_id.begin(), p.global_id.end(), [&](int g) { return g >= -1 && g < n_vertices; });
      if (fits) {
        const Region& region = checkpoint.regions[p.region_id];
        std::vector<int> boundary = region.boundary;
        std::sort(boundary.begin(), boundary.end());
        fits = welded == boundary && p.proxy_id == checkpoint.proxies[region.proxy].id;
      }
      if (!fits)
        throw InvalidInput(name + ": damaged (the scale of region " + std::to_string(p.region_id) +
                           " does not fit the checkpoint's surface)");
      done.push_back(p.region_id);
    }
    for (const RegionFailure& f : part.failures) done.push_back(f.region_id);
    std::sort(done.begin(), done.end());
    if (done != part.region_ids)
      throw InvalidInput(name + ": damaged (its scales and failures do not cover its regions once each)");
    seen[part.index] = name;
    parts.push_back(std::move(part));
  }
  const int count = parts.front().count;
  for (int i = 0; i < count; ++i)
    if (!seen.count(i))
      throw InvalidInput("merge: shard " + std::to_string(i) + "/" + std::to_string(count) + " of " + checkpoint_name +
                         " is missing (" + std::to_string(parts.size()) + " of " + std::to_string(count) + " parts given)");
  return parts;
}

}  // namespace

void prepare_job(const Config& config_in, const std::vector<std::string>& overrides, const RunOptions& options,
                 const std::filesystem::path& checkpoint) {
  if (config_in.file.empty()) throw UsageError("prepare: the config must come from a file");
  const Config config = with_options(config_in, options);
  if (config.threads < 0) throw UsageError("--threads: must be >= 0 (0 = all cores)");
  OutputFiles outputs(config.file.empty() ? "" : config.file.string() + ": ");
  outputs.add(kCheckpointRole, checkpoint);
  if (options.report) outputs.add(kReportRole, *options.report);
  const std::vector<NamedInput> inputs = run_inputs(config);
  outputs.check(inputs);
  // What the job is, read before the stages use it: the hash then names the
  // bytes they read (an input rewritten during a long prepare aside).
  Checkpoint c;
  c.program_version = SCALES_VERSION;
  c.config_name = config.file.string();
  // Absolute: grow and merge may run in another folder, and the config's
  // relative paths (output.path) stay relative to the config file.
  c.config_base = std::filesystem::absolute(config.file).parent_path().lexically_normal().string();
  c.config_text = read_job_file(config.file);
  c.overrides = overrides;
  for (const NamedInput& in : inputs)
    if (in.path != config.file) c.inputs.push_back({in.role, in.path.string(), read_job_file(in.path)});
  c.content_hash = job_hash(c.program_version, c.config_text, c.overrides, c.inputs);
  run_job(config, options, {}, std::move(outputs), "prepare", [&](RunState& state, Json&) {
    state.progress.set_span(0, kBarrierStages.back().progress_at);  // its own share, 0 to 100 %
    state.barriers_only = true;
    std::unique_ptr<MeshAssembler> none;
    build_and_run_graph(state, none);
    state.enter_stage("checkpoint");
    const auto start = Clock::now();
    c.input_topology = state.input_topology;
    c.proxies = state.proxies;
    c.regions = std::move(state.regions);
    c.report = state.report;
    c.timings = state.timings;
    const std::string bytes = checkpoint_bytes(c);
    state.outputs.stage(kCheckpointRole, stage_bytes(state.outputs.target(kCheckpointRole), bytes));
    state.timings.set("checkpoint", seconds_since(start));
    state.report.set("checkpoint", Json::object()
                                       .set("path", state.outputs.target(kCheckpointRole).string())
                                       .set("bytes", bytes.size())
                                       .set("regions", c.regions.size())
                                       .set("hash", hash_hex(c.content_hash)));
    spdlog::info("checkpoint: {} regions, {:.1f} MB", c.regions.size(), bytes.size() / 1e6);
  });
}

void grow_shard(const std::filesystem::path& checkpoint_file, int index, int count, const std::filesystem::path& part,
                const RunOptions& options, const PipelineHooks& hooks) {
  install_interrupt_handlers();
  Checkpoint checkpoint = load_checkpoint(checkpoint_file, options, {{checkpoint_file, "the checkpoint"}});
  RunOptions threads_only;
  threads_only.threads = options.threads;
  const Config config = with_options(checkpoint_config(checkpoint), threads_only);
  std::vector<int> ids = shard_regions(checkpoint.regions, index, count);
  OutputFiles outputs(checkpoint_file.string() + ": ");
  outputs.add(kPartRole, part);
  if (options.report) outputs.add(kReportRole, *options.report);
  outputs.check({{checkpoint_file, "the checkpoint"}});
  const std::string what = "grow shard " + std::to_string(index) + "/" + std::to_string(count) + " of";
  const JobBody grow = [&](RunState& state, Json&) {
    state.progress.set_span(kBarrierStages.back().progress_at, kRegionPhaseDone);
    load_checkpoint_state(state, checkpoint, false);
    state.shard = std::move(ids);
    std::unique_ptr<MeshAssembler> assembler;
    const RegionPhaseFigures figures = build_and_run_graph(state, assembler, GraphStart::regions);
    state.enter_stage("part");
    ShardPart out;
    out.checkpoint_hash = checkpoint.content_hash;
    out.index = index;
    out.count = count;
    out.region_ids = state.shard;
    for (const int r : state.shard)
      if (const ScalePatch* p = assembler->patch(r)) out.scales.push_back(*p);
    for (RegionFailure& f : assembler->failures()) out.failures.push_back(std::move(f));
    out.figures.step_seconds = figures.step_seconds.seconds;
    out.figures.fallback_flattenings = figures.fallback_flattenings;
    out.figures.seconds = figures.seconds;
    assembler.reset();
    state.outputs.stage(kPartRole, stage_bytes(state.outputs.target(kPartRole), part_bytes(out)));
    Json steps = Json::object();
    for (int k = 0; k < kRegionSteps; ++k) steps.set(kRegionStepNames[k], figures.step_seconds.seconds[k]);
    state.report.set("shard", Json::object()
                                  .set("index", index)
                                  .set("count", count)
                                  .set("checkpoint_hash", hash_hex(checkpoint.content_hash))
                                  .set("regions", out.region_ids.size())
                                  .set("scales", out.scales.size())
                                  .set("failed", out.failures.size())
                                  .set("fallback_flattenings", figures.fallback_flattenings)
                                  .set("region_phase_seconds", figures.seconds)
                                  .set("step_seconds", std::move(steps)));
    spdlog::info("shard {}/{}: {} regions, {} scales, {} failed, region phase {:.3f} s", index, count,
                 out.region_ids.size(), out.scales.size(), out.failures.size(), figures.seconds);
  };
  const Json section = checkpoint_config_section(config, checkpoint);
  run_job(config, options, hooks, std::move(outputs), what.c_str(), grow, &section);
}

void merge_shards(const std::filesystem::path& checkpoint_file, const std::vector<std::filesystem::path>& part_files,
                  const RunOptions& options) {
  install_interrupt_handlers();
  check_run_options(options);
  std::vector<NamedInput> job_files{{checkpoint_file, "the checkpoint"}};
  for (const auto& file : part_files) job_files.push_back({file, "a part"});
  Checkpoint checkpoint = load_checkpoint(checkpoint_file, options, job_files);
  const Config config = with_options(checkpoint_config(checkpoint), options);
  OutputFiles outputs = plan_outputs(config, options, job_files);
  const JobBody merge = [&](RunState& state, Json& report) {
    state.progress.set_span(kRegionPhaseDone, 1.0);
    state.enter_stage("parts");
    std::vector<ShardPart> parts = read_parts(part_files, checkpoint, checkpoint_file.string());
    load_checkpoint_state(state, checkpoint, true);
    state.enter_stage("merge");
    auto assembler = std::make_unique<MeshAssembler>(state.regions, config.seed);
    RegionPhaseFigures figures;
    // Per shard, what its node did: for the farm's accounting of a job.
    Json shards = Json::array();
    for (ShardPart& part : parts) {
      shards.push(Json::object()
                      .set("shard", part.index)
                      .set("regions", part.region_ids.size())
                      .set("scales", part.scales.size())
                      .set("failed", part.failures.size())
                      .set("region_phase_seconds", part.figures.seconds));
      for (int k = 0; k < kRegionSteps; ++k) figures.step_seconds.seconds[k] += part.figures.step_seconds[k];
      figures.fallback_flattenings += part.figures.fallback_flattenings;
      figures.seconds += part.figures.seconds;
      for (ScalePatch& p : part.scales) assembler->add(std::move(p));
      for (RegionFailure& f : part.failures) assembler->add_failure(std::move(f));
      part = ShardPart();
    }
    state.report.set("shards", Json::object()
                                   .set("count", static_cast<int>(parts.size()))
                                   .set("checkpoint", checkpoint_file.string())
                                   .set("checkpoint_hash", hash_hex(checkpoint.content_hash))
                                   .set("parts", std::move(shards)));
    state.progress.update(kRegionPhaseDone);
    run_post_stages(state, *assembler, figures, report);
  };
  const Json section = checkpoint_config_section(config, checkpoint);
  run_job(config, options, {}, std::move(outputs), "merge", merge, &section);
}

}  // namespace scales
