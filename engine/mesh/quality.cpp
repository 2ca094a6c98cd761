#include "engine/mesh/quality.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace scales {
namespace {

//! The smallest angle of triangle (a, b, c) in degrees: opposite its shortest
//! edge, from atan2(|cross|, dot), which stays accurate for tiny angles.
double smallest_angle_degrees(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d p[3] = {a, b, c};
  double best = 180;
  for (int k = 0; k < 3; ++k) {
    const Vec3d u = p[(k + 1) % 3] - p[k], v = p[(k + 2) % 3] - p[k];
    if (u.sqrnorm() == 0 || v.sqrnorm() == 0) return 0;
    best = std::min(best, std::atan2((u % v).norm(), u | v) * (180.0 / M_PI));
  }
  return best;
}

}  // namespace

AngleFigures angle_figures(const TriMesh& mesh) {
  std::vector<double> smallest;
  smallest.reserve(mesh.n_faces());
  for (auto f : mesh.faces()) {
    Vec3d p[3];
    int i = 0;
    for (auto v : mesh.fv_range(f)) p[i++] = mesh.point(v);
    smallest.push_back(smallest_angle_degrees(p[0], p[1], p[2]));
  }
  AngleFigures figures;
  if (smallest.empty()) return figures;
  auto nth = [&](double q) {
    const auto at = smallest.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(smallest.size() - 1));
    std::nth_element(smallest.begin(), at, smallest.end());
    return *at;
  };
  figures.min_degrees = *std::min_element(smallest.begin(), smallest.end());
  figures.p1_min_degrees = nth(0.01);
  figures.median_min_degrees = nth(0.5);
  figures.below_1_degree = std::count_if(smallest.begin(), smallest.end(), [](double a) { return a < 1; });
  figures.below_10_degrees = std::count_if(smallest.begin(), smallest.end(), [](double a) { return a < 10; });
  return figures;
}

}  // namespace scales
