// The `scales` binary end to end: exit codes (0/64/66/73/78) and messages of
// --version, --help, usage errors, validate, info and proxy.

#include "engine/config/config.h"
#include "helpers.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <string>

namespace scales {
namespace {

namespace fs = std::filesystem;
using test::TempDir;
using test::CliResult;
using test::quoted;
using test::scales_cli;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

const std::string kValidBody =
    "mesh: builtin:sphere\n"
    "lateral_line:\n"
    "  polyline: [[0, -1, 0], [1, 0, 0], [0, 1, 0]]\n";

TEST(Cli, Version) {
  const auto r = scales_cli("--version");
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.output, std::string("scales ") + SCALES_VERSION + "\n");
}

TEST(Cli, HelpOnEveryCommand) {
  const auto top = scales_cli("--help");
  EXPECT_EQ(top.code, 0);
  for (const char* command : {"run", "validate", "info", "proxy", "--version", "--verbose", "--quiet"})
    EXPECT_TRUE(contains(top.output, command)) << command << " missing from:\n" << top.output;
  const auto run = scales_cli("run --help");
  EXPECT_EQ(run.code, 0);
  for (const char* option : {"--set", "--threads", "--report", "--stop-after", "--dump-sites", "--dump-regions",
                             "--strict", "-o"})
    EXPECT_TRUE(contains(run.output, option)) << option << " missing from:\n" << run.output;
  for (const char* command : {"validate --help", "info --help", "proxy --help"}) {
    const auto r = scales_cli(command);
    EXPECT_EQ(r.code, 0) << command;
    EXPECT_TRUE(contains(r.output, "Usage")) << r.output;
  }
}

TEST(Cli, UsageErrorsExit64) {
  const auto none = scales_cli("");
  EXPECT_EQ(none.code, 64);
  EXPECT_TRUE(contains(none.output, "error: no command given")) << none.output;
  EXPECT_TRUE(contains(none.output, "validate")) << none.output;  // the usage follows
  const auto unknown = scales_cli("--frobnicate");
  EXPECT_EQ(unknown.code, 64);
  EXPECT_TRUE(contains(unknown.output, "--frobnicate")) << unknown.output;
  const auto unknown_command = scales_cli("frobnicate");
  EXPECT_EQ(unknown_command.code, 64) << unknown_command.output;
  const auto no_config = scales_cli("run");
  EXPECT_EQ(no_config.code, 64);
  EXPECT_TRUE(contains(no_config.output, "config")) << no_config.output;
  const auto stage = scales_cli("run whatever.yaml --stop-after bogus");
  EXPECT_EQ(stage.code, 64);
  EXPECT_TRUE(contains(stage.output, "bogus")) << stage.output;
  const auto threads = scales_cli("run whatever.yaml --threads -3");
  EXPECT_EQ(threads.code, 64) << threads.output;
  const auto both = scales_cli("-v -q info x.obj");
  EXPECT_EQ(both.code, 64) << both.output;
  const auto proxy = scales_cli("proxy no_such_proxy -o x.obj");
  EXPECT_EQ(proxy.code, 64);
  EXPECT_TRUE(contains(proxy.output, "no_such_proxy")) << proxy.output;
}

TEST(Cli, ValidateBadConfigExits78WithKeyAndLine) {
  TempDir dir;
  const auto file = dir.write("bad.yaml", kValidBody + "scales:\n  gamma: -1\n");
  const auto r = scales_cli("validate " + quoted(file));
  EXPECT_EQ(r.code, 78);
  EXPECT_EQ(r.output, "error: " + file.string() + ":5:10: scales.gamma: must be > 0 (got -1)\n");
  const auto typo = scales_cli("validate " + quoted(dir.write("typo.yaml", kValidBody + "scales: {gama: 1}\n")));
  EXPECT_EQ(typo.code, 78);
  EXPECT_TRUE(contains(typo.output, ":4:10: scales.gama: unknown key (did you mean 'gamma'?)")) << typo.output;
  const auto set = scales_cli("validate " + quoted(dir.write("ok.yaml", kValidBody)) + " --set scales.gamma=abc");
  EXPECT_EQ(set.code, 78);
  EXPECT_TRUE(contains(set.output, "error: --set scales.gamma=abc: scales.gamma: expected a number")) << set.output;
}

TEST(Cli, MissingFilesExit66) {
  TempDir dir;
  const auto r = scales_cli("validate " + quoted(dir / "nope.yaml"));
  EXPECT_EQ(r.code, 66);
  EXPECT_TRUE(contains(r.output, "config file not found: " + (dir / "nope.yaml").string())) << r.output;
  const auto mesh = scales_cli("validate " + quoted(dir.write("m.yaml", "mesh: fish.obj\nlateral_line: {polyline: "
                                                                        "[[0, 0, 1], [0, 1, 1]]}\n")));
  EXPECT_EQ(mesh.code, 66);
  EXPECT_TRUE(contains(mesh.output, "mesh: file not found: " + (dir / "fish.obj").string())) << mesh.output;
  const auto info = scales_cli("info " + quoted(dir / "none.obj"));
  EXPECT_EQ(info.code, 66) << info.output;
}

TEST(Cli, ValidateChecksTheOutput) {
  TempDir dir;
  fs::copy_file(test::source_path("configs/meshes/spot.obj"), dir / "spot.obj");
  const auto same = dir.write("same.yaml", "mesh: spot.obj\nlateral_line: {polyline: [[0, 0, 1], [0, 1, 1]]}\n"
                                           "output: {path: ./spot.obj}\n");
  const auto r = scales_cli("validate " + quoted(same));
  EXPECT_EQ(r.code, 78);
  EXPECT_TRUE(contains(r.output, "output.path: would overwrite the input mesh " + (dir / "spot.obj").string()))
      << r.output;
  const auto folder = scales_cli("validate " + quoted(same) + " --set output.path=no/such/folder/out.ply");
  EXPECT_EQ(folder.code, 73);
  EXPECT_TRUE(contains(folder.output, "output.path: the folder " + (dir / "no/such/folder").string() +
                                          " does not exist"))
      << folder.output;
}

// Needs the built-in proxies and shapes of the other engine files.
TEST(Cli, ValidateTheExampleConfig) {
  TempDir dir;
  const auto example = test::source_path("configs/example_sphere.yaml");
  const auto r = scales_cli("validate " + quoted(example) + " --set output.path=" + quoted(dir / "out.ply"));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "ok: " + example.string() + " (mesh builtin:sphere, 1 lateral line")) << r.output;
}

