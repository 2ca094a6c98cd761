//! The cut of Landreneau & Schaefer, "Scales and Scale-like Structures",
//! section 4.1 and Fig. 9: stellate at the boundary vertices, split the proxy
//! edges the boundary crosses, discard the outside.
//!
//! The proxy is copied into a small array mesh (points, triangles, per-edge
//! neighbours). The boundary polygon B is inserted as a chain of mesh edges by
//! walking from each boundary vertex to the next through the fan of the current
//! vertex; every combinatorial decision is an exact orientation test (CGAL's
//! Epick), constructions are in double and snapped so that a point next to a
//! proxy vertex or edge reuses it instead of making a sliver. The inside is then
//! flooded from the chain, which keeps a raised part of any shape or genus.
//!
//! The walk still makes slivers wherever B passes close to (not through) a
//! proxy vertex or edge. The band along B is then re-meshed in place, in
//! scale space (section (d) below): edge collapses take the walk's crossings
//! and the proxy vertices next to B out, Lawson flips make it constrained
//! Delaunay, and Delaunay refinement (Ruppert, "A Delaunay refinement
//! algorithm for quality 2-dimensional mesh generation", J. Algorithms 1995,
//! with Ungor's off-centres, LATIN 2004) bounds its angles. It works on the
//! cut's own arrays: CGAL's constrained triangulation would rebuild the band
//! from scratch (about 0.5 us a point here, three times that on a proxy's
//! concentric rings, whose in-circle tests all go exact), and its mesher
//! splits every encroached constraint, where the edges shared with the
//! raised part must stay. CGAL supplies the exact orientation predicate.

#include "stages/region/cut.h"

#include "engine/core/geometry2d.h"

#include "engine/core/region_error.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace scales {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

K::Point_2 kp(const Vec2d& p) { return K::Point_2(p[0], p[1]); }

//! Exact sign of the orientation of (a, b, c): +1 CCW, 0 collinear, -1 CW. A
//! floating-point filter (Shewchuk's error bound for the 2x2 determinant)
//! decides the clear cases inline; only near-degenerate ones go to CGAL.
int orient2d(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  const double l = (b[0] - a[0]) * (c[1] - a[1]), r = (b[1] - a[1]) * (c[0] - a[0]);
  const double det = l - r;
  constexpr double kBound = 3.3306690738754716e-16;  // (3 + 16 eps) eps, eps = 2^-53
  const double err = kBound * (std::abs(l) + std::abs(r));
  if (det > err) return 1;
  if (det < -err) return -1;
  return static_cast<int>(CGAL::orientation(kp(a), kp(b), kp(c)));
}

//! Exact: q lies strictly between p and r. \pre p, q, r collinear.
bool strictly_between(const Vec2d& p, const Vec2d& q, const Vec2d& r) {
  return CGAL::collinear_are_strictly_ordered_along_line(kp(p), kp(q), kp(r));
}


std::string fmt_point(const Vec2d& p) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%.9g, %.9g)", p[0], p[1]);
  return buf;
}

//! Barycentric coordinates of p in the triangle (a, b, c) of the xy-plane
//! (extrapolated outside it). A cut face's source is a safe face, one to one
//! over the xy-plane: its UVs are interpolated in xy, which the band's new
//! faces need (their corners may lie off the source face's plane, on the
//! proxy's ground beside it).
Vec3d barycentric_xy(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec2d pa(a[0] - p[0], a[1] - p[1]), pb(b[0] - p[0], b[1] - p[1]), pc(c[0] - p[0], c[1] - p[1]);
  const double area = cross2(Vec2d(b[0] - a[0], b[1] - a[1]), Vec2d(c[0] - a[0], c[1] - a[1]));
  if (!(std::abs(area) > 0)) return Vec3d(1, 0, 0);
  const double la = cross2(pb, pc) / area, lb = cross2(pc, pa) / area;
  return Vec3d(la, lb, 1 - la - lb);
}

//! The cosine of the smallest angle of triangle (a, b, c), the one opposite its
//! shortest edge; 1 when an edge has no length.
double cos_smallest(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  const double la = (b - c).sqrnorm(), lb = (c - a).sqrnorm(), lc = (a - b).sqrnorm();
  const double s = std::min({la, lb, lc});
  if (!(s > 0)) return 1;
  return (la + lb + lc - 2 * s) / (2 * std::sqrt(la * lb * lc / s));
}

//! Whether d lies clearly inside the circle through the CCW triangle (a, b,
//! c): the in-circle determinant in double above its rounding error, so that
//! near-cocircular points (a proxy's concentric rings) never flip back and forth.
bool clearly_in_circle(const Vec2d& a, const Vec2d& b, const Vec2d& c, const Vec2d& d) {
  const double adx = a[0] - d[0], ady = a[1] - d[1], bdx = b[0] - d[0], bdy = b[1] - d[1];
  const double cdx = c[0] - d[0], cdy = c[1] - d[1];
  const double al = adx * adx + ady * ady, bl = bdx * bdx + bdy * bdy, cl = cdx * cdx + cdy * cdy;
  const double det = al * (bdx * cdy - cdx * bdy) + bl * (cdx * ady - adx * cdy) + cl * (adx * bdy - bdx * ady);
  const double perm = al * (std::abs(bdx * cdy) + std::abs(cdx * bdy)) + bl * (std::abs(cdx * ady) + std::abs(adx * cdy)) +
                      cl * (std::abs(adx * bdy) + std::abs(bdx * ady));
  return det > 1e-12 * perm;
}

//! Ungor's off-centre for the triangle with shortest edge (p, q) and apex r
//! (Ungor, "Off-centers", LATIN 2004): on the bisector of pq, towards r, the
//! apex of the isosceles triangle on pq whose apex angle is the bound (cosine
//! cos_bound), when that is closer to pq than the circumcentre, else the
//! circumcentre. Fewer points than circumcentres for the same bound.
Vec2d off_centre(const Vec2d& p, const Vec2d& q, const Vec2d& r, double cos_bound) {
  const Vec2d m = 0.5 * (p + q), e = q - p;
  Vec2d n(-e[1], e[0]);
  if ((n | (r - m)) < 0) n = -n;
  const double len = e.norm();
  n /= len;
  // Circumcentre: on the bisector at height h_c with |h_c n + m - p| = |h_c n + m - r|.
  const Vec2d w = r - m;
  const double hc = (w.sqrnorm() - 0.25 * len * len) / (2 * (w | n));
  const double half_angle = 0.5 * std::acos(std::clamp(cos_bound, -1.0, 1.0));
  const double h = 0.5 * len / std::tan(half_angle * 1.1);  // a little inside: the new triangle is no longer bad
  return m + std::min(h, hc) * n;
}

