//! Merging (paper 4.2): similarity [Umeyama 1991, in place of ZG07's], then
//! Laplacian deformation with implicit optimisation [SCOL*04], two rings fixed.

#include "stages/region/deform.h"

#include "engine/core/geometry2d.h"

#include "engine/core/region_error.h"

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace scales {
namespace {


//! Barycentric coordinates of p in (a, b, c); false for a degenerate triangle.
bool barycentric(const Vec2d& p, const Vec2d& a, const Vec2d& b, const Vec2d& c, Vec3d& l) {
  const double d = cross2(b - a, c - a);
  if (d == 0 || !std::isfinite(d)) return false;
  const double l1 = cross2(p - a, c - a) / d;
  const double l2 = cross2(b - a, p - a) / d;
  l = Vec3d(1 - l1 - l2, l1, l2);
  return true;
}

//! Barycentric coordinates of the point of triangle (a, b, c) closest to p,
//! and its squared distance.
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

Vec3d interpolate(const FlatRegion& region, const Tri& t, const Vec3d& l) {
  return l[0] * region.positions[t[0]] + l[1] * region.positions[t[1]] + l[2] * region.positions[t[2]];
}

//! Where a scale-space point lies in the flattened region: a triangle and
//! barycentric coordinates in it. tri is -1 only for a region without triangles.
struct Location {
  int tri = -1;
  Vec3d l{0, 0, 0};
};

//! The flattened triangle containing p (the most interior one where several
//! do, up to rounding), or else the nearest one and the coordinates of its
//! point closest to p. Linear in the triangle count.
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
      best = {static_cast<int>(f), l};
    }
  }
  if (best.tri >= 0) return best;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t f = 0; f < region.triangles.size(); ++f) {
    const Tri& t = region.triangles[f];
    const double d = closest_barycentric(p, region.uv[t[0]], region.uv[t[1]], region.uv[t[2]], l);
    if (d < best_d) {
      best_d = d;
      best = {static_cast<int>(f), l};
    }
  }
  return best;
}

//! Point location in the flattened triangles: a uniform grid of triangle
//! bounding boxes (CSR), falling back to the nearest triangle.
class Locator {
public:
  explicit Locator(const FlatRegion& region) : region_(region) {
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

  //! The flattened triangle containing p, as locate_linear finds it, in the
  //! triangles of p's grid cell first.
  Location locate(const Vec2d& p) const {
    const int x = cell(p[0], 0), y = cell(p[1], 1);
    const std::size_t c = static_cast<std::size_t>(y) * g_ + x;
    Location best;
    double best_min = -1e-12;
    Vec3d l;
    for (int i = start_[c]; i < start_[c + 1]; ++i) {
      const Tri& t = region_.triangles[items_[i]];
      if (!barycentric(p, region_.uv[t[0]], region_.uv[t[1]], region_.uv[t[2]], l)) continue;
      const double m = std::min({l[0], l[1], l[2]});
      if (m > best_min) {
        best_min = m;
        best = {items_[i], l};
      }
    }
    if (best.tri >= 0) return best;
    return locate_linear(region_, p);
  }

  Vec3d map(const Vec2d& p) const {
    const Location at = locate(p);
    return at.tri < 0 ? Vec3d(0, 0, 0) : interpolate(region_, region_.triangles[at.tri], at.l);
  }

private:
  int cell(double v, int axis) const {
    const int c = static_cast<int>((v - lo_[axis]) * inv_cell_[axis]);
    return std::clamp(c, 0, g_ - 1);
  }

  const FlatRegion& region_;
  Vec2d lo_, hi_, inv_cell_;
  int g_ = 1;
  std::vector<int> start_, items_;
};

//! Area-weighted vertex normals (not normalised) of a triangle mesh.
void vertex_normals(const std::vector<Eigen::Vector3d>& x, const std::vector<Tri>& tris,
                    std::vector<Eigen::Vector3d>& n) {
  n.assign(x.size(), Eigen::Vector3d::Zero());
  for (const Tri& t : tris) {
    const Eigen::Vector3d fn = (x[t[1]] - x[t[0]]).cross(x[t[2]] - x[t[0]]);
    for (int k = 0; k < 3; ++k) n[t[k]] += fn;
  }
}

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
  explicit LaplacianSolver(const SpMat& a) : natural_(narrow_envelope(a)) {
    if (natural_) natural_ldlt_.compute(a);
    else amd_ldlt_.compute(a);
  }
  bool ok() const { return (natural_ ? natural_ldlt_.info() : amd_ldlt_.info()) == Eigen::Success; }
  Eigen::MatrixXd solve(const Eigen::MatrixXd& b) const {
    return natural_ ? Eigen::MatrixXd(natural_ldlt_.solve(b)) : Eigen::MatrixXd(amd_ldlt_.solve(b));
  }

private:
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
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::NaturalOrdering<int>> natural_ldlt_;
  Eigen::SimplicialLDLT<SpMat> amd_ldlt_;
};

