//! The stitch of Landreneau & Schaefer, "Scales and Scale-like Structures",
//! section 4.1 and Fig. 9 (bottom right): move the cut proxy's boundary
//! inward, connect each region boundary vertex to its own copy on the moved
//! boundary and the remaining cut-boundary vertices to the closest region
//! boundary vertex (here: to the one of the two that gives the better
//! triangles, see strip_split).
//!
//! Ring 2 is an inset of the region polygon, not the paper's scaled copy: a
//! uniform scaling about the site folds the ring wherever the boundary is not
//! star-shaped about the site, which restricted-Voronoi boundaries often are
//! not. The inset is a mitred offset whose distance varies linearly along each
//! region edge. It is first tried at the full width (1 - shrink) R with the cut
//! vertices next to the boundary relaxed along, narrowed locally where
//! something folds; the inset capped by the cut's feature sizes is the
//! fallback. Exact orientation tests confirm every moved face before anything
//! is returned. The work is O(cut triangles + cut boundary) per region.

#include "stages/region/stitch.h"

#include "engine/core/geometry2d.h"

#include "engine/core/region_error.h"
#include "engine/mesh/flat_locator.h"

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
//! Rounds of pinning the band vertices of folded faces before a fold
//! narrows the strip.
constexpr int kPinRounds = 4;
//! A smoothing move must raise the sine of the smallest angle of the
//! vertex's faces by this factor (the squared sine by its square). Smaller
//! gains were half of the accepted moves on the spike and ring proxies and
//! kept every sweep busy without changing the figures that matter.
constexpr double kSmoothGain = 1.05;
constexpr double kSmoothGainSquared = kSmoothGain * kSmoothGain;
//! A face_quality not measured yet (angle_quality is -1 or in [0, 1]).
constexpr double kQualityUnknown = -2;

//! The faces of each of the np points of `triangles`, as CSR: point v's are
//! faces[start[v] .. start[v + 1]), ascending. `cursor` is scratch.
void vertex_faces(const std::vector<Tri>& triangles, int np, std::vector<int>& start, std::vector<int>& faces,
                  std::vector<int>& cursor) {
  start.assign(np + 1, 0);
  for (const Tri& t : triangles) {
    for (const int v : t) ++start[v + 1];
  }
  for (int v = 0; v < np; ++v) start[v + 1] += start[v];
  faces.resize(start[np]);
  cursor.assign(start.begin(), start.end() - 1);
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    for (const int v : triangles[f]) faces[cursor[v]++] = static_cast<int>(f);
  }
}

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
  // Per region vertex: its cut-boundary entry, the entry of the next one
  // (unwrapped), its corner, its capped and wide offsets, the share of the
  // wide offset it keeps, and whether a fold was blamed on it this round.
  std::vector<int> match, stop;
  std::vector<Corner> corners;
  std::vector<double> capped, wide, share;
  std::vector<char> hit;
  // Per region edge: f * the feature size of its splits, and the cot cap.
  std::vector<double> edge_cap;
  // Per cut-boundary entry: local feature size, UV, whether the UV is set,
  // and the region edge it lies on.
  std::vector<double> feature;
  std::vector<Vec2d> ring_uv;
  std::vector<char> seen;
  std::vector<int> edge_of;
  // Per cut vertex: its cut-boundary entry (-1), its faces (CSR), its BFS
  // depth, the cut-boundary vertex it was reached from, how it relaxes.
  std::vector<int> pos, vf_start, vf, depth, source;
  std::vector<char> by_position, in_band, pinned;
  // The positive cut faces at the boundary (checked for the capped inset),
  // the BFS frontiers, the band in BFS order, every face with a moved vertex
  // (checked for the wide strip) and the faces' marks (0 unseen, 1 positive, 2 not).
  std::vector<int> faces, frontier, next, band, moved_faces;
  std::vector<char> face_mark;
  // Per band vertex: its neighbours (CSR) and the mean of their cut positions.
  std::vector<int> nb_start, nb;
  std::vector<Vec2d> nb_mean;
  // Per split of one region edge: the worst fan face before and after it.
  std::vector<double> split_start, split_end;
  // The smoothing: per output point its faces (CSR), whether it may move and
  // the last sweep it was listed for; the sweep's work list and the next's.
  std::vector<int> out_vf_start, out_vf, queued, work, work_next;
  std::vector<char> movable;
  // Per output face, its angle_quality while none of its points has moved
  // since, else kQualityUnknown: a vertex's star is measured at each of its
  // vertices' turns, and most of those find it as it was.
  std::vector<double> face_quality;
  // Per output point: its surface image (see surface_point) once computed,
  // and the flattened triangle it was last found in (a hint, kept when the
  // images are forgotten, since the points move little).
  std::vector<Vec3d> image;
  std::vector<char> has_image;
  std::vector<int> image_tri;
};

//! One stitch of `cut` to `region`'s boundary: run() builds ring 1, moves ring
//! 2 (and the band of cut vertices next to it) inward and triangulates the
//! strip between them. Everything it keeps lives in the thread's workspace.
class Stitcher {
public:
  Stitcher(const ScaleMesh& cut, const FlatRegion& region, const Similarity2& fit, const StitchParams& params,
           Workspace& ws)
      : cut_(cut), region_(region), fit_(fit), params_(params), w_(ws), locator_(region), corner_(ws.corners),
        n_(static_cast<int>(region.boundary.size())), m_(static_cast<int>(cut.boundary.size())),
        np_(static_cast<int>(cut.points.size())), uv_(!cut.face_uv.empty()) {}

  //! The stitched scale (see stitch() in stitch.h); throws RegionError.
  ScaleMesh run() {
    check_input();
    w_.image_tri.assign(n_ + np_, -1);  // hints from another region would make the result depend on the order
    match_boundary();
    ring1_corners();
    copy_cut();
    scan_cut_faces();
    capped_offsets();
    wide_offsets();
    index_vertex_faces();
    grow_band();
    keep_positive_band();
    band_neighbours();
    if (!wide_strip()) capped_strip();
    smooth_slivers();
    return take_result();
  }

private:
  [[noreturn]] void fail(const std::string& reason) const { throw RegionError(region_.region_id, "stitch", reason); }