//! Buffers reused from one cut to the next on the same thread.
struct Workspace {
  std::vector<Vec2d> xy;
  std::vector<double> z;
  std::vector<Tri> tri;
  std::vector<std::array<int, 3>> nbr;
  std::vector<int> src;
  std::vector<char> touched;    // corners or vertices differ from the proxy's face
  std::vector<signed char> cuttable;  // -1 unknown, 0 no, 1 yes (safe and CCW in xy)
  std::vector<int> chain_next;  // per vertex: next vertex on the cut chain, -1
  std::vector<int> chain_pos;   // per vertex: index in `chain`, -1
  std::vector<int> chain, chain_index;
  std::vector<int> fan;
  std::vector<char> inside;
  std::vector<int> stack, remap;
  std::vector<Vec2d> poly;
  // Per output point: the source face its UV was last interpolated in, and that UV.
  std::vector<int> uv_source;
  std::vector<Vec2d> uv_value;
  // The band's improvement (improve_band): per vertex, a live inside face
  // holding it, its chain predecessor, its region boundary index (-1), a
  // scratch stamp and whether it must stay (on a face that may not change).
  std::vector<int> vface, chain_prev, region_of, mark;
  std::vector<char> fixed_vertex;
  // Per face: may change (inside and cuttable), queued (1: flips, 2: badness).
  std::vector<char> free, queued;
  // The faces queued for flips and for the badness check, two scratch fans,
  // the vertices too close to B.
  std::vector<int> flips, bad, fan2, fan3, near_list;
};

class Cutter {
public:
  Cutter(const PreparedProxy& proxy, const std::vector<std::array<int, 3>>& neighbors, int region_id,
         double snap, double strip, const CutParams& params, Workspace& ws)
      : proxy_(proxy), region_id_(region_id), snap_(snap), strip_(strip), params_(params), w_(ws) {
    const std::size_t nv = proxy.points.size(), nt = proxy.triangles.size();
    w_.xy.resize(nv);
    w_.z.resize(nv);
    for (std::size_t v = 0; v < nv; ++v) {
      w_.xy[v] = Vec2d(proxy.points[v][0], proxy.points[v][1]);
      w_.z[v] = proxy.points[v][2];
    }
    w_.tri.assign(proxy.triangles.begin(), proxy.triangles.end());
    w_.nbr.assign(neighbors.begin(), neighbors.end());
    w_.src.resize(nt);
    for (std::size_t t = 0; t < nt; ++t) w_.src[t] = static_cast<int>(t);
    w_.touched.assign(nt, 0);
    w_.cuttable.assign(nt, -1);
    w_.chain_next.assign(nv, -1);
    w_.chain_pos.assign(nv, -1);
    w_.chain.clear();
    w_.chain_index.clear();
  }

  ScaleMesh run(const std::vector<Vec2d>& poly) {
    const int n = static_cast<int>(poly.size());
    // (a) + (b): the first vertex by point location, every next one by walking.
    const int t0 = locate(poly[0]);
    if (t0 < 0) {
      fail("boundary vertex 0 at " + fmt_point(poly[0]) +
           " is not on a safe face of the proxy (outside it or under its raised part)");
    }
    int u = land_in_closed_triangle(t0, poly[0]);
    int ut = t0;
    push_chain(u, 0);
    for (int i = 0; i < n; ++i) {
      const bool closing = i == n - 1;
      const int target = closing ? w_.chain[0] : -1;
      const Vec2d q = closing ? w_.xy[target] : poly[i + 1];
      const int v = walk(u, ut, poly[i], q, target, i);
      if (closing) break;
      if (v == u) {
        // The next boundary vertex snapped onto the current chain vertex.
        if (w_.chain_index.back() >= 0) {
          fail("boundary vertices " + std::to_string(i) + " and " + std::to_string(i + 1) +
               " coincide (closer than the snapping distance)");
        }
        w_.chain_index.back() = i + 1;
      } else {
        push_chain(v, i + 1);
        u = v;
      }
    }
    if (w_.chain.size() < 3) fail("the cut boundary has fewer than 3 vertices");
    w_.chain_next[w_.chain.back()] = w_.chain[0];
    // (c): keep what lies on the left of the chain.
    return collect_inside();
  }

private:
  [[noreturn]] void fail(const std::string& reason) const { throw RegionError(region_id_, "cut", reason); }

  const Vec2d& P(int v) const { return w_.xy[v]; }

  bool cuttable(int t) {
    signed char& c = w_.cuttable[t];
    if (c < 0) {
      const Tri& f = w_.tri[t];
      c = (proxy_.face_safe[w_.src[t]] && orient2d(P(f[0]), P(f[1]), P(f[2])) > 0) ? 1 : 0;
    }
    return c == 1;
  }

  int corner(int t, int v) const {
    const Tri& f = w_.tri[t];
    return f[0] == v ? 0 : (f[1] == v ? 1 : 2);
  }

  bool is_chain_edge(int a, int b) const { return w_.chain_next[a] == b || w_.chain_next[b] == a; }

  void push_chain(int v, int region_index) {
    if (w_.chain_pos[v] >= 0) fail("the boundary touches itself at " + fmt_point(P(v)));
    w_.chain_pos[v] = static_cast<int>(w_.chain.size());
    if (!w_.chain.empty()) w_.chain_next[w_.chain.back()] = v;
    w_.chain.push_back(v);
    w_.chain_index.push_back(region_index);
  }

  //! The first cuttable face whose closed triangle holds q, or -1.
  int locate(const Vec2d& q) {
    const int nt = static_cast<int>(proxy_.triangles.size());
    for (int t = 0; t < nt; ++t) {
      if (!proxy_.face_safe[t]) continue;
      const Tri& f = w_.tri[t];
      const Vec2d &a = P(f[0]), &b = P(f[1]), &c = P(f[2]);
      if (q[0] < std::min({a[0], b[0], c[0]}) || q[0] > std::max({a[0], b[0], c[0]}) ||
          q[1] < std::min({a[1], b[1], c[1]}) || q[1] > std::max({a[1], b[1], c[1]})) {
        continue;
      }
      if (!cuttable(t)) continue;
      if (orient2d(a, b, q) >= 0 && orient2d(b, c, q) >= 0 && orient2d(c, a, q) >= 0) return t;
    }
    return -1;
  }

  int add_vertex(const Vec2d& p, double z) {
    w_.xy.push_back(p);
    w_.z.push_back(z);
    w_.chain_next.push_back(-1);
    w_.chain_pos.push_back(-1);
    return static_cast<int>(w_.xy.size()) - 1;
  }

  int add_triangle(const Tri& f, const std::array<int, 3>& nb, int parent) {
    w_.tri.push_back(f);
    w_.nbr.push_back(nb);
    w_.src.push_back(w_.src[parent]);
    w_.touched.push_back(1);
    w_.cuttable.push_back(w_.cuttable[parent]);
    return static_cast<int>(w_.tri.size()) - 1;
  }

  void replace_neighbor(int t, int from, int to) {
    if (t < 0) return;
    for (int& n : w_.nbr[t]) {
      if (n == from) {
        n = to;
        return;
      }
    }
  }

  //! Rotates the corners of t so that its edge e becomes edge 0.
  void rotate(int t, int e) {
    w_.touched[t] = 1;
    if (e == 0) return;
    const Tri f = w_.tri[t];
    const std::array<int, 3> nb = w_.nbr[t];
    for (int k = 0; k < 3; ++k) {
      w_.tri[t][k] = f[(k + e) % 3];
      w_.nbr[t][k] = nb[(k + e) % 3];
    }
  }

