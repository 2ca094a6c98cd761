// Pictures of meshes with OSMesa (Mesa's off-screen software OpenGL) and
// libpng. Fixed-function GL: the mesh goes to GL as flat vertex arrays (three
// corners per triangle, so a face keeps its own colour and its creases), drawn
// with glDrawArrays in chunks; the supersampled RGBA buffer is box-filtered to
// the picture size. The GL and PNG headers stay in this file; libOSMesa is
// opened at the first picture (load_osmesa).

#include "engine/render/render.h"

#include "engine/core/errors.h"

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <png.h>
#include <dlfcn.h>
#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <csetjmp>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <new>
#include <string>
#include <utility>

namespace scales {
namespace {

// OSMesa is opened when the first picture is drawn, not linked: it brings in
// Mesa's LLVM, whose loading cost every start of `scales` 60 ms (twice a run,
// which re-executes itself for its allocator, engine/system/memory.h) for a command
// most runs never use. Each GL and OSMesa entry point used here is looked up
// once by name; these pointers shadow the headers' declarations in this file.
#define SCALES_OSMESA_FUNCTIONS(X) \
  X(OSMesaCreateContextExt) X(OSMesaMakeCurrent) X(OSMesaDestroyContext) X(OSMesaGetIntegerv) X(glClear) \
  X(glClearColor) X(glColor3ub) X(glColorMaterial) X(glColorPointer) X(glDepthFunc) X(glDisable) \
  X(glDisableClientState) X(glDrawArrays) X(glEnable) X(glEnableClientState) X(glFinish) X(glFrustum) \
  X(glGetError) X(glLightModelfv) X(glLightModeli) X(glLightfv) X(glLineWidth) X(glLoadIdentity) \
  X(glLoadMatrixd) X(glMaterialfv) X(glMatrixMode) X(glNormalPointer) X(glPolygonMode) X(glPolygonOffset) \
  X(glShadeModel) X(glVertexPointer) X(glViewport)
#define SCALES_DECLARE_POINTER(name) decltype(&::name) name = nullptr;
SCALES_OSMESA_FUNCTIONS(SCALES_DECLARE_POINTER)
#undef SCALES_DECLARE_POINTER

//! Opens libOSMesa and fills the pointers, once. \throw InternalError naming
//! what is missing.
void load_osmesa() {
  static std::once_flag once;
  static std::string error;
  std::call_once(once, [] {
    void* library = ::dlopen("libOSMesa.so.8", RTLD_NOW | RTLD_LOCAL);
    if (!library) library = ::dlopen("libOSMesa.so", RTLD_NOW | RTLD_LOCAL);
    if (!library) {
      const char* why = ::dlerror();
      error = why ? why : "libOSMesa.so.8 not found";
      return;
    }
#define SCALES_LOAD_POINTER(name)                                            \
  name = reinterpret_cast<decltype(name)>(::dlsym(library, #name));           \
  if (!name && error.empty()) error = std::string("it has no ") + #name;
    SCALES_OSMESA_FUNCTIONS(SCALES_LOAD_POINTER)
#undef SCALES_LOAD_POINTER
  });
  if (!error.empty())
    throw InternalError("OSMesa: cannot load Mesa's off-screen OpenGL library (" + error +
                        "; install libosmesa6)");
}

constexpr double kPi = 3.14159265358979323846;
constexpr double kFrameFill = 0.95;  //!< share of the picture the framed mesh spans at zoom 1
constexpr GLsizei kChunkCorners = 3 * (1 << 19);  //!< corners per glDrawArrays call

double radians(double degrees) { return degrees * kPi / 180.0; }

//! splitmix64: a well-mixed 64-bit hash, so neighbouring ids get unrelated colours.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

//! Uniform number in [0, 1) from 16 bits of `bits` starting at `shift`.
double unit(std::uint64_t bits, int shift) { return static_cast<double>((bits >> shift) & 0xffff) / 65536.0; }

Rgb8 hsv(double h, double s, double v) {
  const double hh = 6.0 * (h - std::floor(h));
  const int sector = static_cast<int>(hh) % 6;
  const double f = hh - std::floor(hh);
  const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = v, g = t, b = p;
  switch (sector) {
    case 0: r = v; g = t; b = p; break;
    case 1: r = q; g = v; b = p; break;
    case 2: r = p; g = v; b = t; break;
    case 3: r = p; g = q; b = v; break;
    case 4: r = t; g = p; b = v; break;
    default: r = v; g = p; b = q; break;
  }
  auto byte = [](double c) { return static_cast<std::uint8_t>(std::lround(std::clamp(c, 0.0, 1.0) * 255.0)); };
  return {byte(r), byte(g), byte(b)};
}

void check_options(const RenderOptions& o) {
  auto fail = [](const std::string& what) { throw UsageError("render: " + what); };
  if (o.width < 1 || o.width > 16384 || o.height < 1 || o.height > 16384)
    fail("the picture size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
         " is out of range (1 .. 16384 each way)");
  if (o.supersample < 1 || o.supersample > 8) fail("supersample must be 1 .. 8");
  if (!(o.crease_degrees >= 0 && o.crease_degrees <= 180)) fail("the crease angle must be 0 .. 180 degrees");
  if (!(o.elevation_degrees >= -90 && o.elevation_degrees <= 90)) fail("the elevation must be -90 .. 90 degrees");
  if (!std::isfinite(o.azimuth_degrees)) fail("the azimuth must be a finite number of degrees");
  if (o.up_axis < 0 || o.up_axis > 2) fail("the up axis must be x, y or z");
  if (!(o.zoom > 0 && o.zoom <= 1000)) fail("zoom must be > 0 and <= 1000");
  if (!(o.fov_degrees >= 1 && o.fov_degrees <= 150)) fail("the field of view must be 1 .. 150 degrees");
  if (o.look_at && !(std::isfinite((*o.look_at)[0]) && std::isfinite((*o.look_at)[1]) &&
                     std::isfinite((*o.look_at)[2])))
    fail("--look-at must be three finite numbers");
}

//! Per face, the colour the options ask for. \throw InvalidInput when the
//! mesh lacks the ids that colouring needs.
std::vector<Rgb8> face_colors(const MeshData& data, const RenderOptions& options, const std::string& name,
                              ColorBy& used) {
  const std::size_t n = data.mesh.n_faces();
  const std::optional<std::vector<int>> scale_ids = face_scale_ids(data);
  used = options.color_by;
  const auto region_ids = data.face_properties.find(kRegionIdProperty);
  const bool has_regions = region_ids != data.face_properties.end();
  if (used == ColorBy::automatic) used = scale_ids ? ColorBy::scale : has_regions ? ColorBy::region : ColorBy::none;
  std::vector<Rgb8> colors(n, uniform_color());
  if (used == ColorBy::scale) {
    if (!scale_ids)
      throw InvalidInput(name + ": --color-by scale: the mesh has no scale ids (PLY face property " +
                         kScaleIdProperty + " or OBJ groups scale_<id>)");
    for (std::size_t f = 0; f < n; ++f) colors[f] = scale_color((*scale_ids)[f]);
  } else if (used == ColorBy::proxy) {
    const auto it = data.face_properties.find(kProxyIdProperty);
    if (it == data.face_properties.end())
      throw InvalidInput(name + ": --color-by proxy: the mesh has no PLY face property " +
                         std::string(kProxyIdProperty));
    for (std::size_t f = 0; f < n; ++f)
      colors[f] = scale_ids && (*scale_ids)[f] < 0 ? scale_color(-1)
                                                   : proxy_color(static_cast<int>(std::lround(it->second[f])));
  } else if (used == ColorBy::region) {
    if (!has_regions)
      throw InvalidInput(name + ": --color-by region: the mesh has no PLY face property " +
                         std::string(kRegionIdProperty) + " (write one with scales run --dump-regions FILE.ply)");
    for (std::size_t f = 0; f < n; ++f) colors[f] = region_color(static_cast<int>(std::lround(region_ids->second[f])));
  }
  return colors;
}

//! The flat arrays GL draws: per corner (3 per face, in the face's vertex
//! order) a position relative to `origin`, a unit normal and a colour.
struct CornerArrays {
  std::vector<GLfloat> position, normal;
  std::vector<GLubyte> color;
};

CornerArrays corner_arrays(const TriMesh& mesh, const std::vector<Rgb8>& colors, const RenderOptions& options,
                           const Vec3d& origin) {
  const std::size_t n = mesh.n_faces();
  // Face normals: area-weighted for the averages, unit for the crease test.
  std::vector<Vec3d> area_normal(n), unit_normal(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t f = range.begin(); f != range.end(); ++f) {
      std::array<Vec3d, 3> p;
      int k = 0;
      for (const VertexHandle v : mesh.fv_range(FaceHandle(static_cast<int>(f)))) p[k++] = mesh.point(v);
      const Vec3d c = OpenMesh::cross(p[1] - p[0], p[2] - p[0]);
      const double len = c.norm();
      area_normal[f] = c;
      unit_normal[f] = len > 0 ? c / len : Vec3d(0, 0, 0);
    }
  });

  CornerArrays out;
  out.position.resize(9 * n);
  out.normal.resize(9 * n);
  out.color.resize(9 * n);
  const bool smooth = options.shading == Shading::smooth;
  const double cos_crease = std::cos(radians(options.crease_degrees));
  // Each face writes only its own three corner slots: no order dependence.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t f = range.begin(); f != range.end(); ++f) {
      const FaceHandle fh(static_cast<int>(f));
      const Vec3d& nf = unit_normal[f];
      int k = 0;
      for (const VertexHandle v : mesh.fv_range(fh)) {
        Vec3d normal = nf;
        if (smooth && nf.sqrnorm() > 0) {
          Vec3d sum(0, 0, 0);
          for (const FaceHandle g : mesh.vf_range(v))
            if (OpenMesh::dot(unit_normal[g.idx()], nf) >= cos_crease) sum += area_normal[g.idx()];
          const double len = sum.norm();
          if (len > 0) normal = sum / len;
        }
        const Vec3d p = mesh.point(v) - origin;
        const std::size_t c = 9 * f + 3 * static_cast<std::size_t>(k);
        for (int i = 0; i < 3; ++i) {
          out.position[c + i] = static_cast<GLfloat>(p[i]);
          out.normal[c + i] = static_cast<GLfloat>(normal[i]);
          out.color[c + i] = colors[f][i];
        }
        ++k;
      }
    }
  });
  return out;
}

