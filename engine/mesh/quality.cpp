#include "engine/mesh/quality.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace scales {
namespace {

//! The squared tangent of the angle at `p` of triangle (p, q, r),
//! |cross|^2 / dot^2: increasing with the angle up to 90 degrees, which a
//! smallest angle (at most 60) never reaches; infinite from 90 on, 0 when
//! an edge at p has no length. A division where atan2 took half of the
//! figures' time; only the few figures reported become degrees (degrees_of).
double angle_key(const Vec3d& p, const Vec3d& q, const Vec3d& r) {
  const Vec3d u = q - p, v = r - p;
  if (u.sqrnorm() == 0 || v.sqrnorm() == 0) return 0;
  const double dot = u | v;
  return dot > 0 ? (u % v).sqrnorm() / (dot * dot) : std::numeric_limits<double>::infinity();
}

double degrees_of(double key) { return std::atan(std::sqrt(key)) * (180.0 / M_PI); }
double key_of(double degrees) {
  const double t = std::tan(degrees * (M_PI / 180));
  return t * t;
}

//! The angle_key of the smallest angle of triangle (a, b, c): of the angle
//! opposite its shortest edge, and opposite any edge within a relative 1e-6
//! of it (so that rounding never picks the wrong one: the least of those).
double smallest_angle_key(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d p[3] = {a, b, c};
  double opposite[3];  // squared length of the edge opposite corner k
  for (int k = 0; k < 3; ++k) opposite[k] = (p[(k + 2) % 3] - p[(k + 1) % 3]).sqrnorm();
  const double shortest = std::min({opposite[0], opposite[1], opposite[2]});
  if (shortest == 0) return 0;
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k)
    if (opposite[k] <= shortest * (1 + 1e-6)) best = std::min(best, angle_key(p[k], p[(k + 1) % 3], p[(k + 2) % 3]));
  return best;
}

//! The figures of the per-triangle smallest angles, given by their
//! angle_key (reordered here): the counts and the minimum in parallel, the
//! percentiles by selection (the median among what lies above the 1st
//! percentile).
AngleFigures figures_of(std::vector<double>& smallest) {
  AngleFigures figures;
  if (smallest.empty()) return figures;
  const double key_1 = key_of(1), key_10 = key_of(10);
  struct Sums {
    double min = std::numeric_limits<double>::infinity();
    long below_1 = 0, below_10 = 0;
  };
  const Sums sums = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, smallest.size(), 1 << 16), Sums{},
      [&](const auto& range, Sums s) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
          s.min = std::min(s.min, smallest[i]);
          s.below_1 += smallest[i] < key_1;
          s.below_10 += smallest[i] < key_10;
        }
        return s;
      },
      [](Sums x, const Sums& y) { return Sums{std::min(x.min, y.min), x.below_1 + y.below_1, x.below_10 + y.below_10}; });
  auto at = [&](double q) {
    return smallest.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(smallest.size() - 1));
  };
  const auto p1 = at(0.01), median = at(0.5);
  std::nth_element(smallest.begin(), p1, smallest.end());
  figures.p1_min_degrees = degrees_of(*p1);
  std::nth_element(p1 == median ? p1 : p1 + 1, median, smallest.end());
  figures.median_min_degrees = degrees_of(*median);
  figures.min_degrees = degrees_of(sums.min);
  figures.below_1_degree = sums.below_1;
  figures.below_10_degrees = sums.below_10;
  return figures;
}

//! Per face f < n, the angle_key of the smallest angle of corners(f) (three
//! points), in parallel: millions of faces.
template <class Corners>
std::vector<double> smallest_angles(std::size_t n, const Corners& corners) {
  std::vector<double> smallest(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 8192), [&](const auto& range) {
    for (std::size_t f = range.begin(); f != range.end(); ++f) {
      const std::array<Vec3d, 3> p = corners(f);
      smallest[f] = smallest_angle_key(p[0], p[1], p[2]);
    }
  });
  return smallest;
}

}  // namespace

AngleFigures angle_figures(const TriMesh& mesh) {
  std::vector<FaceHandle> faces;  // the live ones
  faces.reserve(mesh.n_faces());
  for (auto f : mesh.faces()) faces.push_back(f);
  std::vector<double> smallest = smallest_angles(faces.size(), [&](std::size_t i) {
    std::array<Vec3d, 3> p;
    int k = 0;
    for (auto v : mesh.fv_range(faces[i])) p[k++] = mesh.point(v);
    return p;
  });
  return figures_of(smallest);
}

AngleFigures angle_figures(const MeshArrays& mesh) {
  std::vector<double> smallest = smallest_angles(mesh.triangles.size(), [&](std::size_t f) {
    const auto& t = mesh.triangles[f];
    return std::array<Vec3d, 3>{mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]]};
  });
  return figures_of(smallest);
}

}  // namespace scales