  //! Splits edge e of t (and the triangle across it) at p, s along the edge.
  int split_edge(int t, int e, const Vec2d& p, double s) {
    // The halves inherit the parent's cuttability, decided on the parent's own shape.
    cuttable(t);
    if (w_.nbr[t][e] >= 0) cuttable(w_.nbr[t][e]);
    rotate(t, e);
    const int a = w_.tri[t][0], b = w_.tri[t][1], c = w_.tri[t][2];
    const int t2 = w_.nbr[t][0], n1 = w_.nbr[t][1], n2 = w_.nbr[t][2];
    const int v = add_vertex(p, w_.z[a] + s * (w_.z[b] - w_.z[a]));
    const int tn = static_cast<int>(w_.tri.size());
    const int tn2 = t2 >= 0 ? tn + 1 : -1;
    w_.tri[t] = {a, v, c};
    w_.nbr[t] = {tn2, tn, n2};
    add_triangle({v, b, c}, {t2, n1, t}, t);
    replace_neighbor(n1, t, tn);
    if (t2 >= 0) {
      rotate(t2, corner(t2, b));  // its edge b -> a first
      const int d = w_.tri[t2][2], m1 = w_.nbr[t2][1], m2 = w_.nbr[t2][2];
      w_.tri[t2] = {b, v, d};
      w_.nbr[t2] = {tn, tn2, m2};
      add_triangle({v, a, d}, {t, m1, t2}, t2);
      replace_neighbor(m1, t2, tn2);
    }
    return v;
  }

  //! Stellates t at p (strictly inside it).
  int stellate(int t, const Vec2d& p) {
    w_.touched[t] = 1;
    const int a = w_.tri[t][0], b = w_.tri[t][1], c = w_.tri[t][2];
    const int n0 = w_.nbr[t][0], n1 = w_.nbr[t][1], n2 = w_.nbr[t][2];
    const double area = cross2(P(b) - P(a), P(c) - P(a));
    const double la = cross2(P(b) - p, P(c) - p) / area, lb = cross2(P(c) - p, P(a) - p) / area;
    const int v = add_vertex(p, la * w_.z[a] + lb * w_.z[b] + (1 - la - lb) * w_.z[c]);
    const int t1 = static_cast<int>(w_.tri.size()), t2 = t1 + 1;
    w_.tri[t] = {a, b, v};
    w_.nbr[t] = {n0, t1, t2};
    add_triangle({b, c, v}, {n1, t2, t}, t);
    add_triangle({c, a, v}, {n2, t, t1}, t);
    replace_neighbor(n1, t, t1);
    replace_neighbor(n2, t, t2);
    return v;
  }

  //! Splits edge e of t at p when that leaves every cuttable side with
  //! positive orientation (exact); -1 otherwise.
  int try_split(int t, int e, const Vec2d& p) {
    const int a = w_.tri[t][e], b = w_.tri[t][(e + 1) % 3], c = w_.tri[t][(e + 2) % 3];
    if (is_chain_edge(a, b)) fail("the boundary touches itself near " + fmt_point(p));
    if (orient2d(P(a), p, P(c)) <= 0 || orient2d(p, P(b), P(c)) <= 0) return -1;
    const int t2 = w_.nbr[t][e];
    if (t2 >= 0 && cuttable(t2)) {
      const int d = w_.tri[t2][(corner(t2, a) + 1) % 3];
      if (orient2d(P(b), p, P(d)) <= 0 || orient2d(p, P(a), P(d)) <= 0) return -1;
    }
    const Vec2d ab = P(b) - P(a);
    const double s = std::clamp(((p - P(a)) | ab) / (ab | ab), 0.0, 1.0);
    return split_edge(t, e, p, s);
  }

  //! A boundary vertex q on (exact) or within snapping distance of edge e of t.
  int land_on_edge(int t, int e, const Vec2d& q, bool exact) {
    const int a = w_.tri[t][e], b = w_.tri[t][(e + 1) % 3];
    const double da = (q - P(a)).norm(), db = (q - P(b)).norm();
    if (da <= snap_ || db <= snap_) return da <= db ? a : b;
    Vec2d p = q;
    if (!exact) {
      const Vec2d ab = P(b) - P(a);
      const double len = ab.norm();
      const double lo = snap_ / len, hi = 1 - snap_ / len;
      const double s = lo < hi ? std::clamp(((q - P(a)) | ab) / (ab | ab), lo, hi) : 0.5;
      p = P(a) + s * ab;
    }
    const int v = try_split(t, e, p);
    if (v >= 0) return v;
    return da <= db ? a : b;
  }

  //! A boundary vertex q strictly inside t: reuse a vertex, land on an edge, or stellate.
  int land_in_triangle(int t, const Vec2d& q) {
    for (int k = 0; k < 3; ++k) {
      if ((q - P(w_.tri[t][k])).norm() <= snap_) return w_.tri[t][k];
    }
    for (int e = 0; e < 3; ++e) {
      const Vec2d& a = P(w_.tri[t][e]);
      const Vec2d& b = P(w_.tri[t][(e + 1) % 3]);
      if (std::abs(cross2(b - a, q - a)) <= snap_ * (b - a).norm()) return land_on_edge(t, e, q, false);
    }
    return stellate(t, q);
  }

  //! q in the closed triangle t (exact).
  int land_in_closed_triangle(int t, const Vec2d& q) {
    for (int e = 0; e < 3; ++e) {
      if (orient2d(P(w_.tri[t][e]), P(w_.tri[t][(e + 1) % 3]), q) == 0) return land_on_edge(t, e, q, true);
    }
    return land_in_triangle(t, q);
  }

  //! Edge e of t (x -> y) is crossed by the boundary segment s -> q: split it at
  //! the crossing, or reuse an endpoint the crossing is next to.
  int cross_edge(int t, int e, const Vec2d& s, const Vec2d& q, int edge_index) {
    const int x = w_.tri[t][e], y = w_.tri[t][(e + 1) % 3];
    const Vec2d d = q - s;
    const double fx = cross2(d, P(x) - s), fy = cross2(d, P(y) - s);
    double r = fx / (fx - fy);
    if (!std::isfinite(r)) r = 0.5;
    r = std::clamp(r, 0.0, 1.0);
    const double len = (P(y) - P(x)).norm();
    if (r * len <= snap_) return x;
    if ((1 - r) * len <= snap_) return y;
    const int t2 = w_.nbr[t][e];
    if (t2 < 0) fail("boundary edge " + std::to_string(edge_index) + " leaves the proxy");
    if (!cuttable(t2)) fail("boundary edge " + std::to_string(edge_index) + " crosses the raised part");
    const int v = try_split(t, e, (1 - r) * P(x) + r * P(y));
    if (v >= 0) return v;
    return r < 0.5 ? x : y;
  }

  void collect_fan(int u, int ut) {
    auto& fan = w_.fan;
    fan.clear();
    const std::size_t guard = w_.tri.size() + 1;
    int t = ut;
    do {  // counter-clockwise around u
      fan.push_back(t);
      t = w_.nbr[t][(corner(t, u) + 2) % 3];
    } while (t >= 0 && t != ut && fan.size() <= guard);
    if (t < 0) {  // an open fan (u on the proxy's boundary): the clockwise side too
      t = w_.nbr[ut][corner(ut, u)];
      while (t >= 0 && fan.size() <= guard) {
        fan.push_back(t);
        t = w_.nbr[t][corner(t, u)];
      }
    }
  }

