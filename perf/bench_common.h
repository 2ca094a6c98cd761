#pragma once
//! What the corpus benchmarks share: a scale size for a target scale count,
//! a lateral line that any mesh accepts, and numbers read back from a report.

#include "engine/core/mesh.h"

#include <cmath>
#include <regex>
#include <sstream>
#include <string>

namespace scales::bench {

inline double surface_area(const TriMesh& mesh) {
  double area = 0;
  for (auto f : mesh.faces()) {
    Vec3d p[3];
    int i = 0;
    for (auto v : mesh.fv_range(f)) p[i++] = mesh.point(v);
    area += 0.5 * ((p[1] - p[0]) % (p[2] - p[0])).norm();
  }
  return area;
}

//! gamma for about `scales` scales on `mesh`: hexagonal cells of width gamma.
inline double gamma_for(const TriMesh& mesh, int scales) {
  return std::sqrt(surface_area(mesh) / (scales * std::sqrt(3.0) / 2));
}

//! A YAML `lateral_line:` polyline along the bounding box's longest axis, a
//! little above the top along the next axis (the engine projects it onto the
//! surface): any mesh, no hand-picked points.
inline std::string lateral_line_yaml(const TriMesh& mesh) {
  Vec3d lo = mesh.point(VertexHandle(0)), hi = lo;
  for (auto v : mesh.vertices()) lo.minimize(mesh.point(v)), hi.maximize(mesh.point(v));
  const Vec3d d = hi - lo;
  int axis = 0;
  for (int a = 1; a < 3; ++a) axis = d[a] > d[axis] ? a : axis;
  const int up = (axis + 1) % 3;
  std::ostringstream yaml;
  yaml << "lateral_line:\n  polyline: [";
  for (int s = 0; s <= 8; ++s) {
    Vec3d p = 0.5 * (lo + hi);
    p[axis] = lo[axis] + d[axis] * (0.25 + 0.5 * s / 8.0);
    p[up] = hi[up] + 0.05 * d[up];
    yaml << (s ? ", " : "") << "[" << p[0] << ", " << p[1] << ", " << p[2] << "]";
  }
  yaml << "]\n";
  return yaml.str();
}

//! A number from the run report: the n-th `"key": value` after `"section"`
//! (-1 when there is none).
inline double report_number(const std::string& report, const std::string& section, const std::string& key,
                            int n = 0) {
  // The top-level section first (the report's two-space indent): a key of
  // the same name inside "config" or "intersections" comes earlier.
  std::size_t at = report.find("\n  \"" + section + "\": {");
  if (at == std::string::npos) at = report.find("\"" + section + "\": {");
  if (at == std::string::npos) at = report.find("\"" + section + "\": [");
  if (at == std::string::npos) return -1;
  const std::regex pattern("\"" + key + "\": *(-?[0-9.eE+-]+)");
  auto it = std::sregex_iterator(report.begin() + static_cast<std::ptrdiff_t>(at), report.end(), pattern);
  for (int i = 0; i < n && it != std::sregex_iterator(); ++i) ++it;
  return it == std::sregex_iterator() ? -1 : std::stod((*it)[1]);
}

}  // namespace scales::bench
