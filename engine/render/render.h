#pragma once
//! Pictures of meshes (`scales render`): Mesa's off-screen software OpenGL
//! (OSMesa) draws the mesh into an RGBA buffer at a multiple of the picture
//! size, which is box-filtered down (OSMesa has no multisampling) and written
//! as an 8-bit RGB PNG with libpng. No GL header leaves render.cpp.
//!
//! Faces are coloured by scale (a pastel colour per `scale_id`, the kept
//! surface a skin colour), by proxy, or uniformly; lighting is a key, a fill
//! and a faint head light plus ambient, two-sided so the inside of open
//! meshes reads too.

#include "engine/io/mesh_io.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace scales {

//! How faces are coloured. `automatic`: by scale when the mesh has scale ids
//! (PLY `scale_id`, OBJ `g scale_<id>` groups), by region when it has region
//! ids (a `--dump-regions` PLY), else uniform.
enum class ColorBy { automatic, scale, proxy, region, none };

//! The PLY face property of a region dump (engine/io/dumps.h): -1 outside
//! the growth region.
inline constexpr const char* kRegionIdProperty = "region_id";

//! Smooth: per-corner normals averaged over the faces around the vertex that
//! bend less than the crease angle from the face (scale rims stay sharp).
//! Flat: the face normal.
enum class Shading { smooth, flat };

using Rgb8 = std::array<std::uint8_t, 3>;

struct RenderOptions {
  int width = 1200;             //!< picture width in pixels (1 .. 16384)
  int height = 900;             //!< picture height in pixels (1 .. 16384)
  int supersample = 3;          //!< rendered at this multiple, box-filtered down (1 .. 8;
                                //!< lowered when the buffer would exceed OSMesa's maximum)
  ColorBy color_by = ColorBy::automatic;
  Shading shading = Shading::smooth;
  double crease_degrees = 40;   //!< smooth shading: larger bends stay sharp (0 .. 180)
  bool wireframe = false;       //!< thin dark lines on every triangle edge
  double azimuth_degrees = 30;  //!< eye direction around the up axis (see frame_camera)
  double elevation_degrees = 20;//!< eye height above the plane normal to up (-90 .. 90)
  int up_axis = 1;              //!< 0 x, 1 y, 2 z: the axis that points up in the picture
  double zoom = 1;              //!< > 1 magnifies (narrows the field of view), eye stays put
  double fov_degrees = 30;      //!< vertical field of view before zoom (1 .. 150)
  std::optional<Vec3d> look_at; //!< the point at the picture centre; default the bbox centre
  Rgb8 background{255, 255, 255};
};

//! A perspective camera: an orthonormal right-handed frame (right, up, back;
//! the eye looks along -back), a vertical field of view after zoom, and clip
//! distances that enclose the whole mesh.
struct Camera {
  Vec3d eye, target;
  Vec3d right, up, back;
  double fov_y_degrees = 30;
  double aspect = 4.0 / 3.0;  //!< width / height
  double near_plane = 0.1, far_plane = 10;
};

//! Frames the mesh for a `width` x `height` picture. The eye direction is
//! cos(el) (cos(az) A + sin(az) B) + sin(el) U with U the up axis and (A, B, U)
//! cyclic: up y looks from +z at azimuth 0 (positive azimuth moves the eye
//! towards +x), up z from +x (towards +y), up x from +y (towards +z). The eye
//! distance is the smallest at which every vertex projects inside 95 % of the
//! picture at zoom 1, so the mesh fills the frame whatever its proportions;
//! without `look_at` the target is moved in the picture plane from the bbox
//! centre until the projected mesh is centred.
//! \throw InvalidInput for a mesh without vertices.
Camera frame_camera(const TriMesh& mesh, const RenderOptions& options);

//! The colour of scale `id`: a pastel colour from a hash of the id (the same
//! for the same id in any mesh); id < 0 (the kept surface) is the skin colour.
Rgb8 scale_color(int id);
//! The colour of proxy `id`: a fixed palette for the first ones, then a hash.
Rgb8 proxy_color(int id);
//! The colour of region `id`: a saturated colour from a hash of the id, so
//! neighbouring regions stand apart; id < 0 (outside the growth region) is
//! the uniform colour.
Rgb8 region_color(int id);
//! The uniform colour of `--color-by none`.
Rgb8 uniform_color();

//! Per face of `data.mesh`, its scale id: PLY `scale_id`, or OBJ groups
//! `scale_<id>` (other faces -1); nothing when the mesh has neither.
std::optional<std::vector<int>> face_scale_ids(const MeshData& data);

//! An 8-bit RGB picture, rows from the top.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  //!< width * height * 3 bytes
};

//! Renders `data` with OSMesa; `name` (the file) goes into error messages.
//! \throw UsageError for options out of range; InvalidInput when the colouring
//!        asks for face ids the mesh does not have; InternalError naming OSMesa
//!        when no off-screen context or buffer of that size can be made.
Image render_mesh(const MeshData& data, const RenderOptions& options, const std::string& name = "mesh");

//! The PNG bytes of `image` (8-bit RGB, zlib level 9, adaptive filters).
//! \throw InternalError when libpng fails.
std::string encode_png(const Image& image);

//! Writes `image` as a PNG atomically (temporary file, then rename, as the
//! mesh writers do): a failure leaves any existing `file` as it was.
//! \throw CannotWrite naming the file.
void write_png(const std::filesystem::path& file, const Image& image);

}  // namespace scales
