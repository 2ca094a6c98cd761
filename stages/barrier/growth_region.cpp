// Growth region selection (paper Fig. 2 and section 5): which faces of the
// input mesh grow scales.

#include "stages/barrier/growth_region.h"

#include "engine/core/errors.h"
#include "engine/io/input_files.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

namespace scales {
namespace {

std::string quoted(const std::filesystem::path& p) {
  std::string s(1, '\'');  // appended, not "'" + s: GCC 12 warns falsely (-Wrestrict) on that
  s += p.string();
  s += '\'';
  return s;
}

Vec3d to_vec(const Vec3& v) { return {v[0], v[1], v[2]}; }

Vec3d face_centroid(const TriMesh& mesh, FaceHandle f) {
  Vec3d c(0, 0, 0);
  for (auto v : mesh.fv_range(f)) c += mesh.point(v);
  return c / 3.0;
}

//! Checks that `other` (read from `file`) is the input mesh with attributes:
//! same vertex count and positions (within 1e-6 of the bounding box diagonal,
//! so a float PLY of a double OBJ still matches), and when `same_faces`, the
//! same faces in the same order.
void check_same_mesh(const TriMesh& input, const TriMesh& other, const std::filesystem::path& file,
                     bool same_faces) {
  if (other.n_vertices() != input.n_vertices())
    throw InvalidInput("growth region file " + quoted(file) + " has " +
                       std::to_string(other.n_vertices()) + " vertices, the input mesh " +
                       std::to_string(input.n_vertices()) + ": it must be the same mesh");
  Vec3d lo(1e300, 1e300, 1e300), hi(-1e300, -1e300, -1e300);
  for (auto v : input.vertices()) {
    lo.minimize(input.point(v));
    hi.maximize(input.point(v));
  }
  const double tol = 1e-6 * std::max((hi - lo).norm(), 1e-300);
  for (auto v : input.vertices()) {
    const VertexHandle w(v.idx());
    if ((input.point(v) - other.point(w)).norm() > tol) {
      const Vec3d& a = input.point(v);
      const Vec3d& b = other.point(w);
      std::ostringstream msg;
      msg << "growth region file " << quoted(file) << ": vertex " << v.idx() << " is at (" << b[0]
          << ", " << b[1] << ", " << b[2] << "), in the input mesh at (" << a[0] << ", " << a[1]
          << ", " << a[2] << "): it must be the same mesh";
      throw InvalidInput(msg.str());
    }
  }
  if (!same_faces) return;
  if (other.n_faces() != input.n_faces())
    throw InvalidInput("growth region file " + quoted(file) + " has " +
                       std::to_string(other.n_faces()) + " faces, the input mesh " +
                       std::to_string(input.n_faces()) + ": it must be the same mesh");
  for (auto f : input.faces()) {
    std::array<int, 3> a{}, b{};
    int i = 0;
    for (auto v : input.fv_range(f)) a[i++] = v.idx();
    i = 0;
    for (auto v : other.fv_range(FaceHandle(f.idx()))) b[i++] = v.idx();
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    if (a != b)
      throw InvalidInput("growth region file " + quoted(file) + ": face " + std::to_string(f.idx()) +
                         " has other vertices than in the input mesh: it must be the same mesh");
  }
}

//! The attribute source: the input itself, or the spec's file read and checked.
struct Source {
  std::optional<MeshData> owned;
  const MeshData* data = nullptr;
  std::filesystem::path file;
};

Source attribute_source(const MeshData& data, const GrowthRegionSpec& spec,
                        const std::filesystem::path& mesh_file, bool same_faces) {
  Source s;
  bool same_file = spec.file.empty();
  if (!same_file && !mesh_file.empty()) {
    std::error_code ec;
    same_file = std::filesystem::equivalent(spec.file, mesh_file, ec);
  }
  if (same_file) {
    s.data = &data;
    s.file = mesh_file;
    return s;
  }
  s.owned = read_mesh(spec.file);
  s.file = spec.file;
  check_same_mesh(data.mesh, s.owned->mesh, spec.file, same_faces);
  s.data = &*s.owned;
  return s;
}

//! Faces with at least 2 of 3 vertices selected.
std::vector<char> faces_by_majority(const TriMesh& mesh, const std::vector<char>& vertex_in) {
  std::vector<char> in(mesh.n_faces(), 0);
  for (auto f : mesh.faces()) {
    int n = 0;
    for (auto v : mesh.fv_range(f)) n += vertex_in[v.idx()] ? 1 : 0;
    in[f.idx()] = n >= 2 ? 1 : 0;
  }
  return in;
}

std::vector<char> select_vertex_color(const MeshData& data, const GrowthRegionSpec& spec,
                                      const std::filesystem::path& mesh_file) {
  const Source src = attribute_source(data, spec, mesh_file, false);
  const auto& colors = src.data->vertex_colors;
  if (colors.size() != data.mesh.n_vertices())
    throw InvalidInput("growth_region vertex_color: " + quoted(src.file) +
                       " has no vertex colours (add them or set growth_region.file)");
  for (int c : spec.color)
    if (c < 0 || c > 255)
      throw ConfigError("growth_region.color: components must be in 0..255");
  if (!(spec.color_tolerance >= 0))
    throw ConfigError("growth_region.color_tolerance must be >= 0");
  std::vector<char> vin(colors.size(), 0);
  for (size_t v = 0; v < colors.size(); ++v) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = (colors[v][k] - spec.color[k]) / 255.0;
      d2 += d * d;
    }
    vin[v] = std::sqrt(d2) <= spec.color_tolerance ? 1 : 0;
  }
  return faces_by_majority(data.mesh, vin);
}