  // Region edge i runs over the cut-boundary entries first(i) .. last(i),
  // unwrapped (last(i) < 2m); wrap(j) is entry j in 0 .. m - 1, and inner(j)
  // its vertex in the output mesh.
  int first(int i) const { return w_.match[i]; }
  int last(int i) const { return w_.stop[i]; }
  int wrap(int j) const { return j < m_ ? j : j - m_; }
  int inner(int j) const { return n_ + cut_.boundary[wrap(j)]; }

  //! Throws unless shrink is in (0, 1), feature_fraction in (0, 0.5), the
  //! region has 3 vertices or more and the cut's boundary arrays agree.
  void check_input() const {
    if (!(params_.shrink > 0 && params_.shrink < 1)) {
      fail("the shrink factor " + std::to_string(params_.shrink) + " is not in (0, 1)");
    }
    if (!(params_.feature_fraction > 0 && params_.feature_fraction < 0.5)) {
      fail("the feature fraction " + std::to_string(params_.feature_fraction) + " is not in (0, 0.5)");
    }
    if (n_ < 3 || static_cast<int>(cut_.boundary_region_index.size()) != m_) {
      fail("the cut boundary does not match the region's boundary");
    }
  }

  //! Post: first(i) is the cut-boundary entry of region vertex i and last(i)
  //! that of vertex i + 1, unwrapped. Throws unless every region vertex is on
  //! the cut boundary exactly once, in loop order (one turn, not several).
  void match_boundary() {
    std::vector<int>& match = w_.match;
    match.assign(n_, -1);
    for (int j = 0; j < m_; ++j) {
      const int i = cut_.boundary_region_index[j];
      if (i < -1 || i >= n_ || (i >= 0 && match[i] >= 0)) {
        fail("cut boundary entry " + std::to_string(j) + " names region boundary vertex " + std::to_string(i) +
             " twice or out of range");
      }
      if (i >= 0) match[i] = j;
    }
    for (int i = 0; i < n_; ++i) {
      if (match[i] < 0) fail("region boundary vertex " + std::to_string(i) + " is not on the cut boundary");
    }
    long turn = 0;
    for (int i = 0; i < n_; ++i) turn += (match[(i + 1) % n_] - match[i] + m_) % m_;
    if (turn != m_) fail("the cut boundary visits the region boundary vertices out of order");
    std::vector<int>& stop = w_.stop;
    stop.resize(n_);
    for (int i = 0; i < n_; ++i) {
      const int next = match[i + 1 < n_ ? i + 1 : 0];
      stop[i] = next > match[i] ? next : next + m_;
    }
  }

  //! Ring 1: each region vertex at fit.apply(uv), its outgoing edge's unit
  //! direction and length, and the half-angle sine and cotangent of its
  //! interior angle. Throws when two consecutive vertices coincide or the
  //! boundary turns back on itself.
  void ring1_corners() {
    corner_.assign(n_, Corner{});
    for (int i = 0; i < n_; ++i) corner_[i].b = fit_.apply(region_.uv[region_.boundary[i]]);
    for (int i = 0; i < n_; ++i) {
      const Vec2d e = corner_[(i + 1) % n_].b - corner_[i].b;
      corner_[i].length = e.norm();
      if (!(corner_[i].length > 0)) {
        fail("region boundary vertices " + std::to_string(i) + " and " + std::to_string((i + 1) % n_) +
             " coincide");
      }
      corner_[i].dir = e / corner_[i].length;
    }
    for (int i = 0; i < n_; ++i) {
      // Half-angle identities (no trigonometry): theta = pi - turn angle, so
      // sin(theta/2) = sqrt((1 + u.v)/2), cos(theta/2) = sign(u x v) sqrt((1 - u.v)/2).
      const Vec2d& u = corner_[(i + n_ - 1) % n_].dir;
      const Vec2d& v = corner_[i].dir;
      const double dot = std::clamp(u | v, -1.0, 1.0);
      const double sin_half = std::sqrt(0.5 * (1 + dot));
      const double cos_half = std::copysign(std::sqrt(0.5 * (1 - dot)), cross2(u, v));
      if (!(sin_half > 0)) fail("the region boundary folds back on itself at boundary vertex " + std::to_string(i));
      corner_[i].sin_half = sin_half;
      corner_[i].cot_half = cos_half / sin_half;
    }
  }

  //! The output's points: ring 1 at z = 0, then the cut's points as they are;
  //! point_over, source_face and face_uv of the cut faces (their triangles
  //! follow in scan_cut_faces), with room for the ring faces.
  void copy_cut() {
    const std::size_t ring_faces = static_cast<std::size_t>(n_) + m_;
    out_.points.reserve(n_ + cut_.points.size());
    for (int i = 0; i < n_; ++i) out_.points.emplace_back(corner_[i].b[0], corner_[i].b[1], 0.0);
    out_.points.insert(out_.points.end(), cut_.points.begin(), cut_.points.end());
    if (!cut_.point_over.empty()) {
      out_.point_over.assign(n_, 0);
      out_.point_over.insert(out_.point_over.end(), cut_.point_over.begin(), cut_.point_over.end());
    }
    out_.triangles.reserve(cut_.triangles.size() + ring_faces);
    out_.source_face.reserve(cut_.triangles.size() + ring_faces);
    out_.source_face.assign(cut_.source_face.begin(), cut_.source_face.end());
    out_.source_face.resize(cut_.triangles.size(), -1);
    if (uv_) {
      out_.face_uv.reserve(cut_.triangles.size() + ring_faces);
      out_.face_uv.assign(cut_.face_uv.begin(), cut_.face_uv.end());
    }
  }