  //! Walks from vertex u (in triangle ut) along the boundary segment s -> q,
  //! splitting every edge crossed, until q is reached: `target` (the closing
  //! segment) or a vertex made or reused for q, which it returns. Intermediate
  //! chain vertices are pushed; on return u/ut are the last of them.
  int walk(int& u, int& ut, const Vec2d& s, const Vec2d& q, int target, int edge_index) {
    const std::size_t guard = 4 * w_.tri.size() + 16;
    for (std::size_t step = 0; step < guard; ++step) {
      if (u == target) return u;
      if (target < 0 && (q - P(u)).norm() <= snap_) return u;
      collect_fan(u, ut);
      bool any_uncuttable = false;
      int next = -1, next_t = -1;
      for (const int t : w_.fan) {
        if (!cuttable(t)) {
          any_uncuttable = true;
          continue;
        }
        const int k = corner(t, u);
        const int x = w_.tri[t][(k + 1) % 3], y = w_.tri[t][(k + 2) % 3];
        if (target >= 0 && (x == target || y == target)) {
          ut = t;
          return target;
        }
        // Along a fan edge: through a proxy vertex, onto it, or onto the edge.
        for (int side = 0; side < 2 && next < 0; ++side) {
          const int wv = side == 0 ? x : y;
          if (orient2d(P(u), P(wv), q) != 0) continue;
          if (P(wv) == q || strictly_between(P(u), q, P(wv))) {
            if (target >= 0) throw InternalError("cut: closing vertex not found on its own edge");
            ut = t;
            return P(wv) == q ? wv : land_on_edge(t, side == 0 ? k : (k + 2) % 3, q, true);
          }
          if (strictly_between(P(u), P(wv), q)) next = wv, next_t = t;
        }
        if (next >= 0) break;
        if (orient2d(P(u), P(x), q) > 0 && orient2d(P(u), P(y), q) < 0) {
          const int e = (k + 1) % 3;  // x -> y, opposite u
          const int ot = orient2d(P(x), P(y), q);
          if (ot >= 0 || (target < 0 && std::abs(cross2(P(y) - P(x), q - P(x))) <= snap_ * (P(y) - P(x)).norm())) {
            if (target >= 0) throw InternalError("cut: closing vertex inside a triangle");
            ut = t;
            return ot > 0 ? land_in_triangle(t, q) : land_on_edge(t, e, q, ot == 0);
          }
          next = cross_edge(t, e, s, q, edge_index);
          next_t = t;
          break;
        }
      }
      if (next < 0) {
        fail("boundary edge " + std::to_string(edge_index) + (any_uncuttable ? " crosses the raised part" : " leaves the proxy") + " at " +
             fmt_point(P(u)));
      }
      push_chain(next, -1);
      u = next;
      ut = next_t;
    }
    throw InternalError("cut: region " + std::to_string(region_id_) + ": the walk along boundary edge " +
                        std::to_string(edge_index) + " does not end");
  }

  //! (c) + (d): the inside flooded, the band along B re-triangulated, the kept part handed over.
  ScaleMesh collect_inside() {
    flood_inside();
    improve_band();
    return emit_inside();
  }

  //! Marks the triangles on the left of the chain (w_.inside), flooding the
  //! proxy's adjacency from the chain; throws when the chain does not
  //! separate the proxy or a raised face lies outside.
  void flood_inside() {
    const int nt = static_cast<int>(w_.tri.size());
    const auto& next = w_.chain_next;
    w_.inside.assign(nt, 0);
    w_.stack.clear();
    for (int t = 0; t < nt; ++t) {
      const Tri& f = w_.tri[t];
      for (int k = 0; k < 3; ++k) {
        if (next[f[k]] == f[(k + 1) % 3] && !w_.inside[t]) {
          w_.inside[t] = 1;
          w_.stack.push_back(t);
        }
      }
    }
    while (!w_.stack.empty()) {
      const int t = w_.stack.back();
      w_.stack.pop_back();
      const Tri& f = w_.tri[t];
      for (int k = 0; k < 3; ++k) {
        if (is_chain_edge(f[k], f[(k + 1) % 3])) continue;
        const int o = w_.nbr[t][k];
        if (o >= 0 && !w_.inside[o]) {
          w_.inside[o] = 1;
          w_.stack.push_back(o);
        }
      }
    }
    for (int t = 0; t < nt; ++t) {
      if (w_.inside[t]) {
        const Tri& f = w_.tri[t];
        for (int k = 0; k < 3; ++k) {
          if (next[f[(k + 1) % 3]] == f[k]) {
            throw InternalError("cut: region " + std::to_string(region_id_) +
                                ": the boundary does not separate the proxy");
          }
        }
      } else if (!proxy_.face_safe[w_.src[t]]) {
        fail("the raised part is not inside the boundary (proxy face " + std::to_string(w_.src[t]) +
             " lies outside)");
      }
    }
  }

  //! The inside triangles as a ScaleMesh (points renumbered in order of
  //! first use), with source faces, UVs and the chain as its boundary.
  ScaleMesh emit_inside() {
    const int nt = static_cast<int>(w_.tri.size());
    ScaleMesh out;
    w_.remap.assign(w_.xy.size(), -1);
    const bool uv = !proxy_.face_uv.empty();
    if (uv) w_.uv_source.assign(w_.xy.size(), -1), w_.uv_value.resize(w_.xy.size());
    out.points.reserve(w_.xy.size());
    out.triangles.reserve(nt);
    out.source_face.reserve(nt);
    if (uv) out.face_uv.reserve(nt);
    const int n_proxy = static_cast<int>(proxy_.triangles.size());
    const int n_points = static_cast<int>(proxy_.points.size());
    // In the order of their source faces (a counting sort), so that pieces of
    // a split face and the band's new triangles sit with their neighbours:
    // the points are numbered in first use, and deform's factorisation
    // relies on a banded system (stages/region/deform.cpp).
    std::vector<int>& order = w_.stack;
    std::vector<int>& bucket = w_.fan2;
    bucket.assign(n_proxy + 1, 0);
    for (int t = 0; t < nt; ++t) {
      if (w_.inside[t]) ++bucket[w_.src[t] + 1];
    }
    for (int f = 0; f < n_proxy; ++f) bucket[f + 1] += bucket[f];
    order.resize(bucket[n_proxy]);
    for (int t = 0; t < nt; ++t) {
      if (w_.inside[t]) order[bucket[w_.src[t]]++] = t;
    }
    for (const int t : order) {
      Tri g{};
      for (int k = 0; k < 3; ++k) {
        const int v = w_.tri[t][k];
        if (w_.remap[v] < 0) {
          w_.remap[v] = static_cast<int>(out.points.size());
          out.points.emplace_back(P(v)[0], P(v)[1], w_.z[v]);
          if (proxy_.has_overhang) out.point_over.push_back(v < n_points ? proxy_.point_over[v] : 0);
        }
        g[k] = w_.remap[v];
      }
      out.triangles.push_back(g);
      out.source_face.push_back(w_.src[t]);
      if (!uv) continue;
      if (t < n_proxy && !w_.touched[t]) {
        out.face_uv.push_back(proxy_.face_uv[t]);
        continue;
      }
      // Barycentric in the source face (in xy, see barycentric_xy). Faces
      // come in source order: a point's UV in the last source is kept.
      const int sf = w_.src[t];
      const Tri& o = proxy_.triangles[sf];
      const auto& ouv = proxy_.face_uv[sf];
      std::array<Vec2d, 3> c{};
      for (int k = 0; k < 3; ++k) {
        if (w_.uv_source[g[k]] != sf) {
          const Vec3d l = barycentric_xy(out.points[g[k]], proxy_.points[o[0]], proxy_.points[o[1]], proxy_.points[o[2]]);
          w_.uv_source[g[k]] = sf;
          w_.uv_value[g[k]] = l[0] * ouv[0] + l[1] * ouv[1] + l[2] * ouv[2];
        }
        c[k] = w_.uv_value[g[k]];
      }
      out.face_uv.push_back(c);
    }
    out.boundary.reserve(w_.chain.size());
    for (const int v : w_.chain) out.boundary.push_back(w_.remap[v]);
    out.boundary_region_index = w_.chain_index;
    return out;
  }



