// A job split across nodes (graph/checkpoint.h): `scales prepare`, `grow
// --shard I/N` and `merge` give the bytes of `scales run` for any N and any
// thread counts, with nothing of the inputs but the checkpoint; the shards
// partition the regions into compact pieces; an altered, damaged or foreign
// checkpoint or part is refused with its exit code and its file's name.

#include "engine/config/config.h"
#include "engine/core/errors.h"
#include "graph/checkpoint.h"
#include "graph/pipeline.h"
#include "graph/run_state.h"
#include "helpers.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <numeric>
#include <set>
#include <string>

namespace scales {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

//! The scales binary with `args`, in `cwd` when given, quietly unless
//! `progress` (then stderr, not a terminal, has ALF_PROGRESS lines).
test::CliResult sharded_cli(const std::string& args, bool progress = false, const fs::path& cwd = {}) {
  return test::scales_cli(args + (progress ? "" : " --no-progress"), "", cwd);
}

std::string q(const fs::path& p) { return test::quoted(p); }

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

//! prepare + grow of every shard (shard i with threads[i % size]) into `dir`;
//! returns the parts in shard order.
std::vector<fs::path> prepare_and_grow(const fs::path& config, const std::string& sets, const TempDir& dir, int count,
                                       const std::vector<int>& threads = {2}) {
  const auto prepared = sharded_cli("prepare " + q(config) + sets + " -o " + q(dir / "job.ckpt"));
  EXPECT_EQ(prepared.code, 0) << prepared.output;
  std::vector<fs::path> parts;
  for (int i = 0; i < count; ++i) {
    parts.push_back(dir / ("part_" + std::to_string(i) + ".bin"));
    const auto grown = sharded_cli("grow " + q(dir / "job.ckpt") + " --shard " + std::to_string(i) + "/" +
                                  std::to_string(count) + " -o " + q(parts.back()) + " --threads " +
                                  std::to_string(threads[i % threads.size()]));
    EXPECT_EQ(grown.code, 0) << grown.output;
  }
  return parts;
}

std::string merge_args(const TempDir& dir, const std::vector<fs::path>& parts) {
  std::string args = "merge ";
  args += q(dir / "job.ckpt");
  for (const auto& p : parts) {
    args += ' ';
    args += q(p);
  }
  return args;
}

//! The regions and proxies of a config after the barrier stages.
struct Squamation {
  Regions regions;
  std::vector<PreparedProxy> proxies;
};
Squamation squamation_of(const std::string& config_rel) {
  static const RunOptions options;
  static const PipelineHooks hooks;
  const Config config = load_config(test::source_path(config_rel));
  RunState state(config, options, hooks);
  run_squamation(state);
  return {std::move(state.regions), std::move(state.proxies)};
}
Regions regions_of(const std::string& config_rel) { return squamation_of(config_rel).regions; }

TEST(Sharding, ShardsPartitionTheRegionsIntoCompactRuns) {
  const Regions regions = regions_of("configs/example_sphere.yaml");
  const int n = static_cast<int>(regions.size());
  ASSERT_GT(n, 100);
  // Neighbouring regions: those whose boundaries share a vertex.
  std::map<int, std::vector<int>> at_vertex;
  for (const Region& region : regions)
    for (const int v : region.boundary) at_vertex[v].push_back(region.id);
  std::set<std::pair<int, int>> neighbours;
  for (const auto& [v, ids] : at_vertex)
    for (const int a : ids)
      for (const int b : ids)
        if (a < b) neighbours.insert({a, b});
  std::vector<int> all(n);
  std::iota(all.begin(), all.end(), 0);
  for (const int count : {1, 2, 3, 8, n, n + 5}) {
    std::vector<int> seen, shard_of(n, -1);
    std::size_t smallest = n, largest = 0;
    for (int i = 0; i < count; ++i) {
      const std::vector<int> ids = shard_regions(regions, i, count);
      EXPECT_TRUE(std::is_sorted(ids.begin(), ids.end()));
      EXPECT_EQ(ids, shard_regions(regions, i, count)) << "deterministic";
      smallest = std::min(smallest, ids.size());
      largest = std::max(largest, ids.size());
      seen.insert(seen.end(), ids.begin(), ids.end());
      for (const int r : ids) shard_of[r] = i;
    }
    std::sort(seen.begin(), seen.end());
    EXPECT_EQ(seen, all) << count << " shards do not partition the regions";
    EXPECT_LE(largest - smallest, 1u) << count << " shards";
    // Compact: of the neighbouring pairs, few lie in two shards (a random
    // split into 8 would cut 7 in 8 of them).
    if (count == 8) {
      const auto cut = std::count_if(neighbours.begin(), neighbours.end(),
                                     [&](const auto& pair) { return shard_of[pair.first] != shard_of[pair.second]; });
      EXPECT_LT(static_cast<double>(cut), 0.35 * neighbours.size()) << cut << " of " << neighbours.size();
    }
  }
  EXPECT_THROW(shard_regions(regions, -1, 3), UsageError);
  EXPECT_THROW(shard_regions(regions, 3, 3), UsageError);
}

TEST(Sharding, ACheckpointRoundTripsItsState) {
  Checkpoint c;
  c.program_version = SCALES_VERSION;
  c.config_name = "job.yaml";
  c.config_base = ".";
  c.config_text = "mesh: builtin:sphere\n";
  c.overrides = {"scales.gamma=0.3"};
  std::string binary = "v 0 0 0\n";
  binary.push_back('\0');
  binary += "binary";
  c.inputs = {{"a proxy", "p.obj", binary}};
  c.content_hash = job_hash(c.program_version, c.config_text, c.overrides, c.inputs);
  Squamation sq = squamation_of("configs/example_sphere.yaml");
  c.regions = std::move(sq.regions);
  c.proxies = std::move(sq.proxies);
  c.report.set("growth", Json::object().set("edge_splits", 12).set("ok", true).set("list", Json::array().push(1.5)));
  const std::string bytes = checkpoint_bytes(c);
  EXPECT_EQ(bytes, checkpoint_bytes(c)) << "the same state gives the same bytes";
  const Checkpoint back = parse_checkpoint(bytes, "job.ckpt");
  EXPECT_EQ(checkpoint_bytes(back), bytes);
  EXPECT_EQ(back.inputs[0].bytes, c.inputs[0].bytes);
  EXPECT_EQ(back.report.dump(), c.report.dump());
  ASSERT_EQ(back.regions.surface.n_faces(), c.regions.surface.n_faces());
  for (const auto f : c.regions.surface.faces()) {
    std::vector<int> a, b;
    for (const auto v : c.regions.surface.fv_range(f)) a.push_back(v.idx());
    for (const auto v : back.regions.surface.fv_range(FaceHandle(f.idx()))) b.push_back(v.idx());
    ASSERT_EQ(a, b) << "face " << f.idx();
  }
}

TEST(Sharding, AnAlteredDamagedOrForeignCheckpointIsRefused) {
  Checkpoint c;
  c.program_version = SCALES_VERSION;
  c.config_text = "mesh: builtin:sphere\n";
  c.content_hash = job_hash(c.program_version, c.config_text, c.overrides, c.inputs);
  const std::string good = checkpoint_bytes(c);
  EXPECT_NO_THROW(parse_checkpoint(good, "job.ckpt"));

  // Its config changed after prepare (the hash no longer matches): 78.
  Checkpoint altered = c;
  altered.config_text = "mesh: builtin:torus\n";
  try {
    parse_checkpoint(checkpoint_bytes(altered), "job.ckpt");
    FAIL() << "an altered checkpoint was read";
  } catch (const ConfigError& e) {
    EXPECT_TRUE(contains(e.what(), "job.ckpt")) << e.what();
    EXPECT_TRUE(contains(e.what(), "does not match")) << e.what();
  }
  // Prepared by another version of scales: 78, saying which.
  Checkpoint other = c;
  other.program_version = "0.0.1-other";
  other.content_hash = job_hash(other.program_version, other.config_text, other.overrides, other.inputs);
  try {
    parse_checkpoint(checkpoint_bytes(other), "job.ckpt");
    FAIL() << "another version's checkpoint was read";
  } catch (const ConfigError& e) {
    EXPECT_TRUE(contains(e.what(), "0.0.1-other")) << e.what();
  }
  // Damaged, truncated, or not a checkpoint at all: 65, never a crash.
  std::string flipped = good;
  flipped[flipped.size() / 2] ^= 0x40;
  EXPECT_THROW(parse_checkpoint(flipped, "job.ckpt"), InvalidInput);
  for (const std::size_t keep : {std::size_t(0), std::size_t(5), std::size_t(20), good.size() - 1})
    EXPECT_THROW(parse_checkpoint(good.substr(0, keep), "job.ckpt"), InvalidInput) << keep << " bytes";
  EXPECT_THROW(parse_part(good, "job.ckpt"), InvalidInput) << "a checkpoint is not a part";
}

TEST(ShardedRuns, MergedShardsAreByteIdenticalToRunForAnyShardCount) {
  // The forehead: an input mesh file, a painted growth region, Loop subdivision.
  TempDir dir;
  const fs::path config = test::source_path("configs/forehead.yaml");
  const auto run = sharded_cli("run " + q(config) + " -o " + q(dir / "run.ply") + " --report " + q(dir / "run.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  const std::string expected = test::read_bytes(dir / "run.ply");
  ASSERT_FALSE(expected.empty());
  for (const int count : {1, 3}) {
    const std::vector<fs::path> parts = prepare_and_grow(config, "", dir, count, {1, 2});
    const auto merged = sharded_cli(merge_args(dir, parts) + " -o " + q(dir / "run.ply") + " --report " +
                                   q(dir / "merged.json"));
    ASSERT_EQ(merged.code, 0) << merged.output;
    EXPECT_TRUE(test::read_bytes(dir / "run.ply") == expected) << count << " shards differ from run";
    const std::string report = test::read_bytes(dir / "merged.json");
    EXPECT_TRUE(contains(report, "\"status\": \"ok\""));
    // The report's config (file, hash, effective config) is the run's with
    // the same -o.
    auto config_of = [](const std::string& r) { return r.substr(r.find("\"config\":"), r.find("\"seed\":") - r.find("\"config\":")); };
    EXPECT_EQ(config_of(report), config_of(test::read_bytes(dir / "run.json")));
    // One entry per shard in the report's `shards`.
    int entries = 0;
    for (auto at = report.find("\"shard\": "); at != std::string::npos; at = report.find("\"shard\": ", at + 1)) ++entries;
    EXPECT_EQ(entries, count) << report;
  }
}

TEST(ShardedRuns, ImbricateScalesResolvedAcrossShardBorders) {
  // The snake: overlapping shingles, lifted and lowered by the resolution,
  // which merge runs on every shard's scales together.
  TempDir dir;
  const fs::path config = test::source_path("configs/snake.yaml");
  const std::string sets = " --set scales.gamma=0.25";
  const auto run = sharded_cli("run " + q(config) + sets + " -o " + q(dir / "run.ply") + " --report " +
                              q(dir / "run.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  ASSERT_TRUE(contains(test::read_bytes(dir / "run.json"), "\"lifted\"")) << "the case must resolve overlaps";
  const std::vector<fs::path> parts = prepare_and_grow(config, sets, dir, 4, {2, 1});
  // Any order of the parts on the command line.
  const auto merged = sharded_cli(merge_args(dir, {parts[2], parts[0], parts[3], parts[1]}) + " -o " +
                                 q(dir / "merged.ply"));
  ASSERT_EQ(merged.code, 0) << merged.output;
  EXPECT_TRUE(test::read_bytes(dir / "merged.ply") == test::read_bytes(dir / "run.ply"));

  // A shard grown again alone (say its node failed) merges to the same bytes.
  ASSERT_EQ(sharded_cli("grow " + q(dir / "job.ckpt") + " --shard 2/4 -o " + q(parts[2]) + " --threads 1").code, 0);
  ASSERT_EQ(sharded_cli(merge_args(dir, parts) + " -o " + q(dir / "again.ply")).code, 0);
  EXPECT_TRUE(test::read_bytes(dir / "again.ply") == test::read_bytes(dir / "run.ply"));
}

TEST(ShardedRuns, GrowAndMergeNeedOnlyTheCheckpoint) {
  // The config and its mesh in a folder of their own, gone after prepare;
  // prepare run there with relative paths, grow and merge elsewhere.
  TempDir dir, inputs;
  fs::copy_file(test::source_path("configs/meshes/spot_forehead.ply"), inputs / "head.ply");
  const std::string body = "mesh: head.ply\n"
                           "growth_region: {kind: vertex_color, color: [0, 0, 255]}\n"
                           "lateral_line:\n"
                           "  polyline: [[0, 0.44, -0.60], [0, 0.60, -0.55], [0, 0.76, -0.45]]\n"
                           "scales: {gamma: 0.08}\n"
                           "output: {path: result.ply}\n";
  const fs::path config = inputs.write("job.yaml", body);
  const auto run = sharded_cli("run " + q(config) + " -o " + q(dir / "run.ply"));
  ASSERT_EQ(run.code, 0) << run.output;
  const auto prepared = sharded_cli("prepare job.yaml -o " + q(dir / "job.ckpt"), false, inputs.path());
  ASSERT_EQ(prepared.code, 0) << prepared.output;
  fs::remove(inputs / "head.ply");
  fs::remove(config);
  std::vector<fs::path> parts;
  for (int i = 0; i < 2; ++i) {
    parts.push_back(dir / ("p" + std::to_string(i)));
    const auto grown = sharded_cli("grow " + q(dir / "job.ckpt") + " --shard " + std::to_string(i) + "/2 -o " + q(parts.back()));
    ASSERT_EQ(grown.code, 0) << grown.output;
  }
  // To the config's output.path, relative to the config file as in a run.
  const auto merged = sharded_cli(merge_args(dir, parts), false, dir.path());
  ASSERT_EQ(merged.code, 0) << merged.output;
  EXPECT_TRUE(test::read_bytes(inputs / "result.ply") == test::read_bytes(dir / "run.ply"));
}

TEST(ShardedRuns, MissingDuplicateForeignAndDamagedPartsAreRefused) {
  TempDir dir, other;
  const fs::path config = test::source_path("configs/example_sphere.yaml");
  const std::vector<fs::path> parts = prepare_and_grow(config, "", dir, 3);
  const std::vector<fs::path> foreign = prepare_and_grow(config, " --set seed=7", other, 3);
  const fs::path out = dir / "out.ply";
  auto merge = [&](const std::vector<fs::path>& given) { return sharded_cli(merge_args(dir, given) + " -o " + q(out)); };

  const auto missing = merge({parts[0], parts[2]});
  EXPECT_EQ(missing.code, 65);
  EXPECT_TRUE(contains(missing.output, "shard 1/3")) << missing.output;
  EXPECT_TRUE(contains(missing.output, "missing")) << missing.output;

  const auto twice = merge({parts[0], parts[1], parts[1], parts[2]});
  EXPECT_EQ(twice.code, 65);
  EXPECT_TRUE(contains(twice.output, "given twice")) << twice.output;

  // Refused with its report, as a failed run's: status, stage, reason, code.
  const auto alien = sharded_cli(merge_args(dir, {parts[0], foreign[1], parts[2]}) + " -o " + q(out) + " --report " +
                                q(dir / "alien.json"));
  EXPECT_EQ(alien.code, 65);
  const std::string alien_report = test::read_bytes(dir / "alien.json");
  EXPECT_TRUE(contains(alien_report, "\"status\": \"failed\"")) << alien_report;
  EXPECT_TRUE(contains(alien_report, "\"exit_code\": 65")) << alien_report;
  EXPECT_TRUE(contains(alien.output, foreign[1].string())) << alien.output;
  EXPECT_TRUE(contains(alien.output, "another checkpoint")) << alien.output;

  std::string bytes = test::read_bytes(parts[1]);
  const fs::path cut = dir.write("cut.bin", bytes.substr(0, bytes.size() / 2));
  const auto damaged = merge({parts[0], cut, parts[2]});
  EXPECT_EQ(damaged.code, 65);
  EXPECT_TRUE(contains(damaged.output, cut.string())) << damaged.output;
  EXPECT_FALSE(fs::exists(out)) << "a refused merge wrote its output";

  // A part of this checkpoint, its checksum right, but naming a shard that
  // no N has (a writer's bug or a crafted file): damaged, not a usage error.
  ShardPart crafted;
  crafted.checkpoint_hash = parse_checkpoint(test::read_bytes(dir / "job.ckpt"), "job.ckpt").content_hash;
  crafted.index = 5;
  crafted.count = 3;
  const fs::path odd = dir.write("odd.bin", part_bytes(crafted));
  const auto out_of_range = merge({odd, parts[1], parts[2]});
  EXPECT_EQ(out_of_range.code, 65) << out_of_range.output;
  EXPECT_TRUE(contains(out_of_range.output, odd.string())) << out_of_range.output;

  // A part of another shard count, and a shard out of range.
  ASSERT_EQ(sharded_cli("grow " + q(dir / "job.ckpt") + " --shard 0/2 -o " + q(dir / "half.bin")).code, 0);
  const auto mixed = merge({dir / "half.bin", parts[1], parts[2]});
  EXPECT_EQ(mixed.code, 65);
  EXPECT_TRUE(contains(mixed.output, "of 2")) << mixed.output;
  for (const char* shard : {"3/3", "4/3", "3", "a/b", "0/0", "1/-2"}) {
    const auto bad = sharded_cli("grow " + q(dir / "job.ckpt") + " --shard " + shard + " -o " + q(dir / "x.bin"));
    EXPECT_EQ(bad.code, 64) << shard << ": " << bad.output;
  }
  // A checkpoint altered on disk is refused by grow and merge.
  std::string job = test::read_bytes(dir / "job.ckpt");
  job[job.size() / 3] ^= 0x01;
  const fs::path bent = dir.write("bent.ckpt", job);
  const auto grow_bent = sharded_cli("grow " + q(bent) + " --shard 0/3 -o " + q(dir / "y.bin"));
  EXPECT_EQ(grow_bent.code, 65) << grow_bent.output;
  EXPECT_TRUE(contains(grow_bent.output, bent.string())) << grow_bent.output;
  // Refused before its job could start, it still writes its report.
  const auto reported = sharded_cli("grow " + q(bent) + " --shard 0/3 -o " + q(dir / "y.bin") + " --report " +
                                   q(dir / "bent.json"));
  EXPECT_EQ(reported.code, 65);
  const std::string bent_report = test::read_bytes(dir / "bent.json");
  EXPECT_TRUE(contains(bent_report, "\"stage\": \"checkpoint\"")) << bent_report;
  EXPECT_TRUE(contains(bent_report, bent.filename().string())) << bent_report;
  EXPECT_FALSE(fs::exists(dir / "y.bin"));
}

//! The ALF_PROGRESS percentages in `output`, in order.
std::vector<int> progress_of(const std::string& output) {
  std::vector<int> percents;
  for (auto at = output.find("ALF_PROGRESS "); at != std::string::npos; at = output.find("ALF_PROGRESS ", at + 1))
    percents.push_back(std::stoi(output.substr(at + 13)));
  return percents;
}

TEST(ShardedRuns, EachCommandShowsItsOwnProgressAndReport) {
  TempDir dir;
  const fs::path config = test::source_path("configs/example_sphere.yaml");
  const auto prepare = sharded_cli("prepare " + q(config) + " -o " + q(dir / "job.ckpt"), true);
  const auto grow = sharded_cli("grow " + q(dir / "job.ckpt") + " --shard 1/2 -o " + q(dir / "p1") + " --report " +
                               q(dir / "grow.json"), true);
  ASSERT_EQ(sharded_cli("grow " + q(dir / "job.ckpt") + " --shard 0/2 -o " + q(dir / "p0")).code, 0);
  const auto merge = sharded_cli("merge " + q(dir / "job.ckpt") + " " + q(dir / "p0") + " " + q(dir / "p1") + " -o " +
                                q(dir / "out.ply"), true);
  for (const auto* r : {&prepare, &grow, &merge}) {
    ASSERT_EQ(r->code, 0) << r->output;
    const std::vector<int> percents = progress_of(r->output);
    ASSERT_GE(percents.size(), 2u) << r->output;
    EXPECT_LE(percents.front(), 10) << "each command starts near 0 %:\n" << r->output;
    EXPECT_EQ(percents.back(), 100) << r->output;
    EXPECT_TRUE(std::is_sorted(percents.begin(), percents.end())) << r->output;
  }
  const std::string report = test::read_bytes(dir / "grow.json");
  EXPECT_TRUE(contains(report, "\"shard\": {")) << report;
  EXPECT_TRUE(contains(report, "\"index\": 1")) << report;
  EXPECT_TRUE(contains(report, "\"status\": \"ok\"")) << report;
  EXPECT_FALSE(contains(report, "\"site_graph_edges\"")) << "a shard's report holds no barrier figures";
}

TEST(ShardedRuns, TheJobFilesAreNeverAnInputOrEachOther) {
  TempDir dir;
  const fs::path config = test::source_path("configs/example_sphere.yaml");
  const std::vector<fs::path> parts = prepare_and_grow(config, "", dir, 1);
  const std::string job_before = test::read_bytes(dir / "job.ckpt");
  // grow onto its own checkpoint, merge onto the checkpoint or a part: 78, nothing written.
  EXPECT_EQ(sharded_cli("grow " + q(dir / "job.ckpt") + " --shard 0/1 -o " + q(dir / "job.ckpt")).code, 78);
  EXPECT_EQ(sharded_cli(merge_args(dir, parts) + " -o " + q(dir / "job.ckpt")).code, 78);
  EXPECT_EQ(sharded_cli(merge_args(dir, parts) + " --report " + q(parts[0]) + " -o " + q(dir / "o.ply")).code, 78);
  EXPECT_EQ(test::read_bytes(dir / "job.ckpt"), job_before);
  // prepare onto its config: 78.
  TempDir inputs;
  const fs::path own = inputs.write("job.yaml", test::read_bytes(config));
  const auto onto_config = sharded_cli("prepare " + q(own) + " -o " + q(own));
  EXPECT_EQ(onto_config.code, 78) << onto_config.output;
}

}  // namespace
}  // namespace scales
