//! Merging (paper 4.2): the shell map, or similarity [Umeyama 1991, in place
//! of ZG07's] then Laplacian deformation with implicit optimisation
//! [SCOL*04], two rings fixed.

#include "stages/region/deform.h"

#include "engine/core/geometry2d.h"

#include "engine/core/region_error.h"
#include "engine/mesh/flat_locator.h"

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace scales {
namespace {

//! The scale's similarity scale: 3D length per scale-space length, from
//! the best similarity (Umeyama, with scaling) of the flattened region
//! (uv, 0) onto its surface positions; `rotation_translation` gets the whole
//! map (sR, t) when asked for. \throw via `fail` when it is not finite.
template <class Fail>
double similarity_of(const FlatRegion& region, Fail fail, Eigen::Matrix4d* rotation_translation = nullptr) {
  const int nr = static_cast<int>(region.positions.size());
  Eigen::Matrix3Xd src(3, nr), dst(3, nr);
  for (int i = 0; i < nr; ++i) {
    src.col(i) << region.uv[i][0], region.uv[i][1], 0;
    dst.col(i) << region.positions[i][0], region.positions[i][1], region.positions[i][2];
  }
  const Eigen::Matrix4d sim = Eigen::umeyama(src, dst, true);
  if (!sim.allFinite()) fail("the similarity from the flattened region to the surface is not finite");
  if (rotation_translation) *rotation_translation = sim;
  return sim.topLeftCorner<3, 3>().col(0).norm();
}

//! Area-weighted vertex normals (not normalised) of a triangle mesh.
void vertex_normals(const std::vector<Eigen::Vector3d>& x, const std::vector<Tri>& tris,
                    std::vector<Eigen::Vector3d>& n) {
  n.assign(x.size(), Eigen::Vector3d::Zero());
  for (const Tri& t : tris) {
    const Eigen::Vector3d fn = (x[t[1]] - x[t[0]]).cross(x[t[2]] - x[t[0]]);
    for (int k = 0; k < 3; ++k) n[t[k]] += fn;
  }
}

}  // namespace

// The loops over the polygon vectorise, and on x86-64 a copy for AVX2 is
// chosen at load time where the processor has it (see deform.h).
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
void mean_value_sums(std::size_t n, const double* px, const double* py, const double* rx, const double* ry,
                     const double* rz, double u, double v, double* scratch, double* sums) {
  double* sx = scratch;
  double* sy = sx + (n + 1);
  double* r = sy + (n + 1);
  double* t = r + (n + 1);
  for (std::size_t i = 0; i < n; ++i) {
    sx[i] = px[i] - u;
    sy[i] = py[i] - v;
    r[i] = std::sqrt(sx[i] * sx[i] + sy[i] * sy[i]);
  }
  sx[n] = sx[0], sy[n] = sy[0], r[n] = r[0];
  for (std::size_t i = 0; i < n; ++i) {
    const double area = sx[i] * sy[i + 1] - sy[i] * sx[i + 1], dot = sx[i] * sx[i + 1] + sy[i] * sy[i + 1];
    t[i + 1] = (r[i] * r[i + 1] - dot) / area;  // 2 tan(alpha_i / 2), stored one along
  }
  t[0] = t[n];
  double* w = sx;  // the weights in a loop of their own, which vectorises; s_x is read no more
  for (std::size_t i = 0; i < n; ++i) w[i] = (t[i] + t[i + 1]) / r[i];
  double x = 0, y = 0, z = 0, weights = 0;  // in order: these sums do not vectorise without reordering
  for (std::size_t i = 0; i < n; ++i) {
    x += w[i] * rx[i];
    y += w[i] * ry[i];
    z += w[i] * rz[i];
    weights += w[i];
  }
  sums[0] = x, sums[1] = y, sums[2] = z, sums[3] = weights;
}

namespace {

//! The shell over a flattened region (DeformParams::Method::shell): a point
//! (uv, h) of scale space with a height goes to B(uv) + f(h) N(uv).
//! - B, the base, is Q(uv) + R(uv): Q the quadratic fitted to the region's
//!   positions, R the residuals p_k - Q(uv_k) of a polygon (uv_k, p_k) of
//!   surface points around the scale interpolated by mean value coordinates
//!   [Floater 2003; Hormann & Floater 2006]. B is smooth off the polygon,
//!   passes through the surface points on it (linearly along its edges), and
//!   extends past it (an overhang reaching over the next cell) bending with
//!   the region. Not the piecewise-linear surface itself: the scale's
//!   triangles are not the region's, and over a kink of a refined surface
//!   their chords would cross a thin plate lying just above them. Where the
//!   region's projection folded (flatten's fallback: it wraps round a limb
//!   or a fold) and the smooth base folds over it too, B is the surface
//!   itself, continued past the boundary by Q from the boundary point on
//!   the ray from the site (on the armadillo at 600 scales this keeps 4
//!   more of them; a thin roof tile needs the smooth base everywhere else).
//! - N is the unit normal of Q over the smooth base, the surface's
//!   interpolated vertex normal over the surface itself.
//! - f scales the heights on each side of the base by one factor, chosen so
//!   that every point on that side stays smoothly below half the focal
//!   distance of Q (the radius of its concave curvature) at the point's own
//!   uv: the offsets along N cross only above uv where Q curves that much,
//!   so a crease out at the region's edge does not squash a spine standing
//!   clear of it into slivers. The same linear function at every uv: a
//!   point over another stays over it, and a side wall keeps its shape (a
//!   limit applied point by point flattened the top of a tall scale into
//!   slivers).
class Shell {
public:
  //! \pre polygon_uv (at least 3, a simple loop) and polygon_points pair up.
  Shell(const FlatRegion& region, const FlatLocator& locator, std::vector<Vec2d> polygon_uv,
        const std::vector<Eigen::Vector3d>& polygon_points)
      : region_(region), locator_(locator), polygon_(std::move(polygon_uv)) {
    fit_quadratic();
    const std::size_t n = polygon_.size();
    residuals_.reserve(n);
    for (std::size_t k = 0; k < n; ++k) {
      residuals_.push_back(polygon_points[k] - quadratic(polygon_[k]));
      px_.push_back(polygon_[k][0]);
      py_.push_back(polygon_[k][1]);
      rx_.push_back(residuals_[k].x());
      ry_.push_back(residuals_[k].y());
      rz_.push_back(residuals_[k].z());
    }
    scratch_.resize(4 * (n + 1));
    smooth_ = !region.used_fallback || !base_folds();
    if (!smooth_) {
      std::vector<Eigen::Vector3d> x(region.positions.size());
      for (std::size_t v = 0; v < x.size(); ++v) x[v] = position(static_cast<int>(v));
      vertex_normals(x, region.triangles, surface_normals_);
      for (Eigen::Vector3d& n : surface_normals_) n.normalize();
    }
  }

  //! The point of scale-space point uv at height h (scale-space units times
  //! the similarity's scale: a length) over the base. \pre the region's
  //! boundary is a polygon of at least 3 vertices.
  Eigen::Vector3d map(const Vec2d& uv, double h) const {
    if (!smooth_) {
      Eigen::Vector3d normal;
      const Eigen::Vector3d base = surface(uv, normal);
      return h == 0 ? base : Eigen::Vector3d(base + f(h) * normal);
    }
    const Eigen::Vector3d base = quadratic(uv) + boundary_residual(uv);
    if (h == 0) return base;
    return base + f(h) * quadratic_normal(uv);
  }

  //! A point to be mapped off the base: its uv and its height (a length,
  //! positive above the base).
  struct Lifted {
    Vec2d uv;
    double h;
  };

  //! Sets f from the points to be mapped off the base, `top` and `bottom`
  //! the indices of the highest and the lowest (-1: none on that side).
  //! Each side's factor keeps the point whose height times Q's concave
  //! curvature at its own uv is the largest smoothly below half its focal
  //! distance, the curvature capped by its largest at the region's
  //! vertices: never more than that cap allows, and the cap bounds every
  //! point's term, so a point that cannot beat the largest so far is not
  //! measured (the highest goes first).
  void limit_heights(const std::vector<Lifted>& lifted, int top, int bottom) {
    factor_above_ = factor_below_ = 1.0;
    if (top < 0 && bottom < 0) return;
    focal_distances();
    const double cap_above = focal_above_ < kFar ? 1 / focal_above_ : 0.0;
    const double cap_below = focal_below_ < kFar ? 1 / focal_below_ : 0.0;
    double reach_above = 0, reach_below = 0;  // largest height times curvature on each side
    auto measure = [&](const Lifted& p) {
      const bool above = p.h > 0;
      const double cap = above ? cap_above : cap_below, height = std::abs(p.h);
      double& reach = above ? reach_above : reach_below;
      if (!(height * cap > reach)) return;
      const Eigen::Vector2d k = principal_curvatures(p.uv);
      const double bend = above ? k.maxCoeff() : -k.minCoeff();
      reach = std::max(reach, height * std::clamp(bend, 0.0, cap));
    };
    if (top >= 0) measure(lifted[top]);
    if (bottom >= 0) measure(lifted[bottom]);
    for (const Lifted& p : lifted) measure(p);
    factor_above_ = slope(reach_above);
    factor_below_ = slope(reach_below);
  }

private:
  //! f's slope for a point at height h where the normals meet at the focal
  //! distance c, reach = h / c: the point goes to h (1 + (2 h / c)^4)^(-1/4),
  //! about h well below c, smoothly below c / 2 above it.
  static double slope(double reach) {
    const double r = 2 * reach;
    return 1 / std::sqrt(std::sqrt(1 + r * r * r * r));
  }

  //! f(h): the height times the factor of its side (limit_heights).
  double f(double h) const { return h * (h > 0 ? factor_above_ : factor_below_); }

  Eigen::Vector3d position(int v) const {
    const Vec3d& p = region_.positions[v];
    return Eigen::Vector3d(p[0], p[1], p[2]);
  }

  //! Whether the smooth base folds over the region: a region triangle whose
  //! image through B faces against the surface's triangle.
  bool base_folds() const {
    std::vector<Eigen::Vector3d> b(region_.uv.size());
    for (std::size_t v = 0; v < b.size(); ++v) b[v] = quadratic(region_.uv[v]) + boundary_residual(region_.uv[v]);
    for (const Tri& t : region_.triangles) {
      const Eigen::Vector3d nb = (b[t[1]] - b[t[0]]).cross(b[t[2]] - b[t[0]]);
      const Eigen::Vector3d ns = (position(t[1]) - position(t[0])).cross(position(t[2]) - position(t[0]));
      if (nb.dot(ns) <= 0) return true;
    }
    return false;
  }

  //! The piecewise-linear surface at uv, continued past the region's
  //! boundary by Q from the boundary point on the ray from the site, and its
  //! normal: the region's vertex normals interpolated there (where the
  //! projection folded, Q's normal can lie in the surface and would lay a
  //! side wall flat).
  Eigen::Vector3d surface(const Vec2d& uv, Eigen::Vector3d& normal) const {
    const Location at = locator_.containing(uv);
    if (at.tri >= 0) {
      const Tri& t = region_.triangles[at.tri];
      normal = (at.l[0] * surface_normals_[t[0]] + at.l[1] * surface_normals_[t[1]] +
                at.l[2] * surface_normals_[t[2]]).normalized();
      return at.l[0] * position(t[0]) + at.l[1] * position(t[1]) + at.l[2] * position(t[2]);
    }
    const std::vector<int>& loop = region_.boundary;
    const std::size_t n = loop.size();
    int edge = -1;
    double edge_s = 0, last_t = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < n; ++k) {
      const Vec2d& a = region_.uv[loop[k]];
      const Vec2d e = region_.uv[loop[(k + 1) % n]] - a;
      const double den = cross2(uv, e);  // the ray t uv meets a + s e
      if (den == 0) continue;
      const double t = cross2(a, e) / den, s = cross2(a, uv) / den;
      if (s < 0 || s > 1 || t <= 0 || t <= last_t) continue;
      last_t = t, edge = static_cast<int>(k), edge_s = s;
    }
    if (edge < 0) edge = 0;
    const int a = loop[edge], b = loop[(edge + 1) % n];
    const Vec2d c = (1 - edge_s) * region_.uv[a] + edge_s * region_.uv[b];
    normal = ((1 - edge_s) * surface_normals_[a] + edge_s * surface_normals_[b]).normalized();
    return (1 - edge_s) * position(a) + edge_s * position(b) + quadratic(uv) - quadratic(c);
  }

  //! R(uv): the polygon's residuals at mean value coordinates of uv, with
  //! tan(alpha_i / 2) = (r_i r_i+1 - D_i) / (2 A_i), signed, so that they are
  //! defined on both sides of the polygon (mean_value_sums); a point on a
  //! vertex or an edge of it takes boundary_residual_exactly.
  Eigen::Vector3d boundary_residual(const Vec2d& uv) const {
    std::array<double, 4> sums;  // x, y, z, weights
    mean_value_sums(polygon_.size(), px_.data(), py_.data(), rx_.data(), ry_.data(), rz_.data(), uv[0], uv[1],
                    scratch_.data(), sums.data());
    const double x = sums[0], y = sums[1], z = sums[2], weights = sums[3];
    const Eigen::Vector3d result(x / weights, y / weights, z / weights);
    return result.allFinite() ? result : boundary_residual_exactly(uv);
  }

  //! boundary_residual where a point lies on the polygon (or on the line of
  //! an edge, outside it): the vertex's residual, the edge's interpolation,
  //! or zero angles for the collinear edges.
  Eigen::Vector3d boundary_residual_exactly(const Vec2d& uv) const {
    const std::size_t n = polygon_.size();
    std::vector<double> tangents(n), radii(n);
    for (std::size_t i = 0; i < n; ++i) radii[i] = (polygon_[i] - uv).norm();
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = (i + 1) % n;
      if (radii[i] == 0) return residuals_[i];
      const Vec2d si = polygon_[i] - uv, sj = polygon_[j] - uv;
      const double area = cross2(si, sj), dot = si | sj;
      if (area == 0 && dot < 0) {  // on edge (i, j)
        const double f = radii[i] / (radii[i] + radii[j]);
        return (1 - f) * residuals_[i] + f * residuals_[j];
      }
      tangents[i] = area == 0 ? 0.0 : (radii[i] * radii[j] - dot) / area;
    }
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double weights = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double w = (tangents[(i + n - 1) % n] + tangents[i]) / radii[i];
      sum += w * residuals_[i];
      weights += w;
    }
    const Eigen::Vector3d r = sum / weights;
    return r.allFinite() ? r : Eigen::Vector3d::Zero();
  }

  //! focal_above_ / focal_below_: 1 / the largest curvature of Q that turns
  //! its normals towards each other on the side of +N / -N, over the
  //! region's vertices (kFar where none does).
  void focal_distances() {
    double above = 0, below = 0;  // largest curvature bending towards +N, -N
    for (const Vec2d& p : region_.uv) {
      const Eigen::Vector2d k = principal_curvatures(p);
      above = std::max(above, k.maxCoeff());
      below = std::max(below, -k.minCoeff());
    }
    focal_above_ = above > 1 / kFar ? 1 / above : kFar;
    focal_below_ = below > 1 / kFar ? 1 / below : kFar;
  }

  //! Q's principal curvatures at uv, positive where the surface bends
  //! towards its normal (concave seen from outside): the eigenvalues of
  //! I^-1 II, of the first and second fundamental forms.
  Eigen::Vector2d principal_curvatures(const Vec2d& uv) const {
    Eigen::Vector3d qu, qv;
    derivatives(uv, qu, qv);
    const Eigen::Vector3d n = qu.cross(qv).normalized();
    const double s = inv_extent_ * inv_extent_;  // d/du of the scaled basis
    const Eigen::Vector3d quu = 2 * coefficients_.row(3).transpose() * s, quv = coefficients_.row(4).transpose() * s,
                          qvv = 2 * coefficients_.row(5).transpose() * s;
    Eigen::Matrix2d first, second;
    first << qu.dot(qu), qu.dot(qv), qu.dot(qv), qv.dot(qv);
    second << quu.dot(n), quv.dot(n), quv.dot(n), qvv.dot(n);
    const Eigen::Matrix2d shape = first.inverse() * second;
    if (!shape.allFinite()) return Eigen::Vector2d::Zero();
    // The shape operator is self-adjoint in I: its eigenvalues are real.
    const double tr = shape.trace(), det = shape.determinant();
    const double disc = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
    return Eigen::Vector2d(0.5 * tr - disc, 0.5 * tr + disc);
  }

  //! quadratic_: the least-squares quadratic Q(uv) of the region's positions
  //! in uv (centred and scaled to the region's extent); linear with fewer
  //! than 12 vertices, where a quadratic is poorly held.
  void fit_quadratic() {
    const std::size_t nv = region_.uv.size();
    Vec2d lo = region_.uv[0], hi = region_.uv[0];
    for (const Vec2d& p : region_.uv) lo.minimize(p), hi.maximize(p);
    centre_ = 0.5 * (lo + hi);
    const double extent = std::max(hi[0] - lo[0], hi[1] - lo[1]);
    inv_extent_ = extent > 0 ? 1 / extent : 1;
    terms_ = nv >= 12 ? 6 : 3;
    Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(terms_, terms_), atb = Eigen::MatrixXd::Zero(terms_, 3);
    for (std::size_t v = 0; v < nv; ++v) {
      const Eigen::Matrix<double, 6, 1> b = basis(region_.uv[v]);
      ata += b.head(terms_) * b.head(terms_).transpose();
      atb += b.head(terms_) * position(static_cast<int>(v)).transpose();
    }
    coefficients_ = Eigen::Matrix<double, 6, 3>::Zero();
    const Eigen::MatrixXd solved = ata.ldlt().solve(atb);
    if (solved.allFinite()) coefficients_.topRows(terms_) = solved;
  }

  Eigen::Matrix<double, 6, 1> basis(const Vec2d& uv) const {
    const double u = (uv[0] - centre_[0]) * inv_extent_, v = (uv[1] - centre_[1]) * inv_extent_;
    Eigen::Matrix<double, 6, 1> b;
    b << 1, u, v, u * u, u * v, v * v;
    return b;
  }

  Eigen::Vector3d quadratic(const Vec2d& uv) const { return coefficients_.transpose() * basis(uv); }

  //! dQ/du and dQ/dv at uv, in scale-space units.
  void derivatives(const Vec2d& uv, Eigen::Vector3d& qu, Eigen::Vector3d& qv) const {
    const double u = (uv[0] - centre_[0]) * inv_extent_, v = (uv[1] - centre_[1]) * inv_extent_;
    qu = (coefficients_.row(1).transpose() + 2 * u * coefficients_.row(3).transpose() +
          v * coefficients_.row(4).transpose()) * inv_extent_;
    qv = (coefficients_.row(2).transpose() + u * coefficients_.row(4).transpose() +
          2 * v * coefficients_.row(5).transpose()) * inv_extent_;
  }

  //! The unit normal Q_u x Q_v (zero where it vanishes): the region's
  //! triangles are CCW in uv and oriented like the surface, so it points out.
  Eigen::Vector3d quadratic_normal(const Vec2d& uv) const {
    Eigen::Vector3d qu, qv;
    derivatives(uv, qu, qv);
    const Eigen::Vector3d n = qu.cross(qv);
    const double len = n.norm();
    return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
  }

  static constexpr double kFar = 1e30;
  const FlatRegion& region_;
  const FlatLocator& locator_;
  bool smooth_ = true;  // the smooth base; else the surface itself
  std::vector<Eigen::Vector3d> surface_normals_;       // unit, per region vertex, where !smooth_
  const std::vector<Vec2d> polygon_;                   // uv of the surface points B passes through
  std::vector<Eigen::Vector3d> residuals_;             // per polygon point: p_k - Q(uv_k)
  std::vector<double> px_, py_, rx_, ry_, rz_;         // the polygon and its residuals, by coordinate
  mutable std::vector<double> scratch_;                // of boundary_residual: s_x, s_y, r, tan
  double focal_above_ = kFar, focal_below_ = kFar;
  double factor_above_ = 1, factor_below_ = 1;  // f's slope on each side
  Vec2d centre_{0, 0};
  double inv_extent_ = 1;
  int terms_ = 6;
  Eigen::Matrix<double, 6, 3> coefficients_ = Eigen::Matrix<double, 6, 3>::Zero();
};