//! Owns the OSMesa context; destroys it on every path out of render_mesh.
class OffscreenContext {
public:
  OffscreenContext() {
    load_osmesa();
    // Mesa 22's OSMesa crashes inside OSMesaCreateContextExt when GALLIUM_DRIVER
    // names a driver it cannot load; refuse with a message instead.
    if (const char* driver = std::getenv("GALLIUM_DRIVER");
        driver && *driver && std::string(driver) != "llvmpipe" && std::string(driver) != "softpipe")
      throw InternalError(std::string("OSMesa: GALLIUM_DRIVER=") + driver +
                          " is not a software driver OSMesa can use (llvmpipe or softpipe)");
    context_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
    if (!context_)
      throw InternalError("OSMesa: cannot create an off-screen OpenGL context (OSMesaCreateContextExt failed; "
                          "check that Mesa's libOSMesa and its software driver are installed)");
  }
  ~OffscreenContext() { OSMesaDestroyContext(context_); }
  OffscreenContext(const OffscreenContext&) = delete;
  OffscreenContext& operator=(const OffscreenContext&) = delete;

  //! Makes `buffer` (RGBA bytes, width x height) the colour buffer.
  void bind(std::vector<GLubyte>& buffer, int width, int height) {
    if (!OSMesaMakeCurrent(context_, buffer.data(), GL_UNSIGNED_BYTE, width, height))
      throw InternalError("OSMesa: cannot bind a " + std::to_string(width) + "x" + std::to_string(height) +
                          " off-screen buffer (OSMesaMakeCurrent failed)");
  }

private:
  OSMesaContext context_ = nullptr;
};

