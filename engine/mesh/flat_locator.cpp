//! Point location in a flattened region: see flat_locator.h.

#include "engine/mesh/flat_locator.h"

#include "engine/core/geometry2d.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace scales {

double closest_barycentric(const Vec2d& p, const Vec2d& a, const Vec2d& b, const Vec2d& c, Vec3d& l) {
  if (barycentric(p, a, b, c, l) && l[0] >= 0 && l[1] >= 0 && l[2] >= 0) return 0;
  const Vec2d v[3] = {a, b, c};
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const Vec2d& s = v[k];
    const Vec2d e = v[(k + 1) % 3] - s;
    const double l2 = e.sqrnorm();
    const double t = l2 > 0 ? std::clamp(((p - s) | e) / l2, 0.0, 1.0) : 0.0;
    const double d = (p - (s + t * e)).sqrnorm();
    if (d < best) {
      best = d;
      l = Vec3d(0, 0, 0);
      l[k] = 1 - t;
      l[(k + 1) % 3] = t;
    }
  }
  return best;
}

Location locate_linear(const FlatRegion& region, const Vec2d& p) {
  Location best;
  double best_min = -1e-12;
  Vec3d l;
  for (std::size_t f = 0; f < region.triangles.size(); ++f) {
    const Tri& t = region.triangles[f];
    if (!barycentric(p, region.uv[t[0]], region.uv[t[1]], region.uv[t[2]], l)) continue;
    const double m = std::min({l[0], l[1], l[2]});
    if (m > best_min) {
      best_min = m;
      best = {static_cast<int>(f), l, true};
    }
  }
  if (best.tri >= 0) return best;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t f = 0; f < region.triangles.size(); ++f) {
    const Tri& t = region.triangles[f];
    const double d = closest_barycentric(p, region.uv[t[0]], region.uv[t[1]], region.uv[t[2]], l);
    if (d < best_d) {
      best_d = d;
      best = {static_cast<int>(f), l, false};
    }
  }
  return best;
}

FlatLocator::FlatLocator(const FlatRegion& region) : region_(region) {
  const auto& uv = region.uv;
  lo_ = hi_ = uv.empty() ? Vec2d(0, 0) : uv[0];
  for (const Vec2d& p : uv) {
    lo_.minimize(p);
    hi_.maximize(p);
  }
  const std::size_t nt = region.triangles.size();
  g_ = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(nt)) * 0.75));
  const Vec2d ext = hi_ - lo_;
  inv_cell_ = Vec2d(ext[0] > 0 ? g_ / ext[0] : 0, ext[1] > 0 ? g_ / ext[1] : 0);
  start_.assign(static_cast<std::size_t>(g_) * g_ + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> fill;
    if (pass == 1) {
      for (std::size_t i = 1; i < start_.size(); ++i) start_[i] += start_[i - 1];
      items_.resize(start_.back());
      fill.assign(start_.begin(), start_.end() - 1);
    }
    for (std::size_t f = 0; f < nt; ++f) {
      const Tri& t = region.triangles[f];
      Vec2d a = uv[t[0]], b = uv[t[0]];
      for (int k = 1; k < 3; ++k) {
        a.minimize(uv[t[k]]);
        b.maximize(uv[t[k]]);
      }
      const int x0 = cell(a[0], 0), x1 = cell(b[0], 0), y0 = cell(a[1], 1), y1 = cell(b[1], 1);
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          const std::size_t c = static_cast<std::size_t>(y) * g_ + x;
          if (pass == 0) {
            ++start_[c + 1];
          } else {
            items_[fill[c]++] = static_cast<int>(f);
          }
        }
      }
    }
  }
}

Location FlatLocator::locate(const Vec2d& p) const {
  const Location in = containing(p);
  return in.tri >= 0 ? in : locate_linear(region_, p);
}

Vec3d FlatLocator::map_nearby(const Vec2d& p, int& hint) const {
  Location at;
  if (hint >= 0 && hint < static_cast<int>(region_.triangles.size())) {
    const Tri& t = region_.triangles[hint];
    Vec3d l;
    if (barycentric(p, region_.uv[t[0]], region_.uv[t[1]], region_.uv[t[2]], l) && std::min({l[0], l[1], l[2]}) >= 0) {
      at = {hint, l, true};
    }
  }
  if (at.tri < 0) at = containing(p);
  if (at.tri < 0) {
    const int x = cell(p[0], 0), y = cell(p[1], 1);
    const std::size_t c = static_cast<std::size_t>(y) * g_ + x;
    double best_d = std::numeric_limits<double>::infinity();
    Vec3d l;
    for (int i = start_[c]; i < start_[c + 1]; ++i) {
      const Tri& t = region_.triangles[items_[i]];
      const double d = closest_barycentric(p, region_.uv[t[0]], region_.uv[t[1]], region_.uv[t[2]], l);
      if (d < best_d) best_d = d, at = {items_[i], l, false};
    }
    if (at.tri < 0) at = locate_linear(region_, p);
  }
  hint = at.tri;
  return at.tri < 0 ? Vec3d(0, 0, 0) : interpolate(region_, region_.triangles[at.tri], at.l);
}

Vec3d FlatLocator::map(const Vec2d& p) const {
  const Location at = locate(p);
  return at.tri < 0 ? Vec3d(0, 0, 0) : interpolate(region_, region_.triangles[at.tri], at.l);
}

}  // namespace scales