//! The rotation taking unit vector a to unit vector b about a x b.
Eigen::Matrix3d minimal_rotation(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d v = a.cross(b);
  const double c = a.dot(b);
  if (c <= -1 + 1e-9) return Eigen::Matrix3d::Identity();  // opposite: no meaningful estimate
  Eigen::Matrix3d vx;
  vx << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return Eigen::Matrix3d::Identity() + vx + vx * vx / (1 + c);
}

//! The LDLT of a scale's Laplacian system, in the system's own order when its
//! envelope is narrow, with AMD's fill-reducing order otherwise. The cut
//! numbers a scale's points in the proxy's face order, so a coherent proxy
//! gives a banded system (the fish's plates: 228 unknowns, a mean envelope
//! width of 21), and a natural-order factor's fill stays inside the envelope;
//! there the AMD ordering cost more than the factorisation itself (a fifth of
//! this stage). A proxy in scattered order still gets AMD.
class LaplacianSolver {
public:
  using SpMat = Eigen::SparseMatrix<double>;
  //! `upper`: the system's upper triangle, each column's rows ascending: what
  //! the natural-order LDLT reads (SimplicialLDLT::compute would rebuild it
  //! from a full matrix, twice over: its natural-order test does not match
  //! NaturalOrdering<int>). `full()` makes the whole symmetric matrix, for
  //! AMD's order only. The upper triangle of a symmetric matrix has its envelope.
  template <class Full>
  LaplacianSolver(const SpMat& upper, Full full) : natural_(narrow_envelope(upper)) {
    if (natural_) natural_ldlt_.compute_upper(upper);
    else amd_ldlt_.compute(full());
  }
  bool ok() const { return (natural_ ? natural_ldlt_.info() : amd_ldlt_.info()) == Eigen::Success; }
  Eigen::MatrixXd solve(const Eigen::MatrixXd& b) const {
    return natural_ ? Eigen::MatrixXd(natural_ldlt_.solve(b)) : Eigen::MatrixXd(amd_ldlt_.solve(b));
  }

private:
  //! SimplicialLDLT's own symbolic and numeric steps on an upper triangle as
  //! given, in natural order (no permutation): the factor compute() makes of
  //! the matrix this triangle is the upper part of, without its copies.
  class UpperNaturalLDLT : public Eigen::SimplicialLDLT<SpMat, Eigen::Upper, Eigen::NaturalOrdering<int>> {
  public:
    void compute_upper(const SpMat& upper) {
      analyzePattern_preordered(upper, true);
      factorize_preordered<true>(upper);
    }
  };