//! Column-major view matrix of `camera` with positions relative to `origin`.
std::array<GLdouble, 16> view_matrix(const Camera& camera, const Vec3d& origin) {
  const Vec3d eye = camera.eye - origin;
  const Vec3d& r = camera.right;
  const Vec3d& u = camera.up;
  const Vec3d& b = camera.back;
  return {r[0], u[0], b[0], 0,  //
          r[1], u[1], b[1], 0,  //
          r[2], u[2], b[2], 0,  //
          -OpenMesh::dot(r, eye), -OpenMesh::dot(u, eye), -OpenMesh::dot(b, eye), 1};
}

//! Three directional lights fixed to the camera (a key light from the upper
//! left, a weaker fill from the right, a faint headlight so any surface that
//! faces the eye reads, e.g. the underside of an open mesh) and an ambient
//! term, white, with no specular: a face's hue stays its id colour, only its
//! brightness changes. The sum stays below 1 (0.97 at most) so no colour saturates.
void set_lights() {
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  const GLfloat no_light[4] = {0, 0, 0, 1};
  const GLfloat ambient[4] = {0.32f, 0.32f, 0.32f, 1};
  glLightModelfv(GL_LIGHT_MODEL_AMBIENT, ambient);
  glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
  const GLfloat key_dir[4] = {-0.45f, 0.60f, 0.66f, 0};
  const GLfloat key[4] = {0.50f, 0.50f, 0.50f, 1};
  const GLfloat fill_dir[4] = {0.75f, -0.20f, 0.63f, 0};
  const GLfloat fill[4] = {0.18f, 0.18f, 0.18f, 1};
  const GLfloat head_dir[4] = {0, 0, 1, 0};
  const GLfloat head[4] = {0.14f, 0.14f, 0.14f, 1};
  // A diffuse directional light each: key, fill and a head light.
  const std::array<std::pair<const GLfloat*, const GLfloat*>, 3> lights = {
      {{key_dir, key}, {fill_dir, fill}, {head_dir, head}}};
  for (int i = 0; i < 3; ++i) {
    const GLenum light = GL_LIGHT0 + i;
    glLightfv(light, GL_POSITION, lights[i].first);
    glLightfv(light, GL_DIFFUSE, lights[i].second);
    glLightfv(light, GL_AMBIENT, no_light);
    glLightfv(light, GL_SPECULAR, no_light);
    glEnable(light);
  }
  glEnable(GL_LIGHTING);
  const GLfloat black[4] = {0, 0, 0, 1};
  glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, black);
  glMaterialfv(GL_FRONT_AND_BACK, GL_EMISSION, black);
  glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
  glEnable(GL_COLOR_MATERIAL);
}