  //! One pass over the cut triangles: copies them (shifted by n) to the
  //! output; gives each cut-boundary entry the UV of its corner in the first
  //! face that has it, and its local feature size, its smallest height over
  //! the positive cut triangles around it (moving it by less keeps it inside
  //! its star, and the rest of the boundary lies beyond that star); and lists
  //! those triangles. Throws when an entry is on none.
  void scan_cut_faces() {
    std::vector<int>& pos = w_.pos;
    pos.assign(cut_.points.size(), -1);
    for (int j = 0; j < m_; ++j) pos[cut_.boundary[j]] = j;
    std::vector<double>& feature = w_.feature;  // squared until the end of the pass
    feature.assign(m_, kInf);
    w_.ring_uv.assign(uv_ ? m_ : 0, Vec2d(0, 0));
    w_.seen.assign(uv_ ? m_ : 0, 0);
    w_.faces.clear();
    for (std::size_t fc = 0; fc < cut_.triangles.size(); ++fc) {
      const Tri& t = cut_.triangles[fc];
      out_.triangles.push_back({t[0] + n_, t[1] + n_, t[2] + n_});
      const int p[3] = {pos[t[0]], pos[t[1]], pos[t[2]]};
      if ((p[0] & p[1] & p[2]) < 0) continue;  // all three -1: no boundary vertex
      if (uv_) {
        for (int k = 0; k < 3; ++k) {
          if (p[k] >= 0 && !w_.seen[p[k]]) {
            w_.seen[p[k]] = 1;
            w_.ring_uv[p[k]] = cut_.face_uv[fc][k];
          }
        }
      }
      const Vec2d a = xy(cut_.points[t[0]]), b = xy(cut_.points[t[1]]), c = xy(cut_.points[t[2]]);
      const double area2 = cross2(b - a, c - a);
      if (!(area2 > 0) || !ccw(cut_.points[t[0]], cut_.points[t[1]], cut_.points[t[2]])) {
        continue;  // not part of the flat skirt (e.g. a handle): left alone
      }
      w_.faces.push_back(static_cast<int>(fc));
      const double a4 = area2 * area2;
      if (p[0] >= 0) feature[p[0]] = std::min(feature[p[0]], a4 / (c - b).sqrnorm());
      if (p[1] >= 0) feature[p[1]] = std::min(feature[p[1]], a4 / (a - c).sqrnorm());
      if (p[2] >= 0) feature[p[2]] = std::min(feature[p[2]], a4 / (b - a).sqrnorm());
    }
    for (int j = 0; j < m_; ++j) {
      if (!(feature[j] < kInf)) {
        fail("cut boundary vertex " + std::to_string(j) + " is on no counter-clockwise cut triangle");
      }
      feature[j] = std::sqrt(feature[j]);
    }
  }

  //! The capped inset delta_i at each region vertex (see stitch.h): the
  //! paper's (1 - shrink) R capped by f times the feature sizes and by the
  //! cot cap, so that nothing can fold. Post: radius_ = R, corner offsets
  //! set. Throws when a cap is zero (a cut triangle there has no area).
  void capped_offsets() {
    const double f = params_.feature_fraction;
    std::vector<double>& edge_cap = w_.edge_cap;
    edge_cap.assign(n_, kInf);
    for (int i = 0; i < n_; ++i) {
      double d = kInf;
      for (int j = first(i) + 1; j < last(i); ++j) d = std::min(d, w_.feature[wrap(j)]);
      d *= f;
      // Both region vertices of edge i strictly below the inner chain (sum of cotangents, see stitch.h).
      const double s = corner_[i].cot_half + corner_[(i + 1) % n_].cot_half;
      if (s > 0) d = std::min(d, 0.5 * corner_[i].length / s);
      edge_cap[i] = d;
    }
    const Vec2d site = fit_.apply(Vec2d(0, 0));
    radius_ = 0;
    for (const Corner& k : corner_) radius_ += (k.b - site).norm();
    radius_ /= n_;
    for (int i = 0; i < n_; ++i) {
      Corner& k = corner_[i];
      // The mitre point lies delta / sin(theta/2) from b_i: keep it within f of the feature size;
      // the cut vertices between two region vertices move by at most the larger delta of the two.
      const double d = std::min({(1 - params_.shrink) * radius_, f * w_.feature[first(i)] * k.sin_half,
                                 edge_cap[(i + n_ - 1) % n_], edge_cap[i]});
      if (!(d > 0) || !std::isfinite(d)) {
        fail("no room to move the cut boundary inward at region boundary vertex " + std::to_string(i) +
             " (a cut triangle there has no area)");
      }
      k.offset = d;
    }
  }

  //! Keeps the capped offsets aside and computes the wide ones: the paper's
  //! width (1 - shrink) R, limited only by the region polygon (the cot caps of
  //! the two edges at each vertex), not by the cut's triangles.
  void wide_offsets() {
    w_.capped.resize(n_);
    for (int i = 0; i < n_; ++i) w_.capped[i] = corner_[i].offset;
    w_.wide.resize(n_);
    for (int i = 0; i < n_; ++i) {
      double d = (1 - params_.shrink) * radius_;
      for (const int e : {(i + n_ - 1) % n_, i}) {
        const double s = corner_[e].cot_half + corner_[(e + 1) % n_].cot_half;
        if (s > 0) d = std::min(d, 0.5 * corner_[e].length / s);
      }
      w_.wide[i] = d;
    }
  }

  //! Post: the faces of cut vertex v are vf[vf_start[v] .. vf_start[v + 1]),
  //! in increasing order.
  void index_vertex_faces() {
    vertex_faces(cut_.triangles, np_, w_.vf_start, w_.vf, w_.depth);  // depth: the cursor until grow_band
  }

  //! The band, in BFS order from the cut boundary: the cut vertices within
  //! band_rings edges of it, or closer than band_width insets to the
  //! boundary vertex they were reached from (source). Post: depth >= 0 and
  //! source >= 0 on the boundary and every vertex reached, -1 elsewhere.
  void grow_band() {
    std::vector<int>& depth = w_.depth;
    std::vector<int>& source = w_.source;
    std::vector<int>& band = w_.band;
    depth.assign(np_, -1);
    band.clear();
    source.assign(np_, -1);
    for (const int v : cut_.boundary) depth[v] = 0, source[v] = v;
    const double reach2 = std::pow(params_.band_width * (1 - params_.shrink) * radius_, 2);
    std::vector<int>& frontier = w_.frontier;
    std::vector<int>& next = w_.next;
    frontier.assign(cut_.boundary.begin(), cut_.boundary.end());
    for (int d = 1; !frontier.empty(); ++d) {
      next.clear();
      for (const int v : frontier) {
        for (int k = w_.vf_start[v]; k < w_.vf_start[v + 1]; ++k) {
          for (const int u : cut_.triangles[w_.vf[k]]) {
            if (depth[u] >= 0) continue;
            if (d > params_.band_rings && dist2_xy(cut_.points[u], cut_.points[source[v]]) >= reach2) continue;
            depth[u] = d;
            source[u] = source[v];
            next.push_back(u);
          }
        }
      }
      band.insert(band.end(), next.begin(), next.end());
      frontier.swap(next);
    }
  }

