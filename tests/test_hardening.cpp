// Issue 14's defects, each reproduced: the output guard (no input or other
// output overwritten, temporaries created exclusively, stale ones removed,
// everything committed together or nothing), signals honoured in every
// stage and command, no silent geometry loss (degenerate faces, soups,
// inside-out meshes, coordinates out of range) and the parsers' limits.

#include "engine/config/config.h"
#include "engine/config/expression.h"
#include "engine/core/errors.h"
#include "engine/io/output_files.h"
#include "engine/system/side_by_side.h"
#include "engine_fixtures.h"
#include "graph/pipeline.h"
#include "stages/barrier/input_mesh.h"

#include <gtest/gtest.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace scales {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string host() {
  char buf[256] = {};
  ::gethostname(buf, sizeof buf - 1);
  std::string name = buf[0] ? buf : "localhost";
  for (char& c : name)
    if (c == '/' || c == '-') c = '_';
  return name;
}

//! A pid that no process has: a child that has exited and been reaped.
pid_t dead_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return pid;
}

// ------------------------------------------------------------ meshes

struct Obj {
  std::vector<std::array<double, 3>> v;
  std::vector<std::array<int, 3>> f;  // 0-based
  std::string text() const {
    std::ostringstream out;
    out.precision(17);
    for (const auto& p : v) out << "v " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
    for (const auto& t : f) out << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
    return out.str();
  }
};

//! A closed UV sphere of radius 1, normals outwards.
Obj uv_sphere(int rings = 10, int segments = 20) {
  Obj m;
  m.v.push_back({0, 0, 1});
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double th = M_PI * i / rings, ph = 2 * M_PI * j / segments;
      m.v.push_back({std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)});
    }
  m.v.push_back({0, 0, -1});
  for (int j = 0; j < segments; ++j) m.f.push_back({0, 1 + j, 1 + (j + 1) % segments});
  for (int i = 0; i < rings - 2; ++i)
    for (int j = 0; j < segments; ++j) {
      const int a = 1 + i * segments + j, b = 1 + i * segments + (j + 1) % segments;
      m.f.push_back({a, a + segments, b + segments});
      m.f.push_back({a, b + segments, b});
    }
  const int last = static_cast<int>(m.v.size()) - 1, base = 1 + (rings - 2) * segments;
  for (int j = 0; j < segments; ++j) m.f.push_back({base + j, last, base + (j + 1) % segments});
  return m;
}

//! The sphere with a zero-area triangle inside its surface: edge (a, b) of
//! one face gets a vertex m at its middle on the other side, and the
//! triangle (a, m, b) closes the gap. Removing it opens a hole.
Obj sphere_with_degenerate_face() {
  Obj m = uv_sphere();
  const auto [a, b, c] = m.f[30];
  // The neighbour across (a, b) runs b -> a.
  int n = -1, d = -1;
  for (std::size_t i = 0; i < m.f.size() && n < 0; ++i)
    for (int k = 0; k < 3; ++k)
      if (m.f[i][k] == b && m.f[i][(k + 1) % 3] == a) n = static_cast<int>(i), d = m.f[i][(k + 2) % 3];
  EXPECT_GE(n, 0);
  (void)c;
  const int mid = static_cast<int>(m.v.size());
  m.v.push_back({(m.v[a][0] + m.v[b][0]) / 2, (m.v[a][1] + m.v[b][1]) / 2, (m.v[a][2] + m.v[b][2]) / 2});
  m.f[n] = {b, mid, d};
  m.f.push_back({mid, a, d});
  m.f.push_back({a, mid, b});  // zero area
  return m;
}

std::string config_for(const std::string& mesh, const std::string& output, const std::string& extra = "") {
  return "mesh: " + mesh +
         "\nlateral_line: {polyline: [[1, 0, 0], [0, 1, 0], [-1, 0, 0]]}\nscales: {gamma: 0.4}\noutput: {path: " +
         output + "}\n" + extra;
}

