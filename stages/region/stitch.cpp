//! The stitch of Landreneau & Schaefer, "Scales and Scale-like Structures",
//! section 4.1 and Fig. 9 (bottom right): move the cut proxy's boundary
//! inward, connect each region boundary vertex to its own copy on the moved
//! boundary and the remaining cut-boundary vertices to the closest region
//! boundary vertex.
//!
//! Why ring 2 is an inset and not a scaled copy: see stitch.h. The inset is a
//! mitred offset polygon whose offset distance varies linearly along each
//! region edge; with the caps below every strip triangle is positive by
//! construction, and exact orientation tests confirm it (and that no cut
//! triangle at the boundary inverts) before anything is returned. The
//! construction is O(cut triangles + cut boundary) per region.

#include "stages/region/stitch.h"

#include "stages/region/region_error.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace scales {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

//! Exact: (a, b, c) turns left in xy. A floating-point filter (Shewchuk's
//! error bound for the 2x2 determinant) decides the clear cases inline; only
//! near-degenerate ones go to CGAL's exact predicate.
inline bool ccw(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const double l = (b[0] - a[0]) * (c[1] - a[1]), r = (b[1] - a[1]) * (c[0] - a[0]);
  const double det = l - r;
  constexpr double kBound = 3.3306690738754716e-16;  // (3 + 16 eps) eps, eps = 2^-53
  const double err = kBound * (std::abs(l) + std::abs(r));
  if (det > err) return true;
  if (det < -err) return false;
  return CGAL::orientation(K::Point_2(a[0], a[1]), K::Point_2(b[0], b[1]), K::Point_2(c[0], c[1])) ==
         CGAL::LEFT_TURN;
}

double dist2_xy(const Vec3d& a, const Vec3d& b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1];
  return dx * dx + dy * dy;
}

double cross2(const Vec2d& a, const Vec2d& b) { return a[0] * b[1] - a[1] * b[0]; }
Vec2d perp(const Vec2d& v) { return Vec2d(-v[1], v[0]); }  // left normal
Vec2d xy(const Vec3d& p) { return Vec2d(p[0], p[1]); }

constexpr double kInf = std::numeric_limits<double>::infinity();
//! Halvings of the inset tried when the exact checks reject it (never needed
//! on the regions of the shipped configs; a safety net for rounding).
constexpr int kHalvings = 12;

//! Region boundary vertex k of ring 1: its outgoing edge and interior angle.
struct Corner {
  Vec2d b;              //!< position (fit.apply(uv))
  Vec2d dir;            //!< unit direction of the edge b_k -> b_{k+1}
  double length = 0;    //!< |b_{k+1} - b_k|
  double sin_half = 0;  //!< sin(theta / 2), theta the interior angle at b_k
  double cot_half = 0;  //!< cot(theta / 2): > 0 convex, < 0 reflex
  double offset = 0;    //!< the inset distance delta_k at b_k
};

//! Buffers reused from one stitch to the next on the same thread.
struct Workspace {
  std::vector<int> match, stop, pos, faces;
  std::vector<double> feature;  // per cut-boundary entry: local feature size
  std::vector<double> edge_cap;
  std::vector<Corner> corners;
  std::vector<Vec2d> ring2;     // per cut-boundary entry: moved position
  std::vector<Vec2d> ring_uv;
  std::vector<char> seen;
};

}  // namespace