  //! Marks the cut faces of v not seen yet (1 positive, 2 not) and lists the
  //! positive ones among the moved faces.
  void mark_faces(int v) {
    for (int k = w_.vf_start[v]; k < w_.vf_start[v + 1]; ++k) {
      const int fc = w_.vf[k];
      if (w_.face_mark[fc]) continue;
      const Tri& t = cut_.triangles[fc];
      w_.face_mark[fc] = ccw(cut_.points[t[0]], cut_.points[t[1]], cut_.points[t[2]]) ? 1 : 2;
      if (w_.face_mark[fc] == 1) w_.moved_faces.push_back(fc);
    }
  }

  //! Post: moved_faces lists every positive cut face with a boundary or band
  //! vertex, and the band keeps only the vertices whose faces are all
  //! positive (a raised part that is not a height field is never moved).
  void keep_positive_band() {
    w_.face_mark.assign(cut_.triangles.size(), 0);
    w_.moved_faces.clear();
    for (const int v : cut_.boundary) mark_faces(v);
    for (const int v : w_.band) mark_faces(v);
    std::vector<int>& band = w_.band;
    band.erase(std::remove_if(band.begin(), band.end(),
                              [&](int v) {
                                for (int k = w_.vf_start[v]; k < w_.vf_start[v + 1]; ++k) {
                                  if (w_.face_mark[w_.vf[k]] != 1) return true;
                                }
                                return false;
                              }),
               band.end());
  }

  //! Post: edge_of[j] is the region edge of cut-boundary entry j; each band
  //! vertex's neighbours (its faces' next corners: once each, its fan being
  //! closed and positive) and the mean of their cut positions.
  void band_neighbours() {
    w_.edge_of.assign(m_, 0);
    for (int i = 0; i < n_; ++i) {
      for (int j = first(i); j < last(i); ++j) w_.edge_of[wrap(j)] = i;
    }
    const std::vector<int>& band = w_.band;
    std::vector<int>& nb_start = w_.nb_start;
    std::vector<int>& nb = w_.nb;
    std::vector<Vec2d>& nb_mean = w_.nb_mean;
    nb_start.assign(band.size() + 1, 0);
    nb.clear();
    nb_mean.assign(band.size(), Vec2d(0, 0));
    for (std::size_t b = 0; b < band.size(); ++b) {
      const int v = band[b];
      for (int k = w_.vf_start[v]; k < w_.vf_start[v + 1]; ++k) {
        const Tri& t = cut_.triangles[w_.vf[k]];
        const int u = t[0] == v ? t[1] : t[1] == v ? t[2] : t[0];
        nb.push_back(u);
        nb_mean[b] += xy(cut_.points[u]);
      }
      nb_start[b + 1] = static_cast<int>(nb.size());
      nb_mean[b] /= static_cast<double>(nb_start[b + 1] - nb_start[b]);
    }
    w_.by_position.assign(np_, 0);
    w_.in_band.assign(np_, 0);
    for (const int v : band) w_.in_band[v] = 1;
    w_.pinned.assign(np_, 0);
  }

  //! Ring 2 for the corner offsets scaled by `scale`: the mitre point of
  //! each region vertex, and the cut vertices between two of them on the
  //! segment joining their mitre points, at the split's fraction of the region
  //! edge (`proportional`: the chain keeps its order however far the mitre
  //! points slide) or at its own abscissa along it. False when a chain would
  //! run backwards (which the caps rule out, rounding aside).
  bool place_ring2(double scale, bool proportional) {
    for (int i = 0; i < n_; ++i) {
      const Corner& k = corner_[i];
      const Vec2d w = k.b + scale * k.offset * (k.cot_half * k.dir + perp(k.dir));
      Vec3d& p = out_.points[inner(first(i))];
      p[0] = w[0];
      p[1] = w[1];
    }
    for (int i = 0; i < n_; ++i) {
      const Corner& k = corner_[i];
      const int j0 = first(i), j1 = last(i);
      if (j1 - j0 < 2) continue;
      const Vec2d w0 = xy(out_.points[inner(j0)]), w1 = xy(out_.points[inner(j1)]);
      const double t0 = (w0 - k.b) | k.dir, t1 = (w1 - k.b) | k.dir;
      if (!proportional && !(t1 > t0)) return false;
      for (int j = j0 + 1; j < j1; ++j) {
        const double t = (xy(cut_.points[cut_.boundary[wrap(j)]]) - k.b) | k.dir;
        const double u = proportional ? t / k.length : (t - t0) / (t1 - t0);
        const Vec2d w = w0 + u * (w1 - w0);
        Vec3d& p = out_.points[inner(j)];
        p[0] = w[0];
        p[1] = w[1];
      }
    }
    return true;
  }

  //! Every positive cut face at the boundary is still CCW (exact).
  bool cut_faces_ok() const {
    for (const int fc : w_.faces) {
      const Tri& t = out_.triangles[fc];
      if (!ccw(out_.points[t[0]], out_.points[t[1]], out_.points[t[2]])) return false;
    }
    return true;
  }

  //! Every moved cut face is still CCW (exact). With `blame`, every face
  //! that is not marks the region edges of the moved vertices around it (a
  //! band vertex moves with all its neighbours, not only its own source).
  bool moved_faces_ok(bool blame) {
    bool ok = true;
    for (const int fc : w_.moved_faces) {
      const Tri& t = out_.triangles[fc];
      if (ccw(out_.points[t[0]], out_.points[t[1]], out_.points[t[2]])) continue;
      ok = false;
      if (!blame) return false;
      for (const int v : t) {
        for (int k = w_.vf_start[v - n_]; k < w_.vf_start[v - n_ + 1]; ++k) {
          for (const int u : cut_.triangles[w_.vf[k]]) {
            if (w_.source[u] >= 0) hit_entry(w_.pos[w_.source[u]]);
          }
        }
      }
    }
    return ok;
  }