  //! Whether the mean envelope width (row i reaches back to its first nonzero)
  //! is at most 2 sqrt(n), as in a good ordering of a mesh's graph.
  static bool narrow_envelope(const SpMat& a) {
    const int n = static_cast<int>(a.outerSize());
    double envelope = 0;
    for (int c = 0; c < n; ++c) {
      int first = c;
      for (SpMat::InnerIterator it(a, c); it; ++it) first = std::min(first, static_cast<int>(it.row()));
      envelope += c - first;
    }
    return envelope <= 2.0 * n * std::sqrt(static_cast<double>(n));
  }

  bool natural_;
  UpperNaturalLDLT natural_ldlt_;
  Eigen::SimplicialLDLT<SpMat> amd_ldlt_;
};

//! The two ends of an edge key (smaller << 32 | larger).
inline int edge_lower(std::uint64_t e) { return static_cast<int>(e >> 32); }
inline int edge_upper(std::uint64_t e) { return static_cast<int>(e & 0xffffffffu); }

//! How many points reach no held point through the edges (each edge a
//! (smaller << 32 | larger) key): union-find over the edges (path halving,
//! union by smaller root id), then a point counts when its component holds
//! no held point. No adjacency lists to build.
long unconstrained_points(const std::vector<std::uint64_t>& edges, const std::vector<char>& fixed) {
  const int n = static_cast<int>(fixed.size());
  std::vector<int> parent(n);
  for (int i = 0; i < n; ++i) parent[i] = i;
  auto root = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (std::uint64_t e : edges) {
    const int a = root(edge_lower(e)), b = root(edge_upper(e));
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  std::vector<char> held(n, 0);  // per root: its component holds a held point
  for (int i = 0; i < n; ++i) {
    if (fixed[i]) held[root(i)] = 1;
  }
  long unreached = 0;
  for (int i = 0; i < n; ++i) unreached += held[root(i)] ? 0 : 1;
  return unreached;
}

//! One call of deform (paper 4.2), phase by phase: run() lists them. Each
//! phase reads what the earlier ones left in the members; any of them may
//! throw RegionError (stage "deform").
class Deformer {
public:
  Deformer(const ScaleMesh& stitched, const FlatRegion& region, const Similarity2& fit,
           const PreparedProxy& proxy, const DeformParams& params)
      : stitched_(stitched), region_(region), fit_(fit), proxy_(proxy), params_(params),
        nb_(static_cast<int>(region.boundary.size())), n_(static_cast<int>(stitched.points.size())),
        least_squares_(params.energy == DeformParams::Energy::least_squares) {}

  //! The deformed scale: see deform() in deform.h.
  ScalePatch run() {
    check_input();
    mark_rings();
    if (params_.method == DeformParams::Method::shell) {
      check_triangles();
      shell_map();
      return make_patch();
    }
    map_by_similarity();
    const FlatLocator locator(region_);
    place_rings(locator);
    hold_skirt_and_overhangs(locator);
    collect_edges();
    laplacian_coordinates();
    check_reachable();
    number_free_points();
    if (nf_ > 0) solve_laplacian();
    if (layered_) follow_ground();
    return make_patch();
  }

private:
  [[noreturn]] void fail(const std::string& reason) const {
    throw RegionError(region_.region_id, "deform", reason);
  }

  //! Rejects a region of fewer than 3 vertices, a stitched scale with fewer
  //! points than ring 1, a non-positive fit scale or a bad height scale.
  void check_input() const {
    if (nb_ < 3 || region_.positions.size() < 3) fail("the region has fewer than 3 vertices");
    if (n_ < nb_) fail("the stitched scale has fewer points than the region boundary");
    if (!(fit_.scale > 0) || !std::isfinite(fit_.scale)) fail("the fit's scale is not positive and finite");
    if (!(params_.height_scale >= 0) || !std::isfinite(params_.height_scale))
      fail("the height scale is not finite and >= 0");
    if (!(std::abs(params_.tilt_rad) < 0.5 * M_PI)) fail("the tilt is not finite and within (-pi/2, pi/2)");
    if (!(params_.overhang_lift >= 1.0) || !std::isfinite(params_.overhang_lift))
      fail("the overhang lift is not finite and >= 1");
  }

  //! \throw on a triangle with a corner out of range or repeated (the
  //! Laplacian's collect_edges finds them on its way).
  void check_triangles() const {
    for (const Tri& t : stitched_.triangles)
      for (int k = 0; k < 3; ++k)
        if (t[k] < 0 || t[k] >= n_ || t[k] == t[(k + 1) % 3]) fail("the stitched scale has an invalid triangle");
  }

  //! fixed_: 1 on ring 1 (the first nb points) and ring 2 (stitched.ring2).
  //! \throw on a ring-2 point in ring 1, out of range or repeated.
  void mark_rings() {
    fixed_.assign(n_, 0);
    std::fill(fixed_.begin(), fixed_.begin() + nb_, 1);
    for (int v : stitched_.ring2) {
      if (v < nb_ || v >= n_ || fixed_[v]) fail("ring-2 vertex " + std::to_string(v) + " is out of range or repeated");
      fixed_[v] = 1;
    }
  }

  //! Proxy height z as placed: the overhang above reach_above raised by
  //! overhang_lift, then everything times height_scale (z = 0 stays 0).
  double placed_height(double z) const {
    const double h = proxy_.reach_above;
    if (params_.overhang_lift != 1.0 && z > h) z = h + params_.overhang_lift * (z - h);
    return z * params_.height_scale;
  }

  //! (a) x0_: every point mapped to scale space (xy by fit.invert, z by
  //! height_scale / fit.scale), then through the best similarity (Umeyama,
  //! with scaling) of the flattened region (uv, 0) onto its surface positions.
  //! \throw when the similarity is not finite.
  void map_by_similarity() {
    Eigen::Matrix4d sim;
    similarity_of(region_, [this](const std::string& r) { fail(r); }, &sim);
    const Eigen::Matrix3d sr = sim.topLeftCorner<3, 3>();
    const Eigen::Vector3d st = sim.topRightCorner<3, 1>();
    x0_.resize(n_);
    x_.resize(n_);
    // The tilt's shear in proxy coordinates: the height as placed times its
    // tangent, so the lean is the angle itself; z = 0 points stay bit for bit.
    const double shear = params_.tilt_rad != 0 ? std::tan(params_.tilt_rad) : 0.0;
    for (int i = 0; i < n_; ++i) {
      const Vec3d& q = stitched_.points[i];
      const double z = placed_height(q[2]);
      const Vec2d uv = fit_.invert(Vec2d(shear != 0 ? q[0] + z * shear : q[0], q[1]));
      x0_[i] = sr * Eigen::Vector3d(uv[0], uv[1], z / fit_.scale) + st;
    }
  }

  //! x_ by the shell map (DeformParams::Method::shell): point i of the
  //! stitched scale at scale-space position fit.invert(xy) (after the tilt's
  //! shear) and height z height_scale / fit.scale times the similarity's
  //! scale, as the similarity would place it on a plane. The rings are where
  //! paper 4.2 holds them: ring 1 on the region's boundary (make_patch puts
  //! it there bit for bit), ring 2 at its barycentric image on the surface,
  //! so that the stitch bands of two neighbours lie on the same surface and
  //! cannot cross; the rest of the skirt lies on the shell's smooth base.
  void shell_map() {
    const double scale = similarity_of(region_, [this](const std::string& r) { fail(r); });
    const FlatLocator locator(region_);
    // B passes through ring 2's surface images (or, without a ring 2, the
    // region's boundary), so the skirt meets the stitch band on the surface.
    std::vector<Vec2d> polygon_uv;
    std::vector<Eigen::Vector3d> polygon_points;
    if (stitched_.ring2.size() >= 3) {
      for (int v : stitched_.ring2) {
        polygon_uv.push_back(fit_.invert(xy(v)));
        polygon_points.push_back(surface_image(locator, v));
      }
    } else {
      for (int b : region_.boundary) {
        polygon_uv.push_back(region_.uv[b]);
        polygon_points.emplace_back(region_.positions[b][0], region_.positions[b][1], region_.positions[b][2]);
      }
    }
    Shell shell(region_, locator, polygon_uv, polygon_points);
    const double shear = params_.tilt_rad != 0 ? std::tan(params_.tilt_rad) : 0.0;
    const double height_unit = scale / fit_.scale;
    // The points off the base, the highest and the lowest.
    static thread_local std::vector<Shell::Lifted> lifted;
    lifted.clear();
    int top = -1, bottom = -1;
    for (int i = nb_; i < n_; ++i) {
      const Vec3d& q = stitched_.points[i];
      const double z = placed_height(q[2]);
      if (z == 0) continue;
      const double h = z * height_unit;
      const int k = static_cast<int>(lifted.size());
      if (h > 0 && (top < 0 || h > lifted[top].h)) top = k;
      if (h < 0 && (bottom < 0 || h < lifted[bottom].h)) bottom = k;
      lifted.push_back({fit_.invert(Vec2d(shear != 0 ? q[0] + z * shear : q[0], q[1])), h});
    }
    shell.limit_heights(lifted, top, bottom);
    x_.resize(n_);
    // Ring 1 is the region's boundary (make_patch), ring 2 the polygon.
    const bool ring2_placed = stitched_.ring2.size() >= 3;
    for (int i = 0; i < nb_; ++i) x_[i] = Eigen::Vector3d::Zero();
    if (ring2_placed)
      for (std::size_t k = 0; k < stitched_.ring2.size(); ++k) x_[stitched_.ring2[k]] = polygon_points[k];
    for (int i = nb_; i < n_; ++i) {
      if (fixed_[i] && ring2_placed) continue;
      const Vec3d& q = stitched_.points[i];
      const double z = placed_height(q[2]);
      const Vec2d uv = fit_.invert(Vec2d(shear != 0 ? q[0] + z * shear : q[0], q[1]));
      x_[i] = shell.map(uv, z * height_unit);
      if (!x_[i].allFinite()) fail("the shell map of point " + std::to_string(i) + " is not finite");
    }
    shell_ = true;
  }

  //! The surface point of proxy point `i` through the flattened region.
  Eigen::Vector3d surface_image(const FlatLocator& locator, int i) const {
    const Vec3d p = locator.map(fit_.invert(Vec2d(stitched_.points[i][0], stitched_.points[i][1])));
    return Eigen::Vector3d(p[0], p[1], p[2]);
  }

  //! The hard constraints of paper 4.2: ring 1 at the region's boundary
  //! vertices, ring 2 at its barycentric images in the flattened triangles.
  void place_rings(const FlatLocator& locator) {
    for (int i = 0; i < nb_; ++i) {
      const Vec3d& p = region_.positions[region_.boundary[i]];
      x_[i] = Eigen::Vector3d(p[0], p[1], p[2]);
    }
    for (int v : stitched_.ring2) x_[v] = surface_image(locator, v);
  }

  //! The points held besides the rings. With params.pin_skirt every flat
  //! skirt point (z = 0, not over an overhang) at its surface image. With
  //! overhangs (layered_): ring_fixed_ keeps the held set so far, and every
  //! overhang point is held at x0_, out of the Laplacian, which then runs on
  //! the layer below alone; follow_ground places the overhangs after it.
  void hold_skirt_and_overhangs(const FlatLocator& locator) {
    const auto& over = stitched_.point_over;
    layered_ = !over.empty() && std::count(over.begin(), over.end(), 1) > 0;
    if (params_.pin_skirt) {
      for (int i = 0; i < n_; ++i) {
        if (fixed_[i] || stitched_.points[i][2] != 0 || (layered_ && over[i])) continue;
        const Eigen::Vector3d p = surface_image(locator, i);
        fixed_[i] = 1;
        x_[i] = p;
      }
    }
    if (!layered_) return;
    ring_fixed_ = fixed_;
    for (int i = 0; i < n_; ++i) {
      if (over[i] && !fixed_[i]) fixed_[i] = 1, x_[i] = x0_[i];
    }
  }

  //! Whether edge (a, b) is in the Laplacian: with overhangs, only the edges
  //! between points of the ground layer.
  bool in_laplacian(int a, int b) const {
    return !layered_ || (!stitched_.point_over[a] && !stitched_.point_over[b]);
  }

  //! edges_: the stitched mesh's edges in the Laplacian, unique, sorted by
  //! (smaller, larger) end. A counting sort on the smaller end, then each
  //! point's few larger neighbours in place (std::sort of all the face edges
  //! cost a tenth of this stage). \throw on a triangle with an invalid corner.
  void collect_edges() {
    std::vector<int> lower_start(n_ + 1, 0);
    for (const Tri& t : stitched_.triangles) {
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];
        if (a < 0 || b < 0 || a >= n_ || b >= n_ || a == b) fail("the stitched scale has an invalid triangle");
        if (in_laplacian(a, b)) ++lower_start[std::min(a, b) + 1];
      }
    }
    for (int i = 0; i < n_; ++i) lower_start[i + 1] += lower_start[i];
    std::vector<int> upper(lower_start[n_]), cursor(lower_start.begin(), lower_start.end() - 1);
    for (const Tri& t : stitched_.triangles)
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];
        if (in_laplacian(a, b)) upper[cursor[std::min(a, b)]++] = std::max(a, b);
      }
    edges_.reserve(upper.size());
    for (int a = 0; a < n_; ++a) {
      const auto begin = upper.begin() + lower_start[a], end = upper.begin() + lower_start[a + 1];
      std::sort(begin, end);
      for (auto b = begin; b != end; ++b)
        if (b == begin || *b != *(b - 1))
          edges_.push_back((static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(*b));
    }
  }

  //! degree_ and delta_ = L x0_ for the uniform Laplacian L = D - A of edges_:
  //! the Laplacian coordinates the solve reproduces.
  void laplacian_coordinates() {
    degree_.assign(n_, 0);
    delta_.assign(n_, Eigen::Vector3d::Zero());
    for (std::uint64_t e : edges_) {
      const int a = edge_lower(e), b = edge_upper(e);
      ++degree_[a];
      ++degree_[b];
      delta_[a] += x0_[a] - x0_[b];
      delta_[b] += x0_[b] - x0_[a];
    }
  }

  //! \throw unless every point reaches a held one: L_ff is singular otherwise.
  void check_reachable() const {
    const long unreached = unconstrained_points(edges_, fixed_);
    if (unreached > 0) {
      fail(std::to_string(unreached) + " points of the stitched scale are connected to neither constrained ring");
    }
  }

  //! free_index_: per point, its unknown (in point order), -1 when held; nf_
  //! the number of unknowns.
  void number_free_points() {
    free_index_.assign(n_, -1);
    for (int i = 0; i < n_; ++i) {
      if (!fixed_[i]) free_index_[i] = nf_++;
    }
  }

  //! (b, c) x_ on the free points: the Laplacian system (DeformParams::energy)
  //! factored once, solved for delta_, then once per rotation round.
  //! \pre nf_ > 0. \throw on a failed factorisation or solve.
  void solve_laplacian() {
    move_held_to_rhs();
    assemble_system();
    const LaplacianSolver ldlt(upper_, [this]() -> const Eigen::SparseMatrix<double>& {
      if (!least_squares_) assemble_full_membrane();
      return system_;
    });
    if (!ldlt.ok()) fail("the Laplacian factorisation failed");
    rhs_.resize(nf_, 3);
    if (least_squares_) target_.resize(n_, 3);
    solve(ldlt, delta_);
    rotate_and_solve(ldlt);
  }

  //! fixed_part_: per row of L, the sum over its held columns of L_ij x_j.
  void move_held_to_rhs() {
    fixed_part_.assign(n_, Eigen::Vector3d::Zero());
    for (int i = 0; i < n_; ++i) {
      if (free_index_[i] < 0) fixed_part_[i] += degree_[i] * x_[i];
    }
    for (std::uint64_t e : edges_) {
      const int a = edge_lower(e), b = edge_upper(e);
      if (free_index_[b] < 0) fixed_part_[a] -= x_[b];
      if (free_index_[a] < 0) fixed_part_[b] -= x_[a];
    }
  }

  //! upper_: the upper triangle of the membrane's L_ff (free rows and
  //! columns), or of SCOL*04's least squares A^T A with A = L[:, free] (every
  //! row; at_ = A^T, system_ the whole of it), the bi-Laplacian on the free
  //! points. Both SPD once every point reaches a held one (check_reachable).
  void assemble_system() {
    if (least_squares_) {
      std::vector<Eigen::Triplet<double>> trip;
      trip.reserve(n_ + 2 * edges_.size());
      for (int i = 0; i < n_; ++i) {
        if (free_index_[i] >= 0) trip.emplace_back(i, free_index_[i], degree_[i]);
      }
      for (std::uint64_t e : edges_) {
        const int a = edge_lower(e), b = edge_upper(e);
        if (free_index_[b] >= 0) trip.emplace_back(a, free_index_[b], -1.0);
        if (free_index_[a] >= 0) trip.emplace_back(b, free_index_[a], -1.0);
      }
      Eigen::SparseMatrix<double> a_full(n_, nf_);
      a_full.setFromTriplets(trip.begin(), trip.end());
      at_ = a_full.transpose();
      system_ = at_ * a_full;
      upper_.resize(nf_, nf_);
      upper_.selfadjointView<Eigen::Upper>() = system_.selfadjointView<Eigen::Lower>();
      return;
    }
    assemble_upper_membrane();
  }

  //! upper_ for the membrane, straight into compressed columns: column j
  //! (free point b) holds -1 at each free neighbour a < b, rows ascending
  //! (edges_ is sorted by its smaller end), then the degree on the diagonal:
  //! the entries and order of Eigen's own upper triangle of L_ff.
  void assemble_upper_membrane() {
    upper_.resize(nf_, nf_);
    int* outer = upper_.outerIndexPtr();
    std::fill(outer, outer + nf_ + 1, 0);
    for (std::uint64_t e : edges_) {
      const int a = edge_lower(e), b = edge_upper(e);
      if (free_index_[a] >= 0 && free_index_[b] >= 0) ++outer[free_index_[b] + 1];
    }
    for (int j = 0; j < nf_; ++j) outer[j + 1] += outer[j] + 1;  // + the diagonal
    upper_.resizeNonZeros(outer[nf_]);
    int* inner = upper_.innerIndexPtr();
    double* value = upper_.valuePtr();
    cursor_.assign(outer, outer + nf_);
    for (std::uint64_t e : edges_) {
      const int a = edge_lower(e), b = edge_upper(e);
      if (free_index_[a] < 0 || free_index_[b] < 0) continue;
      const int k = cursor_[free_index_[b]]++;
      inner[k] = free_index_[a];
      value[k] = -1.0;
    }
    for (int i = 0; i < n_; ++i) {
      if (free_index_[i] < 0) continue;
      const int k = cursor_[free_index_[i]];
      inner[k] = free_index_[i];
      value[k] = degree_[i];
    }
  }

  //! system_: the membrane's whole L_ff, for AMD's order (a scattered proxy).
  void assemble_full_membrane() {
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(n_ + 2 * edges_.size());
    for (int i = 0; i < n_; ++i) {
      if (free_index_[i] >= 0) trip.emplace_back(free_index_[i], free_index_[i], degree_[i]);
    }
    for (std::uint64_t e : edges_) {
      const int a = edge_lower(e), b = edge_upper(e);
      if (free_index_[a] < 0 || free_index_[b] < 0) continue;
      trip.emplace_back(free_index_[a], free_index_[b], -1.0);
      trip.emplace_back(free_index_[b], free_index_[a], -1.0);
    }
    system_.resize(nf_, nf_);
    system_.setFromTriplets(trip.begin(), trip.end());
  }

  //! x_ on the free points for Laplacian coordinates d (per point).
  //! \pre rhs_ (and, for least squares, target_) sized. \throw on a failed
  //! or non-finite solve.
  void solve(const LaplacianSolver& ldlt, const std::vector<Eigen::Vector3d>& d) {
    for (int i = 0; i < n_; ++i) {
      if (least_squares_) {
        target_.row(i) = (d[i] - fixed_part_[i]).transpose();
      } else if (free_index_[i] >= 0) {
        rhs_.row(free_index_[i]) = (d[i] - fixed_part_[i]).transpose();
      }
    }
    if (least_squares_) rhs_ = at_ * target_;
    sol_ = ldlt.solve(rhs_);
    if (!ldlt.ok() || !sol_.allFinite()) fail("the Laplacian solve failed or is not finite");
    for (int i = 0; i < n_; ++i) {
      if (free_index_[i] >= 0) x_[i] = sol_.row(free_index_[i]).transpose();
    }
  }

  //! Implicit optimisation [SCOL*04] (DeformParams::rotation_rounds, opt-in):
  //! per round each Laplacian coordinate turns by the minimal rotation of its
  //! vertex normal from x0_ to the last solve, and the same factorisation
  //! solves again. No isotropic scale: estimated from one-ring lengths it
  //! feeds back and overshoots.
  void rotate_and_solve(const LaplacianSolver& ldlt) {
    std::vector<Eigen::Vector3d> n0, n1, rotated;
    if (params_.rotation_rounds > 0) {
      vertex_normals(x0_, stitched_.triangles, n0);
      rotated.resize(n_);
    }
    for (int round = 0; round < params_.rotation_rounds; ++round) {
      vertex_normals(x_, stitched_.triangles, n1);
      for (int i = 0; i < n_; ++i) {
        rotated[i] = delta_[i];
        const double a = n0[i].norm(), b = n1[i].norm();
        if (!(a > 0) || !(b > 0)) continue;
        rotated[i] = minimal_rotation(n0[i] / a, n1[i] / b) * delta_[i];
      }
      solve(ldlt, rotated);
    }
  }

  Vec2d xy(std::size_t v) const { return Vec2d(stitched_.points[v][0], stitched_.points[v][1]); }

  //! Overhangs (a roof tile's underside over its skirt, a horn bent over it):
  //! the layers under and over an overhang must move together to keep their
  //! order. The correction h = x_ - x0_ of the ground layer (solved alone) is
  //! carried to the overhang by shear_over_box, or, where that has too few
  //! samples, by follow_ground_triangles. \pre layered_, after the solve.
  void follow_ground() {
    const std::size_t n = stitched_.points.size();
    std::vector<Eigen::Vector3d> h(n);
    for (std::size_t i = 0; i < n; ++i) h[i] = x_[i] - x0_[i];
    std::vector<int> ground;
    std::vector<char> on_ground(n, 0);
    for (std::size_t t = 0; t < stitched_.triangles.size(); ++t) {
      const int s = stitched_.source_face[t];
      if (s >= 0 && !proxy_.face_ground[s]) continue;
      ground.push_back(static_cast<int>(t));
      for (int v : stitched_.triangles[t]) on_ground[v] = 1;
    }
    if (ground.empty()) return;
    if (shear_over_box(h, on_ground)) return;
    follow_ground_triangles(h, ground);
  }

  //! The ground's correction h fitted by a quadratic in proxy xy over the
  //! overhangs' box (the box of their points, 10 % larger); every point in the
  //! box that no ring holds (ring_fixed_), skin and overhang alike, moves by
  //! it: a smooth shear keeps any two points of one vertical line in order,
  //! where the ground's piecewise-linear correction would bend at its edges
  //! and fold a thin overhang. Returns false, changing nothing, with fewer
  //! than 12 ground points in the box or a non-finite fit.
  bool shear_over_box(const std::vector<Eigen::Vector3d>& h, const std::vector<char>& on_ground) {
    const std::size_t n = stitched_.points.size();
    Vec2d lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (std::size_t v = 0; v < n; ++v) {
      if (!stitched_.point_over[v]) continue;
      lo.minimize(xy(v));
      hi.maximize(xy(v));
    }
    const Vec2d pad = 0.1 * (hi - lo);
    lo -= pad;
    hi += pad;
    auto in_box = [&](const Vec2d& p) { return p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1]; };
    auto basis = [](const Vec2d& p) {
      Eigen::Matrix<double, 6, 1> b;
      b << 1, p[0], p[1], p[0] * p[0], p[0] * p[1], p[1] * p[1];
      return b;
    };
    Eigen::Matrix<double, 6, 6> ata = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 3> atb = Eigen::Matrix<double, 6, 3>::Zero();
    int samples = 0;
    for (std::size_t v = 0; v < n; ++v) {
      if (!on_ground[v] || stitched_.point_over[v] || !in_box(xy(v))) continue;
      const auto b = basis(xy(v));
      ata += b * b.transpose();
      atb += b * h[v].transpose();
      ++samples;
    }
    if (samples < 12) return false;
    const Eigen::Matrix<double, 6, 3> quadratic = ata.ldlt().solve(atb);
    if (!quadratic.allFinite()) return false;
    for (std::size_t v = 0; v < n; ++v) {
      if (!ring_fixed_[v] || stitched_.point_over[v]) {
        if (in_box(xy(v))) x_[v] = x0_[v] + quadratic.transpose() * basis(xy(v));
      }
    }
    return true;
  }

  //! Every overhang point moves by the ground's correction h interpolated in
  //! the ground triangle (of `ground`) nearest to it in proxy xy.
  void follow_ground_triangles(const std::vector<Eigen::Vector3d>& h, const std::vector<int>& ground) {
    const std::size_t n = stitched_.points.size();
    for (std::size_t v = 0; v < n; ++v) {
      if (!stitched_.point_over[v]) continue;
      const Vec2d p = xy(v);
      double best = std::numeric_limits<double>::infinity();
      Vec3d best_l(1, 0, 0);
      int best_t = ground[0];
      for (const int t : ground) {
        const Tri& f = stitched_.triangles[t];
        Vec3d l;
        const double d = closest_barycentric(p, xy(f[0]), xy(f[1]), xy(f[2]), l);
        if (d < best) best = d, best_l = l, best_t = t;
        if (d == 0) break;
      }
      const Tri& f = stitched_.triangles[best_t];
      x_[v] = x0_[v] + best_l[0] * h[f[0]] + best_l[1] * h[f[1]] + best_l[2] * h[f[2]];
    }
  }

  //! The patch: x_ with ring 1 replaced by the surface positions bit for bit
  //! and their global ids (-1 elsewhere), the stitched triangles and corner
  //! uvs, and the genus from the Euler characteristic of a one-loop surface.
  ScalePatch make_patch() const {
    ScalePatch patch;
    patch.region_id = region_.region_id;
    patch.proxy_id = static_cast<std::uint8_t>(proxy_.id);
    // With overhangs some edges are not in the Laplacian: count them from the
    // faces (each interior edge twice, the nb edges of ring 1 once).
    const long n_edges = layered_ || shell_ ? (3 * static_cast<long>(stitched_.triangles.size()) + nb_) / 2
                                  : static_cast<long>(edges_.size());
    const long chi = static_cast<long>(n_) - n_edges + static_cast<long>(stitched_.triangles.size());
    patch.genus = static_cast<int>((1 - chi) / 2);
    patch.points.resize(n_);
    patch.global_id.assign(n_, -1);
    for (int i = 0; i < n_; ++i) patch.points[i] = Vec3d(x_[i].x(), x_[i].y(), x_[i].z());
    for (int i = 0; i < nb_; ++i) {
      patch.points[i] = region_.positions[region_.boundary[i]];  // bit for bit
      patch.global_id[i] = region_.global_ids[region_.boundary[i]];
    }
    patch.triangles = stitched_.triangles;
    patch.face_uv.resize(stitched_.face_uv.size());
    for (std::size_t t = 0; t < stitched_.face_uv.size(); ++t)
      for (int k = 0; k < 3; ++k)
        patch.face_uv[t][k] = Vec2f(static_cast<float>(stitched_.face_uv[t][k][0]),
                                    static_cast<float>(stitched_.face_uv[t][k][1]));
    return patch;
  }

  const ScaleMesh& stitched_;
  const FlatRegion& region_;
  const Similarity2& fit_;
  const PreparedProxy& proxy_;
  const DeformParams& params_;
  const int nb_, n_;                  // ring-1 points, all points
  const bool least_squares_;
  std::vector<char> fixed_;           // per point: held in the solve
  std::vector<char> ring_fixed_;      // with overhangs: held before them
  bool layered_ = false;              // the scale has overhangs
  bool shell_ = false;                // placed by the shell map
  std::vector<Eigen::Vector3d> x0_;   // the similarity-mapped scale
  std::vector<Eigen::Vector3d> x_;    // held positions, then the solution
  std::vector<std::uint64_t> edges_;  // (smaller << 32 | larger)
  std::vector<int> degree_;
  std::vector<Eigen::Vector3d> delta_;  // L x0_
  std::vector<int> free_index_;
  int nf_ = 0;
  std::vector<Eigen::Vector3d> fixed_part_;
  Eigen::SparseMatrix<double> at_, system_, upper_;
  std::vector<int> cursor_;  // scratch of assemble_upper_membrane
  Eigen::MatrixXd target_, rhs_, sol_;
};

}  // namespace

Vec3d map_to_surface(const FlatRegion& region, const Vec2d& uv) {
  const Location at = locate_linear(region, uv);
  return at.tri < 0 ? Vec3d(0, 0, 0) : interpolate(region, region.triangles[at.tri], at.l);
}

ScalePatch deform(const ScaleMesh& stitched, const FlatRegion& region, const Similarity2& fit,
                  const PreparedProxy& proxy, const DeformParams& params) {
  return Deformer(stitched, region, fit, proxy, params).run();
}

}  // namespace scales