  // ---- (d) The band along B, improved ---------------------------------------

  //! In strip widths (CutParams::strip_inset): B's edges longer than kPresplit
  //! are split at their middle, no piece of B is made shorter than
  //! kShortestPiece, proxy vertices closer than kClearance to B are taken
  //! out, and no Steiner point goes where the triangle it mends is smaller
  //! than kSpacing. kMaxSteiner bounds the refinement of one cut.
  static constexpr double kPresplit = 1.5, kShortestPiece = 1.5, kClearance = 1.5, kSpacing = 0.3;
  static constexpr int kMaxSteiner = 64;

  //! The walk's crossings and stellations make slivers wherever B passes
  //! close to a proxy vertex or edge. Here the skirt along B (the inside
  //! faces that may be cut: flat in xy and one to one there) is re-meshed in
  //! place, in scale space: the crossings go (B runs straight from one
  //! region vertex to the next), proxy vertices next to B go, long B edges
  //! are split at their middle, edges are flipped to the constrained
  //! Delaunay triangulation and triangles with an angle below
  //! band_angle_degrees get Steiner points (off-centres; a piece of B the
  //! point would crowd is split instead). Faces that may not be cut (the
  //! raised part), their vertices and the region vertices stay as they are.
  //! Every step keeps every triangle counter-clockwise (exact predicates).
  void improve_band() {
    if (!(params_.band_angle_degrees > 0) || !(strip_ > 0)) return;
    cos_bound_ = std::cos(params_.band_angle_degrees * 3.14159265358979323846 / 180);
    prepare_band();
    remove_crossings();
    clear_boundary();
    split_long_edges();
    run_flips();
    refine_band();
    rebuild_chain();
  }

  //! A face the band's improvement may change: inside and cuttable.
  bool is_free(int t) const { return t >= 0 && w_.free[t]; }
  bool on_chain(int v) const { return w_.chain_next[v] >= 0; }

  //! Per-vertex arrays sized to the vertices, after add_vertex.
  void grow_vertex_arrays() {
    const std::size_t nv = w_.xy.size();
    w_.vface.resize(nv, -1);
    w_.chain_prev.resize(nv, -1);
    w_.region_of.resize(nv, -1);
    w_.fixed_vertex.resize(nv, 0);
    w_.mark.resize(nv, 0);
  }

  //! Faces from `first` on are new and inside: their vertices point at them,
  //! they and `also` (-1: none) have their edges queued for flips and are
  //! checked for badness.
  void adopt_faces(int first, int also) {
    w_.inside.resize(w_.tri.size(), 1);
    w_.free.resize(w_.tri.size(), 1);
    w_.queued.resize(w_.tri.size(), 0);
    for (int t = first; t < static_cast<int>(w_.tri.size()); ++t) touch_face(t);
    if (also >= 0) touch_face(also);
  }

  //! Face t was made or changed: its vertices point at it, it is queued (once
  //! until it is taken) for flips of its edges and for the badness check.
  void touch_face(int t) {
    w_.touched[t] = 1;
    const Tri& f = w_.tri[t];
    for (int k = 0; k < 3; ++k) {
      w_.vface[f[k]] = t;
    }
    if (!(w_.queued[t] & 1)) w_.queued[t] |= 1, w_.flips.push_back(t);
    queue_bad(t);
  }

  //! Queues face t (once until it is taken) for the badness check.
  void queue_bad(int t) {
    if (!(w_.queued[t] & 2)) w_.queued[t] |= 2, w_.bad.push_back(t);
  }

  //! Per vertex: an inside face, its chain neighbours and region index; the
  //! vertices of faces that may not change are fixed; B's edges are cut off
  //! the outside (no neighbour), so that nothing below walks out.
  void prepare_band() {
    const int nt = static_cast<int>(w_.tri.size());
    w_.vface.assign(w_.xy.size(), -1);
    w_.chain_prev.assign(w_.xy.size(), -1);
    w_.region_of.assign(w_.xy.size(), -1);
    w_.fixed_vertex.assign(w_.xy.size(), 0);
    w_.mark.assign(w_.xy.size(), 0);
    stamp_ = 0;
    for (std::size_t j = 0; j < w_.chain.size(); ++j) {
      w_.region_of[w_.chain[j]] = w_.chain_index[j];
      w_.chain_prev[w_.chain_next[w_.chain[j]]] = w_.chain[j];
    }
    w_.free.assign(nt, 0);
    w_.queued.assign(nt, 0);
    const int n_proxy = static_cast<int>(proxy_.triangles.size());
    for (int t = 0; t < nt; ++t) {
      if (!w_.inside[t]) continue;
      const Tri& f = w_.tri[t];
      // A face the walk did not touch is cuttable when it is safe (safe faces
      // face up: their exact orientation is not needed, every change below
      // checks its own new faces exactly).
      const bool free = w_.cuttable[t] >= 0 || t >= n_proxy || w_.touched[t] ? cuttable(t) : proxy_.face_safe[t] != 0;
      w_.free[t] = free ? 1 : 0;
      for (int k = 0; k < 3; ++k) {
        w_.vface[f[k]] = t;
        if (!free) w_.fixed_vertex[f[k]] = 1;
        if (w_.chain_next[f[k]] == f[(k + 1) % 3]) w_.nbr[t][k] = -1;
      }
    }
    w_.flips.clear();
    w_.bad.clear();
    // The walk's faces (split or stellated, sliver-prone) are flipped and
    // refined whether or not a step below changes them again.
    for (int t = 0; t < nt; ++t) {
      if (w_.free[t] && w_.touched[t]) touch_face(t);
    }
  }

  //! The inside faces around v (w_.fan), from its face.
  void fan_of(int v) { collect_fan(v, w_.vface[v]); }