  //! Pins (holds at their cut positions) the band vertices of every moved
  //! face that folds, so that the next relaxation goes around them: a band
  //! vertex next to a fixed one (the raised part) must not be pushed past
  //! it. Returns whether it pinned any.
  bool pin_folded() {
    bool any = false;
    for (const int fc : w_.moved_faces) {
      const Tri& t = out_.triangles[fc];
      if (ccw(out_.points[t[0]], out_.points[t[1]], out_.points[t[2]])) continue;
      for (const int v : t) {
        const int c = v - n_;
        if (w_.in_band[c] && !w_.pinned[c]) w_.pinned[c] = 1, any = true;
      }
    }
    return any;
  }

  //! Marks both region vertices of region edge i for narrowing.
  void hit_edge(int i) { w_.hit[i] = w_.hit[(i + 1) % n_] = 1; }

  //! Marks for narrowing the region vertex nearer to cut-boundary entry j
  //! along its region edge, or both when j lies in the edge's middle fifth:
  //! a fold next to one end of a long edge then leaves the other end's strip
  //! its width, where narrowing both left the whole edge a sliver's width.
  void hit_entry(int j) {
    const int e = w_.edge_of[j];
    const Corner& k = corner_[e];
    const double u = ((xy(cut_.points[cut_.boundary[j]]) - k.b) | k.dir) / k.length;
    if (u < 0.6) w_.hit[e] = 1;
    if (u > 0.4) w_.hit[(e + 1) % n_] = 1;
  }

  //! Puts the band back at its cut positions (xy).
  void restore_band() {
    for (const int v : w_.band) {
      Vec3d& p = out_.points[n_ + v];
      p[0] = cut_.points[v][0];
      p[1] = cut_.points[v][1];
    }
  }

  //! Gauss-Seidel sweeps of the uniform Laplacian in xy over the band, from
  //! the cut's positions, in BFS order, ring 2 and the vertices beyond the
  //! band fixed. A vertex relaxes its displacement (keeps the cut's shape and
  //! follows ring 2) or its position (re-spaces it, so that a vertex a
  //! sliver's height from the boundary moves ahead of ring 2): by position
  //! when closer to its source than twice the larger offset of its region
  //! edge, else by displacement.
  void relax_band() {
    const std::vector<int>& band = w_.band;
    for (const int v : band) {
      const Vec2d d = xy(cut_.points[v]) - xy(cut_.points[w_.source[v]]);
      const int i = w_.edge_of[w_.pos[w_.source[v]]];
      const double reach_v = 2 * std::max(corner_[i].offset, corner_[(i + 1) % n_].offset);
      w_.by_position[v] = d.sqrnorm() < reach_v * reach_v;
    }
    restore_band();
    for (int sweep = 0; sweep < params_.band_sweeps; ++sweep) {
      for (std::size_t b = 0; b < band.size(); ++b) {
        const int v = band[b];
        if (w_.pinned[v]) continue;
        double sx = 0, sy = 0;
        for (int k = w_.nb_start[b]; k < w_.nb_start[b + 1]; ++k) {
          const Vec3d& q = out_.points[n_ + w_.nb[k]];
          sx += q[0];
          sy += q[1];
        }
        const double inv = 1.0 / (w_.nb_start[b + 1] - w_.nb_start[b]);
        Vec3d& p = out_.points[n_ + v];
        if (w_.by_position[v]) {
          p[0] = sx * inv;
          p[1] = sy * inv;
        } else {  // the displacement: the mean of the neighbours' less the mean of their cut positions
          p[0] = cut_.points[v][0] + sx * inv - w_.nb_mean[b][0];
          p[1] = cut_.points[v][1] + sy * inv - w_.nb_mean[b][1];
        }
      }
    }
  }

  //! Pre: ring 2 placed. The split of region edge i: the cut-boundary entries
  //! first(i) .. split - 1 fanned to b_i, split .. last(i) - 1 to b_{i+1}
  //! (each ring-2 edge to a region vertex) and the ring-1 edge to entry
  //! `split`. Of the splits whose faces are all CCW (exact), the one whose
  //! smallest angle is the largest (the paper fans each entry to the closer
  //! region vertex, which leaves slivers where ring 2 is dense or the ring-1
  //! edge long); -1 when every split folds. O(entries) with prefix and suffix
  //! bounds over the fans.
  int strip_split(int i) {
    const int j0 = first(i), j1 = last(i), k = j1 - j0;
    const int bi = i, bi1 = (i + 1) % n_;
    // to_start[s]: worst cosine (2: a fold) of the fans j0 .. j0 + s - 1 to b_i;
    // to_end[s]: of the fans j0 + s .. j1 - 1 to b_{i+1}.
    std::vector<double>& to_start = w_.split_start;
    std::vector<double>& to_end = w_.split_end;
    to_start.assign(k + 1, -1);
    to_end.assign(k + 1, -1);
    for (int s = 1; s <= k; ++s) {
      const int j = j0 + s - 1;
      to_start[s] = std::max(to_start[s - 1], face_cost(inner(j + 1), inner(j), bi));
    }
    for (int s = k - 1; s >= 0; --s) {
      const int j = j0 + s;
      to_end[s] = std::max(to_end[s + 1], face_cost(inner(j + 1), inner(j), bi1));
    }
    int best = -1;
    double best_cost = 2;
    for (int s = 0; s <= k; ++s) {
      const double c = std::max({to_start[s], to_end[s], face_cost(bi, bi1, inner(j0 + s))});
      if (c < best_cost) best_cost = c, best = j0 + s;
    }
    return best;
  }

  //! The cosine of the smallest angle of the triangle of output points
  //! (a, b, c) on the surface (surface_point), or 2 when it is not CCW in xy
  //! (exact).
  double face_cost(int a, int b, int c) {
    if (!ccw(out_.points[a], out_.points[b], out_.points[c])) return 2;
    const Vec3d& pa = surface_point(a);
    const Vec3d& pb = surface_point(b);
    const Vec3d& pc = surface_point(c);
    const double la = (pb - pc).sqrnorm(), lb = (pc - pa).sqrnorm(), lc = (pa - pb).sqrnorm();
    const double s = std::min({la, lb, lc});
    if (!(s > 0)) return 2;
    return (la + lb + lc - 2 * s) / (2 * std::sqrt(la * lb * lc / s));
  }