// ------------------------------------------------------------ the output guard

TEST(OutputGuard, RefusesOutputsThatAreInputsOrEachOther) {
  TempDir dir;
  const fs::path mesh = dir.write("ball.obj", uv_sphere().text());
  const fs::path config = dir.write("run.yaml", config_for("ball.obj", "out.ply"));
  const std::string mesh_bytes = test::read_bytes(mesh);
  struct Case {
    std::vector<std::string> args;
    int code;
    std::string message;
  };
  const fs::path shared = dir.write("shared.json", "{}");
  fs::create_symlink(shared, dir / "link.json");
  const std::vector<Case> cases = {
      {{"--report", mesh.string()}, 78, "--report: would overwrite the input mesh"},
      {{"--dump-sites", config.string()}, 78, "--dump-sites: would overwrite the config file"},
      {{"--dump-regions", (dir / "out.ply").string()}, 78, "--dump-regions: " + (dir / "out.ply").string() +
                                                               " is also output.path"},
      {{"--report", shared.string(), "--dump-sites", (dir / "link.json").string()}, 78, "is also --report"},
      {{"--report", (dir / "no" / "r.json").string()}, 73, "--report: the folder " + (dir / "no").string() +
                                                              " does not exist"},
      {{"--report", dir.path().string() + "/"}, 78, "is a folder, not a regular file"},
      {{"-o", (dir / "out.stl").string()}, 78, "unsupported output format '.stl'"},
      {{"--stop-after", "cvt", "--dump-regions", (dir / "g.ply").string()}, 64, "has no regions yet"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args{"run", config.string(), "--no-progress"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    const auto r = test::run_scales(args, dir);
    EXPECT_EQ(r.exit_code, c.code) << c.message << "\n" << r.stderr_text;
    EXPECT_TRUE(contains(r.stderr_text, c.message)) << r.stderr_text;
    EXPECT_FALSE(fs::exists(dir / "out.ply")) << "an output was written before the refusal";
  }
  EXPECT_EQ(test::read_bytes(mesh), mesh_bytes);
  EXPECT_FALSE(fs::exists(dir / "r.json"));
  EXPECT_FALSE(fs::exists(dir / "g.ply"));  // the dump a run stopped after cvt cannot make: refused, not skipped
  // A sizing file is an input too.
  dir.write("size.ply", "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n");
  const auto sizing = test::run_scales(
      {"validate", config.string(), "--set", "scales.sizing={kind: vertex_attribute, file: size.ply}", "--set",
       "output.path=size.ply"},
      dir);
  EXPECT_EQ(sizing.exit_code, 78) << sizing.stderr_text;
  EXPECT_TRUE(contains(sizing.stderr_text, "would overwrite the sizing file")) << sizing.stderr_text;
}

TEST(OutputGuard, RefusesFifosDevicesAndDanglingLinks) {
  TempDir dir;
  ASSERT_EQ(::mkfifo((dir / "fifo.ply").c_str(), 0644), 0);
  fs::create_symlink(dir / "nowhere", dir / "dangling.json");
  OutputFiles fifo;
  fifo.add("output.path", dir / "fifo.ply");
  try {
    fifo.check({});
    ADD_FAILURE() << "a FIFO output was accepted";
  } catch (const ConfigError& e) {
    EXPECT_TRUE(contains(e.what(), "is a FIFO, not a regular file")) << e.what();
  }
  OutputFiles device;
  device.add("--report", "/dev/null");
  EXPECT_THROW(device.check({}), ConfigError);
  OutputFiles dangling;
  dangling.add("--report", dir / "dangling.json");
  try {
    dangling.check({});
    ADD_FAILURE() << "a dangling link was accepted";
  } catch (const ConfigError& e) {
    EXPECT_TRUE(contains(e.what(), "which does not exist")) << e.what();
  }
}

TEST(OutputGuard, AnOutputThroughALinkReplacesTheFileItReaches) {
  TempDir dir;
  const fs::path real = dir.write("real.json", "old");
  fs::create_symlink(real, dir / "link.json");
  OutputFiles outputs;
  outputs.add("--report", dir / "link.json");
  outputs.check({});
  EXPECT_EQ(outputs.target("--report"), fs::canonical(real));
  outputs.stage("--report", stage_bytes(outputs.target("--report"), "new"));
  EXPECT_EQ(test::read_bytes(real), "old");  // nothing in place before the commit
  outputs.commit_all();
  EXPECT_EQ(test::read_bytes(real), "new");
  EXPECT_TRUE(fs::is_symlink(dir / "link.json"));
}

TEST(OutputGuard, TemporariesAreCreatedExclusivelyAndNeverThroughALink) {
  TempDir dir;
  const fs::path target = dir / "out.ply";
  const fs::path victim = dir.write("victim.txt", "keep me");
  // Links planted at the names the next temporaries would take.
  const std::string stem = target.string() + ".tmp-" + host() + "-" + std::to_string(::getpid()) + "-";
  fs::create_symlink(victim, stem + "0");
  fs::create_symlink(victim, stem + "1");
  const Temporary t = create_temporary(target);
  ASSERT_GE(t.fd, 0);
  EXPECT_EQ(t.path.string(), stem + "2");
  ASSERT_EQ(::write(t.fd, "x", 1), 1);
  ::close(t.fd);
  EXPECT_EQ(test::read_bytes(victim), "keep me");
  ::unlink(t.path.c_str());
  // The writers use it: the planted links stay links, the victim untouched.
  write_file_atomically(target, "data");
  EXPECT_EQ(test::read_bytes(target), "data");
  EXPECT_EQ(test::read_bytes(victim), "keep me");
  EXPECT_TRUE(fs::is_symlink(stem + "0"));
}

TEST(OutputGuard, StaleTemporariesOfDeadProcessesAreRemoved) {
  TempDir dir;
  const pid_t dead = dead_pid();
  const std::string me = host();
  const fs::path stale = dir.write("a.ply.tmp-" + me + "-" + std::to_string(dead) + "-0", "stale");
  const fs::path legacy = dir.write("b.ply.tmp-" + std::to_string(dead), "stale");
  const fs::path live = dir.write("c.ply.tmp-" + me + "-" + std::to_string(::getppid()) + "-0", "live");
  const fs::path other_host = dir.write("d.ply.tmp-elsewhere-" + std::to_string(dead) + "-0", "remote");
  const fs::path user_file = dir.write("notes.tmp-draft", "mine");
  fs::create_symlink(dir / "user.txt", dir / ("e.ply.tmp-" + me + "-" + std::to_string(dead) + "-0"));
  EXPECT_EQ(remove_stale_temporaries(dir.path()), 2);
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_FALSE(fs::exists(legacy));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(other_host));
  EXPECT_TRUE(fs::exists(user_file));
  EXPECT_TRUE(fs::is_symlink(dir / ("e.ply.tmp-" + me + "-" + std::to_string(dead) + "-0")));

  // A run into the folder removes them too.
  const fs::path again = dir.write("out.ply.tmp-" + me + "-" + std::to_string(dead) + "-0", "stale");
  dir.write("ball.obj", uv_sphere().text());
  const fs::path config = dir.write("run.yaml", config_for("ball.obj", "out.ply"));
  const auto r = test::run_scales({"run", config.string(), "--no-progress", "--stop-after", "load"}, dir);
  EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_FALSE(fs::exists(again));
}

TEST(OutputGuard, AFailedRunCommitsOnlyItsReport) {
  TempDir dir;
  Config config = test::config_from_yaml(
      "mesh: builtin:sphere\nlateral_line: {polyline: [[1, 0, 0], [0, 1, 0], [-1, 0, 0]]}\n"
      "scales: {gamma: 0.4}\nmax_failed_fraction: 0\n");
  config.output.path = dir / "out.ply";
  RunOptions options;
  options.report = dir / "run.json";
  options.dump_sites = dir / "sites.ply";
  options.dump_regions = dir / "regions.ply";
  options.progress = false;
  PipelineHooks hooks;
  hooks.before_region_stage = [](int region, const char* stage) {
    if (region == 3 && std::string(stage) == "fit") throw std::runtime_error("forced failure");
  };
  try {
    run_pipeline(config, options, hooks);
    ADD_FAILURE() << "the run did not fail";
  } catch (const InternalError& e) {
    EXPECT_TRUE(contains(e.what(), "1 of")) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "out.ply"));
  EXPECT_FALSE(fs::exists(dir / "sites.ply"));  // staged at the sites stage, never committed
  EXPECT_FALSE(fs::exists(dir / "regions.ply"));
  EXPECT_TRUE(test::files_containing(dir.path(), ".tmp").empty());
  const auto report = test::parse_json(test::read_bytes(dir / "run.json"));
  EXPECT_EQ(report["status"].string(), "failed");
  EXPECT_EQ(report["error"]["stage"].string(), "assembly");
  EXPECT_EQ(report["error"]["exit_code"].integer(), 70);
  EXPECT_TRUE(contains(report["error"]["reason"].string(), "regions")) << report["error"]["reason"].string();
  // The same run without the forced failure puts all four in place.
  run_pipeline(config, options);
  for (const char* name : {"out.ply", "sites.ply", "regions.ply", "run.json"}) EXPECT_TRUE(fs::exists(dir / name));
  EXPECT_EQ(test::parse_json(test::read_bytes(dir / "run.json"))["status"].string(), "ok");
}

