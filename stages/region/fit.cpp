//! The fit of paper 4.1. The safety region is represented by the convex hull
//! of the unsafe part (PreparedProxy::safety_hull): enclosing the hull
//! encloses every unsafe face, and a convex safety region makes the "shrink
//! until it meets" and "move until it hits" steps closed-form ray casts. The
//! final placement is checked with CGAL's exact predicates.

#include "stages/region/fit.h"

#include "engine/core/geometry2d.h"

#include "engine/core/region_error.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2_algorithms.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace scales {
namespace {

using Epick = CGAL::Exact_predicates_inexact_constructions_kernel;
constexpr double kInf = std::numeric_limits<double>::infinity();

Vec2d outward(const Vec2d& e) { return Vec2d(e[1], -e[0]); }  // of a CCW polygon's edge

//! The squared distance from p to segment ab. The fit's minima are taken over
//! squares with one root at the end: the same value (the root is monotone and
//! correctly rounded), without a root per pair of the O(hull x boundary) loops.
double point_segment_distance2(const Vec2d& p, const Vec2d& a, const Vec2d& b) {
  const Vec2d e = b - a;
  const double l2 = e.sqrnorm();
  const double t = l2 > 0 ? std::clamp(((p - a) | e) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * e)).sqrnorm();
}

//! Smallest tau >= 0 at which o + tau d leaves the CCW polygon `poly` through
//! an edge it crosses outwards (a point on the boundary going out gives 0).
double ray_exit(const std::vector<Vec2d>& poly, const Vec2d& o, const Vec2d& d, double tiny) {
  double best = kInf;
  for (std::size_t i = 0, n = poly.size(); i < n; ++i) {
    const Vec2d& p = poly[i];
    const Vec2d e = poly[i + 1 < n ? i + 1 : 0] - p;  // (no division on the hot path)
    if ((d | outward(e)) <= 0) continue;  // entering or parallel
    const double den = cross2(d, e);
    const double u = cross2(p - o, d) / den;
    if (u < -1e-12 || u > 1 + 1e-12) continue;  // misses the edge: most do
    const double tau = cross2(p - o, e) / den;
    if (tau < -tiny) continue;
    best = std::min(best, std::max(tau, 0.0));
  }
  return best;
}

//! The parameter interval of the line o + mu d inside the convex CCW polygon
//! `hull` (Cyrus-Beck); lo > hi when the line misses it. `normals[i]` is
//! outward(hull[i + 1] - hull[i]).
void convex_interval(const std::vector<Vec2d>& hull, const std::vector<Vec2d>& normals, const Vec2d& o,
                     const Vec2d& d, double& lo, double& hi) {
  lo = -kInf;
  hi = kInf;
  for (std::size_t i = 0, n = hull.size(); i < n; ++i) {
    const Vec2d& m = normals[i];
    const double num = -(m | (o - hull[i]));  // inside: mu * (m.d) <= num
    const double den = m | d;
    if (den == 0) {
      if (num < 0) {
        lo = kInf;
        hi = -kInf;
        return;
      }
    } else if (den > 0) {
      hi = std::min(hi, num / den);
    } else {
      lo = std::max(lo, num / den);
    }
  }
}

//! The scale-and-move iteration on one region boundary.
class Fitter {
public:
  Fitter(const PreparedProxy& proxy, const FlatRegion& region, const FitParams& params)
      : hull_(proxy.safety_hull), params_(params), region_id_(region.region_id) {
    poly_.reserve(region.boundary.size());
    for (int v : region.boundary) poly_.push_back(region.uv[v]);
    double d = 0;
    for (std::size_t i = 1; i < hull_.size(); ++i) d = std::max(d, (hull_[i] - hull_[0]).norm());
    hull_size_ = d;
    hull_normals_.reserve(hull_.size());
    for (std::size_t i = 0, n = hull_.size(); i < n; ++i)
      hull_normals_.push_back(outward(hull_[(i + 1) % n] - hull_[i]));
    q_.resize(poly_.size());
  }