void draw_chunks(GLsizei corners) {
  for (GLsizei first = 0; first < corners; first += kChunkCorners)
    glDrawArrays(GL_TRIANGLES, first, std::min(kChunkCorners, corners - first));
}

void check_gl(const char* what) {
  const GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  if (e == GL_OUT_OF_MEMORY) throw InternalError(std::string("OSMesa: out of memory while ") + what);
  throw InternalError(std::string("OSMesa: OpenGL error 0x") + [&] {
    char b[16];
    std::snprintf(b, sizeof b, "%04x", static_cast<unsigned>(e));
    return std::string(b);
  }() + " while " + what);
}

//! Averages `factor` x `factor` blocks of the bottom-up RGBA buffer into top-down RGB.
Image box_filter(const std::vector<GLubyte>& buffer, int width, int height, int factor) {
  Image image;
  image.width = width;
  image.height = height;
  image.rgb.resize(static_cast<std::size_t>(width) * height * 3);
  const std::size_t big_width = static_cast<std::size_t>(width) * factor;
  const std::size_t big_height = static_cast<std::size_t>(height) * factor;
  const unsigned area = static_cast<unsigned>(factor * factor);
  tbb::parallel_for(0, height, [&](int y) {
    for (int x = 0; x < width; ++x) {
      unsigned sum[3] = {0, 0, 0};
      for (int j = 0; j < factor; ++j) {
        const std::size_t row = big_height - 1 - (static_cast<std::size_t>(y) * factor + j);
        const GLubyte* p = buffer.data() + (row * big_width + static_cast<std::size_t>(x) * factor) * 4;
        for (int i = 0; i < factor; ++i, p += 4)
          for (int c = 0; c < 3; ++c) sum[c] += p[c];
      }
      std::uint8_t* out = image.rgb.data() + (static_cast<std::size_t>(y) * width + x) * 3;
      for (int c = 0; c < 3; ++c) out[c] = static_cast<std::uint8_t>((sum[c] + area / 2) / area);
    }
  });
  return image;
}

void png_append(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  try {
    out->append(reinterpret_cast<const char*>(data), length);
  } catch (const std::bad_alloc&) {
    png_error(png, "out of memory");
  }
}