// ------------------------------------------------------------ signals

//! Waits until `pid` runs scales and catches SIGTERM (its handler is
//! installed: the SigCgt mask of /proc/PID/status), so that a signal tests
//! the handling, not the default action of a process that has not started
//! yet (nor the forked test process before its exec, which has the handler
//! of an in-process run).
void wait_for_handler(pid_t pid) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  const fs::path binary = fs::canonical(SCALES_BINARY);
  while (std::chrono::steady_clock::now() < deadline) {
    std::error_code ec;
    if (fs::read_symlink("/proc/" + std::to_string(pid) + "/exe", ec) != binary) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    std::istringstream status(test::read_bytes("/proc/" + std::to_string(pid) + "/status"));
    for (std::string line; std::getline(status, line);)
      if (line.rfind("SigCgt:", 0) == 0 && (std::stoull(line.substr(7), nullptr, 16) >> (SIGTERM - 1)) & 1) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ADD_FAILURE() << "process " << pid << " never installed its SIGTERM handler";
}

//! Starts `args`, sends SIGTERM `delay` after its handler is in place,
//! returns the exit code and the seconds from the signal to the exit.
std::pair<int, double> terminate_after(const std::vector<std::string>& args, const fs::path& err,
                                       std::chrono::milliseconds delay) {
  const pid_t pid = test::start_scales(args, err);
  wait_for_handler(pid);
  std::this_thread::sleep_for(delay);
  const auto sent = std::chrono::steady_clock::now();
  ::kill(pid, SIGTERM);
  const int code = test::wait_exit_code(pid);
  return {code, std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count()};
}