//! Overhangs (a roof tile's underside over its skirt, a horn bent over it):
//! under and over an overhang the layers must move together to keep their
//! order. The correction x - x0 of the ground layer (the Laplacian's, on the
//! skin alone) is fitted by a quadratic in proxy xy over the overhang's box
//! (the box of its points, 10 % larger), and every point in that box that no
//! ring holds, skin and overhang alike, moves by it: a smooth shear, which
//! keeps any two points of one vertical line in order. The ground's own
//! piecewise-linear correction bends at its edges (most near the pinned
//! rings), and a thin overhang over several of its triangles would fold.
//! Too few skin points in the box (< 12): the correction of the ground
//! triangle below each overhang point instead.
void follow_ground(const ScaleMesh& stitched, const PreparedProxy& proxy, const std::vector<char>& fixed,
                   const std::vector<Eigen::Vector3d>& x0, std::vector<Eigen::Vector3d>& x) {
  const std::size_t n = stitched.points.size();
  std::vector<Eigen::Vector3d> h(n);
  for (std::size_t i = 0; i < n; ++i) h[i] = x[i] - x0[i];
  std::vector<int> ground;
  std::vector<char> on_ground(n, 0);
  for (std::size_t t = 0; t < stitched.triangles.size(); ++t) {
    const int s = stitched.source_face[t];
    if (s >= 0 && !proxy.face_ground[s]) continue;
    ground.push_back(static_cast<int>(t));
    for (int v : stitched.triangles[t]) on_ground[v] = 1;
  }
  if (ground.empty()) return;
  auto xy = [&](std::size_t v) { return Vec2d(stitched.points[v][0], stitched.points[v][1]); };
  Vec2d lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (std::size_t v = 0; v < n; ++v) {
    if (!stitched.point_over[v]) continue;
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
    if (!on_ground[v] || stitched.point_over[v] || !in_box(xy(v))) continue;
    const auto b = basis(xy(v));
    ata += b * b.transpose();
    atb += b * h[v].transpose();
    ++samples;
  }
  if (samples >= 12) {
    const Eigen::Matrix<double, 6, 3> quadratic = ata.ldlt().solve(atb);
    if (quadratic.allFinite()) {
      for (std::size_t v = 0; v < n; ++v) {
        if (!fixed[v] || stitched.point_over[v]) {
          if (in_box(xy(v))) x[v] = x0[v] + quadratic.transpose() * basis(xy(v));
        }
      }
      return;
    }
  }
  for (std::size_t v = 0; v < n; ++v) {
    if (!stitched.point_over[v]) continue;
    const Vec2d p = xy(v);
    double best = std::numeric_limits<double>::infinity();
    Vec3d best_l(1, 0, 0);
    int best_t = ground[0];
    for (const int t : ground) {
      const Tri& f = stitched.triangles[t];
      Vec3d l;
      const double d = closest_barycentric(p, xy(f[0]), xy(f[1]), xy(f[2]), l);
      if (d < best) best = d, best_l = l, best_t = t;
      if (d == 0) break;
    }
    const Tri& f = stitched.triangles[best_t];
    x[v] = x0[v] + best_l[0] * h[f[0]] + best_l[1] * h[f[1]] + best_l[2] * h[f[2]];
  }
}

//! The points held before the Laplacian solve besides the rings: with
//! params.pin_skirt every flat skirt point on the surface at its image
//! through the flattened region; for a proxy with overhangs (see
//! follow_ground) the overhang points at their mapped place, out of the
//! Laplacian, to be placed after it. Returns the held set before the
//! overhangs (ring 1, ring 2, the pinned skirt) when the scale has
//! overhangs, an empty vector otherwise.
std::vector<char> hold_skirt_and_overhangs(const ScaleMesh& stitched, const Similarity2& fit,
                                           const DeformParams& params, const Locator& locator,
                                           const std::vector<Eigen::Vector3d>& x0, std::vector<char>& fixed,
                                           std::vector<Eigen::Vector3d>& x) {
  const int n = static_cast<int>(fixed.size());
  const bool over = !stitched.point_over.empty() &&
                    std::count(stitched.point_over.begin(), stitched.point_over.end(), 1) > 0;
  if (params.pin_skirt) {
    for (int i = 0; i < n; ++i) {
      if (fixed[i] || stitched.points[i][2] != 0 || (over && stitched.point_over[i])) continue;
      const Vec3d p = locator.map(fit.invert(Vec2d(stitched.points[i][0], stitched.points[i][1])));
      fixed[i] = 1;
      x[i] = Eigen::Vector3d(p[0], p[1], p[2]);
    }
  }
  if (!over) return {};
  std::vector<char> held = fixed;
  for (int i = 0; i < n; ++i) {
    if (stitched.point_over[i] && !fixed[i]) fixed[i] = 1, x[i] = x0[i];
  }
  return held;
}

