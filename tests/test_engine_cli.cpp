// `scales run` as a child process: SIGTERM (exit 75, no output, no temporary
// left, the report of the interrupted run), --stop-after (no output mesh), the --dump-sites / --dump-regions
// files, and the ALF_PROGRESS lines on a non-terminal stderr.

#include "engine_fixtures.h"

#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace scales {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

//! The unit sphere with a lateral line along a quarter of the equator.
fs::path write_sphere_config(const TempDir& dir, double gamma) {
  return dir.write("sphere.yaml",
                   "mesh: builtin:sphere\n"
                   "lateral_line:\n"
                   "  polyline: [[0, -1, 0], [0.7071, -0.7071, 0], [1, 0, 0], [0.7071, 0.7071, 0], [0, 1, 0]]\n"
                   "scales: {gamma: " + std::to_string(gamma) + "}\n");
}

//! The percentages of the ALF_PROGRESS lines in `text`, in order.
std::vector<int> progress_percentages(const std::string& text) {
  std::vector<int> percent;
  const std::regex line("ALF_PROGRESS ([0-9]+)%");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), line); it != std::sregex_iterator(); ++it)
    percent.push_back(std::stoi((*it)[1]));
  return percent;
}

//! Waits until `file` contains `text` (true) or `seconds` pass (false).
bool wait_for_text(const fs::path& file, const std::string& text, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < deadline) {
    if (test::read_bytes(file).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

void expect_no_output_left(const TempDir& dir, const fs::path& output) {
  EXPECT_FALSE(fs::exists(output)) << output;
  EXPECT_TRUE(test::files_containing(dir.path(), ".tmp").empty());
}

// ------------------------------------------------------------ signals

TEST(EngineCli, SigtermDuringTheBarriersExits75WithoutOutput) {
  // The shipped fish config takes tens of seconds; stop it while in the barrier stages.
  TempDir dir;
  const fs::path output = dir / "fish.ply", report = dir / "fish.json", err = dir / "stderr.txt";
  const pid_t pid = test::start_scales(
      {"run", test::source_path("configs/fish.yaml").string(), "-o", output.string(), "--report", report.string()},
      err);
  ASSERT_GT(pid, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  EXPECT_EQ(test::wait_exit_code(pid), 75);
  const std::string text = test::read_bytes(err);
  EXPECT_NE(text.find("interrupted by SIGTERM"), std::string::npos) << text;
  expect_no_output_left(dir, output);
  // The report says why (a short one when the watchdog ended the run
  // inside a library call: engine/system/interrupt.h).
  const auto r = test::parse_json(test::read_bytes(report));
  EXPECT_EQ(r["status"].string(), "interrupted");
  EXPECT_EQ(r["error"]["exit_code"].integer(), 75);
}

TEST(EngineCli, SigtermDuringTheRegionPhaseExits75WithoutOutput) {
  // ~600 regions; the region phase runs from 35% to 90% of the progress.
  TempDir dir;
  const fs::path config = write_sphere_config(dir, 0.15);
  const fs::path output = dir / "sphere.ply", report = dir / "sphere.json", err = dir / "stderr.txt";
  const pid_t pid =
      test::start_scales({"run", config.string(), "-o", output.string(), "--report", report.string()}, err);
  ASSERT_GT(pid, 0);
  const bool reached = wait_for_text(err, "ALF_PROGRESS 40%", 120);
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  EXPECT_EQ(test::wait_exit_code(pid), 75);
  EXPECT_TRUE(reached) << "the region phase never started:\n" << test::read_bytes(err);
  const std::string text = test::read_bytes(err);
  EXPECT_NE(text.find("interrupted by SIGTERM"), std::string::npos) << text.substr(text.size() > 2000 ? text.size() - 2000 : 0);
  EXPECT_TRUE(progress_percentages(text).back() < 100);
  expect_no_output_left(dir, output);
  // The region phase polls the signal per region step: the run unwinds by
  // itself and commits its report alone.
  const auto r = test::parse_json(test::read_bytes(report));
  EXPECT_EQ(r["status"].string(), "interrupted");
  EXPECT_EQ(r["error"]["stage"].string(), "region phase");
  EXPECT_EQ(r["error"]["exit_code"].integer(), 75);
  EXPECT_TRUE(r["error"]["reason"].string().find("SIGTERM") != std::string::npos);
}

// ------------------------------------------------------------ --stop-after and dumps

TEST(EngineCli, StopAfterWritesNoMesh) {
  TempDir dir;
  const fs::path config = write_sphere_config(dir, 0.3);
  const std::vector<std::string> stages = {"load", "growth", "sites", "field", "cvt", "regions"};
  for (size_t s = 2; s < stages.size(); ++s) {
    SCOPED_TRACE(stages[s]);
    const fs::path output = dir / ("out_" + stages[s] + ".ply"), report = dir / ("r_" + stages[s] + ".json");
    const auto r = test::run_scales({"run", config.string(), "-o", output.string(), "--report", report.string(),
                                     "--stop-after", stages[s], "--no-progress"},
                                    dir);
    EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
    EXPECT_FALSE(fs::exists(output));
    // The report times the stages that ran, and only those.
    const test::JsonValue json = test::parse_json(test::read_bytes(report));
    for (size_t k = 0; k < stages.size(); ++k)
      EXPECT_EQ(json["stage_seconds"].has(stages[k]), k <= s) << stages[k];
    EXPECT_FALSE(json.has("scales"));
    EXPECT_FALSE(json.has("output"));
  }
  EXPECT_TRUE(test::files_containing(dir.path(), ".ply").empty());
}

//! The header of a binary PLY and the size of what follows it.
struct PlyHeader {
  std::vector<std::string> lines;
  size_t body_bytes = 0;
};

PlyHeader read_ply_header(const fs::path& file) {
  const std::string bytes = test::read_bytes(file);
  const size_t end = bytes.find("end_header\n");
  PlyHeader header;
  if (end == std::string::npos) return header;
  std::istringstream in(bytes.substr(0, end));
  for (std::string line; std::getline(in, line);) header.lines.push_back(line);
  header.body_bytes = bytes.size() - end - std::string("end_header\n").size();
  return header;
}

TEST(EngineCli, DumpSitesHasTheFrameAndOnePointPerSite) {
  TempDir dir;
  const fs::path config = write_sphere_config(dir, 0.3);
  const fs::path sites = dir / "sites.ply", report = dir / "r.json";
  const auto r = test::run_scales({"run", config.string(), "-o", (dir / "out.ply").string(), "--report",
                                   report.string(), "--stop-after", "cvt", "--dump-sites", sites.string(),
                                   "--no-progress"},
                                  dir);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const int n = test::parse_json(test::read_bytes(report))["sites"]["total"].integer();
  ASSERT_GT(n, 50);
  const PlyHeader header = read_ply_header(sites);
  const std::vector<std::string> expected = {
      "ply", "format binary_little_endian 1.0", "element vertex " + std::to_string(n),
      "property float x", "property float y", "property float z",
      "property float ox_x", "property float ox_y", "property float ox_z",
      "property float oy_x", "property float oy_y", "property float oy_z",
      "property float oz_x", "property float oz_y", "property float oz_z",
      "property uchar lateral"};
  std::vector<std::string> got;
  for (const auto& line : header.lines)
    if (line.rfind("comment", 0) != 0) got.push_back(line);
  EXPECT_EQ(got, expected);
  EXPECT_EQ(header.body_bytes, static_cast<size_t>(n) * (12 * 4 + 1));
}

TEST(EngineCli, DumpRegionsHasARegionIdPerFace) {
  TempDir dir;
  const fs::path config = write_sphere_config(dir, 0.3);
  const fs::path regions = dir / "regions.ply", report = dir / "r.json";
  const auto r = test::run_scales({"run", config.string(), "-o", (dir / "out.ply").string(), "--report",
                                   report.string(), "--stop-after", "regions", "--dump-regions", regions.string(),
                                   "--no-progress"},
                                  dir);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const test::JsonValue json = test::parse_json(test::read_bytes(report));
  const PlyHeader header = read_ply_header(regions);
  bool has_region_id = false;
  for (const auto& line : header.lines) has_region_id |= line == "property int region_id";
  EXPECT_TRUE(has_region_id);
  const MeshData data = read_mesh(regions);
  EXPECT_EQ(static_cast<int>(data.mesh.n_faces()), json["regions"]["surface_faces"].integer());
  std::set<int> ids;
  for (const double id : data.face_properties.at("region_id")) ids.insert(static_cast<int>(id));
  ids.erase(-1);  // outside the growth region (none on the whole sphere)
  EXPECT_EQ(static_cast<int>(ids.size()), json["regions"]["count"].integer());
  EXPECT_EQ(*ids.begin(), 0);
  EXPECT_EQ(*ids.rbegin(), json["regions"]["count"].integer() - 1);
}

// ------------------------------------------------------------ progress

TEST(EngineCli, ProgressLinesIncreaseToOneHundredOnANonTerminal) {
  TempDir dir;
  const fs::path config = write_sphere_config(dir, 0.3);
  const auto r = test::run_scales({"run", config.string(), "-o", (dir / "out.ply").string()}, dir);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const std::vector<int> percent = progress_percentages(r.stderr_text);
  ASSERT_GE(percent.size(), 10u) << r.stderr_text;
  EXPECT_LE(percent.front(), 5);
  for (size_t i = 1; i < percent.size(); ++i) EXPECT_LT(percent[i - 1], percent[i]) << "line " << i;
  EXPECT_EQ(percent.back(), 100);
  EXPECT_EQ(r.stderr_text.find('\r'), std::string::npos);  // no bar on a non-terminal
  // --no-progress: no lines at all.
  const auto quiet = test::run_scales({"run", config.string(), "-o", (dir / "out2.ply").string(), "--no-progress"}, dir);
  ASSERT_EQ(quiet.exit_code, 0);
  EXPECT_TRUE(progress_percentages(quiet.stderr_text).empty());
}

}  // namespace
}  // namespace scales