TEST(Signals, EveryStageStopsSoonWith75AndNoOutput) {
  // The fish: load, growth, sites, field, cvt, the region phase and the post
  // stages follow each other over ~5 s; a signal at any moment stops it.
  TempDir dir;
  const fs::path output = dir / "fish.ply", report = dir / "fish.json";
  double slowest = 0;
  for (const int ms : {5, 40, 150, 400, 900, 1600, 2500, 3500}) {
    fs::remove(report);
    const auto [code, seconds] = terminate_after({"run", test::source_path("configs/fish.yaml").string(), "-o",
                                                  output.string(), "--report", report.string(), "--no-progress"},
                                                 dir / "err.txt", std::chrono::milliseconds(ms));
    const std::string err = test::read_bytes(dir / "err.txt");
    if (code == 0) continue;  // finished before the signal (a fast machine)
    EXPECT_EQ(code, 75) << "signal after " << ms << " ms:\n" << err;
    EXPECT_TRUE(contains(err, "interrupted by SIGTERM")) << err;
    EXPECT_FALSE(fs::exists(output));
    EXPECT_TRUE(test::files_containing(dir.path(), ".tmp").empty());
    // A run that unwinds by itself writes its whole report; one ended by
    // the watchdog inside a library call a short one; both say why.
    const auto r = test::parse_json(test::read_bytes(report));
    EXPECT_EQ(r["status"].string(), "interrupted");
    EXPECT_EQ(r["error"]["exit_code"].integer(), 75);
    slowest = std::max(slowest, seconds);
  }
  // kInterruptGrace (0.4 s) is the design bound; the slack is for a loaded CI machine.
  EXPECT_LT(slowest, 3.0);
}