//! How many points reach no held point through the edges (each edge a
//! (smaller << 32 | larger) key; degree: per point, its edge count).
long unconstrained_points(const std::vector<std::uint64_t>& edges, const std::vector<int>& degree,
                          const std::vector<char>& fixed) {
  const int n = static_cast<int>(fixed.size());
  std::vector<int> start(n + 1, 0), adj(2 * edges.size());
  for (int i = 0; i < n; ++i) start[i + 1] = start[i] + degree[i];
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (std::uint64_t e : edges) {
    const int a = static_cast<int>(e >> 32), b = static_cast<int>(e & 0xffffffffu);
    adj[fill[a]++] = b;
    adj[fill[b]++] = a;
  }
  std::vector<char> reached(fixed);
  std::vector<int> stack;
  for (int i = 0; i < n; ++i) {
    if (fixed[i]) stack.push_back(i);
  }
  while (!stack.empty()) {
    const int v = stack.back();
    stack.pop_back();
    for (int k = start[v]; k < start[v + 1]; ++k) {
      if (!reached[adj[k]]) {
        reached[adj[k]] = 1;
        stack.push_back(adj[k]);
      }
    }
  }
  return static_cast<long>(std::count(reached.begin(), reached.end(), 0));
}

}  // namespace

Vec3d map_to_surface(const FlatRegion& region, const Vec2d& uv) {
  const Location at = locate_linear(region, uv);
  return at.tri < 0 ? Vec3d(0, 0, 0) : interpolate(region, region.triangles[at.tri], at.l);
}

