//! Per-scale intersection detection (the limit of paper section 5, Fig. 12):
//! CGAL Box_intersection_d at two levels (scale boxes, then the face boxes of
//! one scale against its own faces, of two overlapping scales within their
//! common box, and of a scale against the kept surface near it; CGAL's
//! all-pairs scan where a round checks only a few scales) and the narrow phase of
//! CGAL's PMP::self_intersections (internal::do_faces_intersect, CGAL 5.5),
//! with the faces' shared vertices taken from the weld identities instead of
//! a halfedge structure.

#include "stages/region/intersections.h"

#include "engine/core/errors.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <numeric>
#include <utility>

namespace scales {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Segment = Kernel::Segment_3;
//! A face box; info is the face's index in its list. Ids from the box
//! address, as in PMP::self_intersections: boxes stay put, the algorithm
//! reorders pointers to them.
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, int, CGAL::Box_intersection_d::ID_FROM_BOX_ADDRESS>;

using Corners = std::array<Vec3d, 3>;
using Ids = std::array<std::int64_t, 3>;

Point point(const Vec3d& v) { return Point(v[0], v[1], v[2]); }

CGAL::Bbox_3 bbox(const Corners& p) {
  return CGAL::Bbox_3(std::min({p[0][0], p[1][0], p[2][0]}), std::min({p[0][1], p[1][1], p[2][1]}),
                      std::min({p[0][2], p[1][2], p[2][2]}), std::max({p[0][0], p[1][0], p[2][0]}),
                      std::max({p[0][1], p[1][1], p[2][1]}), std::max({p[0][2], p[1][2], p[2][2]}));
}

bool collinear(const Corners& p) { return CGAL::collinear(point(p[0]), point(p[1]), point(p[2])); }

// ---- a floating-point filter in front of the exact predicates -------------
//
// Most box pairs of a surface-like mesh are neighbours on a smooth sheet,
// nearly coplanar: the exact predicates then often leave their static filters
// for interval or exact arithmetic. The tests below decide only "certainly
// disjoint", each from a sign computed in doubles whose magnitude exceeds
// 1e-12 times the product of the operands' L1 norms (the rounding error of
// the products and of the input differences is below 20 ulps of that), so
// they never contradict the exact predicates; everything else goes to them.

inline double l1(const Vec3d& v) { return std::abs(v[0]) + std::abs(v[1]) + std::abs(v[2]); }
constexpr double kRelative = 1e-12;

//! +1 / -1 when the sign of `value` is certain given its error scale, else 0.
inline int certain_sign(double value, double scale) {
  const double bound = kRelative * scale;
  return value > bound ? 1 : value < -bound ? -1 : 0;
}

//! One face with its corners and their weld identities (owner: the scale's
//! region id or kKeptSurface), and what the filter needs of its plane.
struct Face {
  Corners p;
  Ids id;
  int owner = kKeptSurface;
  Vec3d n;                        //!< (p1 - p0) x (p2 - p0)
  double n_scale = 0;             //!< |p1 - p0|_1 |p2 - p0|_1: the error scale of n . w, over |w|_1
  std::array<Vec3d, 3> m;         //!< n x (p[k+1] - p[k]): in the plane, normal to edge k, inward
  std::array<double, 3> m_scale;  //!< |n|_1 |p[k+1] - p[k]|_1
  std::array<bool, 3> m_ok;       //!< the opposite corner is certainly inside edge k's line
  bool prepared = false;