TEST(Signals, SigtermDuringSubdivisionOrTheWriteLeavesNoOutput) {
  // ~600 scales and one Loop level: subdivision and write take ~1 s after
  // the validation's 95%.
  TempDir dir;
  const fs::path config = dir.write("run.yaml", config_for("builtin:sphere", "out.ply"));
  const fs::path err = dir / "err.txt";
  const pid_t pid = test::start_scales({"run", config.string(), "--set", "scales.gamma=0.15", "--set",
                                        "output.subdivision_levels=1", "--report", (dir / "r.json").string()},
                                       err);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (test::read_bytes(err).find("ALF_PROGRESS 95%") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ::kill(pid, SIGTERM);
  EXPECT_EQ(test::wait_exit_code(pid), 75) << test::read_bytes(err);
  EXPECT_FALSE(fs::exists(dir / "out.ply"));
  EXPECT_TRUE(test::files_containing(dir.path(), ".tmp").empty());
}

TEST(Signals, TheWatchdogEndsAStepThatCannotPollAndWritesTheReport) {
  // The fish with CGAL's whole-mesh intersection test (~8 s, one library
  // call that cannot poll the signal) right after the assembly's line.
  TempDir dir;
  const fs::path output = dir / "fish.ply", report = dir / "fish.json", err = dir / "err.txt";
  const pid_t pid = test::start_scales({"run", test::source_path("configs/fish.yaml").string(), "-o", output.string(),
                                        "--report", report.string(), "--set", "validation.self_intersections=full"},
                                       err);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  while (test::read_bytes(err).find(" placed; ") == std::string::npos && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto sent = std::chrono::steady_clock::now();
  ::kill(pid, SIGTERM);
  EXPECT_EQ(test::wait_exit_code(pid), 75);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  EXPECT_LT(seconds, 3.0);  // kInterruptGrace (0.4 s); the rest is slack for a loaded machine
  const std::string text = test::read_bytes(err);
  EXPECT_TRUE(contains(text, "interrupted by SIGTERM inside validation, a step that cannot be interrupted")) << text;
  EXPECT_FALSE(fs::exists(output));
  EXPECT_TRUE(test::files_containing(dir.path(), ".tmp").empty());  // the staged output too
  const auto r = test::parse_json(test::read_bytes(report));
  EXPECT_EQ(r["status"].string(), "interrupted");
  EXPECT_EQ(r["error"]["stage"].string(), "validation");
  EXPECT_EQ(r["error"]["exit_code"].integer(), 75);
}

TEST(SideBySide, AJobThatThrowsLeavesTheOthersLoopsWhole) {
  // The validation beside a write that fails (a full disk, a signal): its
  // nested parallel loops must still cover their whole range, or it goes on
  // with half-made results (a half-built mesh crashed CGAL's test).
  constexpr long n = 1 << 20;
  std::atomic<bool> thrown{false};
  std::atomic<long> covered{0};
  auto write = [&] {
    thrown = true;
    throw CannotWrite("out.ply: cannot write the file: No space left on device");
  };
  auto validate = [&] {
    // After the other job's throw; bounded, since one thread runs them in turn.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (!thrown && std::chrono::steady_clock::now() < until) std::this_thread::yield();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    tbb::parallel_for(tbb::blocked_range<long>(0, n, 256), [&](const tbb::blocked_range<long>& range) {
      std::this_thread::sleep_for(std::chrono::microseconds(20));
      covered += static_cast<long>(range.size());
    });
  };
  EXPECT_THROW(run_side_by_side(validate, write), CannotWrite);
  EXPECT_EQ(covered.load(), n);
  // Both throw: the first job's exception is the one rethrown.
  EXPECT_THROW(run_side_by_side([] { throw InvalidInput("first"); }, write), InvalidInput);
}