  FitResult run(const PreparedProxy& proxy) {
    check_boundary();
    if (hull_.size() < 3 || !(hull_size_ > 0)) fail("the proxy has no safety hull (not prepared?)");
    const double tiny = 1e-12 * hull_size_;

    FitResult result;
    Vec2d z = proxy.safety_centroid;  // where the anchor sits
    double s = min_scale(z);
    for (int it = 0; it < params_.iterations; ++it) {
      if (!std::isfinite(s) || !(s > 0)) break;
      place(s, z);
      // Move along the normal of the closest safety edge by half the room there is.
      Vec2d n(0, 0);
      const double rho = best_move(n, tiny);
      z += (0.5 * rho) * n;
      const double s_new = min_scale(z);
      result.iterations = it + 1;
      const bool small = 0.5 * rho <= params_.tolerance * hull_size_ && std::abs(s - s_new) <= params_.tolerance * s;
      s = s_new;
      if (small) {
        result.converged = true;
        break;
      }
    }
    if (!std::isfinite(s) || !(s > 0)) fail("the fitted scale is not finite (" + std::to_string(s) + ")");

    // Margin, then an exact check that the hull is enclosed (enlarging when a
    // non-star-shaped boundary defeated the ray casts).
    s *= 1 + params_.margin;
    int grow = 0;
    for (place(s, z); !encloses_hull(); place(s, z)) {
      if (++grow > 60) fail("the boundary cannot be scaled to enclose the proxy's raised part");
      s *= 1.05;
    }
    if (params_.footprint_factor != 1) shrink_footprint(s, z, proxy.safety_centroid);
    if (params_.check_footprint && !inside_footprint(proxy.outline)) {
      const std::string factor = params_.footprint_factor != 1
                                     ? " (footprint factor " + std::to_string(params_.footprint_factor) + ")"
                                     : "";
      fail("the boundary scaled by " + std::to_string(s) + factor +
           " to enclose the proxy's raised part leaves the proxy's footprint (the cut would fall off the proxy)");
    }
    result.similarity.scale = s;
    result.similarity.translation = z - s * anchor_;
    result.clearance = boundary_distance();
    return result;
  }

private:
  [[noreturn]] void fail(const std::string& reason) const { throw RegionError(region_id_, "fit", reason); }

  void check_boundary() {
    const std::size_t n = poly_.size();
    if (n < 3) fail("the boundary has " + std::to_string(n) + " vertices");
    Vec2d lo = poly_[0], hi = poly_[0];
    for (const Vec2d& p : poly_) {
      lo.minimize(p);
      hi.maximize(p);
      if (!std::isfinite(p[0]) || !std::isfinite(p[1])) fail("the boundary has a non-finite uv");
    }
    const double diag = (hi - lo).norm();
    const double area = signed_area(poly_);
    if (!(area > 1e-10 * diag * diag)) {
      fail("the boundary is degenerate or clockwise (signed area " + std::to_string(area) + ")");
    }
    Vec2d c(0, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const double w = cross2(poly_[i], poly_[(i + 1) % n]);
      c += w * (poly_[i] + poly_[(i + 1) % n]);
    }
    c /= 6 * area;
    if (inside_poly(c)) {
      anchor_ = c;
    } else if (inside_poly(Vec2d(0, 0))) {
      anchor_ = Vec2d(0, 0);
    } else {
      fail("the boundary encloses neither its centroid nor the site");
    }
  }

  bool inside_poly(const Vec2d& p) const {
    std::vector<Epick::Point_2> pts;
    pts.reserve(poly_.size());
    for (const Vec2d& v : poly_) pts.emplace_back(v[0], v[1]);
    return CGAL::bounded_side_2(pts.begin(), pts.end(), Epick::Point_2(p[0], p[1]), Epick()) ==
           CGAL::ON_BOUNDED_SIDE;
  }