  //! Prepares the filter's data on first use (most faces are never tested).
  void ready() {
    if (!prepared) prepare();
  }
  void prepare() {
    prepared = true;
    const Vec3d u = p[1] - p[0], v = p[2] - p[0];
    n = u % v;
    n_scale = l1(u) * l1(v);
    const double nl = l1(n);
    for (int k = 0; k < 3; ++k) {
      const Vec3d e = p[(k + 1) % 3] - p[k];
      m[k] = n % e;
      m_scale[k] = nl * l1(e);
    }
    for (int k = 0; k < 3; ++k) m_ok[k] = edge_side(k, p[(k + 2) % 3]) > 0;
  }
  //! Certain sign of x against the plane (the orientation of p0, p1, p2, x).
  int plane_side(const Vec3d& x) const {
    const Vec3d w = x - p[0];
    return certain_sign(n | w, n_scale * l1(w));
  }
  //! Certain sign of x against edge k's line, seen along n (+: inside).
  int edge_side(int k, const Vec3d& x) const {
    const Vec3d w = x - p[k];
    return certain_sign(m[k] | w, m_scale[k] * l1(w));
  }
};

//! True when the points `x` lie certainly strictly on one side of the plane
//! of face t, or (seen along t's normal) strictly outside one of its edge
//! lines: then t and the convex hull of x are disjoint.
template <std::size_t N>
bool certainly_apart(const Face& t, const std::array<const Vec3d*, N>& x) {
  const int s0 = t.plane_side(*x[0]);
  if (s0 != 0) {
    bool all = true;
    for (std::size_t i = 1; i < N && all; ++i) all = t.plane_side(*x[i]) == s0;
    if (all) return true;
  }
  for (int k = 0; k < 3; ++k) {
    if (!t.m_ok[k]) continue;
    bool all = true;
    for (std::size_t i = 0; i < N && all; ++i) all = t.edge_side(k, *x[i]) < 0;
    if (all) return true;
  }
  return false;
}

//! CGAL 5.5 internal::do_faces_intersect on explicit corners and identities,
//! each case behind the filter above.
//! \pre both faces prepared and not degenerate.
bool intersect(const Face& hf, const Face& gf, bool filter = true) {
  const Corners& hc = hf.p;
  const Corners& gc = gf.p;
  const Ids& hv = hf.id;
  const Ids& gv = gf.id;
  int shared = 0, hi = -1, gj = -1;
  bool h_shared[3] = {false, false, false}, g_shared[3] = {false, false, false};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (hv[i] == gv[j]) {
        if (shared == 0) hi = i, gj = j;
        ++shared;
        h_shared[i] = g_shared[j] = true;
      }
  if (shared >= 3) return true;  // the same face twice (not in a manifold mesh)
  if (shared == 2) {
    // A shared edge (p, q): only a fold onto the other face intersects: the
    // four points coplanar and both opposite vertices on one side of pq.
    const int r = !h_shared[0] ? 0 : !h_shared[1] ? 1 : 2;
    const int s = !g_shared[0] ? 0 : !g_shared[1] ? 1 : 2;
    if (filter) {
      // Filter: s on the other side of pq than r, within the plane through pq
      // that contains r (when the four are coplanar this is the exact test's
      // side; when not, they do not intersect either).
      const Vec3d e = hc[(r + 2) % 3] - hc[(r + 1) % 3];
      const Vec3d u = hc[r] - hc[(r + 1) % 3], w = gc[s] - hc[(r + 1) % 3];
      const double value = (w | u) * (e | e) - (w | e) * (e | u);
      if (certain_sign(value, l1(w) * l1(u) * l1(e) * l1(e)) < 0) return false;
    }
    const Point h[3] = {point(hc[0]), point(hc[1]), point(hc[2])};
    const Point g[3] = {point(gc[0]), point(gc[1]), point(gc[2])};
    const Point& p = h[(r + 1) % 3];
    const Point& q = h[(r + 2) % 3];
    return CGAL::coplanar(p, q, h[r], g[s]) && CGAL::coplanar_orientation(p, q, h[r], g[s]) == CGAL::POSITIVE;
  }
  if (!filter) {
  } else if (shared == 1) {
    // A shared vertex: the opposite edge of either face must meet the other face.
    const std::array<const Vec3d*, 2> h_edge{&hc[(hi + 1) % 3], &hc[(hi + 2) % 3]};
    const std::array<const Vec3d*, 2> g_edge{&gc[(gj + 1) % 3], &gc[(gj + 2) % 3]};
    if (certainly_apart(hf, g_edge) && certainly_apart(gf, h_edge)) return false;
  } else if (certainly_apart(hf, std::array<const Vec3d*, 3>{&gc[0], &gc[1], &gc[2]}) ||
             certainly_apart(gf, std::array<const Vec3d*, 3>{&hc[0], &hc[1], &hc[2]})) {
    return false;
  }
  const Point h[3] = {point(hc[0]), point(hc[1]), point(hc[2])};
  const Point g[3] = {point(gc[0]), point(gc[1]), point(gc[2])};
  const Triangle th(h[0], h[1], h[2]), tg(g[0], g[1], g[2]);
  if (shared == 1) {
    const Segment sh(h[(hi + 1) % 3], h[(hi + 2) % 3]);
    const Segment sg(g[(gj + 1) % 3], g[(gj + 2) % 3]);
    return CGAL::do_intersect(th, sg) || CGAL::do_intersect(tg, sh);
  }
  return CGAL::do_intersect(th, tg);
}

// ---- an embedded scale needs no test against itself -----------------------
//
// A set of faces whose every face projects with a certainly positive
// orientation along one direction d, whose directed edges are each used once
// and whose boundary projects to disjoint simple polygons, exactly one of them
// counter-clockwise, projects one to one: the number of preimages of a point
// is the winding number of the projected boundary around it, which is then 1
// inside the counter-clockwise loop and outside the others (the holes), else
// 0. So no two of its faces meet except in the corners and edges they share,
// and none is degenerate: PMP::self_intersections would count no pair within
// it. Every sign below is a certain one (see above); anything uncertain
// declines, and the faces get the full test.

//! Certain sign of ((b - a) x (c - a)) . d: the orientation of a, b, c seen along d.
inline int oriented_along(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  const Vec3d u = b - a, v = c - a;
  return certain_sign((u % v) | d, l1(u) * l1(v) * l1(d));
}

//! Whether the projected segments (a, b) and (c, e) are certainly disjoint.
inline bool segments_apart(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& e, const Vec3d& d) {
  const int c_side = oriented_along(a, b, c, d), e_side = oriented_along(a, b, e, d);
  if (c_side != 0 && c_side == e_side) return true;
  const int a_side = oriented_along(c, e, a, d), b_side = oriented_along(c, e, b, d);
  return a_side != 0 && a_side == b_side;
}

//! Whether the projected segments (a, b) and (b, c) certainly share b only:
//! c off the line ab, or the turn at b certainly less than a right angle (the
//! projected (c - b) . (b - a) > 0; `d` has L1 norm 1, so |d|^2 >= 1/3 and
//! the error of the projected product stays below 4x the bound used).
inline bool turn_apart(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  if (oriented_along(a, b, c, d) != 0) return true;
  const Vec3d x = c - b, y = b - a;
  const double projected = (x | y) - (x | d) * (y | d) / (d | d);
  return certain_sign(projected, 4 * l1(x) * l1(y)) > 0;
}

//! Per-thread buffers of the certificate (no allocation per scale).
struct EmbeddingScratch {
  std::vector<int> faces;  // the faces of the set being certified
  std::vector<int> out_start, out_to, fill, boundary_next, boundary_edge;  // directed edges by vertex
  std::vector<int> edge_from, edge_next;              // boundary edges: start vertex, next edge in its loop
  std::vector<std::array<double, 4>> edge_box;        // projected boxes of the boundary edges
  std::vector<int> by_x;                              // the boundary edges by the low x of their boxes
  std::vector<int> sheet;                             // per face: its sheet (scale_sheets)
};

bool loops_certainly_simple(const std::vector<Vec3d>& p, const Vec3d& d, EmbeddingScratch& s);

//! The directed edges of faces `faces` of `tris` (over nv vertices) by
//! their start vertex, a counting sort: those from a are
//! s.out_to[s.out_start[a] .. s.out_start[a + 1]).
void index_directed_edges(int nv, const std::vector<Tri>& tris, const std::vector<int>& faces, EmbeddingScratch& s) {
  s.out_start.assign(nv + 1, 0);
  for (int f : faces)
    for (int k = 0; k < 3; ++k) ++s.out_start[tris[f][k] + 1];
  for (int v = 0; v < nv; ++v) s.out_start[v + 1] += s.out_start[v];
  s.out_to.resize(3 * faces.size());
  s.fill.assign(s.out_start.begin(), s.out_start.end() - 1);
  for (int f : faces)
    for (int k = 0; k < 3; ++k) s.out_to[s.fill[tris[f][k]]++] = tris[f][(k + 1) % 3];
}

//! Whether index_directed_edges found the edge a -> b.
inline bool has_directed_edge(const EmbeddingScratch& s, int a, int b) {
  for (int i = s.out_start[a]; i < s.out_start[a + 1]; ++i)
    if (s.out_to[i] == b) return true;
  return false;
}

//! The certificate above for faces `faces` of (p, tris).
bool faces_certainly_embedded(const std::vector<Vec3d>& p, const std::vector<Tri>& tris, const std::vector<int>& faces,
                              Vec3d d, EmbeddingScratch& s) {
  const int nv = static_cast<int>(p.size());
  if (faces.empty()) return false;

  // 1. The direction (the faces' area-weighted normal unless given). All faces certainly positive along it.
  if (d == Vec3d(0, 0, 0)) {
    for (int f : faces) {
      const Tri& t = tris[f];
      d += (p[t[1]] - p[t[0]]) % (p[t[2]] - p[t[0]]);
    }
  }
  if (!(l1(d) > 0)) return false;
  d /= l1(d);
  for (int f : faces)
    if (oriented_along(p[tris[f][0]], p[tris[f][1]], p[tris[f][2]], d) <= 0) return false;

  // 2. Consistently oriented edges: each directed edge once; the boundary
  //    edges (those without their opposite) leave every vertex at most once,
  //    so that they form loops through distinct vertices.
  index_directed_edges(nv, tris, faces, s);
  s.boundary_next.assign(nv, -1);
  int boundary_edges = 0;
  for (int a = 0; a < nv; ++a)
    for (int i = s.out_start[a]; i < s.out_start[a + 1]; ++i) {
      const int b = s.out_to[i];
      for (int j = i + 1; j < s.out_start[a + 1]; ++j)
        if (s.out_to[j] == b) return false;  // a directed edge twice
      if (has_directed_edge(s, b, a)) continue;
      if (s.boundary_next[a] >= 0) return false;  // two boundary edges leave a
      s.boundary_next[a] = b;
      ++boundary_edges;
    }
  if (boundary_edges < 3) return false;
  return loops_certainly_simple(p, d, s);
}

//! Steps 3 and 4 of the certificate: the loops of s.boundary_next (per
//! vertex of p, the next along its boundary loop, -1 off the boundary), seen
//! along d (L1 norm 1), are disjoint simple polygons, exactly one of them
//! counter-clockwise.
bool loops_certainly_simple(const std::vector<Vec3d>& p, const Vec3d& d, EmbeddingScratch& s) {
  const int nv = static_cast<int>(p.size());
  // 3. The loops, in an orthonormal frame of the plane normal to d: edge k
  //    starts at edge_from[k], edge_next[k] follows it in its loop. Exactly
  //    one loop may turn counter-clockwise (a certain signed area).
  const Vec3d e1 = (std::abs(d[0]) < 0.6 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0)) % d;
  const Vec3d x_axis = e1 / e1.norm(), y_axis = (d % x_axis) / (d % x_axis).norm();
  s.boundary_edge.assign(nv, -1);
  s.edge_from.clear();
  s.edge_next.clear();
  double extent = 0;
  int counter_clockwise = 0;
  for (int start = 0; start < nv; ++start) {
    if (s.boundary_next[start] < 0 || s.boundary_edge[start] >= 0) continue;
    const int first = static_cast<int>(s.edge_from.size());
    double area = 0, area_scale = 0;
    for (int v = start; s.boundary_edge[v] < 0;) {
      s.boundary_edge[v] = static_cast<int>(s.edge_from.size());
      s.edge_from.push_back(v);
      const int w = s.boundary_next[v];
      if (w < 0) return false;  // the boundary does not close
      const double ax = p[v] | x_axis, ay = p[v] | y_axis, bx = p[w] | x_axis, by = p[w] | y_axis;
      area += ax * by - ay * bx;
      area_scale += std::abs(ax * by) + std::abs(ay * bx);
      extent = std::max(extent, l1(p[v]));
      v = w;
      if (v != start && s.boundary_edge[v] >= 0) return false;  // joins another loop
    }
    const int last = static_cast<int>(s.edge_from.size());
    for (int k = first; k < last; ++k) s.edge_next.push_back(k + 1 < last ? k + 1 : first);
    // The shoelace sum's rounding stays far below 1e-12 of its scale.
    const int sign = certain_sign(area, area_scale);
    if (sign == 0) return false;
    if (sign > 0 && ++counter_clockwise > 1) return false;
  }
  if (counter_clockwise != 1) return false;
  const int m = static_cast<int>(s.edge_from.size());