// Needs read_mesh and compute_topology.
TEST(Cli, InfoOnRealMeshes) {
  const auto fish = scales_cli("info " + quoted(test::source_path("configs/meshes/fish.obj")));
  EXPECT_EQ(fish.code, 0) << fish.output;
  for (const char* line : {"\nvertices: 5952\n", "\nfaces: 11900\n", "\ngenus: 0\n", "\nclosed: yes\n",
                           "\nboundary_edges: 0\n", "\nboundary_loops: 0\n", "\ncomponents: 1\n", "\neuler: 2\n",
                           "\nmanifold: yes\n"})
    EXPECT_TRUE(contains(fish.output, line)) << line << " missing from:\n" << fish.output;
  const auto fertility = scales_cli("info " + quoted(test::source_path("configs/meshes/fertility.obj")));
  EXPECT_EQ(fertility.code, 0) << fertility.output;
  EXPECT_TRUE(contains(fertility.output, "\ngenus: 4\n")) << fertility.output;
  const auto alligator = scales_cli("info --json " + quoted(test::source_path("configs/meshes/alligator.obj")));
  EXPECT_EQ(alligator.code, 0) << alligator.output;
  EXPECT_TRUE(contains(alligator.output, "\"vertices\": 3208, \"faces\": 5981")) << alligator.output;
  EXPECT_TRUE(contains(alligator.output, "\"boundary_edges\": 433")) << alligator.output;
  EXPECT_TRUE(contains(alligator.output, "\"closed\": false")) << alligator.output;
}

// Needs make_builtin_proxy and write_mesh.
TEST(Cli, ProxyWritesABuiltinProxy) {
  TempDir dir;
  const auto r = scales_cli("proxy ring -o " + quoted(dir / "ring.obj"));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "ring.obj"));
  EXPECT_TRUE(contains(r.output, "proxy ring")) << r.output;
  const auto back = scales_cli("info " + quoted(dir / "ring.obj"));
  EXPECT_EQ(back.code, 0) << back.output;
  EXPECT_TRUE(contains(back.output, "\nclosed: no\n")) << back.output;
  EXPECT_TRUE(contains(back.output, "\ngenus: 1\n")) << back.output;
}

}  // namespace
}  // namespace scales