  //! The largest cosine of the smallest angle over v's faces (w_.fan2) once
  //! v is moved onto u (the faces that hold both vanish); 2 when that
  //! collapse is not allowed: a face of v may not change, the link condition
  //! fails (u and v share a neighbour that no shared face holds), a face would
  //! turn (exact) or B's edge past v would lose its face, or no face is left.
  double collapse_cost(int v, int u) {
    fan_of(u);
    stamp_ += 2;
    for (const int t : w_.fan) {
      for (const int x : w_.tri[t]) w_.mark[x] = stamp_;  // next to u
    }
    auto holds = [&](int t, int x) { return w_.tri[t][0] == x || w_.tri[t][1] == x || w_.tri[t][2] == x; };
    const int p = w_.chain_prev[v], q = w_.chain_next[v];
    for (const int t : w_.fan2) {
      if (!is_free(t)) return 2;
      const int kv = corner(t, v);
      if (p < 0 && (w_.nbr[t][kv] < 0 || w_.nbr[t][(kv + 2) % 3] < 0)) return 2;  // off B, v's fan must be closed
      if (!holds(t, u)) continue;
      if (p >= 0 && holds(t, p) && holds(t, q)) return 2;
      const int k = corner(t, v), zk = w_.tri[t][(k + 1) % 3] == u ? (k + 2) % 3 : (k + 1) % 3;
      if (w_.nbr[t][zk] < 0 && w_.nbr[t][(zk + 2) % 3] < 0) return 2;  // its third vertex would be left alone
      for (const int x : w_.tri[t]) w_.mark[x] = stamp_ + 1;  // the third vertex of a shared face
    }
    int kept = 0;
    double worst = -1;
    for (const int t : w_.fan2) {
      if (holds(t, u)) continue;
      Tri g = w_.tri[t];
      for (int& x : g) {
        if (x != v && w_.mark[x] == stamp_) return 2;  // the link condition
        x = x == v ? u : x;
      }
      if (orient2d(P(g[0]), P(g[1]), P(g[2])) <= 0) return 2;
      worst = std::max(worst, cos_smallest(P(g[0]), P(g[1]), P(g[2])));
      ++kept;
    }
    return kept == 0 ? 2 : worst;
  }

  //! Moves v onto u (see collapse_cost, which must have allowed it, with v's
  //! faces still in w_.fan2): the faces that hold both vanish and their two
  //! other neighbours meet, the others take u for v; on B, v leaves the chain.
  void collapse(int v, int u) {
    for (const int t : w_.fan2) {
      const int k = corner(t, v);
      Tri& f = w_.tri[t];
      if (f[(k + 1) % 3] == u || f[(k + 2) % 3] == u) {
        const int e1 = (k + 1) % 3, e2 = (k + 2) % 3;  // the two edges without the edge u v
        const int n1 = f[e1] == u ? w_.nbr[t][e1] : w_.nbr[t][k];
        const int n2 = f[e1] == u ? w_.nbr[t][e2] : w_.nbr[t][e1];
        replace_neighbor(n1, t, n2);
        replace_neighbor(n2, t, n1);
        const int z = f[e1] == u ? f[e2] : f[e1];
        w_.vface[z] = n1 >= 0 ? n1 : n2;  // z keeps a face (collapse_cost saw to it)
        w_.inside[t] = w_.free[t] = 0;
        w_.nbr[t] = {-1, -1, -1};
      }
    }
    for (const int t : w_.fan2) {
      if (!w_.inside[t]) continue;
      w_.tri[t][corner(t, v)] = u;
      touch_face(t);
    }
    if (on_chain(v)) {
      const int p = w_.chain_prev[v], q = w_.chain_next[v];
      w_.chain_next[p] = q;
      w_.chain_prev[q] = p;
      w_.chain_next[v] = w_.chain_prev[v] = -1;
    }
    w_.vface[v] = -1;
  }

  //! Moves v onto the first of `candidates` whose collapse is allowed and
  //! leaves no angle below the bound, else onto the allowed one that leaves
  //! the largest smallest angle; returns whether v moved.
  bool collapse_onto(int v, const std::vector<int>& candidates) {
    fan_of(v);
    w_.fan2.assign(w_.fan.begin(), w_.fan.end());
    int best = -1;
    double best_cost = 2;
    for (const int u : candidates) {
      const double c = collapse_cost(v, u);
      if (c < best_cost) best_cost = c, best = u;
      if (best_cost <= cos_bound_) break;
    }
    if (best < 0) return false;
    collapse(v, best);
    return true;
  }

  //! Every crossing or stellation of the walk on B (a chain vertex that is no
  //! region vertex and no vertex of a face that stays) moves onto a chain
  //! neighbour, the nearer first: B then runs straight from one region vertex
  //! to the next, and the stitch's ring 2 (its copy) is no denser than the
  //! region's boundary and the splits below make it.
  void remove_crossings() {
    std::vector<int> pair(2);
    for (const int v : w_.chain) {  // the walk's chain; collapses relink chain_next only
      if (w_.region_of[v] >= 0 || w_.fixed_vertex[v] || !on_chain(v)) continue;
      pair[0] = w_.chain_prev[v], pair[1] = w_.chain_next[v];
      if ((P(pair[1]) - P(v)).sqrnorm() < (P(pair[0]) - P(v)).sqrnorm()) std::swap(pair[0], pair[1]);
      if (collapse_onto(v, pair) || !open_ear(v)) continue;
      collapse_onto(v, pair);
    }
  }

  //! When v's only face is the ear (p, v, q) of its chain neighbours, flips
  //! the ear's inner edge q p (the quad strictly convex, exact), so that v
  //! can go without B's edge p -> q losing its face; returns whether it did.
  bool open_ear(int v) {
    const int p = w_.chain_prev[v], q = w_.chain_next[v];
    fan_of(v);
    if (w_.fan.size() != 1) return false;
    const int t = w_.fan[0], k = corner(t, v);
    if (w_.tri[t][(k + 1) % 3] != q || w_.tri[t][(k + 2) % 3] != p) return false;
    return flip(t, (k + 1) % 3, true);
  }

  //! The distance from x to B's two edges at chain vertex y.
  double distance_to_b_at(int x, int y) const {
    double d = std::numeric_limits<double>::infinity();
    for (const int z : {w_.chain_next[y], w_.chain_prev[y]}) {
      const Vec2d a = P(y), ab = P(z) - a;
      const double s = std::clamp(((P(x) - a) | ab) / (ab | ab), 0.0, 1.0);
      d = std::min(d, (P(x) - (a + s * ab)).norm());
    }
    return d;
  }

  //! Proxy vertices closer than kClearance strip widths to B (and free to
  //! go) move onto the neighbour that leaves the best triangles: the stitch
  //! moves B inward by a strip width, and a vertex there would be squeezed
  //! against it or make slivers with it. Candidates are the vertices next to
  //! the chain, measured against the B edges at their chain neighbours.
  void clear_boundary() {
    const double clear = kClearance * strip_;
    std::vector<int>& near = w_.near_list;
    near.clear();
    stamp_ += 2;
    for (int y = w_.chain[0], guard = 0; guard == 0 || y != w_.chain[0]; y = w_.chain_next[y], ++guard) {
      fan_of(y);
      for (const int t : w_.fan) {
        for (const int x : w_.tri[t]) {
          if (on_chain(x) || w_.fixed_vertex[x] || w_.mark[x] == stamp_) continue;
          if (distance_to_b_at(x, y) < clear) w_.mark[x] = stamp_, near.push_back(x);
        }
      }
    }
    std::vector<int> neighbours;
    for (const int x : near) {
      fan_of(x);
      neighbours.clear();
      for (const int t : w_.fan) neighbours.push_back(w_.tri[t][(corner(t, x) + 1) % 3]);
      collapse_onto(x, neighbours);
    }
  }

  //! The inside face with directed edge a -> b and that edge's index, or -1.
  std::pair<int, int> face_of_edge(int a, int b) {
    fan_of(a);
    for (const int t : w_.fan) {
      const int k = corner(t, a);
      if (w_.tri[t][(k + 1) % 3] == b) return {t, k};
    }
    return {-1, -1};
  }