  // 4. The projected loops are disjoint simple polygons. Broad phase on boxes
  //    in the frame, widened by far more than their rounding; the decisions
  //    are the certain signs along d.
  s.edge_box.resize(m);
  for (int i = 0; i < m; ++i) {
    const Vec3d& a = p[s.edge_from[i]];
    const Vec3d& b = p[s.edge_from[s.edge_next[i]]];
    const double ax = a | x_axis, ay = a | y_axis, bx = b | x_axis, by = b | y_axis;
    s.edge_box[i] = {std::min(ax, bx), std::max(ax, bx), std::min(ay, by), std::max(ay, by)};
  }
  // The frame is orthogonal to d up to rounding, so the boxes may be off by
  // a few ulps of the points' coordinates (along d too): far below the pad.
  const double pad = 1e-9 * extent;
  auto from = [&](int edge) -> const Vec3d& { return p[s.edge_from[edge]]; };
  // The next edge of each: they share a vertex only, unless the loop turns back.
  for (int i = 0; i < m; ++i) {
    const int j = s.edge_next[i];
    if (!turn_apart(from(i), from(j), from(s.edge_next[j]), d)) return false;
  }
  // Edges that are not neighbours in a loop: a sweep along x (m log m plus the box pairs).
  s.by_x.resize(m);
  std::iota(s.by_x.begin(), s.by_x.end(), 0);
  std::sort(s.by_x.begin(), s.by_x.end(), [&](int i, int j) { return s.edge_box[i][0] < s.edge_box[j][0]; });
  for (int k = 0; k < m; ++k) {
    const int i = s.by_x[k];
    const auto& bi = s.edge_box[i];
    for (int l = k + 1; l < m && s.edge_box[s.by_x[l]][0] <= bi[1] + pad; ++l) {
      const int j = s.by_x[l];
      const auto& bj = s.edge_box[j];
      if (bi[3] + pad < bj[2] || bj[3] + pad < bi[2]) continue;
      if (s.edge_next[i] == j || s.edge_next[j] == i) continue;  // neighbours: checked above
      if (!segments_apart(from(i), from(s.edge_next[i]), from(j), from(s.edge_next[j]), d)) return false;
    }
  }
  return true;
}

//! Whether triangle t of the patch lies on the skin (every corner at height
//! 0): the skin sheet of scale_sheets. \pre the patch has heights.
inline bool on_skin(const ScalePatch& patch, const Tri& t) {
  return patch.height[t[0]] == 0 && patch.height[t[1]] == 0 && patch.height[t[2]] == 0;
}

//! The sheets of a scale that is not embedded as a whole: its faces on the
//! skin (every corner at height 0: the skirt and the stitch's ring), and its
//! raised faces by their orientation along the scale's area-weighted normal
//! N, certainly facing along it (a plate's top) or not (the underside of an
//! imbricate scale's overhang, which lies over its own skirt). Each sheet on
//! its own projects one to one far more often than the whole. Fills
//! s.sheet (per face) and returns N.
Vec3d scale_sheets(const ScalePatch& patch, EmbeddingScratch& s) {
  const std::vector<Vec3d>& p = patch.points;
  Vec3d normal(0, 0, 0);
  for (const Tri& t : patch.triangles) normal += (p[t[1]] - p[t[0]]) % (p[t[2]] - p[t[0]]);
  const bool heights = patch.height.size() == p.size();
  s.sheet.resize(patch.triangles.size());
  for (std::size_t f = 0; f < patch.triangles.size(); ++f) {
    const Tri& t = patch.triangles[f];
    if (heights && on_skin(patch, t)) {
      s.sheet[f] = 0;
    } else {
      s.sheet[f] = oriented_along(p[t[0]], p[t[1]], p[t[2]], normal) > 0 ? 1 : 2;
    }
  }
  return normal;
}
constexpr int kSheets = 3;

//! How much of a scale is certainly embedded (ScalePatch::certified_embedded):
//! the skin's sheet along its own normal, the raised sheets along N and -N.
Embedding certify(const ScalePatch& patch, EmbeddingScratch& s) {
  if (patch.triangles.empty()) return Embedding::none;
  s.faces.resize(patch.triangles.size());
  std::iota(s.faces.begin(), s.faces.end(), 0);
  if (faces_certainly_embedded(patch.points, patch.triangles, s.faces, Vec3d(0, 0, 0), s)) return Embedding::whole;
  const Vec3d normal = scale_sheets(patch, s);
  const Vec3d along[kSheets] = {Vec3d(0, 0, 0), normal, -normal};
  for (int k = 0; k < kSheets; ++k) {
    s.faces.clear();
    for (std::size_t f = 0; f < patch.triangles.size(); ++f)
      if (s.sheet[f] == k) s.faces.push_back(static_cast<int>(f));
    if (s.faces.empty()) continue;
    if (!faces_certainly_embedded(patch.points, patch.triangles, s.faces, along[k], s)) return Embedding::none;
  }
  return Embedding::sheets;
}

//! One narrow-phase test of a box pair: both faces prepared on first use, counted in `tests`.
bool tested_intersect(Face& a, Face& b, std::int64_t& tests) {
  ++tests;
  a.ready();
  b.ready();
  return intersect(a, b);
}

//! Compressed lists: items of key k are items[start[k] .. start[k+1]).
struct Csr {
  std::vector<int> start, items;
  //! From (key, item) pairs; keys in [0, n). Items sorted per key (deterministic).
  static Csr from_pairs(std::vector<std::pair<int, int>> pairs, int n) {
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    Csr out;
    out.start.assign(n + 1, 0);
    for (const auto& [k, v] : pairs) ++out.start[k + 1];
    std::partial_sum(out.start.begin(), out.start.end(), out.start.begin());
    out.items.reserve(pairs.size());
    for (const auto& pair : pairs) out.items.push_back(pair.second);
    return out;
  }
  template <typename F>
  void for_each(int k, F&& f) const {
    for (int i = start[k]; i < start[k + 1]; ++i) f(items[i]);
  }
};

//! The corners of triangle t of scale `patch` as a Face.
//! Whether the box of triangle abc overlaps `box` (closed boxes, as CGAL::do_overlap).
bool overlaps(const CGAL::Bbox_3& box, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  for (int k = 0; k < 3; ++k) {
    if (std::max({a[k], b[k], c[k]}) < box.min(k)) return false;
    if (std::min({a[k], b[k], c[k]}) > box.max(k)) return false;
  }
  return true;
}

Face scale_face(const ScalePatch& patch, int region, const Tri& t) {
  Face f;
  f.owner = region;
  for (int k = 0; k < 3; ++k) {
    f.p[k] = patch.points[t[k]];
    f.id[k] = weld_key(region, t[k], patch.global_id[t[k]]);
  }
  return f;
}

//! The surface whose faces outside every scale are kept, as the detection
//! reads it: a mesh's points, its faces' corners (from the mesh, or given),
//! and per face the region whose scale covers it (< 0: none). Weld ids of
//! its corners are the mesh's vertex ids.
struct SurfaceFaces {
  const TriMesh& mesh;
  const std::vector<int>& face_region;
  const std::vector<std::array<int, 3>>* corners = nullptr;  //!< per face; nullptr: the mesh's

  int size() const { return static_cast<int>(face_region.size()); }
  Face face(int face) const {
    Face f;
    if (corners) {
      for (int k = 0; k < 3; ++k) {
        const int v = (*corners)[face][k];
        f.p[k] = mesh.point(VertexHandle(v));
        f.id[k] = v;
      }
      return f;
    }
    int k = 0;
    for (auto v : mesh.fv_range(FaceHandle(face))) {
      f.p[k] = mesh.point(v);
      f.id[k] = v.idx();
      ++k;
    }
    return f;
  }
};

void pointers(const std::vector<Box>& boxes, std::vector<const Box*>& out) {
  out.clear();
  for (const Box& b : boxes) out.push_back(&b);
}