  //! Appends ring face (a, b, d) with source_face -1 and, with UVs, those of
  //! the cut-boundary entries ja, jb, jd (unwrapped).
  void add_face(int a, int b, int d, int ja, int jb, int jd) {
    out_.triangles.push_back({a, b, d});
    out_.source_face.push_back(-1);
    if (uv_) out_.face_uv.push_back({w_.ring_uv[wrap(ja)], w_.ring_uv[wrap(jb)], w_.ring_uv[wrap(jd)]});
  }

  //! Pre: ring 2 placed. Appends the strip of every region edge, in order:
  //! m faces of a ring-2 edge and a region vertex, n of a ring-1 edge and a
  //! ring-2 vertex. Returns -1, or the first region edge whose strip folds
  //! (its faces and those after it not appended; drop_ring() clears the rest).
  int triangulate_strips() {
    forget_images();
    for (int i = 0; i < n_; ++i) {
      const int split = strip_split(i);
      if (split < 0) return i;
      const int i1 = (i + 1) % n_;
      const int j0 = first(i), j1 = last(i);
      for (int j = j0; j < j1; ++j) {
        const int b = j < split ? i : i1;
        add_face(inner(j + 1), inner(j), b, j + 1, j, j < split ? j0 : j1);
      }
      add_face(i, i1, inner(split), j0, j1, split);
    }
    return -1;
  }

  //! Removes the ring faces appended so far.
  void drop_ring() {
    out_.triangles.resize(cut_.triangles.size());
    out_.source_face.resize(cut_.triangles.size());
    if (uv_) out_.face_uv.resize(cut_.triangles.size());
  }

  //! One round of the wide strip at the current offsets, ring 2 placed: the
  //! band relaxed until the moved faces and the strip are all CCW, retried
  //! with the band vertices of its folded faces pinned (up to kPinRounds
  //! times). Its remaining folds mark region vertices for narrowing. True
  //! (ring faces appended) when it succeeds.
  bool wide_round() {
    bool ok = false;
    for (int attempt = 0;; ++attempt) {
      relax_band();
      ok = moved_faces_ok(false);
      if (ok || attempt == kPinRounds || !pin_folded()) break;
    }
    if (!ok) {
      moved_faces_ok(true);  // blame the region vertices around the folds
      return false;
    }
    const int folded_edge = triangulate_strips();
    if (folded_edge < 0) return true;
    drop_ring();
    hit_edge(folded_edge);
    return false;
  }

  //! The wide strip: up to kWideRounds rounds, each halving the share of the
  //! wide offset of the region vertices blamed for a fold, so that a tight
  //! spot narrows the strip there only. True when a round succeeds (ring 2,
  //! band and ring faces final); false with the band moved.
  bool wide_strip() {
    std::vector<double>& share = w_.share;
    share.assign(n_, 1.0);
    w_.hit.assign(n_, 0);
    for (int round = 0; round < kWideRounds; ++round) {
      for (int i = 0; i < n_; ++i) corner_[i].offset = share[i] * w_.wide[i];
      place_ring2(1.0, true);
      std::fill(w_.hit.begin(), w_.hit.end(), 0);
      if (wide_round()) return true;
      for (int i = 0; i < n_; ++i) {
        if (w_.hit[i]) share[i] *= 0.5;
      }
    }
    return false;
  }

  //! The fallback: the band back in place and ring 2 at the capped offsets,
  //! halved (up to kHalvings times) until the cut faces at the boundary and
  //! the strip are CCW. Throws when even the smallest inset folds.
  void capped_strip() {
    restore_band();
    for (int i = 0; i < n_; ++i) corner_[i].offset = w_.capped[i];
    int folded = -1;
    bool cut_ok = false;
    double scale = 1;
    for (int attempt = 0; attempt <= kHalvings; ++attempt, scale *= 0.5) {
      cut_ok = place_ring2(scale, false) && cut_faces_ok();
      if (!cut_ok) continue;
      folded = triangulate_strips();
      if (folded < 0) break;
      drop_ring();  // try a smaller inset
    }
    if (!cut_ok) {
      fail("moving the cut boundary inward inverts a cut triangle (or reverses ring 2) however little it moves");
    }
    if (folded >= 0) {
      fail("the ring between region boundary vertices " + std::to_string(folded) + " and " +
           std::to_string((folded + 1) % n_) + " folds however little the cut boundary moves inward");
    }
  }

  //! Whether every face of output point v has an angle_quality above
  //! `bound` (the images of their points known); stops at the first that has
  //! not. Face `first` of its star goes first: the one that was worst, which
  //! is the one that fails most moves.
  bool star_above(int v, int first, double bound) const {
    if (!(known_quality(out_.triangles[w_.out_vf[first]]) > bound)) return false;
    for (int k = w_.out_vf_start[v]; k < w_.out_vf_start[v + 1]; ++k) {
      if (k != first && !(known_quality(out_.triangles[w_.out_vf[k]]) > bound)) return false;
    }
    return true;
  }

  //! The paper's width of the strip, (1 - shrink) R.
  double full_width() const { return (1 - params_.shrink) * radius_; }

  //! Whether q keeps output point v, when it is a ring-2 vertex of a proxy
  //! with an overhang, no farther from the line of its region edge (both
  //! edges, for the copy of a region vertex) than the strip's full width.
  //! Under an overhang a wider strip would lift its faces, chords of the
  //! skin, into the overhang above them where the skin is concave.
  bool within_strip_width(int v, const Vec2d& q) const {
    if (out_.point_over.empty()) return true;
    const int j = w_.pos[v - n_];
    if (j < 0) return true;
    const int r = cut_.boundary_region_index[j];
    const int edges[2] = {r >= 0 ? (r + n_ - 1) % n_ : w_.edge_of[j], r >= 0 ? r : -1};
    for (const int e : edges) {
      if (e >= 0 && cross2(corner_[e].dir, q - corner_[e].b) > full_width()) return false;
    }
    return true;
  }