TEST(Signals, AFifoInputIsRefusedNotWaitedFor) {
  TempDir dir;
  ASSERT_EQ(::mkfifo((dir / "ball.obj").c_str(), 0644), 0);
  const fs::path config = dir.write("run.yaml", config_for("ball.obj", "out.ply"));
  for (const char* command : {"validate", "run"}) {
    const auto r = test::run_scales({command, config.string()}, dir);
    EXPECT_EQ(r.exit_code, 66) << r.stderr_text;
    EXPECT_TRUE(contains(r.stderr_text, "is a FIFO, not a regular file")) << r.stderr_text;
  }
  const auto info = test::run_scales({"info", (dir / "ball.obj").string()}, dir);
  EXPECT_EQ(info.exit_code, 66) << info.stderr_text;
  ASSERT_EQ(::mkfifo((dir / "fifo.yaml").c_str(), 0644), 0);
  const auto yaml = test::run_scales({"validate", (dir / "fifo.yaml").string()}, dir);
  EXPECT_EQ(yaml.exit_code, 66) << yaml.stderr_text;
}

TEST(Signals, ValidateHonoursSigterm) {
  // validate reads the armadillo (~0.2 s); a signal meanwhile is 75, not ok.
  TempDir dir;
  fs::copy_file(test::source_path("configs/meshes/armadillo.obj"), dir / "a.obj");
  const fs::path config = dir.write("run.yaml", config_for("a.obj", "out.ply"));
  const auto [code, seconds] =
      terminate_after({"validate", config.string()}, dir / "err.txt", std::chrono::milliseconds(0));
  EXPECT_EQ(code, 75) << test::read_bytes(dir / "err.txt");
  EXPECT_LT(seconds, 3.0);
}

// ------------------------------------------------------------ no silent geometry loss

TEST(InputMesh, DegenerateFacesAreAnErrorUnlessRepairRemovesThem) {
  TempDir dir;
  dir.write("ball.obj", sphere_with_degenerate_face().text());
  const fs::path config = dir.write("run.yaml", config_for("ball.obj", "out.ply"));
  for (const char* command : {"validate", "run"}) {
    const auto r = test::run_scales({command, config.string()}, dir);
    EXPECT_EQ(r.exit_code, 65) << r.stderr_text;
    EXPECT_TRUE(contains(r.stderr_text, "1 degenerate face (zero area or a repeated vertex): face " +
                                            std::to_string(sphere_with_degenerate_face().f.size()) + " (line "))
        << r.stderr_text;
    EXPECT_TRUE(contains(r.stderr_text, "repair.degenerate_faces: remove")) << r.stderr_text;
  }
  EXPECT_FALSE(fs::exists(dir / "out.ply"));
  const auto repaired = test::run_scales({"run", config.string(), "--no-progress", "--report",
                                          (dir / "r.json").string(), "--set", "repair.degenerate_faces=remove"},
                                         dir);
  EXPECT_EQ(repaired.exit_code, 0) << repaired.stderr_text;
  EXPECT_TRUE(contains(repaired.stderr_text, "removed 1 degenerate face")) << repaired.stderr_text;
  const auto report = test::parse_json(test::read_bytes(dir / "r.json"));
  EXPECT_EQ(report["input"]["removed_degenerate_faces"].integer(), 1);
  EXPECT_EQ(report["input"]["boundary_loops"].integer(), 1);  // the hole it leaves, said
}