std::vector<const Box*> pointers(const std::vector<Box>& boxes) {
  std::vector<const Box*> out;
  pointers(boxes, out);
  return out;
}

// ---- two embedded neighbours need no test against each other -------------
//
// Two scales welded along their common boundary, each with a part certified
// embedded (the whole scale, or the skin sheet of one certified sheet by
// sheet), have parts embedded together when every face of both projects
// positively along one direction d and the boundary of their union projects
// to simple disjoint loops, one counter-clockwise (the certificate above on
// the union; a skin's slots under its raised part are holes). The faces'
// part of it holds when d lies within the normal cones of both; the
// boundary's part needs the two outlines only. So each scale's cone and
// outline are taken once, and a pair costs its outlines; only the faces
// outside the parts (an imbricate scale's raised sheets) are then tested
// against the other scale.

//! A boundary edge of a scale's certified part, by the weld keys of its
//! ends (weld_key: global ids where welded), and where it starts.
struct OutlineEdge {
  std::int64_t from = -1, to = -1;
  Vec3d at;
};

//! The edges by their ends, either way.
std::pair<std::int64_t, std::int64_t> outline_key(const OutlineEdge& e) {
  return {std::min(e.from, e.to), std::max(e.from, e.to)};
}
bool outline_order(const OutlineEdge& x, const OutlineEdge& y) { return outline_key(x) < outline_key(y); }

//! What the pair certificate needs of a scale's certified part.
struct Outline {
  bool ok = false;             //!< usable: see make_outline
  bool whole = false;          //!< the part is the whole scale, else its skin sheet
  Vec3d normal{0, 0, 0};       //!< unit area-weighted normal of the part
  double cone = 0;             //!< every face's normal lies within this angle of it (radians, rounded up)
  std::vector<OutlineEdge> edges;  //!< by outline_order
};

//! The margin below a right angle that the cones leave (radians): far above
//! the rounding of the angles, so every face is certainly positive along d.
constexpr double kConeMargin = 1e-6;

//! The boundary of a scale certified whole (each directed edge once): its
//! directed edges between welded vertices without their reverse, which are
//! all of it when they number 2 V - F - 2 through as many welded vertices
//! (Euler: a disk; a hole would add at least one edge more than it takes).
//! False on a chord (an inner edge between two welded vertices).
bool whole_boundary(const ScalePatch& patch, const std::vector<int>& faces, std::vector<OutlineEdge>& edges) {
  const std::vector<Vec3d>& p = patch.points;
  const std::vector<int>& id = patch.global_id;
  // Per-thread buffers: no allocation per scale.
  static thread_local std::vector<char> used;
  static thread_local std::vector<std::pair<int, int>> welded_edges, point_of;
  used.assign(p.size(), 0);
  welded_edges.clear();
  for (const int f : faces) {
    const Tri& t = patch.triangles[f];
    for (int k = 0; k < 3; ++k) {
      used[t[k]] = 1;
      const int a = id[t[k]], b = id[t[(k + 1) % 3]];
      if (a >= 0 && b >= 0) welded_edges.emplace_back(a, b);
    }
  }
  std::sort(welded_edges.begin(), welded_edges.end());
  int welded_vertices = 0, vertices = 0;
  for (std::size_t v = 0; v < p.size(); ++v) vertices += used[v], welded_vertices += used[v] && id[v] >= 0;
  for (const auto& [a, b] : welded_edges) {
    if (std::binary_search(welded_edges.begin(), welded_edges.end(), std::make_pair(b, a))) return false;  // a chord
    edges.push_back({a, b, Vec3d(0, 0, 0)});
  }
  const int boundary = static_cast<int>(edges.size());
  if (boundary < 3 || boundary != 2 * vertices - static_cast<int>(faces.size()) - 2 || boundary != welded_vertices)
    return false;
  // Each edge's start point: the welded points by id.
  point_of.clear();
  for (std::size_t v = 0; v < p.size(); ++v)
    if (used[v] && id[v] >= 0) point_of.emplace_back(id[v], static_cast<int>(v));
  std::sort(point_of.begin(), point_of.end());
  const auto same_id = [](const auto& x, const auto& y) { return x.first == y.first; };
  if (std::adjacent_find(point_of.begin(), point_of.end(), same_id) != point_of.end()) return false;  // welded twice
  for (OutlineEdge& e : edges) {
    const auto it = std::lower_bound(point_of.begin(), point_of.end(), std::make_pair(static_cast<int>(e.from), -1));
    if (it == point_of.end() || it->first != e.from) return false;
    e.at = p[it->second];
  }
  return true;
}

//! The boundary of a skin sheet certified on its own (each directed edge
//! once): every directed edge of it without its reverse, by a counting
//! sort of its edges; the region's outline and the slots under its raised
//! part (unwelded). False on a chord, or a used welded vertex that no
//! boundary edge leaves (inside the skin, where a neighbour's boundary
//! could run through).
bool skin_boundary(const ScalePatch& patch, int r, const std::vector<int>& faces, EmbeddingScratch& s,
                   std::vector<OutlineEdge>& edges) {
  const std::vector<Vec3d>& p = patch.points;
  const std::vector<int>& id = patch.global_id;
  const int nv = static_cast<int>(p.size());
  index_directed_edges(nv, patch.triangles, faces, s);
  for (int a = 0; a < nv; ++a) {
    bool on_boundary = false;
    for (int i = s.out_start[a]; i < s.out_start[a + 1]; ++i) {
      const int b = s.out_to[i];
      if (has_directed_edge(s, b, a)) {
        if (id[a] >= 0 && id[b] >= 0) return false;  // a chord
        continue;
      }
      on_boundary = true;
      edges.push_back({weld_key(r, a, id[a]), weld_key(r, b, id[b]), p[a]});
    }
    if (id[a] >= 0 && s.out_start[a + 1] > s.out_start[a] && !on_boundary) return false;
  }
  return true;
}

//! The outline of the part of region r's scale that `embedding` certified
//! (Embedding::whole: all of it; Embedding::sheets: its skin sheet, each
//! certified on its own): its boundary edges (whole_boundary,
//! skin_boundary), normal and cone. Not ok where the boundary declines, on
//! a face too thin for a certain normal, or a cone of a right angle or more.
Outline make_outline(const ScalePatch& patch, int r, Embedding embedding, EmbeddingScratch& s) {
  Outline out;
  const std::vector<Vec3d>& p = patch.points;
  const std::vector<int>& id = patch.global_id;
  const bool skin_only = embedding == Embedding::sheets;
  if (embedding != Embedding::whole && !skin_only) return out;
  if (patch.triangles.empty() || id.size() != p.size()) return out;
  if (skin_only && patch.height.size() != p.size()) return out;
  std::vector<int>& faces = s.faces;
  faces.clear();
  for (std::size_t f = 0; f < patch.triangles.size(); ++f)
    if (!skin_only || on_skin(patch, patch.triangles[f])) faces.push_back(static_cast<int>(f));
  if (faces.empty()) return out;
  Vec3d n(0, 0, 0);
  for (const int f : faces) {
    const Tri& t = patch.triangles[f];
    n += (p[t[1]] - p[t[0]]) % (p[t[2]] - p[t[0]]);
  }
  if (!(n.norm() > 0)) return out;
  n /= n.norm();
  double min_cos2 = 1;  // the smallest squared cosine of a face's normal to n (no root per face)
  for (const int f : faces) {
    const Tri& t = patch.triangles[f];
    const Vec3d u = p[t[1]] - p[t[0]], v = p[t[2]] - p[t[0]], c = u % v;
    const double length2 = c.sqrnorm(), along = c | n;
    // A face whose sine is below 1e-6 has no certain direction in doubles.
    if (!(length2 > 1e-12 * u.sqrnorm() * v.sqrnorm()) || !(along > 0)) return out;
    min_cos2 = std::min(min_cos2, along * along / length2);
  }
  const double min_cos = std::sqrt(min_cos2) - 1e-9;
  if (!(min_cos > 0)) return out;
  if (skin_only) {
    if (!skin_boundary(patch, r, faces, s, out.edges)) return out;
  } else if (!whole_boundary(patch, faces, out.edges)) {
    return out;
  }
  if (out.edges.size() < 3) return out;
  std::sort(out.edges.begin(), out.edges.end(), outline_order);
  out.whole = !skin_only;
  out.normal = n;
  out.cone = std::acos(std::min(1.0, min_cos));
  out.ok = out.cone < 0.5 * M_PI - kConeMargin;
  return out;
}

