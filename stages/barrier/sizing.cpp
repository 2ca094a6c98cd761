//! The sizing field (paper section 6): per-vertex factor of the scale
//! spacing from a PLY attribute, the lateral-line parameter, or an expression.

#include "stages/barrier/sizing.h"

#include "engine/config/expression.h"
#include "engine/core/errors.h"

#include <CGAL/AABB_segment_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Simple_cartesian.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <string>

namespace scales {
namespace {

using K = CGAL::Simple_cartesian<double>;
using Segment = K::Segment_3;
using SegmentIterator = std::vector<Segment>::const_iterator;
using Primitive = CGAL::AABB_segment_primitive<K, SegmentIterator>;
using SegmentTree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

std::string point_text(const Vec3d& p) {
  std::ostringstream s;
  s << "(" << p[0] << ", " << p[1] << ", " << p[2] << ")";
  return s.str();
}

}  // namespace

std::vector<double> read_sizing_attribute(const MeshData& data, const SizingSpec& spec,
                                          const std::filesystem::path& mesh_file) {
  std::optional<MeshData> owned;
  const MeshData* source = &data;
  std::filesystem::path file = mesh_file;
  if (!spec.file.empty()) {
    std::error_code ec;
    if (mesh_file.empty() || !std::filesystem::equivalent(spec.file, mesh_file, ec)) {
      owned = read_mesh(spec.file);
      source = &*owned;
      file = spec.file;
      if (owned->mesh.n_vertices() != data.mesh.n_vertices())
        throw InvalidInput("scales.sizing.file: " + quoted(file) + " has " +
                           std::to_string(owned->mesh.n_vertices()) + " vertices, the mesh " +
                           std::to_string(data.mesh.n_vertices()));
    }
  }
  const auto& props = source->vertex_properties;
  const auto it = props.find(spec.property);
  if (it == props.end()) {
    std::string present;
    for (const auto& [name, values] : props) present += (present.empty() ? "" : ", ") + name;
    throw ConfigError("scales.sizing.property: " + quoted(file) + " has no vertex property '" + spec.property +
                      "' (present: " + (present.empty() ? "none" : present) + ")");
  }
  const std::vector<double>& values = it->second;
  if (values.size() != data.mesh.n_vertices())
    throw InvalidInput("scales.sizing: property '" + spec.property + "' of " + quoted(file) + " has " +
                       std::to_string(values.size()) + " values for " + std::to_string(data.mesh.n_vertices()) +
                       " vertices");
  for (std::size_t v = 0; v < values.size(); ++v)
    if (!(values[v] > 0) || !std::isfinite(values[v])) {
      std::ostringstream value;
      value << values[v];
      throw InvalidInput("scales.sizing: property '" + spec.property + "' of " + quoted(file) + " is " +
                         value.str() + " at vertex " + std::to_string(v) + " " +
                         point_text(source->mesh.point(VertexHandle(static_cast<int>(v)))) +
                         "; sizes must be > 0");
    }
  return values;
}

std::vector<double> lateral_parameter(const TriMesh& surface, const std::vector<LateralLine>& lines) {
  // Every non-degenerate segment of every line, with its line and first point.
  std::vector<Segment> segments;
  struct Origin {
    int line, point;
  };
  std::vector<Origin> origin;
  for (int l = 0; l < static_cast<int>(lines.size()); ++l) {
    const auto& pts = lines[l].points;
    for (int i = 0; i + 1 < static_cast<int>(pts.size()); ++i) {
      if (pts[i] == pts[i + 1]) continue;
      segments.emplace_back(K::Point_3(pts[i][0], pts[i][1], pts[i][2]),
                            K::Point_3(pts[i + 1][0], pts[i + 1][1], pts[i + 1][2]));
      origin.push_back({l, i});
    }
  }
  const int nv = static_cast<int>(surface.n_vertices());
  std::vector<double> t(nv, 0.0);
  if (segments.empty()) return t;  // lines of one point: t = 0 everywhere
  SegmentTree tree(segments.begin(), segments.end());
  tree.accelerate_distance_queries();
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 512), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v != r.end(); ++v) {
      const Vec3d p = surface.point(VertexHandle(v));
      const auto [q, id] = tree.closest_point_and_primitive(K::Point_3(p[0], p[1], p[2]));
      const Origin o = origin[static_cast<std::size_t>(id - segments.cbegin())];
      const LateralLine& line = lines[o.line];
      const Vec3d a = line.points[o.point];
      const double s = line.arc_length[o.point] + (Vec3d(q.x(), q.y(), q.z()) - a).norm();
      const double length = line.length();
      t[v] = length > 0 ? std::clamp(s / length, 0.0, 1.0) : 0.0;
    }
  });
  return t;
}