TEST(InputMesh, ATriangleSoupIsRefused) {
  const Obj ball = uv_sphere();
  Obj soup;
  for (const auto& t : ball.f) {
    const int k = static_cast<int>(soup.v.size());
    for (const int i : t) soup.v.push_back(ball.v[i]);
    soup.f.push_back({k, k + 1, k + 2});
  }
  TempDir dir;
  dir.write("soup.obj", soup.text());
  const fs::path config = dir.write("run.yaml", config_for("soup.obj", "out.ply"));
  const auto r = test::run_scales({"run", config.string(), "--strict", "--no-progress"}, dir);
  EXPECT_EQ(r.exit_code, 65) << r.stderr_text;
  EXPECT_TRUE(contains(r.stderr_text, "a triangle soup: no two of its " + std::to_string(ball.f.size()) +
                                          " faces share an edge"))
      << r.stderr_text;
  EXPECT_FALSE(fs::exists(dir / "out.ply"));
}

TEST(InputMesh, AnInsideOutMeshIsFlippedWithAWarningOrRefused) {
  Obj ball = uv_sphere();
  for (auto& t : ball.f) std::swap(t[1], t[2]);
  MeshData data;
  {
    TempDir dir;
    data = read_mesh(dir.write("in.obj", ball.text()));
  }
  EXPECT_LT(signed_volume(data.mesh), 0);
  MeshData flipped = data;
  const InputMeshRepairs done = check_input_mesh(flipped, RepairSpec{}, "in.obj");
  EXPECT_TRUE(done.flipped);
  EXPECT_NEAR(signed_volume(flipped.mesh), -done.signed_volume, 1e-12);
  EXPECT_GT(signed_volume(flipped.mesh), 3.0);  // a sphere of radius 1, slightly less than 4.19
  EXPECT_EQ(flipped.mesh.n_faces(), data.mesh.n_faces());
  for (int v = 0; v < static_cast<int>(data.mesh.n_vertices()); ++v)
    EXPECT_EQ(flipped.mesh.point(VertexHandle(v)), data.mesh.point(VertexHandle(v)));
  RepairSpec refuse;
  refuse.inside_out = RepairSpec::InsideOut::error;
  MeshData again = data;
  EXPECT_THROW(check_input_mesh(again, refuse, "in.obj"), InvalidInput);
  // Once flipped, it is left alone.
  MeshData outward = data;
  check_input_mesh(outward, RepairSpec{}, "in.obj");
  EXPECT_FALSE(check_input_mesh(outward, RepairSpec{}, "in.obj").flipped);

  // End to end: the scales grow outwards (the output reaches past the unit sphere).
  TempDir dir;
  dir.write("ball.obj", ball.text());
  const fs::path config = dir.write("run.yaml", config_for("ball.obj", "out.ply"));
  const auto r = test::run_scales({"run", config.string(), "--no-progress"}, dir);
  EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_TRUE(contains(r.stderr_text, "the mesh is inside out")) << r.stderr_text;
  const MeshData out = read_mesh(dir / "out.ply");
  double reach = 0;
  for (const auto v : out.mesh.vertices()) reach = std::max(reach, out.mesh.point(v).norm());
  EXPECT_GT(reach, 1.02);
  EXPECT_GT(signed_volume(out.mesh), 0);
  const auto refused = test::run_scales({"run", config.string(), "--no-progress", "--set", "repair.inside_out=error"}, dir);
  EXPECT_EQ(refused.exit_code, 65) << refused.stderr_text;
}