ScaleMesh stitch(const ScaleMesh& cut, const FlatRegion& region, const Similarity2& fit,
                 const StitchParams& params) {
  const int rid = region.region_id;
  auto fail = [rid](const std::string& reason) { throw RegionError(rid, "stitch", reason); };
  const int n = static_cast<int>(region.boundary.size());
  const int m = static_cast<int>(cut.boundary.size());
  if (!(params.shrink > 0 && params.shrink < 1)) {
    fail("the shrink factor " + std::to_string(params.shrink) + " is not in (0, 1)");
  }
  if (!(params.feature_fraction > 0 && params.feature_fraction < 0.5)) {
    fail("the feature fraction " + std::to_string(params.feature_fraction) + " is not in (0, 0.5)");
  }
  if (n < 3 || static_cast<int>(cut.boundary_region_index.size()) != m) {
    fail("the cut boundary does not match the region's boundary");
  }
  static thread_local Workspace ws;

  // Where each region boundary vertex sits on the cut boundary; they must come in loop order.
  std::vector<int>& match = ws.match;
  match.assign(n, -1);
  for (int j = 0; j < m; ++j) {
    const int i = cut.boundary_region_index[j];
    if (i < -1 || i >= n || (i >= 0 && match[i] >= 0)) {
      fail("cut boundary entry " + std::to_string(j) + " names region boundary vertex " + std::to_string(i) +
           " twice or out of range");
    }
    if (i >= 0) match[i] = j;
  }
  for (int i = 0; i < n; ++i) {
    if (match[i] < 0) fail("region boundary vertex " + std::to_string(i) + " is not on the cut boundary");
  }
  // In loop order: the steps from each to the next add up to one turn, not several.
  long turn = 0;
  for (int i = 0; i < n; ++i) turn += (match[(i + 1) % n] - match[i] + m) % m;
  if (turn != m) fail("the cut boundary visits the region boundary vertices out of order");
  // Region edge i runs over cut-boundary entries first(i) .. last(i) (unwrapped: last(i) < 2m).
  std::vector<int>& stop = ws.stop;
  stop.resize(n);
  for (int i = 0; i < n; ++i) {
    const int next = match[i + 1 < n ? i + 1 : 0];
    stop[i] = next > match[i] ? next : next + m;
  }
  auto first = [&](int i) { return match[i]; };
  auto last = [&](int i) { return stop[i]; };

  // Ring 1 and its corners.
  std::vector<Corner>& corner = ws.corners;
  corner.assign(n, Corner{});
  for (int i = 0; i < n; ++i) corner[i].b = fit.apply(region.uv[region.boundary[i]]);
  for (int i = 0; i < n; ++i) {
    const Vec2d e = corner[(i + 1) % n].b - corner[i].b;
    corner[i].length = e.norm();
    if (!(corner[i].length > 0)) {
      fail("region boundary vertices " + std::to_string(i) + " and " + std::to_string((i + 1) % n) + " coincide");
    }
    corner[i].dir = e / corner[i].length;
  }
  for (int i = 0; i < n; ++i) {
    // Half-angle identities (no trigonometry): theta = pi - turn angle, so
    // sin(theta/2) = sqrt((1 + u.v)/2), cos(theta/2) = sign(u x v) sqrt((1 - u.v)/2).
    const Vec2d& u = corner[(i + n - 1) % n].dir;
    const Vec2d& v = corner[i].dir;
    const double dot = std::clamp(u | v, -1.0, 1.0);
    const double sin_half = std::sqrt(0.5 * (1 + dot));
    const double cos_half = std::copysign(std::sqrt(0.5 * (1 - dot)), cross2(u, v));
    if (!(sin_half > 0)) fail("the region boundary folds back on itself at boundary vertex " + std::to_string(i));
    corner[i].sin_half = sin_half;
    corner[i].cot_half = cos_half / sin_half;
  }

  ScaleMesh out;
  const std::size_t ring_faces = static_cast<std::size_t>(n) + m;
  out.points.reserve(n + cut.points.size());
  for (int i = 0; i < n; ++i) out.points.emplace_back(corner[i].b[0], corner[i].b[1], 0.0);
  out.points.insert(out.points.end(), cut.points.begin(), cut.points.end());
  out.triangles.reserve(cut.triangles.size() + ring_faces);
  out.source_face.reserve(cut.triangles.size() + ring_faces);
  out.source_face.assign(cut.source_face.begin(), cut.source_face.end());
  out.source_face.resize(cut.triangles.size(), -1);
  const bool uv = !cut.face_uv.empty();
  if (uv) {
    out.face_uv.reserve(cut.triangles.size() + ring_faces);
    out.face_uv.assign(cut.face_uv.begin(), cut.face_uv.end());
  }

  // One pass over the cut triangles: copy them; give each cut-boundary vertex
  // the UV of its corner in the first face that has it; and find its local
  // feature size, its smallest height over the positive cut triangles around
  // it. Moving it by less keeps it inside its star, and the nearest part of
  // the boundary that is not its own lies beyond that star, so this also
  // bounds its distance to the non-adjacent boundary edges.
  std::vector<int>& pos = ws.pos;
  pos.assign(cut.points.size(), -1);
  for (int j = 0; j < m; ++j) pos[cut.boundary[j]] = j;
  std::vector<double>& feature = ws.feature;  // squared until the end of the pass
  feature.assign(m, kInf);
  std::vector<Vec2d>& ring_uv = ws.ring_uv;
  ring_uv.assign(uv ? m : 0, Vec2d(0, 0));
  ws.seen.assign(uv ? m : 0, 0);
  std::vector<int>& faces = ws.faces;  // positive cut triangles with a boundary vertex: checked after the move
  faces.clear();
  for (std::size_t fc = 0; fc < cut.triangles.size(); ++fc) {
    const Tri& t = cut.triangles[fc];
    out.triangles.push_back({t[0] + n, t[1] + n, t[2] + n});
    const int p[3] = {pos[t[0]], pos[t[1]], pos[t[2]]};
    if ((p[0] & p[1] & p[2]) < 0) continue;  // all three -1: no boundary vertex
    if (uv) {
      for (int k = 0; k < 3; ++k) {
        if (p[k] >= 0 && !ws.seen[p[k]]) {
          ws.seen[p[k]] = 1;
          ring_uv[p[k]] = cut.face_uv[fc][k];
        }
      }
    }
    const Vec2d a = xy(cut.points[t[0]]), b = xy(cut.points[t[1]]), c = xy(cut.points[t[2]]);
    const double area2 = cross2(b - a, c - a);
    if (!(area2 > 0) || !ccw(cut.points[t[0]], cut.points[t[1]], cut.points[t[2]])) {
      continue;  // not part of the flat skirt (e.g. a handle): left alone
    }
    faces.push_back(static_cast<int>(fc));
    const double a4 = area2 * area2;
    if (p[0] >= 0) feature[p[0]] = std::min(feature[p[0]], a4 / (c - b).sqrnorm());
    if (p[1] >= 0) feature[p[1]] = std::min(feature[p[1]], a4 / (a - c).sqrnorm());
    if (p[2] >= 0) feature[p[2]] = std::min(feature[p[2]], a4 / (b - a).sqrnorm());
  }
  for (int j = 0; j < m; ++j) {
    if (!(feature[j] < kInf)) {
      fail("cut boundary vertex " + std::to_string(j) + " is on no counter-clockwise cut triangle");
    }
    feature[j] = std::sqrt(feature[j]);
  }

  // The inset distance delta_i at each region vertex (see stitch.h): the
  // paper's shrink as a width, capped so that nothing can fold.
  auto wrap = [m](int j) { return j < m ? j : j - m; };  // an unwrapped cut-boundary index, j < 2m
  const double f = params.feature_fraction;
  std::vector<double>& edge_cap = ws.edge_cap;  // per region edge: f * the feature size of its splits, and the cot cap
  edge_cap.assign(n, kInf);
  for (int i = 0; i < n; ++i) {
    double d = kInf;
    for (int j = first(i) + 1; j < last(i); ++j) d = std::min(d, feature[wrap(j)]);
    d *= f;
    // Both region vertices of edge i strictly below the inner chain (sum of cotangents, see stitch.h).
    const double s = corner[i].cot_half + corner[(i + 1) % n].cot_half;
    if (s > 0) d = std::min(d, 0.5 * corner[i].length / s);
    edge_cap[i] = d;
  }
  const Vec2d site = fit.apply(Vec2d(0, 0));
  double radius = 0;
  for (const Corner& k : corner) radius += (k.b - site).norm();
  radius /= n;
  for (int i = 0; i < n; ++i) {
    Corner& k = corner[i];
    // The mitre point lies delta / sin(theta/2) from b_i: keep it within f of the feature size;
    // the cut vertices between two region vertices move by at most the larger delta of the two.
    const double d = std::min({(1 - params.shrink) * radius, f * feature[first(i)] * k.sin_half,
                               edge_cap[(i + n - 1) % n], edge_cap[i]});
    if (!(d > 0) || !std::isfinite(d)) {
      fail("no room to move the cut boundary inward at region boundary vertex " + std::to_string(i) +
           " (a cut triangle there has no area)");
    }
    k.offset = d;
  }

  auto inner = [&](int j) { return n + cut.boundary[wrap(j)]; };
  auto add_face = [&](int a, int b, int d, int ja, int jb, int jd) {
    out.triangles.push_back({a, b, d});
    out.source_face.push_back(-1);
    if (uv) out.face_uv.push_back({ring_uv[wrap(ja)], ring_uv[wrap(jb)], ring_uv[wrap(jd)]});
  };

  // Ring 2 for an inset scaled by `scale`: the mitre point of each region
  // vertex, and the cut vertices between two of them on the segment joining
  // their mitre points, each at its own abscissa along the region edge.
  // False when a chain would run backwards (which the caps rule out; rounding aside).
  auto place_ring2 = [&](double scale) {
    for (int i = 0; i < n; ++i) {
      const Corner& k = corner[i];
      const Vec2d w = k.b + scale * k.offset * (k.cot_half * k.dir + perp(k.dir));
      Vec3d& p = out.points[inner(first(i))];
      p[0] = w[0];
      p[1] = w[1];
    }
    for (int i = 0; i < n; ++i) {
      const Corner& k = corner[i];
      const int j0 = first(i), j1 = last(i);
      if (j1 - j0 < 2) continue;
      const Vec2d w0 = xy(out.points[inner(j0)]), w1 = xy(out.points[inner(j1)]);
      const double t0 = (w0 - k.b) | k.dir, t1 = (w1 - k.b) | k.dir;
      if (!(t1 > t0)) return false;
      for (int j = j0 + 1; j < j1; ++j) {
        const double t = (xy(cut.points[cut.boundary[wrap(j)]]) - k.b) | k.dir;
        const Vec2d w = w0 + ((t - t0) / (t1 - t0)) * (w1 - w0);
        Vec3d& p = out.points[inner(j)];
        p[0] = w[0];
        p[1] = w[1];
      }
    }
    return true;
  };
  auto cut_faces_ok = [&] {
    for (const int fc : faces) {
      const Tri& t = out.triangles[fc];
      if (!ccw(out.points[t[0]], out.points[t[1]], out.points[t[2]])) return false;
    }
    return true;
  };
  // The strip between region vertices i, i+1 and their copies j0 .. j1 on
  // ring 2: inner vertices j0 .. split go to b_i, split .. j1 to b_{i+1}.
  // Returns the first region edge whose strip folds, -1 when none does.
  auto triangulate_strips = [&]() -> int {
    for (int i = 0; i < n; ++i) {
      const int i1 = (i + 1) % n;
      const int j0 = first(i), j1 = last(i);
      const Vec3d& bi = out.points[i];
      const Vec3d& bi1 = out.points[i1];
      auto strip_ok = [&](int split) {
        for (int j = j0; j < j1; ++j) {
          const Vec3d& b = j < split ? bi : bi1;
          if (!ccw(out.points[inner(j + 1)], out.points[inner(j)], b)) return false;
        }
        return ccw(bi, bi1, out.points[inner(split)]);
      };
      // Closest region vertex first (the paper's rule), then any split that does not fold.
      int split = j0;
      while (split + 1 < j1 &&
             dist2_xy(out.points[inner(split + 1)], bi) <= dist2_xy(out.points[inner(split + 1)], bi1)) {
        ++split;
      }
      if (!strip_ok(split)) {
        int found = -1;
        for (int k = j0; k <= j1 && found < 0; ++k) {
          if (strip_ok(k)) found = k;
        }
        if (found < 0) return i;
        split = found;
      }
      for (int j = j0; j < j1; ++j) {
        const int b = j < split ? i : i1;
        add_face(inner(j + 1), inner(j), b, j + 1, j, j < split ? j0 : j1);
      }
      add_face(i, i1, inner(split), j0, j1, split);
    }
    return -1;
  };

  int folded = -1;
  bool cut_ok = false;
  double scale = 1;
  for (int attempt = 0; attempt <= kHalvings; ++attempt, scale *= 0.5) {
    cut_ok = place_ring2(scale) && cut_faces_ok();
    if (!cut_ok) continue;
    folded = triangulate_strips();
    if (folded < 0) break;
    out.triangles.resize(cut.triangles.size());  // drop the partial ring and try a smaller inset
    out.source_face.resize(cut.triangles.size());
    if (uv) out.face_uv.resize(cut.triangles.size());
  }
  if (!cut_ok) fail("moving the cut boundary inward inverts a cut triangle (or reverses ring 2) however little it moves");
  if (folded >= 0) {
    fail("the ring between region boundary vertices " + std::to_string(folded) + " and " +
         std::to_string((folded + 1) % n) + " folds however little the cut boundary moves inward");
  }

  out.boundary.resize(n);
  out.boundary_region_index.resize(n);
  for (int i = 0; i < n; ++i) out.boundary[i] = out.boundary_region_index[i] = i;
  out.ring2.reserve(m);
  for (const int v : cut.boundary) out.ring2.push_back(v + n);
  return out;
}

}  // namespace scales
