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

//! A closed polygon's edges in chunks of kChunk consecutive edges, each with
//! the bounding box of its vertices: the fit's point-to-polygon distances and
//! ray casts skip a chunk that a box test certifies cannot change their
//! result, and compute the rest exactly as over all edges (the same values,
//! the same minimum). The boxes are widened by `pad`, far above rounding.
class ChunkedPolygon {
public:
  static constexpr std::size_t kChunk = 8;

  //! Points at `poly` (kept by reference: rebuild after changing it). The pad
  //! is 1e-7 of the polygon's extent and offset from the origin.
  void build(const std::vector<Vec2d>& poly) {
    poly_ = &poly;
    const std::size_t n = poly.size(), chunks = (n + kChunk - 1) / kChunk;
    Vec2d all_lo = poly.empty() ? Vec2d(0, 0) : poly[0], all_hi = all_lo;
    for (const Vec2d& p : poly) {
      all_lo.minimize(p);
      all_hi.maximize(p);
    }
    const double pad = 1e-7 * ((all_hi - all_lo).max_abs() + std::max(all_lo.max_abs(), all_hi.max_abs()));
    lo_.resize(chunks);
    hi_.resize(chunks);
    for (std::size_t c = 0; c < chunks; ++c) {
      Vec2d lo = poly[c * kChunk], hi = lo;
      for (std::size_t i = c * kChunk + 1, end = std::min(n, (c + 1) * kChunk); i <= end; ++i) {
        lo.minimize(poly[i < n ? i : 0]);
        hi.maximize(poly[i < n ? i : 0]);
      }
      lo_[c] = lo - Vec2d(pad, pad);
      hi_[c] = hi + Vec2d(pad, pad);
    }
  }

  const std::vector<Vec2d>& points() const { return *poly_; }
  std::size_t chunks() const { return lo_.size(); }
  std::size_t begin(std::size_t c) const { return c * kChunk; }
  std::size_t end(std::size_t c) const { return std::min(poly_->size(), (c + 1) * kChunk); }

  //! Squared distance from p to chunk c's (widened) box: a lower bound of p's
  //! distance to its edges and vertices.
  double box_distance2(std::size_t c, const Vec2d& p) const {
    const double dx = std::max({0.0, lo_[c][0] - p[0], p[0] - hi_[c][0]});
    const double dy = std::max({0.0, lo_[c][1] - p[1], p[1] - hi_[c][1]});
    return dx * dx + dy * dy;
  }

  //! Squared distance between chunk c's box and the box of segment ab.
  double box_distance2(std::size_t c, const Vec2d& a, const Vec2d& b) const {
    const double dx = std::max({0.0, lo_[c][0] - std::max(a[0], b[0]), std::min(a[0], b[0]) - hi_[c][0]});
    const double dy = std::max({0.0, lo_[c][1] - std::max(a[1], b[1]), std::min(a[1], b[1]) - hi_[c][1]});
    return dx * dx + dy * dy;
  }

  //! Whether chunk c's box lies strictly on one side of the line o + t d.
  bool box_off_line(std::size_t c, const Vec2d& o, const Vec2d& d) const {
    const double c00 = cross2(lo_[c] - o, d), c11 = cross2(hi_[c] - o, d);
    const double c01 = cross2(Vec2d(lo_[c][0], hi_[c][1]) - o, d), c10 = cross2(Vec2d(hi_[c][0], lo_[c][1]) - o, d);
    return (c00 > 0 && c11 > 0 && c01 > 0 && c10 > 0) || (c00 < 0 && c11 < 0 && c01 < 0 && c10 < 0);
  }

private:
  const std::vector<Vec2d>* poly_ = nullptr;
  std::vector<Vec2d> lo_, hi_;
};

//! Whether a box at squared distance `box2` may hold a point nearer than the
//! running squared minimum `best2`: the box is widened by pad, so this keeps
//! every chunk whose points' computed distances could reach the minimum.
inline bool may_be_nearer(double box2, double best2) { return !(box2 > best2); }

//! min(best2, the smallest squared distance from p to an edge of `poly`),
//! over the chunks that may hold a nearer edge: the same value as the loop
//! over all edges.
double min_distance2_to_edges(const ChunkedPolygon& poly, const Vec2d& p, double best2) {
  const std::vector<Vec2d>& q = poly.points();
  const std::size_t m = q.size();
  for (std::size_t c = 0; c < poly.chunks(); ++c) {
    if (!may_be_nearer(poly.box_distance2(c, p), best2)) continue;
    for (std::size_t i = poly.begin(c), end = poly.end(c); i < end; ++i)
      best2 = std::min(best2, point_segment_distance2(p, q[i], q[i + 1 < m ? i + 1 : 0]));
  }
  return best2;
}

