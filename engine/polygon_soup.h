#pragma once
//! The polygon soup every mesh reader produces (engine-internal; see mesh_io.h
//! for the public interface): points and polygons exactly as the file gives
//! them, plus where each came from, so that a defect can be reported by the
//! file's own numbering. `build_mesh` validates the soup, triangulates it and
//! turns it into a TriMesh.

#include "engine/mesh_io.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace scales::detail {

struct PolygonSoup {
  std::string file;                              //!< as given to the reader, for messages
  std::vector<Vec3d> points;
  std::vector<std::vector<long long>> polygons;  //!< 0-based point indices, not yet range-checked
  //! 1-based line of each point / polygon in a text file; empty for binary files.
  std::vector<std::size_t> point_lines, polygon_lines;
  //! Per polygon, an index into group_sets (-1: no group); empty when the file has no groups.
  std::vector<int> polygon_group;
  std::vector<std::vector<std::string>> group_sets;
  //! Per point RGB colour; empty when the file has none.
  std::vector<std::array<std::uint8_t, 3>> colors;
  //! Extra per-point / per-polygon scalar properties (name -> value per point / polygon).
  std::map<std::string, std::vector<double>> point_properties, polygon_properties;
  //! How the file numbers its vertices and faces (OBJ from 1, PLY and OFF from 0).
  int index_base = 0;
  //! False when the file has no vertex numbers (STL): messages then give positions only.
  bool numbered_vertices = true;
};

//! Validates the soup and builds the mesh: non-finite coordinates, no faces,
//! indices out of range, non-manifold edges and vertices are InvalidInput
//! naming soup.file and the element; polygons are triangulated, degenerate
//! triangles removed and counted, unreferenced points dropped.
MeshData build_mesh(PolygonSoup&& soup);

//! Triangulates one planar-ish polygon (ear clipping in the plane of its
//! Newell normal, fan as a fallback): n - 2 triangles of polygon corner
//! positions (indices into `polygon`), in the polygon's orientation.
std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<Vec3d>& corners);

//! Shortest text that reads back as exactly `value` (locale independent).
std::string format_double(double value);
//! "(x, y, z)" with format_double.
std::string format_point(const Vec3d& p);

}  // namespace scales::detail
