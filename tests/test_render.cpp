// `scales render` and engine/render/render.h: pictures read back with libpng. Size
// and background, the disc an automatically framed sphere covers (computed
// from the camera), colours per scale id (hue kept by the white, specular-free
// lighting), view directions, OBJ scale groups, exit codes, atomic replacement
// and identical bytes for any number of rasterizer threads.

#include "engine/core/squamation.h"
#include "engine/io/dumps.h"
#include "engine/io/mesh_io.h"
#include "engine/proxies/builtin_shapes.h"
#include "engine/proxies/proxy.h"
#include "engine/render/render.h"
#include "helpers.h"

#include <gtest/gtest.h>
#include <png.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <set>
#include <string>

namespace scales {
namespace {

namespace fs = std::filesystem;
using test::TempDir;
using test::CliResult;
using test::quoted;
using test::scales_cli;

constexpr double kPi = 3.14159265358979323846;

//! A PNG read back with libpng's own reader; `rgb` empty when it is not a valid 8-bit RGB PNG.
struct Png {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  std::array<std::uint8_t, 3> at(int x, int y) const {
    const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

Png read_png(const fs::path& file) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  Png out;
  if (!png_image_begin_read_from_file(&image, file.c_str())) return out;
  const bool rgb8 = image.format == PNG_FORMAT_RGB;  // the file's own format: 8-bit RGB, no alpha
  image.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> pixels(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, pixels.data(), 0, nullptr) || !rgb8) return out;
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  out.rgb = std::move(pixels);
  return out;
}

Png from_image(const Image& image) { return {image.width, image.height, image.rgb}; }

using Chroma = std::array<double, 2>;
//! Chromaticity (r, g) / (r + g + b): what a white light and ambient term leave unchanged.
Chroma chroma(const std::array<std::uint8_t, 3>& c) {
  const double sum = std::max(1.0, static_cast<double>(c[0]) + c[1] + c[2]);
  return {c[0] / sum, c[1] / sum};
}
double distance(const Chroma& a, const Chroma& b) { return std::hypot(a[0] - b[0], a[1] - b[1]); }

bool is_background(const std::array<std::uint8_t, 3>& c, const Rgb8& bg) {
  return std::abs(c[0] - bg[0]) <= 1 && std::abs(c[1] - bg[1]) <= 1 && std::abs(c[2] - bg[2]) <= 1;
}

double coverage(const Png& png, const Rgb8& bg) {
  std::size_t covered = 0;
  for (int y = 0; y < png.height; ++y)
    for (int x = 0; x < png.width; ++x) covered += is_background(png.at(x, y), bg) ? 0 : 1;
  return static_cast<double>(covered) / (static_cast<double>(png.width) * png.height);
}

//! Per id in `colors`, how many pixels have that colour's chromaticity (within `tol`).
std::map<int, int> pixels_per_color(const Png& png, const std::map<int, Rgb8>& colors, double tol) {
  std::map<int, int> count;
  for (int y = 0; y < png.height; ++y)
    for (int x = 0; x < png.width; ++x) {
      const auto c = png.at(x, y);
      if (c[0] + c[1] + c[2] < 60) continue;  // too dark for a stable ratio
      const Chroma k = chroma(c);
      for (const auto& [id, color] : colors)
        if (distance(k, chroma(color)) <= tol) ++count[id];
    }
  return count;
}

TriMesh unit_sphere() { return make_builtin_shape("sphere", {{"radius", 1.0}, {"subdivisions", 4.0}}); }

Vec3d centroid(const TriMesh& mesh, FaceHandle f) {
  Vec3d c(0, 0, 0);
  for (const VertexHandle v : mesh.fv_range(f)) c += mesh.point(v);
  return c / 3.0;
}

//! 24 scale ids on the sphere: 12 longitude sectors times two hemispheres,
//! with the band |y| < 0.2 left as kept surface (-1).
std::vector<int> sector_ids(const TriMesh& mesh) {
  std::vector<int> ids;
  for (const FaceHandle f : mesh.faces()) {
    const Vec3d c = centroid(mesh, f);
    if (std::abs(c[1]) < 0.2) {
      ids.push_back(-1);
      continue;
    }
    const double angle = std::atan2(c[2], c[0]) + kPi;  // 0 .. 2 pi
    const int sector = std::min(11, static_cast<int>(angle / (2 * kPi / 12)));
    ids.push_back(sector + (c[1] > 0 ? 12 : 0));
  }
  return ids;
}

MeshData with_scale_ids(const TriMesh& mesh, const std::vector<int>& ids) {
  MeshData data;
  data.mesh = mesh;
  data.face_properties[kScaleIdProperty].assign(ids.begin(), ids.end());
  return data;
}

RenderOptions small(int width = 400, int height = 300) {
  RenderOptions o;
  o.width = width;
  o.height = height;
  return o;
}

TEST(Render, ScaleColorsAreStablePastelAndDistinct) {
  std::set<Rgb8> distinct;
  for (int id = 0; id < 10000; ++id) {
    const Rgb8 c = scale_color(id);
    EXPECT_EQ(c, scale_color(id));
    const int hi = std::max({c[0], c[1], c[2]}), lo = std::min({c[0], c[1], c[2]});
    EXPECT_GE(hi, 215) << id;  // light ...
    EXPECT_GE(lo, 105) << id;  // ... and not saturated
    EXPECT_NE(c, scale_color(-1)) << id;
    distinct.insert(c);
  }
  EXPECT_GE(distinct.size(), 9900u);
  EXPECT_EQ(scale_color(-1), scale_color(-7));  // every id < 0 is the kept surface
  EXPECT_NE(proxy_color(0), proxy_color(1));
}

TEST(Render, FramedSphereCoversTheDiscTheCameraPredicts) {
  TempDir dir;
  const TriMesh sphere = unit_sphere();
  const fs::path mesh = dir / "sphere.ply";
  write_mesh(mesh, sphere);
  const fs::path png_file = dir / "sphere.png";
  const auto r = scales_cli("render " + quoted(mesh) + " -o " + quoted(png_file) + " --width 400 --height 300 -q");
  ASSERT_EQ(r.code, 0) << r.output;
  const Png png = read_png(png_file);
  ASSERT_EQ(png.width, 400);
  ASSERT_EQ(png.height, 300);
  const Rgb8 white{255, 255, 255};
  for (const auto& [x, y] : {std::pair{0, 0}, {399, 0}, {0, 299}, {399, 299}})
    EXPECT_EQ(png.at(x, y), (std::array<std::uint8_t, 3>{255, 255, 255})) << x << "," << y;

  // The silhouette of a sphere of radius 1 seen from distance d is a disc of
  // angular radius asin(1/d); on the picture its radius is tan of that over
  // tan(fov/2), in half-heights.
  const Camera camera = frame_camera(sphere, small());
  const double d = camera.eye.norm();
  const double r_px = std::tan(std::asin(1.0 / d)) / std::tan(camera.fov_y_degrees * kPi / 360) * 150.0;
  const double expected = kPi * r_px * r_px / (400.0 * 300.0);
  EXPECT_NEAR(r_px, 0.95 * 150, 1.5);  // the framing fills 95 % of the height
  EXPECT_NEAR(coverage(png, white), expected, 0.015 * expected);  // measured +0.5 %: the anti-aliased rim
  // Only the uniform colour (and its blend into the white background) appears.
  const auto none = pixels_per_color(png, {{0, uniform_color()}}, 0.004);
  EXPECT_GE(none.at(0), 0.97 * coverage(png, white) * 400 * 300);
}

TEST(Render, FramingCentresAndFillsLopsidedMeshes) {
  const TriMesh mesh = make_builtin_shape("bent_cylinder", {});
  for (const auto& [az, el] : {std::pair{30.0, 20.0}, {-75.0, 50.0}, {180.0, -90.0}}) {
    RenderOptions o = small();
    o.azimuth_degrees = az;
    o.elevation_degrees = el;
    const Camera c = frame_camera(mesh, o);
    EXPECT_NEAR(OpenMesh::dot(c.right, c.up), 0, 1e-12);
    EXPECT_NEAR(OpenMesh::dot(c.up, c.back), 0, 1e-12);
    EXPECT_NEAR(OpenMesh::cross(c.right, c.up).norm(), 1, 1e-12);
    const double ty = std::tan(c.fov_y_degrees * kPi / 360), tx = ty * c.aspect;
    double x_lo = 1e9, x_hi = -1e9, y_lo = 1e9, y_hi = -1e9;
    for (const VertexHandle v : mesh.vertices()) {
      const Vec3d q = mesh.point(v) - c.eye;
      const double depth = -OpenMesh::dot(q, c.back);
      ASSERT_GT(depth, c.near_plane);
      ASSERT_LT(depth, c.far_plane);
      const double x = OpenMesh::dot(q, c.right) / depth / tx, y = OpenMesh::dot(q, c.up) / depth / ty;
      x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x), y_lo = std::min(y_lo, y), y_hi = std::max(y_hi, y);
    }
    // Inside 95 % of the frame, touching it on one axis, centred on both.
    EXPECT_LE(std::max({-x_lo, x_hi, -y_lo, y_hi}), 0.95 + 1e-9) << az << "," << el;
    EXPECT_GE(std::max(x_hi - x_lo, y_hi - y_lo), 2 * 0.95 - 0.03) << az << "," << el;
    EXPECT_NEAR(x_lo + x_hi, 0, 0.005) << az << "," << el;
    EXPECT_NEAR(y_lo + y_hi, 0, 0.005) << az << "," << el;
  }
}

TEST(Render, EachScaleIdGetsItsOwnColour) {
  const TriMesh sphere = unit_sphere();
  const std::vector<int> ids = sector_ids(sphere);
  const Png png = from_image(render_mesh(with_scale_ids(sphere, ids), small()));
  std::map<int, Rgb8> colors;
  for (int id = -1; id < 24; ++id) colors[id] = scale_color(id);
  // Count only ids whose colour no other id shares (a hash may bring two close).
  const double tol = 0.004;
  std::set<int> unique;
  for (const auto& [id, c] : colors) {
    bool alone = true;
    for (const auto& [other, oc] : colors) alone = alone && (other == id || distance(chroma(c), chroma(oc)) > 3 * tol);
    if (alone) unique.insert(id);
  }
  ASSERT_GE(unique.size(), 16u);
  const auto count = pixels_per_color(png, colors, tol);
  int seen = 0;
  for (const int id : unique) seen += count.count(id) && count.at(id) >= 300 ? 1 : 0;
  // About half of the 24 sectors face the camera at (30, 20).
  EXPECT_GE(seen, 8);
  EXPECT_GE(count.count(-1) ? count.at(-1) : 0, 300);  // the kept band, skin-coloured
}

TEST(Render, RegionDumpsAreColouredByRegion) {
  // A region dump as `scales run --dump-regions` writes it: the sectors as
  // regions, the band outside the growth region (-1).
  test::TempDir dir;
  Regions regions;
  regions.surface = unit_sphere();
  regions.face_region = sector_ids(regions.surface);
  const fs::path dump = dir / "regions.ply";
  write_regions_ply(dump, regions);
  const MeshData data = read_mesh(dump);
  ASSERT_TRUE(data.face_properties.count(kRegionIdProperty));

  std::map<int, Rgb8> colors;
  for (int id = -1; id < 24; ++id) colors[id] = region_color(id);
  EXPECT_EQ(region_color(-1), uniform_color());
  EXPECT_EQ(region_color(5), region_color(5));
  // The regions whose colour no other shares, as for scales above.
  const double tol = 0.004;
  std::set<int> unique;
  for (const auto& [id, c] : colors) {
    bool alone = true;
    for (const auto& [other, oc] : colors) alone = alone && (other == id || distance(chroma(c), chroma(oc)) > 3 * tol);
    if (alone && id >= 0) unique.insert(id);
  }
  ASSERT_GE(unique.size(), 16u);
  RenderOptions o = small();
  o.color_by = ColorBy::region;
  const Png png = from_image(render_mesh(data, o));
  const auto count = pixels_per_color(png, colors, tol);
  int seen = 0;
  for (const int id : unique) seen += count.count(id) && count.at(id) >= 300 ? 1 : 0;
  EXPECT_GE(seen, 8);
  // Automatic colouring picks the regions of a dump (it has no scale ids).
  EXPECT_EQ(from_image(render_mesh(data, small())).rgb, png.rgb);

  // Through the command line; a mesh without region ids is refused (65).
  const auto ok = scales_cli("render " + quoted(dump) + " -o " + quoted(dir / "r.png") +
                             " --width 400 --height 300 --color-by region");
  ASSERT_EQ(ok.code, 0) << ok.output;
  EXPECT_EQ(read_png(dir / "r.png").rgb, png.rgb);
  const fs::path plain = dir / "plain.obj";
  write_mesh(plain, unit_sphere());
  const auto refused = scales_cli("render " + quoted(plain) + " -o " + quoted(dir / "p.png") + " --color-by region");
  EXPECT_EQ(refused.code, 65) << refused.output;
  EXPECT_NE(refused.output.find("--dump-regions"), std::string::npos) << refused.output;
}

TEST(Render, ViewDirectionsFollowTheUpAxis) {
  const TriMesh sphere = unit_sphere();
  struct Case {
    int up;
    double az, el;
    int axis;  // the coordinate whose sign decides which half the eye sees
  };
  // up y: elevation 90 looks down from +y; azimuth 90 from +x, azimuth 0 from +z.
  // up z: azimuth 0 from +x; up x: azimuth 0 from +y.
  for (const Case& k : {Case{1, 0, 90, 1}, Case{1, 0, -90, 1}, Case{1, 90, 0, 0}, Case{1, 0, 0, 2},
                        Case{1, 180, 0, 2}, Case{2, 0, 0, 0}, Case{2, 0, 90, 2}, Case{0, 0, 0, 1}}) {
    std::vector<int> ids;
    for (const FaceHandle f : sphere.faces()) ids.push_back(centroid(sphere, f)[k.axis] > 0 ? 1 : 2);
    RenderOptions o = small(200, 150);
    o.up_axis = k.up;
    o.azimuth_degrees = k.az;
    o.elevation_degrees = k.el;
    const Png png = from_image(render_mesh(with_scale_ids(sphere, ids), o));
    const auto count = pixels_per_color(png, {{1, scale_color(1)}, {2, scale_color(2)}}, 0.004);
    const bool positive = k.el == 90 || (k.el == 0 && k.az == 0) || (k.el == 0 && k.az == 90);
    const int seen = positive ? 1 : 2, hidden = positive ? 2 : 1;
    EXPECT_GT(count.count(seen) ? count.at(seen) : 0, 5000) << k.up << " " << k.az << "," << k.el;
    EXPECT_EQ(count.count(hidden) ? count.at(hidden) : 0, 0) << k.up << " " << k.az << "," << k.el;
  }
}

TEST(Render, OpenMeshesAreLitOnBothSides) {
  // The plate proxy is open, its skirt flat at z = 0: seen straight from
  // above (front faces) and from below (back faces) it must be equally bright,
  // far above the ambient-only level a one-sided light model gives the back.
  MeshData data;
  data.mesh = make_builtin_proxy("plate").mesh;
  double mean[2] = {0, 0};
  for (const int side : {0, 1}) {
    RenderOptions o = small(200, 150);
    o.up_axis = 2;
    o.elevation_degrees = side == 0 ? 90 : -90;
    const Png png = from_image(render_mesh(data, o));
    double sum = 0;
    int n = 0;
    for (int y = 0; y < png.height; ++y)
      for (int x = 0; x < png.width; ++x)
        if (const auto c = png.at(x, y); !is_background(c, o.background)) sum += c[2], ++n;
    ASSERT_GT(n, 5000);
    mean[side] = sum / n;
  }
  const double lit_full = uniform_color()[2];  // the blue channel, fully lit
  EXPECT_GT(mean[0], 0.75 * lit_full);
  EXPECT_GT(mean[1], 0.75 * lit_full);
  EXPECT_NEAR(mean[0], mean[1], 0.03 * lit_full);
}

TEST(Render, ObjScaleGroupsAreScaleIds) {
  TempDir dir;
  const TriMesh sphere = unit_sphere();
  const std::vector<int> ids = sector_ids(sphere);
  FaceAttributes attributes;
  attributes.scale_id = ids;
  write_mesh(dir / "sphere.obj", sphere, attributes);
  const MeshData back = read_mesh(dir / "sphere.obj");
  const auto read_ids = face_scale_ids(back);
  ASSERT_TRUE(read_ids.has_value());
  EXPECT_EQ(*read_ids, ids);
  MeshData plain;
  plain.mesh = sphere;
  EXPECT_FALSE(face_scale_ids(plain).has_value());
}

TEST(Render, PipelineOutputShowsManyScales) {
  TempDir dir;
  const fs::path mesh = dir / "example_sphere.ply";
  const auto run = scales_cli("run " + quoted(test::source_path("configs/example_sphere.yaml")) + " -o " +
                              quoted(mesh) + " --no-progress -q");
  ASSERT_EQ(run.code, 0) << run.output;
  const fs::path png_file = dir / "example_sphere.png";
  const auto r = scales_cli("render " + quoted(mesh) + " -o " + quoted(png_file) + " --width 600 --height 450 -q");
  ASSERT_EQ(r.code, 0) << r.output;
  const Png png = read_png(png_file);
  ASSERT_EQ(png.width, 600);
  const auto ids = face_scale_ids(read_mesh(mesh));
  ASSERT_TRUE(ids.has_value());
  std::map<int, Rgb8> colors;
  for (const int id : *ids) colors[id] = scale_color(id);
  ASSERT_GE(colors.size(), 60u);
  const auto count = pixels_per_color(png, colors, 0.003);
  int seen = 0;
  for (const auto& [id, n] : count) seen += id >= 0 && n >= 100 ? 1 : 0;
  EXPECT_GE(seen, 30);
}

TEST(Render, SameBytesForAnyRasterizerThreadCount) {
  TempDir dir;
  const TriMesh sphere = unit_sphere();
  FaceAttributes attributes;
  attributes.scale_id = sector_ids(sphere);
  const fs::path mesh = dir / "sphere.ply";
  write_mesh(mesh, sphere, attributes);
  const std::string args = "render " + quoted(mesh) + " --width 320 --height 240 --wireframe -q -o ";
  ASSERT_EQ(scales_cli(args + quoted(dir / "one.png"), "LP_NUM_THREADS=1").code, 0);
  ASSERT_EQ(scales_cli(args + quoted(dir / "four.png"), "LP_NUM_THREADS=4").code, 0);
  ASSERT_EQ(scales_cli(args + quoted(dir / "again.png")).code, 0);
  const std::string one = test::read_bytes(dir / "one.png");
  EXPECT_GT(one.size(), 1000u);
  EXPECT_EQ(one, test::read_bytes(dir / "four.png"));
  EXPECT_EQ(one, test::read_bytes(dir / "again.png"));
}

TEST(Render, BadInputsKeepTheOldPicture) {
  TempDir dir;
  const fs::path out = dir / "out.png";
  const std::string old = "an older picture";
  dir.write("out.png", old);
  auto entries = [&] {
    int n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++n;
    return n;
  };

  const auto missing = scales_cli("render " + quoted(dir / "nothing.ply") + " -o " + quoted(out));
  EXPECT_EQ(missing.code, 66) << missing.output;
  const fs::path garbage = dir.write("garbage.ply", "ply\nformat ascii 1.0\nelement vertex 2\nend_header\n1 2\n");
  const auto bad = scales_cli("render " + quoted(garbage) + " -o " + quoted(out));
  EXPECT_EQ(bad.code, 65) << bad.output;
  EXPECT_EQ(test::read_bytes(out), old);

  // Options: not a .png, bad numbers, ids the mesh does not have.
  const fs::path mesh = dir / "sphere.obj";
  write_mesh(mesh, unit_sphere());
  EXPECT_EQ(scales_cli("render " + quoted(mesh) + " -o " + quoted(dir / "out.jpg")).code, 64);
  EXPECT_EQ(scales_cli("render " + quoted(mesh) + " -o " + quoted(out) + " --view 30").code, 64);
  EXPECT_EQ(scales_cli("render " + quoted(mesh) + " -o " + quoted(out) + " --look-at 1,x,2").code, 64);
  EXPECT_EQ(scales_cli("render " + quoted(mesh) + " -o " + quoted(out) + " --width 0").code, 64);
  const auto no_ids = scales_cli("render " + quoted(mesh) + " -o " + quoted(out) + " --color-by scale");
  EXPECT_EQ(no_ids.code, 65) << no_ids.output;
  EXPECT_NE(no_ids.output.find("scale ids"), std::string::npos) << no_ids.output;
  EXPECT_EQ(scales_cli("render " + quoted(mesh) + " -o " + quoted(out) + " --color-by proxy").code, 65);
  EXPECT_EQ(scales_cli("render " + quoted(mesh) + " -o " + quoted(dir / "no" / "such" / "dir.png")).code, 73);
  // No usable OSMesa driver: exit 70 with a message naming OSMesa.
  const auto no_gl = scales_cli("render " + quoted(mesh) + " -o " + quoted(out), "GALLIUM_DRIVER=none");
  EXPECT_EQ(no_gl.code, 70) << no_gl.output;
  EXPECT_NE(no_gl.output.find("OSMesa"), std::string::npos) << no_gl.output;
  EXPECT_EQ(test::read_bytes(out), old);
  EXPECT_EQ(entries(), 3);  // out.png, garbage.ply, sphere.obj: and no temporary left behind

  // Success replaces it: a valid picture in the asked size and background.
  const auto ok = scales_cli("render " + quoted(mesh) + " -o " + quoted(out) +
                             " --width 64 --height 48 --background=#102030 --view=-30,-10 --zoom 0.5");
  ASSERT_EQ(ok.code, 0) << ok.output;
  const Png png = read_png(out);
  ASSERT_EQ(png.width, 64);
  ASSERT_EQ(png.height, 48);
  EXPECT_EQ(png.at(0, 0), (std::array<std::uint8_t, 3>{0x10, 0x20, 0x30}));
  EXPECT_EQ(entries(), 3);
}

}  // namespace
}  // namespace scales