void png_flush(png_structp) {}

const char* color_by_name(ColorBy c) {
  switch (c) {
    case ColorBy::scale: return "scale";
    case ColorBy::proxy: return "proxy";
    case ColorBy::region: return "region";
    case ColorBy::none: return "none";
    default: return "auto";
  }
}

}  // namespace

Rgb8 scale_color(int id) {
  if (id < 0) return {214, 190, 160};  // the kept surface: a neutral skin tone
  const std::uint64_t h = mix(static_cast<std::uint64_t>(static_cast<std::uint32_t>(id)));
  return hsv(unit(h, 0), 0.28 + 0.22 * unit(h, 16), 0.86 + 0.12 * unit(h, 32));
}

Rgb8 proxy_color(int id) {
  static const Rgb8 palette[] = {{128, 170, 226}, {240, 160, 104}, {140, 204, 140}, {214, 140, 196},
                                 {226, 206, 110}, {130, 204, 210}, {190, 160, 230}, {230, 130, 130}};
  if (id >= 0 && id < static_cast<int>(std::size(palette))) return palette[id];
  const std::uint64_t h = mix(0x5ca1e5ULL + static_cast<std::uint64_t>(static_cast<std::uint32_t>(id)));
  return hsv(unit(h, 0), 0.45, 0.88);
}

Rgb8 region_color(int id) {
  if (id < 0) return uniform_color();
  const std::uint64_t h = mix(0x4e610aULL + static_cast<std::uint64_t>(static_cast<std::uint32_t>(id)));
  return hsv(unit(h, 0), 0.55 + 0.3 * unit(h, 16), 0.7 + 0.25 * unit(h, 32));
}

Rgb8 uniform_color() { return {196, 202, 212}; }

std::optional<std::vector<int>> face_scale_ids(const MeshData& data) {
  const std::size_t n = data.mesh.n_faces();
  if (const auto it = data.face_properties.find(kScaleIdProperty); it != data.face_properties.end()) {
    std::vector<int> ids(n);
    for (std::size_t f = 0; f < n; ++f) ids[f] = static_cast<int>(std::lround(it->second[f]));
    return ids;
  }
  std::vector<int> ids(n, -1);
  bool any = false;
  for (const auto& [group, faces] : data.face_groups) {
    if (group.rfind("scale_", 0) != 0 || group.size() == 6) continue;
    char* end = nullptr;
    const long id = std::strtol(group.c_str() + 6, &end, 10);
    if (*end != '\0' || id < 0 || id > std::numeric_limits<int>::max()) continue;
    for (const int f : faces) ids[static_cast<std::size_t>(f)] = static_cast<int>(id);
    any = true;
  }
  if (!any) return std::nullopt;
  return ids;
}