//! A box in a BoxFrame's coordinates (frame_box); empty when nothing was added.
struct FrameBox {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  std::array<double, 3> lo{kInf, kInf, kInf}, hi{-kInf, -kInf, -kInf};
  void add(const FrameBox& b) {
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], b.lo[a]), hi[a] = std::max(hi[a], b.hi[a]);
  }
  bool overlaps(const FrameBox& b) const {
    for (int a = 0; a < 3; ++a)
      if (hi[a] < b.lo[a] || b.hi[a] < lo[a]) return false;
    return true;
  }
};

//! The overlapping pairs of a scale that the pair certificate spared: all
//! of both (two scales certified whole), or the pairs of faces within
//! their certified parts (a skin sheet at least).
struct PairsCertified {
  int whole = 0, parts = 0;
};

//! Per-thread buffers of ScaleCheck::run.
struct Scratch {
  EmbeddingScratch embedding;
  std::vector<FrameBox> frame_boxes;  //!< per face of the scale in sheets_test
  std::vector<Face> own, other;
  std::vector<Box> own_boxes, other_boxes;
  std::vector<const Box*> own_ptr, other_ptr;
  // The union outline of two scales (pair_certainly_embedded).
  std::vector<OutlineEdge> pair_edges;
  std::vector<std::int64_t> pair_ids;
  std::vector<Vec3d> pair_points;
};

//! Whether two scales with usable outlines are certainly embedded together
//! (see above), along the direction between their normals that leaves both
//! cones the same room: phi_a + cone_a = phi_b + cone_b, phi the angles to
//! the normals, which sum to the angle between them.
bool pair_certainly_embedded(const Outline& a, const Outline& b, Scratch& s) {
  const double between = std::acos(std::clamp(a.normal | b.normal, -1.0, 1.0));
  if (!(0.5 * (between + a.cone + b.cone) < 0.5 * M_PI - kConeMargin)) return false;
  Vec3d d = a.normal;
  const Vec3d across = b.normal - (a.normal | b.normal) * a.normal;
  if (across.norm() > 1e-12) {
    const double phi_a = std::clamp(0.5 * (between + b.cone - a.cone), 0.0, between);
    d = std::cos(phi_a) * a.normal + std::sin(phi_a) * (across / across.norm());
  }
  d /= d.norm();
  for (const Outline* o : {&a, &b}) {
    const double tilt = std::acos(std::clamp(o->normal | d, -1.0, 1.0));
    if (!(o->cone + tilt < 0.5 * M_PI - kConeMargin)) return false;
  }
  // The union's boundary: both outlines less the edges they share, each
  // once one way and once the other (the same way twice: they overlap).
  std::vector<OutlineEdge>& edges = s.pair_edges;
  edges.clear();
  bool shared = false;
  for (std::size_t i = 0, j = 0; i < a.edges.size() || j < b.edges.size();) {
    if (j == b.edges.size() || (i < a.edges.size() && outline_order(a.edges[i], b.edges[j]))) {
      edges.push_back(a.edges[i++]);
    } else if (i == a.edges.size() || outline_order(b.edges[j], a.edges[i])) {
      edges.push_back(b.edges[j++]);
    } else {  // the same edge in both
      if (a.edges[i].from == b.edges[j].from) return false;
      shared = true;
      ++i, ++j;
    }
  }
  if (!shared) return false;
  // Compact vertex numbers, then the certificate's loops.
  std::vector<std::int64_t>& ids = s.pair_ids;
  ids.clear();
  for (const OutlineEdge& e : edges) ids.push_back(e.from);
  std::sort(ids.begin(), ids.end());
  if (std::adjacent_find(ids.begin(), ids.end()) != ids.end()) return false;  // two edges leave a vertex
  auto index = [&](std::int64_t id) {
    const auto it = std::lower_bound(ids.begin(), ids.end(), id);
    return it != ids.end() && *it == id ? static_cast<int>(it - ids.begin()) : -1;
  };
  std::vector<Vec3d>& points = s.pair_points;
  points.resize(ids.size());
  s.embedding.boundary_next.assign(ids.size(), -1);
  for (const OutlineEdge& e : edges) {
    const int from = index(e.from), to = index(e.to);
    if (to < 0) return false;  // the boundary does not close
    points[from] = e.at;
    s.embedding.boundary_next[from] = to;
  }
  return loops_certainly_simple(points, d / l1(d), s.embedding);
}

//! Small point sets are compared pairwise below this size (CGAL's cutoff).
constexpr std::ptrdiff_t kCutoff = 64;
//! Up to this many pairs of faces, count_pairs compares every box of one
//! side with every box of the other (CGAL's all-pairs scan) instead of
//! sorting both for the segment tree: a shingle's sheets (a few hundred
//! faces each) and a raised part against a neighbour's faces near it are
//! this small, and the scan took 15 % off the first detection's broad and
//! narrow phases on the shingle fish.
constexpr std::size_t kAllFacePairsUpTo = std::size_t{1} << 16;

//! The common part of two overlapping boxes.
CGAL::Bbox_3 common_box(const CGAL::Bbox_3& a, const CGAL::Bbox_3& b) {
  return CGAL::Bbox_3(std::max(a.xmin(), b.xmin()), std::max(a.ymin(), b.ymin()), std::max(a.zmin(), b.zmin()),
                      std::min(a.xmax(), b.xmax()), std::min(a.ymax(), b.ymax()), std::min(a.zmax(), b.zmax()));
}

//! The box of `faces`.
CGAL::Bbox_3 box_of(const std::vector<Face>& faces) {
  CGAL::Bbox_3 box;
  for (const Face& f : faces) box += bbox(f.p);
  return box;
}

//! Which faces of a scale faces_in takes: all, or those outside or inside
//! the part its outline certified (Outline::whole: all of it, else its skin).
enum class Part { all, outside, inside };

//! Replaces `out` by the faces of region r's scale whose boxes overlap
//! `box`, of `part` (by `outline`), without the degenerate ones when
//! `skip_degenerate` (a certified scale has none). Most faces are rejected
//! from their points alone, before a Face is made.
void faces_in(const ScalePatch& patch, int r, const CGAL::Bbox_3& box, bool skip_degenerate, std::vector<Face>& out,
              Part part = Part::all, const Outline* outline = nullptr) {
  out.clear();
  if (part != Part::all && outline->whole) {
    if (part == Part::outside) return;
    part = Part::all;
  }
  for (const Tri& t : patch.triangles) {
    if (part != Part::all && on_skin(patch, t) != (part == Part::inside)) continue;
    if (!overlaps(box, patch.points[t[0]], patch.points[t[1]], patch.points[t[2]])) continue;
    Face f = scale_face(patch, r, t);
    if (skip_degenerate && collinear(f.p)) continue;
    out.push_back(std::move(f));
  }
}

//! Boxes of `faces` (info: the index) and pointers to them, in `boxes` and `ptr`.
void face_boxes(const std::vector<Face>& faces, std::vector<Box>& boxes, std::vector<const Box*>& ptr) {
  boxes.clear();
  for (std::size_t i = 0; i < faces.size(); ++i) boxes.emplace_back(bbox(faces[i].p), static_cast<int>(i));
  pointers(boxes, ptr);
}

//! An orthonormal frame (x, y, z) with z along a given direction.
struct BoxFrame {
  Vec3d x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};
  //! The frame along d; x, y, z when d is 0.
  static BoxFrame along(const Vec3d& d) {
    BoxFrame f;
    const double n = d.norm();
    if (!(n > 0)) return f;
    f.z = d / n;
    const Vec3d e = (std::abs(f.z[0]) < 0.6 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0)) % f.z;
    f.x = e / e.norm();
    f.y = f.z % f.x;
    return f;
  }
};