std::vector<char> select_vertex_mask(const MeshData& data, const GrowthRegionSpec& spec,
                                     const std::filesystem::path& mesh_file) {
  const Source src = attribute_source(data, spec, mesh_file, false);
  const auto& props = src.data->vertex_properties;
  const auto it = props.find(spec.property);
  if (it == props.end()) {
    std::string present;
    for (const auto& [name, values] : props) present += (present.empty() ? "" : ", ") + name;
    throw ConfigError("growth_region.property: " + quoted(src.file) + " has no vertex property '" +
                      spec.property + "' (present: " + (present.empty() ? "none" : present) + ")");
  }
  if (it->second.size() != data.mesh.n_vertices())
    throw InvalidInput("growth_region vertex_mask: property '" + spec.property + "' of " +
                       quoted(src.file) + " has " + std::to_string(it->second.size()) +
                       " values for " + std::to_string(data.mesh.n_vertices()) + " vertices");
  std::vector<char> vin(it->second.size(), 0);
  for (size_t v = 0; v < vin.size(); ++v) vin[v] = it->second[v] >= spec.threshold ? 1 : 0;
  return faces_by_majority(data.mesh, vin);
}

std::vector<char> select_face_list(const TriMesh& mesh, const std::filesystem::path& file) {
  if (file.empty()) throw ConfigError("growth_region.file: face_list needs a file");
  std::string bytes;
  try {
    bytes = read_input_file(file);
  } catch (const MissingFile& e) {
    throw MissingFile("growth region face list " + quoted(file) + " cannot be opened: " + e.what());
  }
  std::istringstream in(bytes);
  std::vector<char> sel(mesh.n_faces(), 0);
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream tokens(line);
    std::string token;
    while (tokens >> token) {
      long long index = -1;
      size_t used = 0;
      try {
        index = std::stoll(token, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != token.size())
        throw InvalidInput("growth region face list " + quoted(file) + " line " +
                           std::to_string(line_no) + ": '" + token + "' is not a face index");
      if (index < 0 || index >= static_cast<long long>(mesh.n_faces()))
        throw InvalidInput("growth region face list " + quoted(file) + " line " +
                           std::to_string(line_no) + ": face index " + std::to_string(index) +
                           " is out of range (the mesh has " + std::to_string(mesh.n_faces()) +
                           " faces, 0-based)");
      sel[index] = 1;
    }
  }
  return sel;
}

