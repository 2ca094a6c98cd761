// The proxies' texture coordinates reach the output (issue 4): every face of
// a scale carries its corners' UVs, the kept surface carries none, and the
// UVs of the raised part are the proxy's own planar map.

#include "engine/proxies/proxy.h"
#include "engine_fixtures.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace scales {
namespace {

TEST(EngineUv, ScaleFacesCarryTheProxyUvsInObjOutput) {
  test::TempDir dir;
  Config config = test::config_from_yaml(
      "mesh: builtin:sphere\n"
      "growth_region: {kind: half_space, point: [0, 0, 0], normal: [1, 0, 0]}\n"
      "lateral_line: {polyline: [[1, 0, -0.5], [1, 0, 0.5]]}\n"
      "scales: {gamma: 0.3}\n");
  RunOptions options;
  options.output = dir / "uv.obj";
  options.progress = false;
  run_pipeline(config, options);

  std::ifstream in(*options.output);
  std::string line, group = "surface";
  int vt = 0, scale_faces = 0, scale_faces_with_uv = 0, surface_faces = 0, surface_faces_with_uv = 0;
  std::vector<std::array<double, 2>> uvs;
  while (std::getline(in, line)) {
    if (line.rfind("vt ", 0) == 0) {
      std::istringstream s(line.substr(3));
      std::array<double, 2> uv{};
      s >> uv[0] >> uv[1];
      uvs.push_back(uv);
      ++vt;
    } else if (line.rfind("g ", 0) == 0) {
      group = line.substr(2);
    } else if (line.rfind("f ", 0) == 0) {
      const bool with_uv = line.find('/') != std::string::npos;
      if (group == "surface") {
        ++surface_faces;
        surface_faces_with_uv += with_uv;
      } else {
        ++scale_faces;
        scale_faces_with_uv += with_uv;
      }
    }
  }
  ASSERT_GT(scale_faces, 1000);
  ASSERT_GT(surface_faces, 100);
  EXPECT_EQ(scale_faces_with_uv, scale_faces);
  EXPECT_EQ(surface_faces_with_uv, 0);
  EXPECT_EQ(vt, 3 * scale_faces);
  // The built-in proxies map their [-1,1]^2 core to [0,1]^2 and their skirt beyond:
  // the UVs are finite and most lie in the unit square.
  int in_unit = 0;
  for (const auto& uv : uvs) {
    ASSERT_TRUE(std::isfinite(uv[0]) && std::isfinite(uv[1]));
    in_unit += uv[0] >= 0 && uv[0] <= 1 && uv[1] >= 0 && uv[1] <= 1;
  }
  EXPECT_GT(in_unit, static_cast<int>(uvs.size()) / 2);
}

}  // namespace
}  // namespace scales

namespace scales {
namespace {

TEST(EngineUv, ProxyCommandWritesTheProxyUvs) {
  test::TempDir dir;
  const auto file = dir / "plate.obj";
  const std::string command = std::string(SCALES_BINARY) + " proxy plate -o " + file.string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0);
  std::ifstream in(file);
  std::string line;
  int vt = 0, faces = 0, faces_with_uv = 0;
  while (std::getline(in, line)) {
    vt += line.rfind("vt ", 0) == 0;
    if (line.rfind("f ", 0) == 0) {
      ++faces;
      faces_with_uv += line.find('/') != std::string::npos;
    }
  }
  EXPECT_EQ(faces, static_cast<int>(make_builtin_proxy("plate").mesh.n_faces()));
  EXPECT_EQ(faces_with_uv, faces);
  EXPECT_EQ(vt, 3 * faces);
}

}  // namespace
}  // namespace scales