SizingField build_sizing_field(const TriMesh& surface, const std::vector<char>& growth_faces,
                               const SizingSpec& spec, const SizingInputs& inputs) {
  using Kind = SizingSpec::Kind;
  SizingField field;
  if (spec.kind == Kind::none) return field;
  const int nv = static_cast<int>(surface.n_vertices());
  std::vector<double>& f = field.factor;
  const bool needs_t = spec.kind == Kind::lateral_distance ||
                       (spec.kind == Kind::expression && Expression(spec.expression).uses_t());
  std::vector<double> t;
  if (needs_t) {
    if (!inputs.lines || inputs.lines->empty())
      throw InvalidInput("build_sizing_field: the sizing field needs the lateral line");
    t = lateral_parameter(surface, *inputs.lines);
  }
  switch (spec.kind) {
    case Kind::none: break;
    case Kind::vertex_attribute:
      if (!inputs.vertex_values || static_cast<int>(inputs.vertex_values->size()) != nv)
        throw InvalidInput("build_sizing_field: " +
                           std::string(inputs.vertex_values ? "the attribute has " +
                                                                  std::to_string(inputs.vertex_values->size()) +
                                                                  " values for " + std::to_string(nv) + " vertices"
                                                            : "no attribute values"));
      f = *inputs.vertex_values;
      break;
    case Kind::lateral_distance:
      f.resize(nv);
      for (int v = 0; v < nv; ++v) f[v] = spec.from + (spec.to - spec.from) * t[v];
      break;
    case Kind::expression: {
      const Expression e(spec.expression);
      f.resize(nv);
      tbb::parallel_for(tbb::blocked_range<int>(0, nv, 1024), [&](const tbb::blocked_range<int>& r) {
        for (int v = r.begin(); v != r.end(); ++v) {
          const Vec3d p = surface.point(VertexHandle(v));
          f[v] = e.evaluate(p[0], p[1], p[2], t.empty() ? 0.0 : t[v]);
        }
      });
      for (int v = 0; v < nv; ++v)  // the first bad vertex, in order: the same error for any thread count
        if (!std::isfinite(f[v]))
          throw ConfigError("scales.sizing.expression: '" + spec.expression + "' is not a finite number at vertex " +
                            std::to_string(v) + " " + point_text(surface.point(VertexHandle(v))));
      break;
    }
  }
  for (double& x : f) x = std::clamp(x, spec.min, spec.max);

  field.min_factor = spec.max;
  field.max_factor = spec.min;
  bool any = false;
  for (auto face : surface.faces()) {
    if (!growth_faces[face.idx()]) continue;
    for (auto v : surface.fv_range(face)) {
      field.min_factor = std::min(field.min_factor, f[v.idx()]);
      field.max_factor = std::max(field.max_factor, f[v.idx()]);
      any = true;
    }
  }
  if (!any) field.min_factor = field.max_factor = 1;
  return field;
}

double hexagonal_site_count(const TriMesh& surface, const std::vector<char>& growth_faces,
                            const SizingField& field, double gamma) {
  const double cell = std::sqrt(3.0) / 2 * gamma * gamma;
  double count = 0;  // serial, in face order
  for (auto face : surface.faces()) {
    if (!growth_faces[face.idx()]) continue;
    double inv2 = 1;
    if (field.active()) {
      inv2 = 0;
      for (auto v : surface.fv_range(face)) inv2 += 1.0 / (3.0 * field.factor[v.idx()] * field.factor[v.idx()]);
    }
    count += surface.calc_face_area(face) * inv2 / cell;
  }
  return count;
}

}  // namespace scales