//! The box of corners a, b, c in `frame`'s coordinates. Two faces that
//! meet have overlapping boxes in any orthonormal frame; the boxes are
//! widened by far more than the rounding of the coordinates.
FrameBox frame_box(const Vec3d& a, const Vec3d& b, const Vec3d& c, const BoxFrame& frame) {
  FrameBox box;
  double extent = 0;
  for (const Vec3d* p : {&a, &b, &c}) {
    const std::array<double, 3> x = {*p | frame.x, *p | frame.y, *p | frame.z};
    for (int k = 0; k < 3; ++k) box.lo[k] = std::min(box.lo[k], x[k]), box.hi[k] = std::max(box.hi[k], x[k]);
    extent = std::max(extent, l1(*p));
  }
  const double pad = 1e-12 * extent;
  for (int k = 0; k < 3; ++k) box.lo[k] -= pad, box.hi[k] += pad;
  return box;
}

//! face_boxes in `frame` (frame_box of each face).
void frame_boxes(const std::vector<Face>& faces, const BoxFrame& frame, std::vector<Box>& boxes,
                 std::vector<const Box*>& ptr) {
  boxes.clear();
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const FrameBox b = frame_box(faces[i].p[0], faces[i].p[1], faces[i].p[2], frame);
    boxes.emplace_back(CGAL::Bbox_3(b.lo[0], b.lo[1], b.lo[2], b.hi[0], b.hi[1], b.hi[2]), static_cast<int>(i));
  }
  pointers(boxes, ptr);
}

//! The intersecting pairs of a face of `a` and a face of `b`: CGAL's broad
//! phase on their boxes (in `frame`, when given), the exact narrow phase on
//! each box pair.
std::int64_t count_pairs(std::vector<Face>& a, std::vector<Face>& b, Scratch& scratch, std::int64_t& tests,
                         const BoxFrame* frame = nullptr) {
  if (a.empty() || b.empty()) return 0;
  if (frame) {
    frame_boxes(a, *frame, scratch.own_boxes, scratch.own_ptr);
    frame_boxes(b, *frame, scratch.other_boxes, scratch.other_ptr);
  } else {
    face_boxes(a, scratch.own_boxes, scratch.own_ptr);
    face_boxes(b, scratch.other_boxes, scratch.other_ptr);
  }
  std::int64_t found = 0;
  const auto test = [&](const Box* x, const Box* y) {
    if (tested_intersect(a[x->info()], b[y->info()], tests)) ++found;
  };
  if (a.size() * b.size() <= kAllFacePairsUpTo)
    CGAL::box_intersection_all_pairs_d(scratch.own_ptr.begin(), scratch.own_ptr.end(), scratch.other_ptr.begin(),
                                       scratch.other_ptr.end(), test);
  else
    CGAL::box_intersection_d(scratch.own_ptr.begin(), scratch.own_ptr.end(), scratch.other_ptr.begin(),
                             scratch.other_ptr.end(), test, kCutoff);
  return found;
}

//! The checks of one scale (see detect_intersections). Appends its records.
class ScaleCheck {
public:
  ScaleCheck(const SurfaceFaces& surface, const std::vector<const ScalePatch*>& patches, const std::vector<char>& check,
             const std::vector<CGAL::Bbox_3>& scale_box, const Csr& scale_neighbours, const Csr& near_kept,
             const std::vector<Outline>& outlines, const std::vector<Embedding>& certified)
      : surface_(surface), patches_(patches), check_(check), scale_box_(scale_box),
        scale_neighbours_(scale_neighbours), near_kept_(near_kept), outlines_(outlines), certified_(certified) {}

  //! Returns what the certificate proved of the scale (what it was spared).
  //! `pairs_certified` counts its neighbours spared by pair_certainly_embedded.
  Embedding run(int s, std::vector<IntersectionRecord>& records, std::int64_t& tests,
                PairsCertified& pairs_certified) const {
    // Buffers reused by the scales that run on this thread (no allocation,
    // no fresh pages per scale); their contents do not outlive the call.
    static thread_local Scratch scratch;
    const Embedding embedding = certified_[s];
    if (embedding == Embedding::none) self_test(s, records, tests, scratch);
    if (embedding == Embedding::sheets) sheets_test(s, records, tests, scratch);
    // A certified scale has no degenerate face.
    const bool clean = embedding != Embedding::none;
    neighbour_tests(s, embedding, records, tests, pairs_certified, scratch);
    surface_test(s, clean, records, tests, scratch);
    return embedding;
  }

private:
  //! Every pair of the scale's faces, and its degenerate faces (each counts
  //! once, like PMP).
  void self_test(int s, std::vector<IntersectionRecord>& records, std::int64_t& tests, Scratch& scratch) const {
    const ScalePatch& patch = *patches_[s];
    std::vector<Face>& own = scratch.own;
    own.clear();
    std::int64_t self = 0;
    for (const Tri& t : patch.triangles) {
      Face f = scale_face(patch, s, t);
      if (collinear(f.p))
        ++self;
      else
        own.push_back(std::move(f));
    }
    face_boxes(own, scratch.own_boxes, scratch.own_ptr);
    CGAL::box_self_intersection_d(
        scratch.own_ptr.begin(), scratch.own_ptr.end(),
        [&](const Box* a, const Box* b) {
          if (tested_intersect(own[a->info()], own[b->info()], tests)) ++self;
        },
        kCutoff);
    if (self > 0) records.push_back({s, s, self});
  }

  //! A scale whose sheets are each certified: the pairs of faces of two
  //! different sheets, sheet k against every later one. The boxes are taken
  //! in a frame along the scale's normal (the skin against the rest) or the
  //! raised sheet's (the rest), where a thin plate's top and underside,
  //! which are apart along it, overlap far less than in x, y, z.
  //! Only the faces of either side whose frame boxes overlap the other
  //! side's box go to the broad phase: an imbricate scale's overhang rises
  //! off its skin, so most of its raised faces lie above every skin face.
  void sheets_test(int s, std::vector<IntersectionRecord>& records, std::int64_t& tests, Scratch& scratch) const {
    const ScalePatch& patch = *patches_[s];
    const BoxFrame frame = BoxFrame::along(scale_sheets(patch, scratch.embedding));
    const std::vector<int>& sheet = scratch.embedding.sheet;
    const std::size_t nf = patch.triangles.size();
    std::vector<FrameBox>& boxes = scratch.frame_boxes;
    boxes.resize(nf);
    std::array<FrameBox, kSheets> sheet_box;
    for (std::size_t f = 0; f < nf; ++f) {
      const Tri& t = patch.triangles[f];
      boxes[f] = frame_box(patch.points[t[0]], patch.points[t[1]], patch.points[t[2]], frame);
      sheet_box[sheet[f]].add(boxes[f]);
    }
    std::int64_t self = 0;
    for (int k = 0; k + 1 < kSheets; ++k) {
      FrameBox later;
      for (int l = k + 1; l < kSheets; ++l) later.add(sheet_box[l]);
      scratch.own.clear();
      scratch.other.clear();
      for (std::size_t f = 0; f < nf; ++f) {
        if (sheet[f] < k) continue;
        const bool own = sheet[f] == k;
        if (boxes[f].overlaps(own ? later : sheet_box[k]))
          (own ? scratch.own : scratch.other).push_back(scale_face(patch, s, patch.triangles[f]));
      }
      // Between the raised sheets (a plate's top and its underside) the boxes
      // are taken along the top's own normal: a lifted plate leans off N, and
      // along it the two lie a thickness apart.
      BoxFrame pair_frame = frame;
      if (k > 0) {
        Vec3d d(0, 0, 0);
        for (const Face& f : scratch.own) d += (f.p[1] - f.p[0]) % (f.p[2] - f.p[0]);
        pair_frame = BoxFrame::along(d);
      }
      self += count_pairs(scratch.own, scratch.other, scratch, tests, &pair_frame);
    }
    if (self > 0) records.push_back({s, s, self});
  }