Camera frame_camera(const TriMesh& mesh, const RenderOptions& options) {
  if (mesh.n_vertices() == 0) throw InvalidInput("render: the mesh has no vertices");
  Vec3d lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (const VertexHandle v : mesh.vertices()) {
    lo.minimize(mesh.point(v));
    hi.maximize(mesh.point(v));
  }
  Camera camera;
  camera.target = options.look_at ? *options.look_at : (lo + hi) * 0.5;
  camera.aspect = static_cast<double>(options.width) / options.height;

  // (A, B, U) cyclic with U the up axis; back = the unit vector towards the eye,
  // up = its derivative in elevation (never parallel to it, even at +-90 degrees).
  const int u_axis = options.up_axis;
  Vec3d a(0, 0, 0), b(0, 0, 0), u(0, 0, 0);
  u[u_axis] = 1;
  a[(u_axis + 1) % 3] = 1;
  b[(u_axis + 2) % 3] = 1;
  const double az = radians(options.azimuth_degrees), el = radians(options.elevation_degrees);
  const Vec3d horizontal = a * std::cos(az) + b * std::sin(az);
  camera.back = horizontal * std::cos(el) + u * std::sin(el);
  camera.up = -horizontal * std::sin(el) + u * std::cos(el);
  camera.right = OpenMesh::cross(camera.up, camera.back);

  // The nearest eye distance d at which every vertex p projects inside the
  // frame: |x| <= fill (d - z) tan(fov_x / 2) and the same for y, with
  // (x, y, z) = p - target in the camera frame.
  const double ty = std::tan(radians(options.fov_degrees) / 2) * kFrameFill;
  const double tx = ty * camera.aspect;
  double d = 0, z_max = 0, z_min = 0, radius = 0;
  auto fit = [&] {
    d = 0;
    z_max = -std::numeric_limits<double>::infinity();
    z_min = -z_max;
    radius = 0;
    for (const VertexHandle v : mesh.vertices()) {
      const Vec3d q = mesh.point(v) - camera.target;
      const double x = OpenMesh::dot(q, camera.right), y = OpenMesh::dot(q, camera.up),
                   z = OpenMesh::dot(q, camera.back);
      d = std::max({d, z + std::abs(x) / tx, z + std::abs(y) / ty});
      z_max = std::max(z_max, z);
      z_min = std::min(z_min, z);
      radius = std::max(radius, q.norm());
    }
    if (radius == 0) radius = 1;  // a single point: any distance frames it
    d = std::max(d, z_max + 0.05 * radius);  // keep the eye clear of the mesh: the near plane needs room
  };
  fit();
  // Without --look-at, move the target in the picture plane so the projected
  // mesh is centred (the bbox centre projects off-centre in perspective and
  // for lopsided shapes), then fit again, until it is centred to 0.1 % of the
  // frame (a few rounds).
  for (int round = 0; round < 8 && !options.look_at; ++round) {
    double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
    for (const VertexHandle v : mesh.vertices()) {
      const Vec3d q = mesh.point(v) - camera.target;
      const double depth = d - OpenMesh::dot(q, camera.back);
      const double x = OpenMesh::dot(q, camera.right) / depth, y = OpenMesh::dot(q, camera.up) / depth;
      x_lo = std::min(x_lo, x);
      x_hi = std::max(x_hi, x);
      y_lo = std::min(y_lo, y);
      y_hi = std::max(y_hi, y);
    }
    if (std::abs(x_lo + x_hi) < 2e-3 * tx && std::abs(y_lo + y_hi) < 2e-3 * ty) break;
    camera.target += (camera.right * (x_lo + x_hi) + camera.up * (y_lo + y_hi)) * (0.5 * d);
    fit();
  }
  camera.eye = camera.target + camera.back * d;
  camera.near_plane = std::max((d - z_max) * 0.9, 1e-6 * radius);
  camera.far_plane = (d - z_min) * 1.1 + 1e-6 * radius;
  camera.fov_y_degrees = 2 * std::atan(std::tan(radians(options.fov_degrees) / 2) / options.zoom) * 180 / kPi;
  return camera;
}

