#pragma once
//! The polygon soup every mesh reader produces (engine-internal; see mesh_io.h
//! for the public interface): points and polygons exactly as the file gives
//! them, plus where each came from, so that a defect can be reported by the
//! file's own numbering. `build_mesh` validates the soup, triangulates it and
//! turns it into a TriMesh.

#include "engine/io/mesh_io.h"

#include <array>
#include <climits>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace scales::detail {

//! The polygons of a soup as one flat array of corners, so that reading
//! millions of faces costs no allocation per face. While every polygon is a
//! triangle (the usual case) no offsets are stored at all. A corner index
//! that does not fit an int is kept aside exactly, for the error message
//! that names it (any such index is out of range: a mesh has < 2^30 vertices).
class PolygonList {
public:
  std::size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }
  //! Whether every polygon has exactly three corners.
  bool all_triangles() const { return starts_.empty(); }
  std::size_t corner_count() const { return corners_.size(); }
  std::size_t begin_of(std::size_t f) const { return starts_.empty() ? 3 * f : starts_[f]; }
  std::size_t end_of(std::size_t f) const { return starts_.empty() ? 3 * f + 3 : starts_[f + 1]; }
  //! Corner i of the flat array (kWide when it is kept aside; see corner_value).
  int corner(std::size_t i) const { return corners_[i]; }
  const int* corners() const { return corners_.data(); }
  //! The exact index of flat corner i.
  long long corner_value(std::size_t i) const;

  //! Room for `polygons` polygons of `corners` corners in all.
  void reserve(std::size_t polygons, std::size_t corners);
  void add_corner(long long index) {
    if (index > kWide && index <= INT_MAX) {
      corners_.push_back(static_cast<int>(index));
    } else {
      wide_.emplace_back(corners_.size(), index);
      corners_.push_back(kWide);
    }
  }
  //! Closes the polygon made of the corners added since the last one.
  void end_polygon() {
    const std::size_t end = corners_.size();
    if (starts_.empty() && end != 3 * (count_ + 1)) materialize_starts();
    if (!starts_.empty()) starts_.push_back(end);
    ++count_;
  }
  void add_polygon(const std::vector<long long>& polygon) {
    for (const long long index : polygon) add_corner(index);
    end_polygon();
  }
  void clear() { *this = PolygonList(); }

  //! Stands in for an index that does not fit an int.
  static constexpr int kWide = INT_MIN;

private:
  void materialize_starts();
  std::vector<int> corners_;
  std::vector<std::size_t> starts_;  //!< size() + 1 offsets into corners_, or empty: all triangles
  std::vector<std::pair<std::size_t, long long>> wide_;  //!< (flat position, index), by position
  std::size_t count_ = 0;
};

struct PolygonSoup {
  std::string file;                              //!< as given to the reader, for messages
  std::vector<Vec3d> points;
  PolygonList polygons;                          //!< 0-based point indices, not yet range-checked
  //! 1-based line of each point / polygon in a text file; empty for binary files.
  std::vector<std::size_t> point_lines, polygon_lines;
  //! Per polygon, an index into group_sets (-1: no group); empty when the file has no groups.
  std::vector<int> polygon_group;
  std::vector<std::vector<std::string>> group_sets;
  //! Per point RGB colour; empty when the file has none.
  std::vector<std::array<std::uint8_t, 3>> colors;
  //! Per flat corner of `polygons` (the same order), its texture coordinates;
  //! per polygon, whether it has them (OBJ `f v/vt`, PLY face `texcoord`).
  //! Both empty when the file gives corners none; PLY vertex properties s/t
  //! (or u/v, texture_u/texture_v) are turned into corner UVs by build_mesh.
  std::vector<Vec2f> corner_uvs;
  std::vector<char> polygon_has_uv;
  //! Extra per-point / per-polygon scalar properties (name -> value per point / polygon).
  std::map<std::string, std::vector<double>> point_properties, polygon_properties;
  //! How the file numbers its vertices and faces (OBJ from 1, PLY and OFF from 0).
  int index_base = 0;
  //! False when the file has no vertex numbers (STL): messages then give positions only.
  bool numbered_vertices = true;
};

//! How build_mesh makes the connectivity: `fast` with build_trimesh (one
//! pass over the half-edges) when the triangles are an oriented 2-manifold,
//! falling back to `general`, OpenMesh's add_face after the soup checks. Both
//! give the same MeshData; `general` exists so that tests can compare them.
enum class BuildPath { fast, general };

//! Coordinates a mesh may have, in absolute value (beyond, InvalidInput):
//! squares of lengths and areas of a mesh within it cannot overflow a double
//! (sqrt(DBL_MAX) / 2 is 6.7e153), which would make faces degenerate.
inline constexpr double kMaxCoordinate = 1e150;

//! Validates the soup and builds the mesh: non-finite or out-of-range
//! (kMaxCoordinate) coordinates, no faces,
//! indices out of range, non-manifold edges and vertices are InvalidInput
//! naming soup.file and the element; polygons are triangulated, degenerate
//! triangles removed and counted, unreferenced points dropped.
MeshData build_mesh(PolygonSoup&& soup, BuildPath path = BuildPath::fast);

//! The soup of a mesh file, as read_mesh would build it (same checks of the
//! file and the same errors up to, not including, build_mesh).
PolygonSoup read_soup(const std::filesystem::path& file);

//! Triangulates one planar-ish polygon (ear clipping in the plane of its
//! Newell normal, fan as a fallback): n - 2 triangles of polygon corner
//! positions (indices into `polygon`), in the polygon's orientation.
std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<Vec3d>& corners);

//! Shortest text that reads back as exactly `value` (locale independent).
std::string format_double(double value);
//! "(x, y, z)" with format_double.
std::string format_point(const Vec3d& p);

}  // namespace scales::detail
