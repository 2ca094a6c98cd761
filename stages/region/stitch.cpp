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

#include "engine/core/geometry2d.h"

#include "engine/core/region_error.h"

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

Vec2d perp(const Vec2d& v) { return Vec2d(-v[1], v[0]); }  // left normal
Vec2d xy(const Vec3d& p) { return Vec2d(p[0], p[1]); }

constexpr double kInf = std::numeric_limits<double>::infinity();
//! Halvings of the inset tried when the exact checks reject it (never needed
//! on the regions of the shipped configs; a safety net for rounding).
constexpr int kHalvings = 12;
//! Rounds of local narrowing tried for the wide strip before falling back
//! to the inset capped by the cut's triangles.
constexpr int kWideRounds = 10;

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
  // The band relaxation: vertex -> faces (CSR), BFS depth, band vertices in
  // BFS order, the faces whose orientation is checked, the capped offsets.
  std::vector<int> vf_start, vf, depth, band, moved_faces;
  std::vector<char> face_mark;
  std::vector<double> capped;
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
  if (!cut.point_over.empty()) {
    out.point_over.assign(n, 0);
    out.point_over.insert(out.point_over.end(), cut.point_over.begin(), cut.point_over.end());
  }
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

  // The offsets of the wide strip: the paper's width, limited only by the
  // region polygon itself (the cot cap that keeps both region vertices of an
  // edge outside the inner chain), not by the cut's triangles, whose
  // boundary slivers (crossings next to proxy vertices) are relaxed away below.
  std::vector<double>& capped = ws.capped;
  capped.resize(n);
  for (int i = 0; i < n; ++i) capped[i] = corner[i].offset;
  std::vector<double> wide(n);
  for (int i = 0; i < n; ++i) {
    double d = (1 - params.shrink) * radius;
    for (const int e : {(i + n - 1) % n, i}) {
      const double s = corner[e].cot_half + corner[(e + 1) % n].cot_half;
      if (s > 0) d = std::min(d, 0.5 * corner[e].length / s);
    }
    wide[i] = d;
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
  auto place_ring2 = [&](double scale, bool proportional) {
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
      if (!proportional && !(t1 > t0)) return false;
      for (int j = j0 + 1; j < j1; ++j) {
        const double t = (xy(cut.points[cut.boundary[wrap(j)]]) - k.b) | k.dir;
        // Wide: the split's fraction of the region edge, so that the chain
        // keeps its order however far the mitre points slide along the edge.
        const double u = proportional ? t / k.length : (t - t0) / (t1 - t0);
        const Vec2d w = w0 + u * (w1 - w0);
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

  // The band: cut vertices within params.band_rings edges of the cut
  // boundary or band_width insets of it, whose faces are all positive (a raised part that is not a height
  // field is never moved), in BFS order; and every cut face with a moved
  // vertex, whose orientation is checked exactly after the move.
  const int np = static_cast<int>(cut.points.size());
  std::vector<int>& vf_start = ws.vf_start;
  std::vector<int>& vf = ws.vf;
  vf_start.assign(np + 1, 0);
  for (const Tri& t : cut.triangles) {
    for (const int v : t) ++vf_start[v + 1];
  }
  for (int v = 0; v < np; ++v) vf_start[v + 1] += vf_start[v];
  vf.resize(vf_start[np]);
  {
    std::vector<int>& fill = ws.depth;  // reused as the insertion cursor
    fill.assign(vf_start.begin(), vf_start.end() - 1);
    for (std::size_t fc = 0; fc < cut.triangles.size(); ++fc) {
      for (const int v : cut.triangles[fc]) vf[fill[v]++] = static_cast<int>(fc);
    }
  }
  std::vector<int>& depth = ws.depth;
  std::vector<int>& band = ws.band;
  depth.assign(np, -1);
  band.clear();
  // source: the cut-boundary vertex each band vertex was reached from; a
  // vertex joins when it is within band_rings edges of the boundary or
  // closer to its source than band_width times the inset.
  std::vector<int> source(np, -1);
  for (const int v : cut.boundary) depth[v] = 0, source[v] = v;
  const double reach2 = std::pow(params.band_width * (1 - params.shrink) * radius, 2);
  std::vector<int> frontier(cut.boundary.begin(), cut.boundary.end()), next;
  for (int d = 1; !frontier.empty(); ++d) {
    next.clear();
    for (const int v : frontier) {
      for (int k = vf_start[v]; k < vf_start[v + 1]; ++k) {
        for (const int u : cut.triangles[vf[k]]) {
          if (depth[u] >= 0) continue;
          if (d > params.band_rings && dist2_xy(cut.points[u], cut.points[source[v]]) >= reach2) continue;
          depth[u] = d;
          source[u] = source[v];
          next.push_back(u);
        }
      }
    }
    band.insert(band.end(), next.begin(), next.end());
    frontier.swap(next);
  }
  std::vector<char>& face_mark = ws.face_mark;  // 0 unseen, 1 positive, 2 not
  face_mark.assign(cut.triangles.size(), 0);
  std::vector<int>& moved_faces = ws.moved_faces;
  moved_faces.clear();
  auto mark_faces = [&](int v) {
    for (int k = vf_start[v]; k < vf_start[v + 1]; ++k) {
      const int fc = vf[k];
      if (face_mark[fc]) continue;
      const Tri& t = cut.triangles[fc];
      face_mark[fc] = ccw(cut.points[t[0]], cut.points[t[1]], cut.points[t[2]]) ? 1 : 2;
      if (face_mark[fc] == 1) moved_faces.push_back(fc);
    }
  };
  for (const int v : cut.boundary) mark_faces(v);
  for (const int v : band) mark_faces(v);
  // A band vertex on a face that is not positive stays where it is.
  band.erase(std::remove_if(band.begin(), band.end(),
                            [&](int v) {
                              for (int k = vf_start[v]; k < vf_start[v + 1]; ++k) {
                                if (face_mark[vf[k]] != 1) return true;
                              }
                              return false;
                            }),
             band.end());

  // Relaxing the band: Gauss-Seidel sweeps of the uniform Laplacian in xy,
  // ring 2 where place_ring2 put it and the vertices beyond the band fixed,
  // from the cut's own positions, in BFS order (deterministic). Relaxing a
  // vertex's displacement keeps the cut's shape and follows ring 2; relaxing
  // its position (Tutte) re-spaces it, so that a vertex a sliver's height
  // from the boundary moves ahead of ring 2 instead of being overtaken, but
  // pulls vertices towards a densely split boundary.
  std::vector<int> edge_of(m);
  for (int i = 0; i < n; ++i) {
    for (int j = first(i); j < last(i); ++j) edge_of[wrap(j)] = i;
  }
  // Each band vertex's neighbours (its faces' next corners: once each, its
  // fan being closed and positive), and the mean of their cut positions.
  std::vector<int> nb_start(band.size() + 1, 0), nb;
  std::vector<Vec2d> nb_mean(band.size(), Vec2d(0, 0));
  for (std::size_t b = 0; b < band.size(); ++b) {
    const int v = band[b];
    for (int k = vf_start[v]; k < vf_start[v + 1]; ++k) {
      const Tri& t = cut.triangles[vf[k]];
      const int u = t[0] == v ? t[1] : t[1] == v ? t[2] : t[0];
      nb.push_back(u);
      nb_mean[b] += xy(cut.points[u]);
    }
    nb_start[b + 1] = static_cast<int>(nb.size());
    nb_mean[b] /= static_cast<double>(nb_start[b + 1] - nb_start[b]);
  }
  // Mode 0 (mixed): a vertex closer to its source than twice the inset there
  // (one ring 2 could overtake) relaxes its position, the others their
  // displacement; mode 1 displacements only; mode 2 positions only. Mode 0
  // alone narrows the strip where it folds; 1 and 2 are second chances.
  std::vector<char> by_position(np, 0);
  auto relax_band = [&](int mode) {
    for (const int v : band) {
      const Vec2d d = xy(cut.points[v]) - xy(cut.points[source[v]]);
      const int i = edge_of[pos[source[v]]];
      const double reach_v = 2 * std::max(corner[i].offset, corner[(i + 1) % n].offset);
      by_position[v] = mode == 2 || (mode == 0 && d.sqrnorm() < reach_v * reach_v);
    }
    for (const int v : band) {
      Vec3d& p = out.points[n + v];
      p[0] = cut.points[v][0];
      p[1] = cut.points[v][1];
    }
    for (int sweep = 0; sweep < params.band_sweeps; ++sweep) {
      for (std::size_t b = 0; b < band.size(); ++b) {
        const int v = band[b];
        double sx = 0, sy = 0;
        for (int k = nb_start[b]; k < nb_start[b + 1]; ++k) {
          const Vec3d& q = out.points[n + nb[k]];
          sx += q[0];
          sy += q[1];
        }
        const double inv = 1.0 / (nb_start[b + 1] - nb_start[b]);
        Vec3d& p = out.points[n + v];
        if (by_position[v]) {
          p[0] = sx * inv;
          p[1] = sy * inv;
        } else {  // the displacement: the mean of the neighbours' less the mean of their cut positions
          p[0] = cut.points[v][0] + sx * inv - nb_mean[b][0];
          p[1] = cut.points[v][1] + sy * inv - nb_mean[b][1];
        }
      }
    }
  };
  auto drop_ring = [&] {
    out.triangles.resize(cut.triangles.size());
    out.source_face.resize(cut.triangles.size());
    if (uv) out.face_uv.resize(cut.triangles.size());
  };
  auto restore_band = [&] {
    for (const int v : band) {
      Vec3d& p = out.points[n + v];
      p[0] = cut.points[v][0];
      p[1] = cut.points[v][1];
    }
  };

  // The wide strip. Each region vertex has its own share of the full inset;
  // a round places ring 2, relaxes the band (displacements, then positions)
  // and checks every moved cut face and the strip exactly; where something
  // folds, the shares of the region vertices of the edges involved (through
  // the cut-boundary vertex each band vertex came from) are halved, so that a
  // tight spot narrows the strip there only. The capped inset of the cut as
  // it is when that does not settle within kWideRounds rounds.
  std::vector<double> share(n, 1.0);
  std::vector<char> hit(n, 0);
  auto hit_edge = [&](int i) { hit[i] = hit[(i + 1) % n] = 1; };
  auto collect_faces = [&](bool blame) {
    bool ok = true;
    for (const int fc : moved_faces) {
      const Tri& t = out.triangles[fc];
      if (ccw(out.points[t[0]], out.points[t[1]], out.points[t[2]])) continue;
      ok = false;
      if (!blame) return false;
      // Blame the region edges of every moved vertex around the face: a
      // band vertex moves with all its neighbours, not only its own source.
      for (const int v : t) {
        for (int k = vf_start[v - n]; k < vf_start[v - n + 1]; ++k) {
          for (const int u : cut.triangles[vf[k]]) {
            if (source[u] >= 0) hit_edge(edge_of[pos[source[u]]]);
          }
        }
      }
    }
    return ok;
  };
  bool done = false;
  for (int round = 0; round < kWideRounds && !done; ++round) {
    for (int i = 0; i < n; ++i) corner[i].offset = share[i] * wide[i];
    place_ring2(1.0, true);
    std::fill(hit.begin(), hit.end(), 0);
    for (const int mode : {0, 1, 2}) {
      relax_band(mode);
      if (!collect_faces(mode == 0)) continue;
      const int folded_edge = triangulate_strips();
      if (folded_edge < 0) {
        done = true;
        break;
      }
      drop_ring();
      if (mode != 0) continue;
      hit_edge(folded_edge);
    }
    for (int i = 0; i < n; ++i) {
      if (hit[i]) share[i] *= 0.5;
    }
  }
  if (!done) {
    restore_band();
    for (int i = 0; i < n; ++i) corner[i].offset = capped[i];
  }

  int folded = -1;
  bool cut_ok = done;
  double scale = 1;
  for (int attempt = 0; attempt <= kHalvings && !done; ++attempt, scale *= 0.5) {
    cut_ok = place_ring2(scale, false) && cut_faces_ok();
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