  //! FitParams::footprint_factor f: the placement (s, z) scaled by 1 / f
  //! about the safety centroid c (z is where the anchor lands), then placed.
  void shrink_footprint(double& s, Vec2d& z, const Vec2d& c) {
    const double f = params_.footprint_factor;
    if (!(f > 0 && f <= 1)) fail("the footprint factor " + std::to_string(f) + " is not in (0, 1]");
    s /= f;
    z = c + (z - c) / f;
    place(s, z);
  }

  void place(double s, const Vec2d& z) {
    for (std::size_t i = 0; i < poly_.size(); ++i) q_[i] = z + s * (poly_[i] - anchor_);
  }

  //! The smallest scale about anchor -> z at which the boundary encloses the
  //! hull: every hull vertex inside (ray from the anchor) and no boundary
  //! vertex inside the hull (ray from z through the hull).
  double min_scale(const Vec2d& z) const {
    double s = 0;
    for (const Vec2d& k : hull_) {
      const Vec2d d = k - z;
      if (d.norm() <= 1e-14 * hull_size_) continue;
      const double tau = ray_exit(poly_, anchor_, d, 0.0);
      if (!(tau > 0)) return kInf;
      s = std::max(s, 1.0 / tau);
    }
    for (const Vec2d& v : poly_) {
      double lo, hi;
      convex_interval(hull_, hull_normals_, z, v - anchor_, lo, hi);
      if (lo <= hi && hi > 0) s = std::max(s, hi);
    }
    return s;
  }

  //! Largest translation along n keeping the hull inside the placed boundary.
  double room_along(const Vec2d& n, double tiny) const {
    double rho = kInf;
    for (const Vec2d& k : hull_) rho = std::min(rho, ray_exit(q_, k, -n, tiny));
    for (const Vec2d& v : q_) {
      double lo, hi;
      convex_interval(hull_, hull_normals_, v, n, lo, hi);
      if (lo <= hi && hi > tiny) rho = std::min(rho, std::max(lo, 0.0));
    }
    return std::isfinite(rho) ? rho : 0.0;
  }

  //! The closest safety edge to the placed boundary (ties: the one with most
  //! room), its outward normal in n; returns the room rho along it.
  double best_move(Vec2d& n, double tiny) {
    const std::size_t h = hull_.size();
    std::vector<double>& vertex_dist = vertex_dist_;  // hull vertex -> placed boundary, squared
    vertex_dist.assign(h, kInf);
    for (std::size_t k = 0; k < h; ++k) {
      for (std::size_t i = 0, m = q_.size(); i < m; ++i) {
        vertex_dist[k] = std::min(vertex_dist[k], point_segment_distance2(hull_[k], q_[i], q_[i + 1 < m ? i + 1 : 0]));
      }
    }
    std::vector<double>& edge_dist = edge_dist_;
    edge_dist.resize(h);
    double best = kInf;
    for (std::size_t j = 0; j < h; ++j) {
      const Vec2d& a = hull_[j];
      const Vec2d& b = hull_[(j + 1) % h];
      double d2 = std::min(vertex_dist[j], vertex_dist[(j + 1) % h]);
      for (const Vec2d& v : q_) d2 = std::min(d2, point_segment_distance2(v, a, b));
      edge_dist[j] = std::sqrt(d2);
      best = std::min(best, edge_dist[j]);
    }
    double rho_best = -1;
    for (std::size_t j = 0; j < h; ++j) {
      if (edge_dist[j] > best + 1e-9 * hull_size_) continue;
      Vec2d m = outward(hull_[(j + 1) % h] - hull_[j]);
      const double len = m.norm();
      if (!(len > 0)) continue;
      m /= len;
      const double rho = room_along(m, tiny);
      if (rho > rho_best) {
        rho_best = rho;
        n = m;
      }
    }
    return std::max(rho_best, 0.0);
  }