ScalePatch deform(const ScaleMesh& stitched, const FlatRegion& region, const Similarity2& fit,
                  const PreparedProxy& proxy, const DeformParams& params) {
  auto fail = [&](const std::string& reason) -> void { throw RegionError(region.region_id, "deform", reason); };
  const int nb = static_cast<int>(region.boundary.size());
  const int n = static_cast<int>(stitched.points.size());
  if (nb < 3 || region.positions.size() < 3) fail("the region has fewer than 3 vertices");
  if (n < nb) fail("the stitched scale has fewer points than the region boundary");
  if (!(fit.scale > 0) || !std::isfinite(fit.scale)) fail("the fit's scale is not positive and finite");
  if (!(params.height_scale >= 0) || !std::isfinite(params.height_scale)) fail("the height scale is not finite and >= 0");

  // Constrained points: ring 1 (the first nb), ring 2.
  std::vector<char> fixed(n, 0);
  std::fill(fixed.begin(), fixed.begin() + nb, 1);
  for (int v : stitched.ring2) {
    if (v < nb || v >= n || fixed[v]) fail("ring-2 vertex " + std::to_string(v) + " is out of range or repeated");
    fixed[v] = 1;
  }

  // (a) Best similarity (uv, 0) -> surface positions; the scale mapped to scale space through it.
  const int nr = static_cast<int>(region.positions.size());
  Eigen::Matrix3Xd src(3, nr), dst(3, nr);
  for (int i = 0; i < nr; ++i) {
    src.col(i) << region.uv[i][0], region.uv[i][1], 0;
    dst.col(i) << region.positions[i][0], region.positions[i][1], region.positions[i][2];
  }
  const Eigen::Matrix4d sim = Eigen::umeyama(src, dst, true);
  if (!sim.allFinite()) fail("the similarity from the flattened region to the surface is not finite");
  const Eigen::Matrix3d sr = sim.topLeftCorner<3, 3>();
  const Eigen::Vector3d st = sim.topRightCorner<3, 1>();

  std::vector<Eigen::Vector3d> x0(n), x(n);
  for (int i = 0; i < n; ++i) {
    const Vec3d& q = stitched.points[i];
    const Vec2d uv = fit.invert(Vec2d(q[0], q[1]));
    x0[i] = sr * Eigen::Vector3d(uv[0], uv[1], q[2] * params.height_scale / fit.scale) + st;
  }

  // Hard constraints: ring 1 the surface vertices, ring 2 their barycentric images.
  const Locator locator(region);
  for (int i = 0; i < nb; ++i) {
    const Vec3d& p = region.positions[region.boundary[i]];
    x[i] = Eigen::Vector3d(p[0], p[1], p[2]);
  }
  for (int v : stitched.ring2) {
    const Vec3d p = locator.map(fit.invert(Vec2d(stitched.points[v][0], stitched.points[v][1])));
    x[v] = Eigen::Vector3d(p[0], p[1], p[2]);
  }

  // Overhangs: the Laplacian runs on the layer below them alone (see
  // follow_ground), so that a raised part lying over the skin does not bend
  // the skin under it; they are placed after the solve.
  const std::vector<char> ring_fixed = hold_skirt_and_overhangs(stitched, fit, params, locator, x0, fixed, x);
  const bool layered = ring_fixed.size() == fixed.size();
  auto in_laplacian = [&](int a, int b) { return !layered || (!stitched.point_over[a] && !stitched.point_over[b]); };

  // Edges of the stitched mesh (undirected, unique, sorted by (min, max)) ->
  // uniform Laplacian. A counting sort on the smaller end, then each vertex's
  // few larger neighbours in place: std::sort of all the face edges was a
  // tenth of this stage.
  std::vector<int> lower_start(n + 1, 0);
  for (const Tri& t : stitched.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (a < 0 || b < 0 || a >= n || b >= n || a == b) fail("the stitched scale has an invalid triangle");
      if (in_laplacian(a, b)) ++lower_start[std::min(a, b) + 1];
    }
  }
  for (int i = 0; i < n; ++i) lower_start[i + 1] += lower_start[i];
  std::vector<int> upper(lower_start[n]), cursor(lower_start.begin(), lower_start.end() - 1);
  for (const Tri& t : stitched.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (in_laplacian(a, b)) upper[cursor[std::min(a, b)]++] = std::max(a, b);
    }
  std::vector<std::uint64_t> edges;
  edges.reserve(upper.size());
  for (int a = 0; a < n; ++a) {
    const auto begin = upper.begin() + lower_start[a], end = upper.begin() + lower_start[a + 1];
    std::sort(begin, end);
    for (auto b = begin; b != end; ++b)
      if (b == begin || *b != *(b - 1))
        edges.push_back((static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(*b));
  }

  std::vector<int> degree(n, 0);
  std::vector<Eigen::Vector3d> delta(n, Eigen::Vector3d::Zero());  // L x0, L = D - A
  for (std::uint64_t e : edges) {
    const int a = static_cast<int>(e >> 32), b = static_cast<int>(e & 0xffffffffu);
    ++degree[a];
    ++degree[b];
    delta[a] += x0[a] - x0[b];
    delta[b] += x0[b] - x0[a];
  }

  // Every part of the scale must reach a constraint, or L_ff is singular there.
  const long unreached = unconstrained_points(edges, degree, fixed);
  if (unreached > 0) {
    fail(std::to_string(unreached) + " points of the stitched scale are connected to neither constrained ring");
  }

  std::vector<int> free_index(n, -1);
  int nf = 0;
  for (int i = 0; i < n; ++i) {
    if (!fixed[i]) free_index[i] = nf++;
  }

  ScalePatch patch;
  patch.region_id = region.region_id;
  patch.proxy_id = static_cast<std::uint8_t>(proxy.id);
  {
    // With overhangs some edges are not in the Laplacian: count them from the
    // faces (each interior edge twice, the nb edges of ring 1 once).
    const long n_edges = layered ? (3 * static_cast<long>(stitched.triangles.size()) + nb) / 2
                                 : static_cast<long>(edges.size());
    const long chi = static_cast<long>(n) - n_edges + static_cast<long>(stitched.triangles.size());
    patch.genus = static_cast<int>((1 - chi) / 2);  // one boundary loop
  }

  if (nf > 0) {
    // (b, c) The constrained vertices moved to the right-hand side. SCOL*04's
    // least squares over every row of L (A = L[:, free]; A^T A is the
    // bi-Laplacian on the free vertices: the scale continues the surface's
    // curvature across the two rings) or the membrane L_ff x_f = ... (the
    // harmonic interpolant, flatter, cheaper). Both SPD once every part
    // reaches a constraint (checked above).
    const bool least_squares = params.energy == DeformParams::Energy::least_squares;
    // fixed_part: per row of L, the sum over its constrained columns of L_ij x_j.
    std::vector<Eigen::Vector3d> fixed_part(n, Eigen::Vector3d::Zero());
    for (int i = 0; i < n; ++i) {
      if (free_index[i] < 0) fixed_part[i] += degree[i] * x[i];
    }
    for (std::uint64_t e : edges) {
      const int a = static_cast<int>(e >> 32), b = static_cast<int>(e & 0xffffffffu);
      if (free_index[b] < 0) fixed_part[a] -= x[b];
      if (free_index[a] < 0) fixed_part[b] -= x[a];
    }
    // least squares: A = L[:, free] (all rows); membrane: L_ff (free rows only).
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(n + 2 * edges.size());
    auto row = [&](int i) { return least_squares ? i : free_index[i]; };
    for (int i = 0; i < n; ++i) {
      if (free_index[i] >= 0) trip.emplace_back(row(i), free_index[i], degree[i]);
    }
    for (std::uint64_t e : edges) {
      const int a = static_cast<int>(e >> 32), b = static_cast<int>(e & 0xffffffffu);
      if (free_index[b] >= 0 && (least_squares || free_index[a] >= 0)) trip.emplace_back(row(a), free_index[b], -1.0);
      if (free_index[a] >= 0 && (least_squares || free_index[b] >= 0)) trip.emplace_back(row(b), free_index[a], -1.0);
    }
    Eigen::SparseMatrix<double> a_full, at, system;
    if (least_squares) {
      a_full.resize(n, nf);
      a_full.setFromTriplets(trip.begin(), trip.end());
      at = a_full.transpose();
      system = at * a_full;
    } else {
      system.resize(nf, nf);
      system.setFromTriplets(trip.begin(), trip.end());
    }
    const LaplacianSolver ldlt(system);
    if (!ldlt.ok()) fail("the Laplacian factorisation failed");

    Eigen::MatrixXd target, rhs(nf, 3), sol;
    if (least_squares) target.resize(n, 3);
    auto solve = [&](const std::vector<Eigen::Vector3d>& d) {
      for (int i = 0; i < n; ++i) {
        if (least_squares) {
          target.row(i) = (d[i] - fixed_part[i]).transpose();
        } else if (free_index[i] >= 0) {
          rhs.row(free_index[i]) = (d[i] - fixed_part[i]).transpose();
        }
      }
      if (least_squares) rhs = at * target;
      sol = ldlt.solve(rhs);
      if (!ldlt.ok() || !sol.allFinite()) fail("the Laplacian solve failed or is not finite");
      for (int i = 0; i < n; ++i) {
        if (free_index[i] >= 0) x[i] = sol.row(free_index[i]).transpose();
      }
    };
    solve(delta);

    // Implicit optimisation (opt-in, see DeformParams::rotation_rounds): each
    // Laplacian coordinate follows the rotation of its vertex normal from the
    // mapped scale to the last solve (the minimal rotation between them), then
    // the same factorisation solves again. No isotropic scale: estimated from
    // one-ring lengths it feeds back and overshoots.
    std::vector<Eigen::Vector3d> n0, n1, rotated;
    if (params.rotation_rounds > 0) {
      vertex_normals(x0, stitched.triangles, n0);
      rotated.resize(n);
    }
    for (int round = 0; round < params.rotation_rounds; ++round) {
      vertex_normals(x, stitched.triangles, n1);
      for (int i = 0; i < n; ++i) {
        rotated[i] = delta[i];
        const double a = n0[i].norm(), b = n1[i].norm();
        if (!(a > 0) || !(b > 0)) continue;
        rotated[i] = minimal_rotation(n0[i] / a, n1[i] / b) * delta[i];
      }
      solve(rotated);
    }
  }

  if (layered) follow_ground(stitched, proxy, ring_fixed, x0, x);

  patch.points.resize(n);
  patch.global_id.assign(n, -1);
  for (int i = 0; i < n; ++i) patch.points[i] = Vec3d(x[i].x(), x[i].y(), x[i].z());
  for (int i = 0; i < nb; ++i) {
    patch.points[i] = region.positions[region.boundary[i]];  // bit for bit
    patch.global_id[i] = region.global_ids[region.boundary[i]];
  }
  patch.triangles = stitched.triangles;
  patch.face_uv.resize(stitched.face_uv.size());
  for (std::size_t t = 0; t < stitched.face_uv.size(); ++t)
    for (int k = 0; k < 3; ++k)
      patch.face_uv[t][k] = Vec2f(static_cast<float>(stitched.face_uv[t][k][0]),
                                  static_cast<float>(stitched.face_uv[t][k][1]));
  return patch;
}

}  // namespace scales