  //! Splits B's edge a -> b at its middle; the new vertex joins the chain.
  //! Returns it, or -1 when that would not leave both halves CCW (exact).
  int split_chain_edge(int a, int b) {
    const auto [t, e] = face_of_edge(a, b);
    if (t < 0) return -1;
    const int first = static_cast<int>(w_.tri.size());
    const Vec2d p = 0.5 * (P(a) + P(b));
    const Vec2d& c = P(w_.tri[t][(e + 2) % 3]);
    if (orient2d(P(a), p, c) <= 0 || orient2d(p, P(b), c) <= 0) return -1;
    const int v = split_edge(t, e, p, 0.5);
    grow_vertex_arrays();
    w_.chain_next[a] = v, w_.chain_prev[v] = a;
    w_.chain_next[v] = b, w_.chain_prev[b] = v;
    adopt_faces(first, t);
    return v;
  }

  //! B's edges longer than kPresplit strip widths split at their middle: the
  //! stitch's ring faces are at their best with one point there (stitch.h).
  void split_long_edges() {
    const double limit = kPresplit * strip_;
    for (int a = w_.chain[0], guard = 0; guard == 0 || a != w_.chain[0]; ++guard) {
      const int b = w_.chain_next[a];
      if ((P(b) - P(a)).norm() > limit) split_chain_edge(a, b);
      a = b;
    }
  }

  //! Flips queued edges between two free faces that are clearly not locally
  //! Delaunay (floating-point in-circle test with a margin for rounding, so
  //! that each flip is a true one and the flips end), when the quad is
  //! strictly convex (exact).
  void run_flips() {
    const std::size_t limit = 20 * w_.flips.size() + 4096;
    for (std::size_t q = 0; q < w_.flips.size() && q < limit; ++q) {
      const int t = w_.flips[q];
      w_.queued[t] &= ~1;
      if (!w_.free[t]) continue;
      for (int k = 0; k < 3 && !flip(t, k); ++k) {
      }
    }
    for (std::size_t q = 0; q < w_.flips.size(); ++q) w_.queued[w_.flips[q]] &= ~1;
    w_.flips.clear();
  }

  //! Flips edge k of t (see run_flips; `force`: whether or not it is locally
  //! Delaunay); returns whether it did.
  bool flip(int t, int k, bool force = false) {
    const int t2 = w_.nbr[t][k];
    if (!is_free(t) || !is_free(t2)) return false;
    const int a = w_.tri[t][k], b = w_.tri[t][(k + 1) % 3], c = w_.tri[t][(k + 2) % 3];
    const int e2 = corner(t2, b);
    if (w_.tri[t2][(e2 + 1) % 3] != a) return false;
    const int d = w_.tri[t2][(e2 + 2) % 3];
    if (!force && !clearly_in_circle(P(a), P(b), P(c), P(d))) return false;
    if (orient2d(P(a), P(d), P(c)) <= 0 || orient2d(P(b), P(c), P(d)) <= 0) return false;
    const int n_bc = w_.nbr[t][(k + 1) % 3], n_ca = w_.nbr[t][(k + 2) % 3];
    const int n_ad = w_.nbr[t2][(e2 + 1) % 3], n_db = w_.nbr[t2][(e2 + 2) % 3];
    w_.tri[t] = {a, d, c};
    w_.nbr[t] = {n_ad, t2, n_ca};
    w_.tri[t2] = {b, c, d};
    w_.nbr[t2] = {n_bc, t, n_db};
    replace_neighbor(n_ad, t2, t);
    replace_neighbor(n_bc, t, t2);
    touch_face(t);
    touch_face(t2);
    return true;
  }

  //! The corner of t at its smallest angle when that angle is below the
  //! bound and not between two edges that must stay (B or a fixed face's:
  //! an input angle), else -1.
  int bad_corner(int t) {
    if (!is_free(t)) return -1;
    const Tri& f = w_.tri[t];
    double l[3];
    for (int k = 0; k < 3; ++k) l[k] = (P(f[(k + 1) % 3]) - P(f[(k + 2) % 3])).sqrnorm();
    const int k = l[0] <= l[1] ? (l[0] <= l[2] ? 0 : 2) : (l[1] <= l[2] ? 1 : 2);
    if (cos_smallest(P(f[0]), P(f[1]), P(f[2])) <= cos_bound_) return -1;
    const bool in_edge = !is_free(w_.nbr[t][(k + 2) % 3]), out_edge = !is_free(w_.nbr[t][k]);
    return in_edge && out_edge ? -1 : k;
  }

  //! Walks from t towards x through free faces, along the segment from t's
  //! centroid. Returns the face holding x and -1, or the face and edge where
  //! the walk meets B or a face that may not change.
  std::pair<int, int> walk_to(int t, const Vec2d& x) {
    const Tri& f0 = w_.tri[t];
    const Vec2d o = (P(f0[0]) + P(f0[1]) + P(f0[2])) / 3.0;
    int cur = t, from = -1;
    for (int step = 0; step < 256; ++step) {
      const Tri& f = w_.tri[cur];
      int exit = -1, beyond = -1;
      for (int j = 0; j < 3 && exit < 0; ++j) {
        if (w_.nbr[cur][j] == from && from >= 0) continue;
        if (orient2d(P(f[j]), P(f[(j + 1) % 3]), x) >= 0) continue;
        beyond = j;
        const int oa = orient2d(o, x, P(f[j])), ob = orient2d(o, x, P(f[(j + 1) % 3]));
        if (oa != ob || oa == 0) exit = j;
      }
      if (exit < 0) exit = beyond;
      if (exit < 0) return {cur, -1};
      const int next = w_.nbr[cur][exit];
      if (!is_free(next)) return {cur, exit};
      from = cur;
      cur = next;
    }
    return {-1, -1};
  }

  //! Splits B's edge k of t (a -> b) when it is not too short: at the middle.
  bool split_b_edge(int t, int k) {
    const int a = w_.tri[t][k], b = w_.tri[t][(k + 1) % 3];
    if (w_.chain_next[a] != b || (P(b) - P(a)).norm() < 2 * kShortestPiece * strip_) return false;
    return split_chain_edge(a, b) >= 0;
  }

  //! One bad face: its off-centre inserted, or the piece of B that point
  //! lies beyond or crowds (within its diametral circle) split at its middle.
  void treat(int t) {
    const int k = bad_corner(t);
    if (k < 0) return;
    const Tri& f = w_.tri[t];
    const Vec2d x = off_centre(P(f[(k + 1) % 3]), P(f[(k + 2) % 3]), P(f[k]), cos_bound_);
    const auto [at, edge] = walk_to(t, x);
    if (at < 0) return;
    const Tri& g = w_.tri[at];
    const double gap = std::min({(x - P(g[0])).norm(), (x - P(g[1])).norm(), (x - P(g[2])).norm()});
    if (!(gap > kSpacing * strip_)) return;  // a small feature: no cascade of points into it
    if (edge >= 0) {
      if (split_b_edge(at, edge)) queue_bad(t);
      return;
    }
    // An edge that must stay (B's, a fixed face's) near x that x crowds:
    // sees at a right angle or more, or (B's) is within the clearance of.
    // A piece of B is split instead, a fixed edge keeps the face as it is.
    const auto [cf, ce] = crowded_edge(at, x);
    if (cf >= 0) {
      if (split_b_edge(cf, ce)) queue_bad(t);
      return;
    }
    insert_point(at, x);
  }