std::vector<char> select_obj_groups(const MeshData& data, const GrowthRegionSpec& spec,
                                    const std::filesystem::path& mesh_file) {
  if (spec.groups.empty()) throw ConfigError("growth_region.groups: obj_group needs at least one group");
  const Source src = attribute_source(data, spec, mesh_file, true);
  const auto& groups = src.data->face_groups;
  std::vector<char> sel(data.mesh.n_faces(), 0);
  for (const auto& name : spec.groups) {
    const auto it = groups.find(name);
    if (it == groups.end()) {
      std::string present;
      for (const auto& [g, faces] : groups) present += (present.empty() ? "" : ", ") + g;
      throw ConfigError("growth_region.groups: no group '" + name + "' in " + quoted(src.file) +
                        " (groups present: " + (present.empty() ? "none" : present) + ")");
    }
    for (int f : it->second) {
      if (f < 0 || f >= static_cast<int>(sel.size()))
        throw InvalidInput("growth region group '" + name + "' of " + quoted(src.file) +
                           " names face " + std::to_string(f) + ", out of range");
      sel[f] = 1;
    }
  }
  return sel;
}

template <class Inside>
std::vector<char> select_by_centroid(const TriMesh& mesh, Inside inside) {
  std::vector<char> sel(mesh.n_faces(), 0);
  for (auto f : mesh.faces()) sel[f.idx()] = inside(face_centroid(mesh, f)) ? 1 : 0;
  return sel;
}

}  // namespace

std::vector<char> select_growth_faces(const MeshData& data, const GrowthRegionSpec& spec,
                                      const std::filesystem::path& mesh_file) {
  const TriMesh& mesh = data.mesh;
  using Kind = GrowthRegionSpec::Kind;
  std::vector<char> sel;
  switch (spec.kind) {
    case Kind::all: sel.assign(mesh.n_faces(), 1); break;
    case Kind::vertex_color: sel = select_vertex_color(data, spec, mesh_file); break;
    case Kind::vertex_mask: sel = select_vertex_mask(data, spec, mesh_file); break;
    case Kind::face_list: sel = select_face_list(mesh, spec.file); break;
    case Kind::obj_group: sel = select_obj_groups(data, spec, mesh_file); break;
    case Kind::box: {
      const Vec3d lo = to_vec(spec.min), hi = to_vec(spec.max);
      for (int k = 0; k < 3; ++k)
        if (!(lo[k] <= hi[k])) throw ConfigError("growth_region: box min must be <= max on every axis");
      sel = select_by_centroid(mesh, [&](const Vec3d& c) {
        return c[0] >= lo[0] && c[1] >= lo[1] && c[2] >= lo[2] && c[0] <= hi[0] && c[1] <= hi[1] &&
               c[2] <= hi[2];
      });
      break;
    }
    case Kind::sphere: {
      if (!(spec.radius > 0)) throw ConfigError("growth_region.radius must be > 0 for a sphere");
      const Vec3d center = to_vec(spec.center);
      const double r2 = spec.radius * spec.radius;
      sel = select_by_centroid(mesh, [&](const Vec3d& c) { return (c - center).sqrnorm() <= r2; });
      break;
    }
    case Kind::half_space: {
      const Vec3d n = to_vec(spec.normal), p = to_vec(spec.point);
      if (!(n.norm() > 0)) throw ConfigError("growth_region.normal must not be the zero vector");
      sel = select_by_centroid(mesh, [&](const Vec3d& c) { return OpenMesh::dot(c - p, n) >= 0; });
      break;
    }
  }
  if (spec.invert)
    for (auto& s : sel) s = s ? 0 : 1;
  if (std::find(sel.begin(), sel.end(), 1) == sel.end())
    throw ConfigError("growth_region: selects no faces of " +
                      (mesh_file.empty() ? std::string("the mesh") : quoted(mesh_file)) +
                      (spec.invert ? " (after growth_region.invert)" : ""));
  return sel;
}

}  // namespace scales