  //! The overlapping scales, each pair once. A face pair of s and t can only
  //! meet within the common part of the two scale boxes: only the faces of
  //! either that overlap it go to the broad phase (half the boxes of testing
  //! all of s against the faces of its neighbours within its box). Where
  //! the certified parts of both are embedded together, only the pairs with
  //! a face outside them are tested: s's rest against all of t, s's part
  //! against t's rest.
  void neighbour_tests(int s, Embedding embedding, std::vector<IntersectionRecord>& records, std::int64_t& tests,
                       PairsCertified& pairs_certified, Scratch& scratch) const {
    const bool embedded = embedding != Embedding::none;
    const ScalePatch& patch = *patches_[s];
    const Outline& own = outlines_[s];
    scale_neighbours_.for_each(s, [&](int t) {
      if (t == s || (check_[t] && t < s)) return;
      const Outline& other = outlines_[t];
      const bool parts = own.ok && other.ok && pair_certainly_embedded(own, other, scratch);
      if (parts && own.whole && other.whole) {
        ++pairs_certified.whole;
        return;
      }
      const CGAL::Bbox_3 common = common_box(scale_box_[s], scale_box_[t]);
      std::int64_t n = 0;
      if (!parts) {
        faces_in(patch, s, common, !embedded, scratch.own);
        if (scratch.own.empty()) return;
        faces_in(*patches_[t], t, common, true, scratch.other);
        n = count_pairs(scratch.own, scratch.other, scratch, tests);
      } else {
        // The faces outside the parts are few (a raised part): the other
        // side's faces are taken within their box only.
        ++pairs_certified.parts;
        faces_in(patch, s, common, false, scratch.own, Part::outside, &own);
        if (!scratch.own.empty()) {
          faces_in(*patches_[t], t, common_box(common, box_of(scratch.own)), true, scratch.other);
          n += count_pairs(scratch.own, scratch.other, scratch, tests);
        }
        faces_in(*patches_[t], t, common, true, scratch.other, Part::outside, &other);
        if (!scratch.other.empty()) {
          faces_in(patch, s, common_box(common, box_of(scratch.other)), false, scratch.own, Part::inside, &own);
          n += count_pairs(scratch.own, scratch.other, scratch, tests);
        }
      }
      if (n > 0) records.push_back({s, t, n});
    });
  }

  //! The kept surface faces near the scale.
  void surface_test(int s, bool embedded, std::vector<IntersectionRecord>& records, std::int64_t& tests,
                    Scratch& scratch) const {
    std::vector<Face>& other = scratch.other;
    other.clear();
    CGAL::Bbox_3 near;
    near_kept_.for_each(s, [&](int face) {
      Face f = surface_.face(face);
      if (collinear(f.p)) return;
      near += bbox(f.p);
      other.push_back(std::move(f));
    });
    if (other.empty()) return;
    faces_in(*patches_[s], s, near, !embedded, scratch.own);
    const std::int64_t n = count_pairs(scratch.own, other, scratch, tests);
    if (n > 0) records.push_back({s, kKeptSurface, n});
  }

private:
  const SurfaceFaces& surface_;
  const std::vector<const ScalePatch*>& patches_;
  const std::vector<char>& check_;
  const std::vector<CGAL::Bbox_3>& scale_box_;
  const Csr& scale_neighbours_;
  const Csr& near_kept_;
  const std::vector<Outline>& outlines_;  //!< per region; ok only for certified scales (see make_outline)
  const std::vector<Embedding>& certified_;  //!< per region: the certificate's answer (every checked scale)
};

}  // namespace

std::int64_t IntersectionResult::face_pairs() const {
  std::int64_t n = 0;
  for (const auto& r : records) n += r.face_pairs;
  return n;
}

bool faces_intersect(const std::array<Vec3d, 3>& a, const std::array<std::int64_t, 3>& a_ids,
                     const std::array<Vec3d, 3>& b, const std::array<std::int64_t, 3>& b_ids, bool filter) {
  Face fa, fb;
  fa.p = a;
  fa.id = a_ids;
  fb.p = b;
  fb.id = b_ids;
  if (collinear(a) || collinear(b)) return false;  // PMP gives degenerate faces no box
  fa.prepare();
  fb.prepare();
  return intersect(fa, fb, filter);
}

bool face_degenerate(const std::array<Vec3d, 3>& p) { return collinear(p); }

bool scale_certainly_embedded(const ScalePatch& patch) {
  static thread_local EmbeddingScratch scratch;  // no allocation per scale on the region path
  scratch.faces.resize(patch.triangles.size());
  std::iota(scratch.faces.begin(), scratch.faces.end(), 0);
  return faces_certainly_embedded(patch.points, patch.triangles, scratch.faces, Vec3d(0, 0, 0), scratch);
}

Embedding scale_embedding(const ScalePatch& patch) {
  static thread_local EmbeddingScratch scratch;
  return certify(patch, scratch);
}

namespace {

Box box_of(const std::array<double, 6>& c, int info) {
  return Box(CGAL::Bbox_3(c[0], c[1], c[2], c[3], c[4], c[5]), info);
}

std::array<double, 6> array_of(const CGAL::Bbox_3& b) {
  return {b.xmin(), b.ymin(), b.zmin(), b.xmax(), b.ymax(), b.zmax()};
}

//! Below this many checked scales, their boxes are compared with every other
//! box (CGAL's all-pairs scan) instead of sorting the others for the
//! segment tree: the rounds of the resolution check a handful of scales
//! against thousands of boxes, which the scan does in a fraction of a sort.
constexpr std::size_t kAllPairsBelow = 32;

//! The segment tree's cutoff for the scale boxes against the scale and kept
//! face boxes: thousands of large boxes over tens of thousands, where the
//! default (10) recursed so deep that this serial step took 4x as long.
constexpr std::ptrdiff_t kScaleBoxCutoff = 1000;

//! The (checked, other) box pairs that overlap, as (info, info) pairs, by
//! whichever of CGAL's two broad phases suits the sizes; both report every
//! overlapping pair once.
std::vector<std::pair<int, int>> overlapping(const std::vector<Box>& checked, const std::vector<Box>& others) {
  std::vector<std::pair<int, int>> pairs;
  std::vector<const Box*> a = pointers(checked), b = pointers(others);
  const auto report = [&](const Box* s, const Box* t) { pairs.emplace_back(s->info(), t->info()); };
  if (a.size() < kAllPairsBelow)
    CGAL::box_intersection_all_pairs_d(a.begin(), a.end(), b.begin(), b.end(), report);
  else
    CGAL::box_intersection_d(a.begin(), a.end(), b.begin(), b.end(), report, kScaleBoxCutoff);
  return pairs;
}

//! The scale boxes (over the points the triangles use): those of the
//! unchecked scales from `cache` when it holds them, which it then holds for all.
std::vector<CGAL::Bbox_3> scale_boxes(const std::vector<const ScalePatch*>& patches, const std::vector<char>& check,
                                      DetectionCache* cache) {
  const int n = static_cast<int>(patches.size());
  const bool cached = cache && static_cast<int>(cache->scales.size()) == n;
  std::vector<CGAL::Bbox_3> scale_box(n);
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 16), [&](const tbb::blocked_range<int>& range) {
    for (int r = range.begin(); r != range.end(); ++r) {
      if (!patches[r]) continue;
      if (cached && !check[r]) {
        scale_box[r] = box_of(cache->scales[r], r).bbox();
        continue;
      }
      CGAL::Bbox_3 b;
      for (const Tri& t : patches[r]->triangles)
        for (int k = 0; k < 3; ++k) b += point(patches[r]->points[t[k]]).bbox();
      scale_box[r] = b;
    }
  });
  if (cache) {
    cache->scales.resize(n);
    for (int r = 0; r < n; ++r) cache->scales[r] = array_of(scale_box[r]);
  }
  return scale_box;
}

//! The boxes of the kept surface faces (outside the growth region or in a
//! region without a scale), info the face. Made again only when the set of
//! regions without a scale differs from the cached one's (a fallback pass).
std::vector<Box> kept_boxes(const SurfaceFaces& surface, const std::vector<const ScalePatch*>& patches,
                            DetectionCache* cache) {
  DetectionCache local;
  DetectionCache& c = cache ? *cache : local;
  std::vector<char> bare(patches.size());
  for (std::size_t r = 0; r < patches.size(); ++r) bare[r] = patches[r] == nullptr;
  if (!c.kept_made || c.kept_regions != bare) {
    c.kept_made = true;
    c.kept_regions = bare;
    c.kept_faces.clear();
    for (int f = 0; f < surface.size(); ++f) {
      const int r = surface.face_region[f];
      if (r < 0 || bare[r]) c.kept_faces.push_back(f);
    }
    c.kept_boxes.resize(c.kept_faces.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, c.kept_faces.size(), 4096),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        for (std::size_t i = range.begin(); i != range.end(); ++i)
                          c.kept_boxes[i] = array_of(bbox(surface.face(c.kept_faces[i]).p));
                      });
  }
  std::vector<Box> out;
  out.reserve(c.kept_faces.size());
  for (std::size_t i = 0; i < c.kept_faces.size(); ++i) out.push_back(box_of(c.kept_boxes[i], c.kept_faces[i]));
  return out;
}

