// The lateral line of paper 3.1: stroke projection through the camera, the
// curve resolved onto the surface, and the lateral scale-sites along it.

#include "stages/barrier/lateral_line.h"

#include "engine/core/errors.h"
#include "engine/core/tangent.h"

#include <algorithm>
#include <cmath>

namespace scales {
namespace {

Vec3d to_vec(const Vec3& v) { return {v[0], v[1], v[2]}; }

//! Position on the dense polyline at arc length s (clamped to [0, L]).
Vec3d position_at(const LateralLine& line, double s) {
  const auto& a = line.arc_length;
  if (s <= 0) return line.points.front();
  if (s >= a.back()) return line.points.back();
  const size_t i = std::upper_bound(a.begin(), a.end(), s) - a.begin();  // a[i-1] <= s < a[i]
  const double len = a[i] - a[i - 1];
  const double t = len > 0 ? (s - a[i - 1]) / len : 0.0;
  return (1 - t) * line.points[i - 1] + t * line.points[i];
}

//! Mean edge length of the mesh (for the default densification step).
double mean_edge_length(const TriMesh& mesh) {
  double sum = 0;
  size_t n = 0;
  for (auto e : mesh.edges()) {
    sum += mesh.calc_edge_length(e);
    ++n;
  }
  return n ? sum / n : 0.0;
}

//! Appends the snapped midpoints between a and b (exclusive), then b's
//! predecessors are complete: recursion on the surface, not on the chord.
void refine_segment(const SurfaceQuery& surface, const Vec3d& a, const Vec3d& b, double step,
                    int depth, std::vector<Vec3d>& out) {
  if ((b - a).norm() <= step || depth >= 24) return;
  const Vec3d mid = surface.closest_point(0.5 * (a + b)).point;
  refine_segment(surface, a, mid, step, depth + 1, out);
  out.push_back(mid);
  refine_segment(surface, mid, b, step, depth + 1, out);
}

}  // namespace

std::vector<Vec3d> project_stroke(const SurfaceQuery& surface, const LateralLineSpec& spec,
                                  int* dropped) {
  const CameraSpec& cam = spec.camera;
  if (spec.stroke.empty()) throw ConfigError("lateral_line.stroke: the stroke has no points");
  if (!(cam.width > 0 && cam.height > 0))
    throw ConfigError("lateral_line.camera: width and height must be > 0");
  if (!(cam.fov_y_deg > 0 && cam.fov_y_deg < 180))
    throw ConfigError("lateral_line.camera.fov_y_deg must be in (0, 180)");
  const Vec3d eye = to_vec(cam.eye);
  Vec3d forward = to_vec(cam.target) - eye;
  if (!(forward.norm() > 0)) throw ConfigError("lateral_line.camera: eye and target coincide");
  forward.normalize();
  Vec3d right = OpenMesh::cross(forward, to_vec(cam.up));
  if (!(right.norm() > 1e-12)) throw ConfigError("lateral_line.camera.up is parallel to the view direction");
  right.normalize();
  const Vec3d up = OpenMesh::cross(right, forward);
  const double tan_half = std::tan(0.5 * cam.fov_y_deg * M_PI / 180.0);
  const double aspect = static_cast<double>(cam.width) / cam.height;

  std::vector<Vec3d> hits;
  hits.reserve(spec.stroke.size());
  int missed = 0;
  for (const auto& px : spec.stroke) {
    const double x = (2.0 * px[0] / cam.width - 1.0) * tan_half * aspect;
    const double y = (1.0 - 2.0 * px[1] / cam.height) * tan_half;
    const auto hit = surface.ray_hit(eye, forward + x * right + y * up);
    if (hit)
      hits.push_back(hit->point);
    else
      ++missed;
  }
  if (dropped) *dropped = missed;
  if (hits.empty())
    throw ConfigError("lateral_line.stroke: none of its " + std::to_string(spec.stroke.size()) +
                      " points hits the mesh through the camera");
  return hits;
}

LateralLine trace_lateral_line(const SurfaceQuery& surface, const std::vector<Vec3d>& polyline,
                               double step) {
  if (polyline.empty()) throw ConfigError("lateral_line.points: the lateral line has no points");
  if (!(step > 0)) step = 0.5 * mean_edge_length(surface.mesh());
  if (!(step > 0)) throw InvalidInput("lateral line: the mesh has no edges of positive length");

  // Snap, dropping points that coincide with their predecessor.
  std::vector<Vec3d> snapped;
  snapped.reserve(polyline.size());
  for (const auto& p : polyline) {
    const Vec3d q = surface.closest_point(p).point;
    if (snapped.empty() || (q - snapped.back()).norm() > 1e-9 * step) snapped.push_back(q);
  }
  if (snapped.size() < 2)
    throw ConfigError("lateral_line.points: the line needs two distinct points on the surface");

  LateralLine line;
  line.points.push_back(snapped.front());
  for (size_t i = 1; i < snapped.size(); ++i) {
    refine_segment(surface, snapped[i - 1], snapped[i], step, 0, line.points);
    line.points.push_back(snapped[i]);
  }
  const size_t n = line.points.size();
  line.arc_length.assign(n, 0.0);
  for (size_t i = 1; i < n; ++i)
    line.arc_length[i] = line.arc_length[i - 1] + (line.points[i] - line.points[i - 1]).norm();

  line.tangents.assign(n, Vec3d(0, 0, 0));
  for (size_t i = 0; i < n; ++i) {
    const Vec3d& a = line.points[i == 0 ? 0 : i - 1];
    const Vec3d& b = line.points[i + 1 == n ? n - 1 : i + 1];
    const Vec3d d = b - a;
    if (d.norm() > 0) line.tangents[i] = d / d.norm();
  }
  // Rare zero tangents (a point revisited): inherit the predecessor's.
  for (size_t i = 1; i < n; ++i)
    if (line.tangents[i].sqrnorm() == 0) line.tangents[i] = line.tangents[i - 1];
  return line;
}

std::vector<Site> place_lateral_sites(const SurfaceQuery& surface, const LateralLine& line,
                                      const std::vector<char>& growth_faces, double gamma,
                                      int line_index, const std::vector<double>* factor) {
  if (!(gamma > 0)) throw ConfigError("gamma must be > 0");
  std::vector<Site> sites;
  if (line.points.empty()) return sites;
  const TriMesh& mesh = surface.mesh();
  if (factor && factor->size() != mesh.n_vertices())
    throw InvalidInput("place_lateral_sites: the sizing field has " + std::to_string(factor->size()) +
                       " values for a mesh of " + std::to_string(mesh.n_vertices()) + " vertices");
  auto factor_at = [&](const SurfacePoint& p) {
    double f = 0;
    int k = 0;
    for (auto v : mesh.fv_range(p.face)) f += p.barycentric[k++] * (*factor)[v.idx()];
    return f;
  };
  const double length = line.length();
  // Arc-length positions of the sites: every gamma, or (graded) at equal steps
  // of N(s) = integral of ds / (gamma f), so that the spacing is gamma f locally.
  std::vector<double> at;
  if (!factor) {
    const int count = static_cast<int>(std::floor(length / gamma + 1e-9)) + 1;
    const double first = 0.5 * (length - (count - 1) * gamma);
    for (int k = 0; k < count; ++k) at.push_back(first + k * gamma);
  } else {
    const auto& a = line.arc_length;
    std::vector<double> inv(a.size()), n(a.size(), 0.0);
    for (size_t i = 0; i < a.size(); ++i)
      inv[i] = 1.0 / (gamma * factor_at(surface.closest_point(line.points[i])));
    for (size_t i = 1; i < a.size(); ++i) n[i] = n[i - 1] + 0.5 * (inv[i - 1] + inv[i]) * (a[i] - a[i - 1]);
    const double total = n.back();
    const int count = static_cast<int>(std::floor(total + 1e-9)) + 1;
    const double first = 0.5 * (total - (count - 1));
    for (int k = 0; k < count; ++k) {
      const double target = first + k;
      const size_t i = std::upper_bound(n.begin(), n.end(), target) - n.begin();  // n[i-1] <= target < n[i]
      if (i == 0) at.push_back(0.0);
      else if (i >= n.size()) at.push_back(length);
      else {
        const double dn = n[i] - n[i - 1];
        at.push_back(a[i - 1] + (dn > 0 ? (target - n[i - 1]) / dn : 0.0) * (a[i] - a[i - 1]));
      }
    }
  }
  sites.reserve(at.size());
  for (const double s : at) {
    const SurfacePoint sp = surface.closest_point(position_at(line, s));
    const double size = factor ? factor_at(sp) : 1.0;
    const double h = 0.25 * gamma * size;  // half-width of the difference quotient for the derivative
    if (!growth_faces[sp.face.idx()]) continue;
    const Vec3d n = surface.normal_at(sp);
    const double s0 = std::max(0.0, s - h), s1 = std::min(length, s + h);
    Vec3d ox = tangent_unit(position_at(line, s1) - position_at(line, s0), n);
    if (ox.sqrnorm() == 0) ox = any_tangent(n);  // the curve runs along the normal here
    Site site;
    site.position = sp.point;
    site.frame.oz = n;
    site.frame.ox = ox;
    site.frame.oy = OpenMesh::cross(n, ox);
    site.lateral = true;
    site.line = line_index;
    site.size = size;
    sites.push_back(site);
  }
  return sites;
}

std::vector<int> nearest_vertices(const SurfaceQuery& surface, const LateralLine& line,
                                  std::vector<Vec3d>* directions) {
  const TriMesh& mesh = surface.mesh();
  std::vector<char> seen(mesh.n_vertices(), 0);
  std::vector<int> out;
  if (directions) directions->clear();
  for (size_t i = 0; i < line.points.size(); ++i) {
    const Vec3d& p = line.points[i];
    const SurfacePoint sp = surface.closest_point(p);
    int best = -1;
    double best_d = 0;
    for (auto v : mesh.fv_range(sp.face)) {
      const double d = (mesh.point(v) - p).sqrnorm();
      if (best < 0 || d < best_d) {
        best = v.idx();
        best_d = d;
      }
    }
    if (best < 0 || seen[best]) continue;
    seen[best] = 1;
    out.push_back(best);
    if (directions) directions->push_back(i < line.tangents.size() ? line.tangents[i] : Vec3d(0, 0, 0));
  }
  return out;
}

}  // namespace scales
