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

#include "stages/region/cut.h"

#include "engine/core/geometry2d.h"

#include "engine/core/region_error.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace scales {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

K::Point_2 kp(const Vec2d& p) { return K::Point_2(p[0], p[1]); }

//! Exact sign of the orientation of (a, b, c): +1 CCW, 0 collinear, -1 CW.
int orient2d(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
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

//! Barycentric coordinates of p in the 3D triangle (a, b, c); p in its plane.
Vec3d barycentric(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d e0 = b - a, e1 = c - a, e2 = p - a;
  const double d00 = e0 | e0, d01 = e0 | e1, d11 = e1 | e1, d20 = e2 | e0, d21 = e2 | e1;
  const double den = d00 * d11 - d01 * d01;
  if (!(std::abs(den) > 0)) return Vec3d(1, 0, 0);
  const double v = (d11 * d20 - d01 * d21) / den;
  const double w = (d00 * d21 - d01 * d20) / den;
  return Vec3d(1 - v - w, v, w);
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
};

class Cutter {
public:
  Cutter(const PreparedProxy& proxy, const std::vector<std::array<int, 3>>& neighbors, int region_id,
         double snap, Workspace& ws)
      : proxy_(proxy), region_id_(region_id), snap_(snap), w_(ws) {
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

  ScaleMesh collect_inside() {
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

    ScaleMesh out;
    w_.remap.assign(w_.xy.size(), -1);
    const bool uv = !proxy_.face_uv.empty();
    out.points.reserve(w_.xy.size());
    out.triangles.reserve(nt);
    out.source_face.reserve(nt);
    if (uv) out.face_uv.reserve(nt);
    const int n_proxy = static_cast<int>(proxy_.triangles.size());
    const int n_points = static_cast<int>(proxy_.points.size());
    for (int t = 0; t < nt; ++t) {
      if (!w_.inside[t]) continue;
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
      // Barycentric in the source face, in 3D: the new points lie in its plane.
      const int sf = w_.src[t];
      const Tri& o = proxy_.triangles[sf];
      const auto& ouv = proxy_.face_uv[sf];
      std::array<Vec2d, 3> c{};
      for (int k = 0; k < 3; ++k) {
        const Vec3d l = barycentric(out.points[g[k]], proxy_.points[o[0]], proxy_.points[o[1]], proxy_.points[o[2]]);
        c[k] = l[0] * ouv[0] + l[1] * ouv[1] + l[2] * ouv[2];
      }
      out.face_uv.push_back(c);
    }
    out.boundary.reserve(w_.chain.size());
    for (const int v : w_.chain) out.boundary.push_back(w_.remap[v]);
    out.boundary_region_index = w_.chain_index;
    return out;
  }

  const PreparedProxy& proxy_;
  int region_id_;
  double snap_;
  Workspace& w_;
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

  if (proxy.face_neighbor.size() == proxy.triangles.size()) {
    return Cutter(proxy, proxy.face_neighbor, rid, snap, ws).run(poly);
  }
  const auto neighbors = compute_face_neighbors(proxy.triangles);  // slow path: not prepared
  return Cutter(proxy, neighbors, rid, snap, ws).run(poly);
}

}  // namespace scales