  //! Whether the strip at cut-boundary entry j is narrower than its full
  //! width: an end of j's region edge (j's own region vertex, for a copy)
  //! has an offset below its wide one.
  bool strip_narrowed(int j) const {
    const int r = cut_.boundary_region_index[j];
    if (r >= 0) return corner_[r].offset < w_.wide[r];
    const int e = w_.edge_of[j], e1 = (e + 1) % n_;
    return corner_[e].offset < w_.wide[e] || corner_[e1].offset < w_.wide[e1];
  }

  //! Where ring 2's cut-boundary entry j lies in the strip of the full
  //! width (the wide offsets, see place_ring2).
  Vec2d wide_place(int j) const {
    auto copy = [&](int i) {
      const Corner& k = corner_[i];
      return k.b + w_.wide[i] * (k.cot_half * k.dir + perp(k.dir));
    };
    const int r = cut_.boundary_region_index[j];
    if (r >= 0) return copy(r);
    const int e = w_.edge_of[j];
    const Corner& k = corner_[e];
    const double u = ((xy(cut_.points[cut_.boundary[j]]) - k.b) | k.dir) / k.length;
    const Vec2d w0 = copy(e);
    return w0 + u * (copy((e + 1) % n_) - w0);
  }

  //! Moves output point v towards the mean of its neighbours, towards the
  //! apex of the equilateral triangle on its worst face's opposite edge (the
  //! mean misses where v sits on a neighbour's edge), or, on ring 2, towards
  //! its place in the strip of the full width; all the way, halfway or a
  //! quarter of the way, when that raises the smallest angle_quality of its
  //! faces by kSmoothGainSquared. True when it moved.
  bool smooth_vertex(int v) {
    double before = 1;
    Vec2d mean(0, 0), worst_apex(0, 0);
    int faces = 0, worst = w_.out_vf_start[v];
    for (int k = w_.out_vf_start[v]; k < w_.out_vf_start[v + 1]; ++k, ++faces) {
      const Tri& t = out_.triangles[w_.out_vf[k]];
      const int c = t[0] == v ? 0 : t[1] == v ? 1 : 2;
      const Vec3d& pa = out_.points[t[(c + 1) % 3]];
      const Vec3d& pb = out_.points[t[(c + 2) % 3]];
      const Vec2d a = xy(pa), b = xy(pb);
      mean += a + b;
      const double q = face_quality(w_.out_vf[k]);
      if (q < 0) return false;  // a face of its star folds already: not ours to fix
      if (q < before) before = q, worst = k, worst_apex = 0.5 * (a + b) + (0.5 * std::sqrt(3.0)) * perp(b - a);
    }
    // (The mean of all the faces' apices is the mean of the neighbours: v's
    // fan is closed, and the perpendiculars of its rim's edges sum to zero.)
    mean /= 2.0 * faces;
    Vec3d& p = out_.points[v];
    const Vec2d start = xy(p);
    // A ring-2 vertex also tries its place in the strip of the full width,
    // where a fold elsewhere along its region edge narrowed the strip.
    const int entry = w_.pos[v - n_];
    const bool narrowed = entry >= 0 && strip_narrowed(entry);
    const Vec2d wide = narrowed ? wide_place(entry) : start;
    const Vec3d start_image = surface_point(v);
    const double bound = kSmoothGainSquared * before;
    const int tri = w_.image_tri[v];  // where v's image lies: the trials use its affine map
    const int targets = narrowed ? 3 : 2;
    const Vec2d target_list[3] = {mean, worst_apex, wide};
    for (int ti = 0; ti < targets; ++ti) {
      const Vec2d& target = target_list[ti];
      for (const double step : {1.0, 0.5, 0.25}) {
        const Vec2d q = start + step * (target - start);
        if (!within_strip_width(v, q)) continue;
        p[0] = q[0];
        p[1] = q[1];
        bool exact = tri < 0;
        if (exact) {
          w_.image[v] = locate_on_surface(v);
        } else {
          exact = affine_image(tri, q, w_.image[v]);
        }
        if (!star_above(v, worst, bound)) continue;
        if (exact) return true;
        w_.image[v] = locate_on_surface(v);  // q left v's triangle: confirm on the surface itself
        if (star_above(v, worst, bound)) return true;
      }
    }
    p[0] = start[0];
    p[1] = start[1];
    w_.image[v] = start_image;
    return false;
  }

  //! See stitch.h (smooth_below_degrees): up to smooth_sweeps passes over the
  //! faces below the bound, each moving their movable vertices, until a pass
  //! moves none. O(faces) per pass, and the first pass finds none on most regions.
  void smooth_slivers() {
    if (!(params_.smooth_below_degrees > 0) || params_.smooth_sweeps <= 0) return;
    const double sin_bound = std::sin(params_.smooth_below_degrees * M_PI / 180);
    const double sin2_bound = sin_bound * sin_bound;
    const int np = static_cast<int>(out_.points.size());
    std::vector<char>& movable = w_.movable;
    movable.assign(np, 0);
    for (const int c : w_.band) movable[n_ + c] = 1;
    for (const int c : cut_.boundary) movable[n_ + c] = 1;
    if (!out_.point_over.empty()) {
      for (int v = n_; v < np; ++v) movable[v] &= !out_.point_over[v];
    }
    // Work lists of the movable vertices of the faces below the bound: all of
    // them first, then those around a vertex that moved. queued[v] is the
    // last sweep v was listed for.
    std::vector<int>& work = w_.work;
    std::vector<int>& next = w_.work_next;
    std::vector<int>& queued = w_.queued;
    queued.assign(np, -1);
    forget_images();
    work.clear();
    auto list_face = [&](const Tri& t, int sweep, std::vector<int>& list) {
      if (!below_bound(t, sin2_bound)) return;
      for (const int v : t) {
        if (movable[v] && queued[v] != sweep) queued[v] = sweep, list.push_back(v);
      }
    };
    // Only the stitch's own faces can be new slivers: the ring faces and the
    // cut faces it moved; the rest are the cut's, whose band is angle-bounded.
    for (const int fc : w_.moved_faces) list_face(out_.triangles[fc], 0, work);
    for (std::size_t f = cut_.triangles.size(); f < out_.triangles.size(); ++f) list_face(out_.triangles[f], 0, work);
    if (work.empty()) return;
    std::vector<int>& start = w_.out_vf_start;
    std::vector<int>& vf = w_.out_vf;
    vertex_faces(out_.triangles, np, start, vf, w_.next);
    w_.face_quality.assign(out_.triangles.size(), kQualityUnknown);
    for (int sweep = 1; sweep <= params_.smooth_sweeps && !work.empty(); ++sweep) {
      next.clear();
      for (const int v : work) {
        if (!smooth_vertex(v)) continue;
        for (int k = start[v]; k < start[v + 1]; ++k) {
          w_.face_quality[vf[k]] = kQualityUnknown;
          list_face(out_.triangles[vf[k]], sweep, next);
        }
      }
      work.swap(next);
    }
  }