  //! Among face `at`, its neighbours and the faces around its chain
  //! vertices, the first edge that must stay (its other side is B's outside
  //! or a fixed face) that x sees at a right angle or more (it lies in the
  //! edge's diametral circle), or that is on B and closer to x than
  //! kClearance strip widths: a point there would be squeezed when the
  //! stitch moves B inward. (-1, -1): none.
  std::pair<int, int> crowded_edge(int at, const Vec2d& x) {
    std::vector<int>& around = w_.fan3;
    around.clear();
    for (const int g : {at, w_.nbr[at][0], w_.nbr[at][1], w_.nbr[at][2]}) {
      if (g >= 0) around.push_back(g);
    }
    for (const int v : w_.tri[at]) {  // B's edges a little farther: those at the face's chain vertices
      if (!on_chain(v)) continue;
      fan_of(v);
      around.insert(around.end(), w_.fan.begin(), w_.fan.end());
    }
    const double clear2 = kClearance * strip_ * kClearance * strip_;
    for (const int g : around) {
      if (!is_free(g)) continue;
      for (int j = 0; j < 3; ++j) {
        if (is_free(w_.nbr[g][j])) continue;
        const int a = w_.tri[g][j], b = w_.tri[g][(j + 1) % 3];
        if (((P(a) - x) | (P(b) - x)) < 0) return {g, j};
        if (w_.chain_next[a] != b) continue;
        const Vec2d ab = P(b) - P(a);
        const double s = std::clamp(((x - P(a)) | ab) / ab.sqrnorm(), 0.0, 1.0);
        if ((x - (P(a) + s * ab)).sqrnorm() < clear2) return {g, j};
      }
    }
    return {-1, -1};
  }

  //! Inserts x into free face t: a stellation, or an edge split when x is
  //! on an edge (B's: not done, an interior one: both faces split).
  void insert_point(int t, const Vec2d& x) {
    const Tri& f = w_.tri[t];
    int on = -1;
    for (int j = 0; j < 3; ++j) {
      if (P(f[j]) == x) return;
      if (orient2d(P(f[j]), P(f[(j + 1) % 3]), x) == 0) on = j;
    }
    const int first = static_cast<int>(w_.tri.size());
    if (on < 0) {
      stellate(t, x);
      grow_vertex_arrays();
      adopt_faces(first, t);
      ++steiner_;
      return;
    }
    const int t2 = w_.nbr[t][on];
    if (!is_free(t2)) return;  // on B or on a fixed face's edge
    const int a = f[on], b = f[(on + 1) % 3];
    const int c = f[(on + 2) % 3], d = w_.tri[t2][(corner(t2, b) + 2) % 3];
    if (orient2d(P(a), x, P(c)) <= 0 || orient2d(x, P(b), P(c)) <= 0 || orient2d(P(b), x, P(d)) <= 0 ||
        orient2d(x, P(a), P(d)) <= 0) {
      return;
    }
    split_edge(t, on, x, std::clamp(((x - P(a)) | (P(b) - P(a))) / (P(b) - P(a)).sqrnorm(), 0.0, 1.0));
    grow_vertex_arrays();
    adopt_faces(first, t);
    touch_face(t2);
    ++steiner_;
  }

  //! Bad faces (those the steps above made, then those each insertion
  //! makes), first in first out, flipping after each insertion, until none
  //! is left or kMaxSteiner points are in.
  void refine_band() {
    for (std::size_t q = 0; q < w_.bad.size() && steiner_ < kMaxSteiner; ++q) {
      const int t = w_.bad[q];
      w_.queued[t] &= ~2;
      if (!w_.free[t]) continue;
      treat(t);
      run_flips();
    }
  }

  //! w_.chain and w_.chain_index from the chain links, from region vertex 0 on.
  void rebuild_chain() {
    const int start = w_.chain[0];
    w_.chain.clear();
    w_.chain_index.clear();
    for (int v = start, guard = 0; guard == 0 || v != start; v = w_.chain_next[v], ++guard) {
      w_.chain.push_back(v);
      w_.chain_index.push_back(w_.region_of[v]);
    }
  }

  const PreparedProxy& proxy_;
  int region_id_;
  double snap_;
  double strip_;  // the stitch's strip width (1 - shrink) R in proxy units; 0: not known
  const CutParams& params_;
  Workspace& w_;
  double cos_bound_ = 1;  // cos(band_angle_degrees)
  int steiner_ = 0;       // Steiner points the band's refinement put in
  int stamp_ = 0;         // w_.mark's current stamp
};

}  // namespace

ScaleMesh cut(const PreparedProxy& proxy, const FlatRegion& region, const Similarity2& fit,
              const CutParams& params) {
  const int rid = region.region_id;
  const int n = static_cast<int>(region.boundary.size());
  if (n < 3) throw RegionError(rid, "cut", "the boundary has " + std::to_string(n) + " vertices (at least 3 needed)");
  if (proxy.triangles.empty() || proxy.face_safe.size() != proxy.triangles.size()) {
    throw InternalError("cut: proxy '" + proxy.name + "' is not prepared (no triangles or no safety flags)");
  }

  static thread_local Workspace ws;
  auto& poly = ws.poly;
  poly.resize(n);
  double area2 = 0;
  for (int i = 0; i < n; ++i) {
    const int v = region.boundary[i];
    if (v < 0 || v >= static_cast<int>(region.uv.size())) {
      throw RegionError(rid, "cut", "boundary entry " + std::to_string(i) + " names no vertex of the region");
    }
    poly[i] = fit.apply(region.uv[v]);
  }
  for (int i = 0; i < n; ++i) area2 += cross2(poly[i], poly[(i + 1) % n]);
  if (!(area2 > 0)) {
    throw RegionError(rid, "cut", "the fitted boundary is not counter-clockwise (signed area " +
                                      std::to_string(0.5 * area2) + ")");
  }

  Vec2d lo = proxy.bbox_min, hi = proxy.bbox_max;
  if (!((hi - lo).norm() > 0)) {
    lo = hi = Vec2d(proxy.points[0][0], proxy.points[0][1]);
    for (const Vec3d& p : proxy.points) {
      lo.minimize(Vec2d(p[0], p[1]));
      hi.maximize(Vec2d(p[0], p[1]));
    }
  }
  const double snap = std::max(0.0, params.snap) * (hi - lo).norm();
  // The stitch's strip width (stitch.h): (1 - shrink) R, R the mean distance of B from the site.
  const Vec2d site = fit.apply(Vec2d(0, 0));
  double radius = 0;
  for (const Vec2d& q : poly) radius += (q - site).norm();
  const double strip = std::max(0.0, params.strip_inset) * radius / n;

  if (proxy.face_neighbor.size() == proxy.triangles.size()) {
    return Cutter(proxy, proxy.face_neighbor, rid, snap, strip, params, ws).run(poly);
  }
  const auto neighbors = compute_face_neighbors(proxy.triangles);  // slow path: not prepared
  return Cutter(proxy, neighbors, rid, snap, strip, params, ws).run(poly);
}

}  // namespace scales