//! detect_intersections over `n` regions whose kept surface is `surface`.
IntersectionResult detect(const SurfaceFaces& surface, int n, const std::vector<const ScalePatch*>& patches,
                          const std::vector<char>& check_in, DetectionCache* cache, bool pair_certificates = true) {
  if (static_cast<int>(patches.size()) != n)
    throw InternalError("detect_intersections: " + std::to_string(patches.size()) + " patches for " +
                        std::to_string(n) + " regions");
  if (!check_in.empty() && static_cast<int>(check_in.size()) != n)
    throw InternalError("detect_intersections: the check mask does not match the regions");
  std::vector<char> check(n, 0);
  for (int r = 0; r < n; ++r) check[r] = patches[r] && (check_in.empty() || check_in[r]);

  const std::vector<CGAL::Bbox_3> scale_box = scale_boxes(patches, check, cache);
  std::vector<Box> boxes, checked_boxes;
  for (int r = 0; r < n; ++r) {
    if (!patches[r] || patches[r]->triangles.empty()) continue;
    boxes.emplace_back(scale_box[r], r);
    if (check[r]) checked_boxes.emplace_back(scale_box[r], r);
  }

  // Which scales overlap each checked one (a pair of checked scales appears
  // both ways: once from each), and the kept surface faces near each.
  std::vector<std::pair<int, int>> pairs = overlapping(checked_boxes, boxes);
  pairs.erase(std::remove_if(pairs.begin(), pairs.end(), [](const auto& p) { return p.first == p.second; }),
              pairs.end());
  const Csr scale_neighbours = Csr::from_pairs(std::move(pairs), n);
  const Csr near_kept = Csr::from_pairs(overlapping(checked_boxes, kept_boxes(surface, patches, cache)), n);

  // The checked scales in parallel, one slot each, concatenated in order.
  std::vector<int> order;
  for (int r = 0; r < n; ++r)
    if (check[r]) order.push_back(r);
  std::vector<std::vector<IntersectionRecord>> slots(order.size());
  std::vector<std::int64_t> tests(order.size(), 0);
  std::vector<Embedding> embedded(order.size(), Embedding::none);
  std::vector<PairsCertified> pairs_embedded(order.size());
  // What the certificate says of the checked scales and, for the pair
  // certificate, of their neighbours (the stored answer, else its own), and
  // the outlines of those embedded as a whole.
  std::vector<char> certify_of(n, 0);
  for (int r = 0; r < n; ++r) {
    if (!check[r]) continue;
    certify_of[r] = 1;
    if (pair_certificates) scale_neighbours.for_each(r, [&](int t) { certify_of[t] = 1; });
  }
  std::vector<Outline> outlines(n);
  std::vector<Embedding> certified(n, Embedding::unknown);
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 16), [&](const tbb::blocked_range<int>& range) {
    static thread_local EmbeddingScratch scratch;
    for (int r = range.begin(); r != range.end(); ++r) {
      if (!certify_of[r] || !patches[r]) continue;
      const ScalePatch& patch = *patches[r];
      certified[r] = patch.certified_embedded != Embedding::unknown ? patch.certified_embedded : certify(patch, scratch);
      if (pair_certificates) outlines[r] = make_outline(patch, r, certified[r], scratch);
    }
  });
  const ScaleCheck scale_check(surface, patches, check, scale_box, scale_neighbours, near_kept, outlines, certified);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, order.size(), 1), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i)
      embedded[i] = scale_check.run(order[i], slots[i], tests[i], pairs_embedded[i]);
  });

  IntersectionResult result;
  result.scales_checked = static_cast<int>(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    std::sort(slots[i].begin(), slots[i].end(),
              [](const IntersectionRecord& a, const IntersectionRecord& b) { return a.other < b.other; });
    result.records.insert(result.records.end(), slots[i].begin(), slots[i].end());
    result.face_tests += tests[i];
    result.scales_embedded += embedded[i] == Embedding::whole;
    result.scales_embedded_by_sheets += embedded[i] == Embedding::sheets;
    result.pairs_embedded += pairs_embedded[i].whole;
    result.pairs_embedded_by_parts += pairs_embedded[i].parts;
  }
  return result;
}

}  // namespace

IntersectionResult detect_intersections(const Regions& regions, const std::vector<const ScalePatch*>& patches,
                                        const std::vector<char>& check, DetectionCache* cache,
                                        bool pair_certificates) {
  return detect(SurfaceFaces{regions.surface, regions.face_region}, static_cast<int>(regions.size()), patches, check,
                cache, pair_certificates);
}

IntersectionResult detect_subdivided_intersections(const TriMesh& mesh, const std::vector<int>& scale_id,
                                                   int regions) {
  const int nf = static_cast<int>(mesh.n_faces()), nv = static_cast<int>(mesh.n_vertices());
  // Per vertex: the one scale (>= 0) or kept surface (-1) all its faces
  // belong to, or kShared when they belong to several: the weld.
  constexpr int kUnseen = -3, kShared = -2;
  std::vector<int> owner(nv, kUnseen);
  // The faces of each scale, by a counting sort (in face order).
  std::vector<int> start(static_cast<std::size_t>(regions) + 1, 0);
  std::vector<std::array<int, 3>> corners(nf);
  for (int f = 0; f < nf; ++f) {
    int k = 0;
    for (auto v : mesh.fv_range(FaceHandle(f))) corners[f][k++] = v.idx();
    const int s = scale_id[f] < 0 ? -1 : scale_id[f];
    for (const int v : corners[f]) {
      owner[v] = owner[v] == kUnseen || owner[v] == s ? s : kShared;
    }
    if (s >= 0) ++start[s + 1];
  }
  for (int r = 0; r < regions; ++r) start[r + 1] += start[r];
  std::vector<int> faces_of(start[regions]);
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int f = 0; f < nf; ++f)
      if (scale_id[f] >= 0) faces_of[fill[scale_id[f]]++] = f;
  }
  // Each scale's patch: its vertices in increasing id, local triangles, the
  // weld's ids where shared.
  std::vector<ScalePatch> patches(regions);
  tbb::parallel_for(tbb::blocked_range<int>(0, regions, 16), [&](const tbb::blocked_range<int>& range) {
    std::vector<int> ids;
    for (int r = range.begin(); r != range.end(); ++r) {
      if (start[r] == start[r + 1]) continue;
      ids.clear();
      for (int i = start[r]; i < start[r + 1]; ++i)
        for (const int v : corners[faces_of[i]]) ids.push_back(v);
      std::sort(ids.begin(), ids.end());
      ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
      ScalePatch& patch = patches[r];
      patch.region_id = r;
      patch.points.reserve(ids.size());
      patch.global_id.reserve(ids.size());
      for (const int v : ids) {
        patch.points.push_back(mesh.point(VertexHandle(v)));
        patch.global_id.push_back(owner[v] == kShared ? v : -1);
      }
      patch.triangles.reserve(start[r + 1] - start[r]);
      for (int i = start[r]; i < start[r + 1]; ++i) {
        Tri t;
        for (int k = 0; k < 3; ++k) {
          t[k] = static_cast<int>(std::lower_bound(ids.begin(), ids.end(), corners[faces_of[i]][k]) - ids.begin());
        }
        patch.triangles.push_back(t);
      }
    }
  });
  std::vector<const ScalePatch*> pointers(regions, nullptr);
  for (int r = 0; r < regions; ++r)
    if (!patches[r].triangles.empty()) pointers[r] = &patches[r];
  std::vector<int> face_region(nf);
  for (int f = 0; f < nf; ++f) face_region[f] = scale_id[f] < 0 ? -1 : scale_id[f];
  return detect(SurfaceFaces{mesh, face_region, &corners}, regions, pointers, {}, nullptr);
}

}  // namespace scales