  //! Where the deform puts output point v on the surface, ignoring its
  //! height: ring 1 at its region vertex, any other point at the image of its
  //! xy through the flattened triangles (ring 2 exactly; the band's shell
  //! base passes within the strip's width of it). The projection squashes
  //! triangles where the surface turns away from the site's tangent plane,
  //! so a strip that is well shaped in xy can be a sliver there.
  Vec3d locate_on_surface(int v) {
    if (v < n_) return region_.positions[region_.boundary[v]];
    return locator_.map_nearby(fit_.invert(xy(out_.points[v])), w_.image_tri[v]);
  }
  //! The image of proxy point q through the affine map of flattened
  //! triangle `tri` (extended beyond it); true when q lies in it, where that
  //! is locate_on_surface's image bit for bit.
  bool affine_image(int tri, const Vec2d& q, Vec3d& image) const {
    const Tri& t = region_.triangles[tri];
    Vec3d l;
    if (!barycentric(fit_.invert(q), region_.uv[t[0]], region_.uv[t[1]], region_.uv[t[2]], l)) {
      image = locator_.map(fit_.invert(q));
      return false;
    }
    image = interpolate(region_, t, l);
    return std::min({l[0], l[1], l[2]}) >= 0;
  }
  const Vec3d& surface_point(int v) {
    if (!w_.has_image[v]) w_.image[v] = locate_on_surface(v), w_.has_image[v] = 1;
    return w_.image[v];
  }
  //! Invalidates the images (the points moved); sized for every output point.
  void forget_images() {
    w_.image.resize(out_.points.size());
    w_.has_image.assign(out_.points.size(), 0);
  }

  //! Twice the area of the triangle of output points t on the surface, and
  //! the product of the squares of its two longer edges: the squared sine
  //! of its smallest angle is area2^2 / product (law of sines).
  struct SineTerms {
    double area2_squared, product;
  };
  static SineTerms sine_terms(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
    const double la = (b - c).sqrnorm(), lb = (c - a).sqrnorm(), lc = (a - b).sqrnorm();
    return {((b - a) % (c - a)).sqrnorm(), std::max({la * lb, lb * lc, lc * la})};
  }
  SineTerms sine_terms(const Tri& t) {
    surface_point(t[0]);
    surface_point(t[1]);
    surface_point(t[2]);
    return sine_terms(w_.image[t[0]], w_.image[t[1]], w_.image[t[2]]);
  }

  //! angle_quality of output face f, measured once while its points stay.
  double face_quality(int f) {
    double& q = w_.face_quality[f];
    if (q == kQualityUnknown) q = angle_quality(out_.triangles[f]);
    return q;
  }

  //! The squared sine of the smallest angle of the triangle of output points
  //! t on the surface, or -1 when it is not CCW in xy (exact).
  double angle_quality(const Tri& t) {
    surface_point(t[0]);
    surface_point(t[1]);
    surface_point(t[2]);
    return known_quality(t);
  }
  //! angle_quality where the images of t's points are known.
  double known_quality(const Tri& t) const {
    if (!ccw(out_.points[t[0]], out_.points[t[1]], out_.points[t[2]])) return -1;
    const SineTerms s = sine_terms(w_.image[t[0]], w_.image[t[1]], w_.image[t[2]]);
    return s.product > 0 ? s.area2_squared / s.product : -1;
  }

  //! Whether the triangle of output points t has an angle on the surface
  //! whose sine squared is below sin2_bound, or is not CCW in xy (in double:
  //! it only picks the faces to work on).
  bool below_bound(const Tri& t, double sin2_bound) {
    const Vec3d& a = out_.points[t[0]];
    const Vec3d& b = out_.points[t[1]];
    const Vec3d& c = out_.points[t[2]];
    if (!((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) > 0)) return true;
    const SineTerms s = sine_terms(t);
    return s.area2_squared < sin2_bound * s.product;
  }

  //! Sets ring 1 as the boundary (region index i at vertex i) and ring 2, and
  //! hands over the mesh.
  ScaleMesh take_result() {
    out_.boundary.resize(n_);
    out_.boundary_region_index.resize(n_);
    for (int i = 0; i < n_; ++i) out_.boundary[i] = out_.boundary_region_index[i] = i;
    out_.ring2.reserve(m_);
    for (const int v : cut_.boundary) out_.ring2.push_back(v + n_);
    return std::move(out_);
  }

  const ScaleMesh& cut_;
  const FlatRegion& region_;
  const Similarity2& fit_;
  const StitchParams& params_;
  Workspace& w_;
  const FlatLocator locator_;    // the deform's map of ring 2 onto the surface
  std::vector<Corner>& corner_;  // w_.corners: ring 1
  const int n_;                  // region boundary vertices (ring 1)
  const int m_;                  // cut-boundary entries (ring 2)
  const int np_;                 // cut points
  const bool uv_;                // the cut has face UVs
  double radius_ = 0;            // R: the mean distance of ring 1 from the site
  ScaleMesh out_;
};

}  // namespace

ScaleMesh stitch(const ScaleMesh& cut, const FlatRegion& region, const Similarity2& fit,
                 const StitchParams& params) {
  static thread_local Workspace ws;
  return Stitcher(cut, region, fit, params, ws).run();
}

}  // namespace scales