Image render_mesh(const MeshData& data, const RenderOptions& options, const std::string& name) {
  check_options(options);
  const TriMesh& mesh = data.mesh;
  if (mesh.n_faces() == 0) throw InvalidInput(name + ": render: the mesh has no faces");
  if (mesh.n_faces() > static_cast<std::size_t>(std::numeric_limits<GLsizei>::max() / 3))
    throw InvalidInput(name + ": render: too many faces for one OpenGL vertex array");
  const auto start = std::chrono::steady_clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };

  ColorBy used = ColorBy::none;
  const std::vector<Rgb8> colors = face_colors(data, options, name, used);
  const Camera camera = frame_camera(mesh, options);
  const CornerArrays arrays = corner_arrays(mesh, colors, options, camera.target);
  const double prepared = seconds();

  OffscreenContext context;
  std::vector<GLubyte> probe(4);
  context.bind(probe, 1, 1);
  GLint max_width = 0, max_height = 0;
  OSMesaGetIntegerv(OSMESA_MAX_WIDTH, &max_width);
  OSMesaGetIntegerv(OSMESA_MAX_HEIGHT, &max_height);
  if (max_width <= 0) max_width = 4096;
  if (max_height <= 0) max_height = 4096;
  if (options.width > max_width || options.height > max_height)
    throw UsageError("render: the picture size " + std::to_string(options.width) + "x" +
                     std::to_string(options.height) + " exceeds OSMesa's largest buffer " +
                     std::to_string(max_width) + "x" + std::to_string(max_height));
  const int factor = std::max(1, std::min({options.supersample, static_cast<int>(max_width / options.width),
                                           static_cast<int>(max_height / options.height)}));
  if (factor < options.supersample)
    spdlog::warn("render: supersampling lowered from {} to {} (OSMesa's largest buffer is {}x{})",
                 options.supersample, factor, max_width, max_height);
  const int big_width = options.width * factor, big_height = options.height * factor;
  std::vector<GLubyte> buffer;
  try {
    buffer.resize(static_cast<std::size_t>(big_width) * big_height * 4);
  } catch (const std::bad_alloc&) {
    throw InternalError("render: out of memory for a " + std::to_string(big_width) + "x" +
                        std::to_string(big_height) + " OSMesa buffer; lower --supersample");
  }
  context.bind(buffer, big_width, big_height);

  glViewport(0, 0, big_width, big_height);
  const Rgb8& bg = options.background;
  glClearColor(bg[0] / 255.0f, bg[1] / 255.0f, bg[2] / 255.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDisable(GL_CULL_FACE);
  glShadeModel(GL_SMOOTH);
  glEnable(GL_NORMALIZE);

  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  const double top = camera.near_plane * std::tan(radians(camera.fov_y_degrees) / 2);
  glFrustum(-top * camera.aspect, top * camera.aspect, -top, top, camera.near_plane, camera.far_plane);
  set_lights();
  const std::array<GLdouble, 16> view = view_matrix(camera, camera.target);
  glLoadMatrixd(view.data());

  const GLsizei corners = static_cast<GLsizei>(3 * mesh.n_faces());
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_NORMAL_ARRAY);
  glEnableClientState(GL_COLOR_ARRAY);
  glVertexPointer(3, GL_FLOAT, 0, arrays.position.data());
  glNormalPointer(GL_FLOAT, 0, arrays.normal.data());
  glColorPointer(3, GL_UNSIGNED_BYTE, 0, arrays.color.data());
  if (options.wireframe) {
    // Push the filled faces back so the lines on their edges win the depth test.
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.0f, 1.0f);
  }
  draw_chunks(corners);
  check_gl("drawing the faces");
  if (options.wireframe) {
    glDisable(GL_POLYGON_OFFSET_FILL);
    glDisable(GL_LIGHTING);
    glDisableClientState(GL_COLOR_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    glColor3ub(48, 48, 52);
    glLineWidth(static_cast<GLfloat>(std::max(1.0, 0.75 * factor)));
    glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
    draw_chunks(corners);
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    check_gl("drawing the edges");
  }
  glFinish();
  check_gl("finishing the picture");
  const double drawn = seconds();

  Image image = box_filter(buffer, options.width, options.height, factor);
  spdlog::info("render: {} triangles, {}x{} at {}x supersampling, colour by {}: prepare {:.2f} s, draw {:.2f} s, "
               "filter {:.2f} s",
               mesh.n_faces(), options.width, options.height, factor, color_by_name(used), prepared,
               drawn - prepared, seconds() - drawn);
  return image;
}

std::string encode_png(const Image& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3)
    throw InternalError("png: the picture buffer does not match its size");
  std::string out;
  std::vector<png_bytep> rows(static_cast<std::size_t>(image.height));
  for (int y = 0; y < image.height; ++y)
    rows[y] = const_cast<png_bytep>(image.rgb.data() + static_cast<std::size_t>(y) * image.width * 3);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) throw InternalError("libpng: cannot create a PNG writer");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw InternalError("libpng: cannot create a PNG writer");
  }
  // libpng reports errors by longjmp; every object above outlives the jump.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw InternalError("libpng: cannot encode the picture");
  }
  png_set_write_fn(png, &out, png_append, png_flush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 9);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_ALL_FILTERS);
  static char key[] = "Software";
  static char text[] = "scales " SCALES_VERSION;
  png_text software{};
  software.compression = PNG_TEXT_COMPRESSION_NONE;
  software.key = key;
  software.text = text;
  png_set_text(png, info, &software, 1);
  png_write_info(png, info);
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

void write_png(const std::filesystem::path& file, const Image& image) {
  const auto start = std::chrono::steady_clock::now();
  const std::string bytes = encode_png(image);
  spdlog::debug("render: PNG of {} bytes encoded in {:.2f} s", bytes.size(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  write_file_atomically(file, bytes);
}

}  // namespace scales