TEST(InputMesh, CoordinatesOutOfRangeAreAnError) {
  Obj ball = uv_sphere();
  ball.v[3] = {1e308, 0, 0};
  TempDir dir;
  dir.write("ball.obj", ball.text());
  const fs::path config = dir.write("run.yaml", config_for("ball.obj", "out.ply"));
  const auto r = test::run_scales({"validate", config.string()}, dir);
  EXPECT_EQ(r.exit_code, 65) << r.stderr_text;
  EXPECT_TRUE(contains(r.stderr_text, "vertex 4 (line 4) at (1e+308, 0, 0)")) << r.stderr_text;
}

// ------------------------------------------------------------ parser limits

TEST(ParserLimits, ExpressionsAreBoundedInDepthAndLength) {
  auto nested = [](int depth) { return std::string(depth, '(') + "x" + std::string(depth, ')'); };
  EXPECT_NO_THROW(Expression(nested(30)));
  EXPECT_NO_THROW(Expression(std::string(40, '-') + "x"));
  std::string powers = "2";
  for (int i = 0; i < 100; ++i) powers += "^2";
  for (const std::string& text :
       {nested(100), nested(20000), std::string(200, '-') + "x", "x" + std::string(5000, ' '), powers}) {
    try {
      Expression e(text);
      ADD_FAILURE() << "accepted an expression of " << text.size() << " characters";
    } catch (const ExpressionError& e) {
      EXPECT_TRUE(contains(e.what(), "levels deep") || contains(e.what(), "characters")) << e.what();
    }
  }
  // Through the config and the binary: 78, not a crash, in validate too.
  TempDir dir;
  const fs::path config = dir.write("run.yaml", config_for("builtin:sphere", "out.ply"));
  const auto r = test::run_scales(
      {"validate", config.string(), "--set", "scales.sizing={kind: expression, expression: '" + nested(20000) + "'}"},
      dir);
  EXPECT_EQ(r.exit_code, 78) << r.stderr_text.substr(0, 500);
  EXPECT_TRUE(contains(r.stderr_text, "more than the 4096 allowed")) << r.stderr_text.substr(0, 500);
  EXPECT_LT(r.stderr_text.size(), 1000u);  // the expression is quoted shortened
}

TEST(ParserLimits, ConfigsAreBoundedInDepthListsAndSize) {
  const std::string base = config_for("builtin:sphere", "out.ply");
  auto error_of = [&](const std::string& yaml, const std::vector<std::string>& sets = {}) {
    try {
      parse_config(yaml, ".", sets, "t.yaml");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_TRUE(contains(error_of(base + "x: " + std::string(40, '[') + std::string(40, ']') + "\n"), "levels deep"));
  EXPECT_TRUE(contains(error_of(base + "x: " + std::string(5000, '[') + std::string(5000, ']') + "\n"), "levels deep"));
  EXPECT_TRUE(contains(error_of(base, {"x=" + std::string(5000, '[') + std::string(5000, ']')}), "levels deep"));
  std::string list = "x: [";
  for (int i = 0; i < 100001; ++i) list += "0,";
  list += "0]\n";
  EXPECT_TRUE(contains(error_of(base + list), "a list of 100002 entries")) << error_of(base + list);
  EXPECT_TRUE(contains(error_of(base + "# " + std::string(17u << 20, 'x') + "\n"), "bytes, more than"));
  // An empty --set value no longer falls back to the default.
  const std::string empty = error_of(base, {"scales.gamma="});
  EXPECT_TRUE(contains(empty, "--set scales.gamma=: no value after '='")) << empty;
  EXPECT_TRUE(contains(error_of(base, {"scales.gamma=  "}), "no value")) << error_of(base, {"scales.gamma=  "});
}

}  // namespace
}  // namespace scales