  bool encloses_hull() const {
    std::vector<Epick::Point_2> q;
    q.reserve(q_.size());
    for (const Vec2d& v : q_) q.emplace_back(v[0], v[1]);
    for (const Vec2d& k : hull_) {
      if (CGAL::bounded_side_2(q.begin(), q.end(), Epick::Point_2(k[0], k[1]), Epick()) != CGAL::ON_BOUNDED_SIDE) {
        return false;
      }
    }
    return !boundaries_cross(q, hull_);
  }

  bool inside_footprint(const std::vector<Vec2d>& outline) const {
    if (outline.size() < 3) return true;  // nothing to check against
    std::vector<Epick::Point_2> o;
    o.reserve(outline.size());
    for (const Vec2d& v : outline) o.emplace_back(v[0], v[1]);
    for (const Vec2d& v : q_) {
      if (CGAL::bounded_side_2(o.begin(), o.end(), Epick::Point_2(v[0], v[1]), Epick()) != CGAL::ON_BOUNDED_SIDE) {
        return false;
      }
    }
    return !boundaries_cross(o, q_);
  }

  //! Whether an edge of polygon `a` intersects an edge of polygon `b` (exact).
  static bool boundaries_cross(const std::vector<Epick::Point_2>& a, const std::vector<Vec2d>& b) {
    for (std::size_t j = 0, m = b.size(); j < m; ++j) {
      const Vec2d& b0 = b[j];
      const Vec2d& b1 = b[(j + 1) % m];
      const double bx0 = std::min(b0[0], b1[0]), bx1 = std::max(b0[0], b1[0]);
      const double by0 = std::min(b0[1], b1[1]), by1 = std::max(b0[1], b1[1]);
      for (std::size_t i = 0, n = a.size(); i < n; ++i) {
        const Epick::Point_2& a0 = a[i];
        const Epick::Point_2& a1 = a[i + 1 < n ? i + 1 : 0];
        // Disjoint bounding boxes cannot intersect (exact: no arithmetic).
        if (std::max(a0.x(), a1.x()) < bx0 || std::min(a0.x(), a1.x()) > bx1 || std::max(a0.y(), a1.y()) < by0 ||
            std::min(a0.y(), a1.y()) > by1) {
          continue;
        }
        if (CGAL::do_intersect(Epick::Segment_2(a0, a1),
                               Epick::Segment_2(Epick::Point_2(b0[0], b0[1]), Epick::Point_2(b1[0], b1[1])))) {
          return true;
        }
      }
    }
    return false;
  }

  double boundary_distance() const {
    double d2 = kInf;
    const std::size_t h = hull_.size(), m = q_.size();
    for (std::size_t k = 0; k < h; ++k) {
      for (std::size_t i = 0; i < m; ++i) {
        d2 = std::min(d2, point_segment_distance2(hull_[k], q_[i], q_[i + 1 < m ? i + 1 : 0]));
        d2 = std::min(d2, point_segment_distance2(q_[i], hull_[k], hull_[k + 1 < h ? k + 1 : 0]));
      }
    }
    return std::sqrt(d2);
  }

  const std::vector<Vec2d>& hull_;
  const FitParams& params_;
  int region_id_;
  std::vector<Vec2d> poly_;  // region boundary, uv
  std::vector<Vec2d> q_;     // placed boundary, proxy xy
  Vec2d anchor_{0, 0};
  double hull_size_ = 0;
  std::vector<Vec2d> hull_normals_;  // outward normal of each hull edge (not unit), for convex_interval
  std::vector<double> vertex_dist_, edge_dist_;  // scratch of best_move
};

}  // namespace

FitResult fit(const PreparedProxy& proxy, const FlatRegion& region, const FitParams& params) {
  return Fitter(proxy, region, params).run(proxy);
}

}  // namespace scales