//! min(best2, the smallest squared distance from a vertex of `poly` to the
//! segment ab), over the chunks that may hold a nearer vertex.
double min_distance2_of_vertices(const ChunkedPolygon& poly, const Vec2d& a, const Vec2d& b, double best2) {
  const std::vector<Vec2d>& q = poly.points();
  for (std::size_t c = 0; c < poly.chunks(); ++c) {
    if (!may_be_nearer(poly.box_distance2(c, a, b), best2)) continue;
    for (std::size_t i = poly.begin(c), end = poly.end(c); i < end; ++i)
      best2 = std::min(best2, point_segment_distance2(q[i], a, b));
  }
  return best2;
}

//! Smallest tau >= 0 at which o + tau d leaves the CCW polygon `poly` through
//! an edge it crosses outwards (a point on the boundary going out gives 0).
//! A chunk whose widened box lies off the line has no edge the line crosses
//! (every such edge fails the u test below by far more than rounding).
double ray_exit(const ChunkedPolygon& chunked, const Vec2d& o, const Vec2d& d, double tiny) {
  const std::vector<Vec2d>& poly = chunked.points();
  double best = kInf;
  for (std::size_t c = 0, n = poly.size(); c < chunked.chunks(); ++c) {
    if (chunked.box_off_line(c, o, d)) continue;
    for (std::size_t i = chunked.begin(c), end = chunked.end(c); i < end; ++i) {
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
  }
  return best;
}

//! The parameter interval of the line o + mu d inside the convex CCW polygon
//! `hull` (Cyrus-Beck): mu (m_i.d) <= -(m_i.(o - hull[i])) for every outward
//! edge normal m_i, given as num[i] (the right side) and den[i] (m_i.d). The
//! callers hold o or d fixed over many lines and compute that half once.
//! lo > hi when the line misses the hull. lo_edge and hi_edge: the edges
//! that bound the interval (-1 for none), a caller's guess for the next line.
void convex_interval(const std::vector<double>& num, const std::vector<double>& den, double& lo, double& hi,
                     int& lo_edge, int& hi_edge) {
  lo = -kInf;
  hi = kInf;
  lo_edge = hi_edge = -1;
  for (std::size_t i = 0, n = num.size(); i < n; ++i) {
    if (den[i] == 0) {
      if (num[i] < 0) {
        lo = kInf;
        hi = -kInf;
        return;
      }
    } else if (den[i] > 0) {
      const double mu = num[i] / den[i];
      if (mu < hi) hi = mu, hi_edge = static_cast<int>(i);
    } else {
      const double mu = num[i] / den[i];
      if (lo < mu) lo = mu, lo_edge = static_cast<int>(i);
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
    poly_chunks_.build(poly_);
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
    q_chunks_.build(q_);
  }

  //! The smallest scale about anchor -> z at which the boundary encloses the
  //! hull: every hull vertex inside (ray from the anchor) and no boundary
  //! vertex inside the hull (ray from z through the hull).
  double min_scale(const Vec2d& z) {
    double s = 0;
    for (const Vec2d& k : hull_) {
      const Vec2d d = k - z;
      if (d.norm() <= 1e-14 * hull_size_) continue;
      const double tau = ray_exit(poly_chunks_, anchor_, d, 0.0);
      if (!(tau > 0)) return kInf;
      s = std::max(s, 1.0 / tau);
    }
    const std::size_t h = hull_.size();
    num_.resize(h);
    den_.resize(h);
    for (std::size_t i = 0; i < h; ++i) num_[i] = -(hull_normals_[i] | (z - hull_[i]));
    // hi <= mu_g for any one edge g with m_g.d > 0 (hi is the minimum over
    // such edges, mu_g among them, computed alike): the last line's exit edge
    // g certifies most lines without the loop over the hull.
    int guess = -1;
    for (const Vec2d& v : poly_) {
      const Vec2d d = v - anchor_;
      if (guess >= 0) {
        const double den = hull_normals_[guess] | d;
        if (den > 0 && num_[guess] / den <= s) continue;
      }
      for (std::size_t i = 0; i < h; ++i) den_[i] = hull_normals_[i] | d;
      double lo, hi;
      int lo_edge;
      convex_interval(num_, den_, lo, hi, lo_edge, guess);
      if (lo <= hi && hi > 0) s = std::max(s, hi);
    }
    return s;
  }

  //! Largest translation along n keeping the hull inside the placed boundary.
  //! A boundary vertex whose line along n passes the hull's extent across n
  //! by more than a pad (1e-6 of the hull) misses the hull: skipped.
  double room_along(const Vec2d& n, double tiny) {
    double rho = kInf;
    for (const Vec2d& k : hull_) rho = std::min(rho, ray_exit(q_chunks_, k, -n, tiny));
    const std::size_t h = hull_.size();
    num_.resize(h);
    den_.resize(h);
    double across_lo = kInf, across_hi = -kInf;
    for (std::size_t i = 0; i < h; ++i) {
      den_[i] = hull_normals_[i] | n;
      across_lo = std::min(across_lo, cross2(hull_[i], n));
      across_hi = std::max(across_hi, cross2(hull_[i], n));
    }
    const double pad = 1e-6 * (hull_size_ + std::max(std::abs(across_lo), std::abs(across_hi)));
    // lo >= mu_g for any one edge g with m_g.n < 0 (lo is the maximum over
    // them): the last line's entry edge g certifies a vertex that cannot
    // lower rho without the loop over the hull.
    int guess = -1;
    for (const Vec2d& v : q_) {
      const double across = cross2(v, n);
      if (across < across_lo - pad || across > across_hi + pad) continue;
      if (guess >= 0 && std::max(-(hull_normals_[guess] | (v - hull_[guess])) / den_[guess], 0.0) >= rho) continue;
      for (std::size_t i = 0; i < h; ++i) num_[i] = -(hull_normals_[i] | (v - hull_[i]));
      double lo, hi;
      int hi_edge;
      convex_interval(num_, den_, lo, hi, guess, hi_edge);
      if (lo <= hi && hi > tiny) rho = std::min(rho, std::max(lo, 0.0));
    }
    return std::isfinite(rho) ? rho : 0.0;
  }

  //! The closest safety edge to the placed boundary (ties: the one with most
  //! room), its outward normal in n; returns the room rho along it.
  double best_move(Vec2d& n, double tiny) {
    const std::size_t h = hull_.size();
    std::vector<double>& vertex_dist = vertex_dist_;  // hull vertex -> placed boundary, squared
    vertex_dist.resize(h);
    for (std::size_t k = 0; k < h; ++k) vertex_dist[k] = min_distance2_to_edges(q_chunks_, hull_[k], kInf);
    std::vector<double>& edge_dist = edge_dist_;
    edge_dist.resize(h);
    double best = kInf;
    for (std::size_t j = 0; j < h; ++j) {
      const Vec2d& a = hull_[j];
      const Vec2d& b = hull_[(j + 1) % h];
      const double d2 = min_distance2_of_vertices(q_chunks_, a, b, std::min(vertex_dist[j], vertex_dist[(j + 1) % h]));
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
    for (std::size_t k = 0, h = hull_.size(); k < h; ++k) {
      d2 = min_distance2_to_edges(q_chunks_, hull_[k], d2);
      d2 = min_distance2_of_vertices(q_chunks_, hull_[k], hull_[k + 1 < h ? k + 1 : 0], d2);
    }
    return std::sqrt(d2);
  }

  const std::vector<Vec2d>& hull_;
  const FitParams& params_;
  int region_id_;
  std::vector<Vec2d> poly_;  // region boundary, uv
  std::vector<Vec2d> q_;     // placed boundary, proxy xy
  ChunkedPolygon poly_chunks_, q_chunks_;  // their chunks (q_chunks_ rebuilt by place)
  Vec2d anchor_{0, 0};
  double hull_size_ = 0;
  std::vector<Vec2d> hull_normals_;  // outward normal of each hull edge (not unit), for convex_interval
  std::vector<double> vertex_dist_, edge_dist_;  // scratch of best_move
  std::vector<double> num_, den_;                // scratch of convex_interval's callers
};

}  // namespace

FitResult fit(const PreparedProxy& proxy, const FlatRegion& region, const FitParams& params) {
  return Fitter(proxy, region, params).run(proxy);
}

}  // namespace scales
