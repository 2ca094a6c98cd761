// Proxy scale models (paper section 4; Fig. 7 examples, Fig. 1 four-prong,
// Fig. 11 genus-1 ring, Fig. 13 long and serrated spines) and the checks a
// user's proxy must pass.
//
// A built-in proxy is a flat skirt over a square [-R, R]^2 at z = 0 with one
// hole per raised part, meshed by CGAL's Delaunay refinement (min angle ~20.7
// deg) with a graded size bound, and lofts that rise from the hole rims:
// closed rings of a parametric surface P(t, angle), spaced by its own arc
// length and stitched by zip_rings, ending in an apex or in another hole's
// rim (the ring's arch, which makes the surface genus 1).
//
// The footprint is sized so that any region the fit (4.1) can meet, up to a
// 3:1 diamond (alpha > 0, Figs. 5-6) or a jagged Voronoi cell, still lies on
// the proxy once scaled to enclose the raised part (see footprint_for), and
// the skirt is fine next to the raised part, where the cut boundary usually
// runs, and coarser outward, where only elongated regions reach.

#include "engine/proxies/proxy.h"

#include "engine/core/errors.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/graded_mesh_criteria.h"
#include "engine/mesh/ring_zip.h"
#include "engine/mesh/triangle_soup.h"
#include "engine/mesh/validation.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_mesh_face_base_2.h>
#include <CGAL/Delaunay_mesh_size_criteria_2.h>
#include <CGAL/Delaunay_mesh_vertex_base_2.h>
#include <CGAL/Delaunay_mesher_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/convex_hull_2.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <list>
#include <map>
#include <mutex>
#include <numeric>
#include <sstream>

namespace scales {
namespace {

using Tri = std::array<int, 3>;
constexpr double kPi = M_PI;
constexpr double kTwoPi = 2.0 * M_PI;
// Skirt edge bound h(d) = min(kSkirtEdgeMax, kSkirtEdge + kSkirtGrowth d) at
// xy distance d from the raised part's convex hull: a cut boundary that hugs
// the raised part (hexagonal regions) crosses edges of 0.15 - 0.4, the tips
// of elongated regions far out cross coarse ones.
constexpr double kSkirtEdge = 0.15;     // next to the raised part (about 1/8 of a plate's width)
constexpr double kSkirtGrowth = 0.8;    // per unit of distance; below 1 keeps the grading smooth
constexpr double kSkirtEdgeMax = 1.0;   // far out, where only the tips of elongated regions reach
// An overhanging proxy's skin lies under its own overhang or its covering
// neighbour's: it only carries the deformation (a smooth shell). Twice the
// bound takes 9 % of the shingle fish's faces off; its smallest angle goes
// from 1.88 to 1.49 degrees, its 1st percentile from 12.8 to 12.6.
constexpr double kHiddenSkirtEdge = 2 * kSkirtEdge;
constexpr double kRaisedEdge = 0.09;    // loft edge target on the raised parts
constexpr double kMinEdge = 0.02;       // finest loft edge, near apexes
constexpr int kMinRing = 8;             // loft rings keep this many vertices until kMinEdge
// A shingle bends little along its length (its mid-line's slope changes by
// 1.2 tan(lift) over it): between its ends its rings lie twice the edge
// target apart, which takes a third of its triangles (and of the scales'
// cost downstream) off at a smallest angle of 28 degrees. Over the first and
// last kShingleEnds of t, where the cross-section turns upright and where it
// closes (its perimeter falls linearly over the last quarter of t), the
// spacing falls smoothly back to one edge (over the last fifth alone, the
// perimeter halved between two rings and left 11-degree triangles at the
// plate's edge target 0.13).
constexpr double kShingleRingSpacing = 2.0;
constexpr double kShingleEnds = 0.3;
// A 3:1 rhombus that encloses a disk of radius r about its centre reaches
// sqrt(10) r = 3.16 r from it; the footprint reaches kReach r, the rest being
// room for jagged cells, the fit's moves and its margin.
constexpr double kReach = 3.6;

using Soup = TriangleSoup;

// -------------------------------------------------------------------- lofts

//! A surface P(t, angle), t in [0, 1]; angle in [0, 2 pi) runs round a ring.
using Surface = std::function<Vec3d(double t, double angle)>;
//! A closed curve c(angle) in the xy-plane.
using Curve2 = std::function<Vec2d(double angle)>;

//! The local edge target of a ring of perimeter `perimeter`, at most `edge`.
double ring_edge(double perimeter, double edge = kRaisedEdge) {
  return std::clamp(perimeter / kMinRing, kMinEdge, edge);
}

//! Angles of `n` points at equal arc length along c over [a0, a1) (sampled
//! at `samples` angles), the first at `offset` (in [0, 1)) of a step.
template <class PointAt>
std::vector<double> equal_arc_angles_between(PointAt c, int n, double a0, double a1, int samples, double offset) {
  std::vector<double> arc(samples + 1, 0.0);
  auto prev = c(a0);
  for (int i = 1; i <= samples; ++i) {
    const auto p = c(a0 + (a1 - a0) * i / samples);
    arc[i] = arc[i - 1] + (p - prev).norm();
    prev = p;
  }
  std::vector<double> angles(n);
  for (int k = 0; k < n; ++k) {
    const double s = (k + offset) * arc.back() / n;
    const auto it = std::upper_bound(arc.begin(), arc.end(), s);
    const int i = std::clamp(static_cast<int>(it - arc.begin()) - 1, 0, samples - 1);
    const double w = arc[i + 1] > arc[i] ? (s - arc[i]) / (arc[i + 1] - arc[i]) : 0.0;
    angles[k] = a0 + (a1 - a0) * (i + w) / samples;
  }
  return angles;
}

//! Angles of `n` points at equal arc length along the closed curve c, the
//! first at `offset` (in [0, 1)) of a step.
template <class PointAt>
std::vector<double> equal_arc_angles(PointAt c, int n, double offset) {
  return equal_arc_angles_between(c, n, 0.0, kTwoPi, 720, offset);
}

template <class PointAt>
double perimeter(PointAt c) {
  constexpr int kSamples = 180;
  double len = 0;
  for (int i = 0; i < kSamples; ++i) len += (c(kTwoPi * (i + 1) / kSamples) - c(kTwoPi * i / kSamples)).norm();
  return len;
}

//! How a loft places each ring's vertices (see loft).
enum class RingSampling { staggered, on_rims };

//! Adds the rings of P for 0 < t < 1 and stitches start -> rings -> end, or
//! -> the apex P(1, .) when `end` is null. Rings are spaced so that the step
//! between them, measured along P at the angle where it is longest, matches
//! spacing(t) times the local edge target (1 when not given); each ring gets
//! vertices at that target spacing. The target is at most `edge`.
//! Rings are staggered (every other starts half a step on), or, for thin
//! plates whose rims lie at the angles 0 and pi, `on_rims`: every ring has a
//! multiple of 4 vertices, half of them on each side of the plate, and a
//! vertex at 0, pi/2 (a keel), pi and 3 pi / 2, so that the rims and ridges
//! are edges, not zigzags.
//! \pre P(0, .) runs along `start` with its angles; P(1, .) along `end`.
void loft(Soup& soup, const Surface& P, const AngularRing& start, const AngularRing* end,
          RingSampling sampling = RingSampling::staggered, const std::function<double(double)>& spacing = {},
          double edge = kRaisedEdge) {
  constexpr int kSteps = 400, kAngles = 96;
  std::vector<double> length(kSteps + 1, 0.0);  // cumulative steps in units of the local edge target
  auto edge_at = [&](double t) { return ring_edge(perimeter([&](double a) { return P(t, a); }), edge); };
  double prev_edge = edge_at(0.0);
  for (int i = 0; i < kSteps; ++i) {
    const double t0 = static_cast<double>(i) / kSteps, t1 = static_cast<double>(i + 1) / kSteps;
    double step = 0;
    for (int j = 0; j < kAngles; ++j) {
      const double a = kTwoPi * j / kAngles;
      step = std::max(step, (P(t1, a) - P(t0, a)).norm());
    }
    const double next_edge = edge_at(t1);
    length[i + 1] = length[i] + step / ((spacing ? spacing(0.5 * (t0 + t1)) : 1.0) * std::min(prev_edge, next_edge));
    prev_edge = next_edge;
  }
  const int bands = std::max(1, static_cast<int>(std::lround(length.back())));

  AngularRing previous = start;
  for (int k = 1; k < bands; ++k) {
    // Invert the cumulative length for ring k.
    const double target = length.back() * k / bands;
    const auto it = std::upper_bound(length.begin(), length.end(), target);
    const int i = std::clamp(static_cast<int>(it - length.begin()) - 1, 0, kSteps - 1);
    const double w = (target - length[i]) / (length[i + 1] - length[i]);
    const double t = (i + w) / kSteps;
    auto ring_point = [&](double a) { return P(t, a); };
    const double per = perimeter(ring_point);
    const int n = std::max(3, static_cast<int>(std::lround(per / ring_edge(per, edge))));
    AngularRing ring;
    if (sampling == RingSampling::staggered) {
      ring.angles = equal_arc_angles(ring_point, n, 0.5 * (k % 2));
    } else {
      const int quarter = std::max(1, (n + 2) / 4);
      for (int side = 0; side < 4; ++side) {
        const double a0 = 0.5 * kPi * side;
        for (double a : equal_arc_angles_between(ring_point, quarter, a0, a0 + 0.5 * kPi, 360, 0.0)) ring.angles.push_back(a);
      }
    }
    for (double a : ring.angles) ring.ids.push_back(soup.add(P(t, a)));
    zip_rings(ring, previous, soup.tris);
    previous = std::move(ring);
  }
  if (end) {
    zip_rings(*end, previous, soup.tris);
  } else {
    AngularRing apex;
    apex.ids = {soup.add(P(1.0, 0.0))};
    apex.angles = {0.0};
    zip_rings(apex, previous, soup.tris);
  }
}

// -------------------------------------------------------------------- skirt

//! A hole of the skirt, where a loft starts or ends: its rim curve (the loft's
//! P at t = 0 or 1, in xy) and a point inside it.
struct Hole {
  Curve2 rim;
  Vec2d inside;
  double edge = kRaisedEdge;  //!< the rim's sampling: the raised part's edge target
};

struct VertexInfo {
  int hole = -1;       // the hole whose rim this input vertex samples; -1 otherwise
  double angle = 0;    // its rim angle
  int index = -1;      // its index in the soup
};

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Delaunay_mesh_vertex_base_2<Kernel, CGAL::Triangulation_vertex_base_with_info_2<VertexInfo, Kernel>>;
using Fb = CGAL::Delaunay_mesh_face_base_2<Kernel>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Kernel, CGAL::Triangulation_data_structure_2<Vb, Fb>>;

//! The footprint [-half_width, half_width]^2 and the skirt's size bound over it.
struct SkirtLayout {
  double half_width = 1.0;
  //! The convex hull in xy (CCW) of the raised part that the fit keeps
  //! within the cell (all of it but for an overhanging proxy's part above
  //! reach_above); empty: the bound is kSkirtEdge everywhere.
  std::vector<Vec2d> raised_hull;
  //! Only for an overhanging proxy: the hull of its base, where the raised
  //! part meets the skirt. The skirt under the raised part, between the base
  //! and the raised hull's boundary (where the cut runs), is hidden and only
  //! carries the deformation: it coarsens away from both.
  std::vector<Vec2d> base_hull;

  //! xy distance from p to the boundary of the convex polygon `hull`, and
  //! whether p is inside it.
  static double to_boundary(const std::vector<Vec2d>& hull, const Vec2d& p, bool& inside) {
    inside = true;
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const Vec2d& a = hull[i];
      const Vec2d e = hull[(i + 1) % hull.size()] - a;
      const Vec2d w = p - a;
      inside = inside && e[0] * w[1] - e[1] * w[0] >= 0;
      const double t = std::clamp((w | e) / e.sqrnorm(), 0.0, 1.0);
      d = std::min(d, (w - t * e).norm());
    }
    return d;
  }
  //! The distance the grading grows with: from the raised hull (0 inside
  //! it), but inside it, for an overhanging proxy, from its boundary or the
  //! base, whichever is nearer.
  double distance(const Vec2d& p) const {
    if (raised_hull.size() < 3) return 0.0;
    bool inside = false, in_base = false;
    const double edge = to_boundary(raised_hull, p, inside);
    if (!inside) return edge;
    if (base_hull.size() < 3) return 0.0;
    const double base = to_boundary(base_hull, p, in_base);
    return std::min(edge, in_base ? 0.0 : base);
  }
  //! The skirt's edge bound at p: fine by the raised part (kHiddenSkirtEdge
  //! for an overhanging proxy, which alone has a base hull), coarser outward.
  double edge_bound(const Vec2d& p) const {
    const double near = base_hull.size() < 3 ? kSkirtEdge : kHiddenSkirtEdge;
    return std::min(kSkirtEdgeMax, near + kSkirtGrowth * distance(p));
  }
};

//! Meshes the layout's square minus the holes, lifts it by z = height(x, y)
//! (0 on the rim of the square) and returns each hole's rim as an angular ring.
//! Delaunay refinement may split rim segments; those points take the angle
//! interpolated along the rim between the sampled neighbours.
std::vector<AngularRing> skirt(Soup& soup, const std::vector<Hole>& holes,
                               const std::function<double(double, double)>& height, const SkirtLayout& layout) {
  Cdt cdt;
  auto insert_loop = [&](const std::vector<Vec2d>& pts, int hole, const std::vector<double>& angles) {
    std::vector<Cdt::Vertex_handle> vs;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      auto v = cdt.insert(Kernel::Point_2(pts[i][0], pts[i][1]));
      if (hole >= 0) v->info().hole = hole, v->info().angle = angles[i];
      vs.push_back(v);
    }
    for (std::size_t i = 0; i < vs.size(); ++i) cdt.insert_constraint(vs[i], vs[(i + 1) % vs.size()]);
  };
  // The square, each side cut evenly at the finest bound along it.
  const double r = layout.half_width;
  const Vec2d corners[4] = {{-r, -r}, {r, -r}, {r, r}, {-r, r}};
  std::vector<Vec2d> square;
  for (int s = 0; s < 4; ++s) {
    const Vec2d a = corners[s], b = corners[(s + 1) % 4];
    double h = kSkirtEdgeMax;
    for (int i = 0; i <= 16; ++i) h = std::min(h, layout.edge_bound(a + (b - a) * (i / 16.0)));
    const int n = static_cast<int>(std::ceil(2 * r / h));
    for (int i = 0; i < n; ++i) {
      const double w = static_cast<double>(i) / n;
      // Exact on the side: one coordinate is copied, not interpolated.
      Vec2d p = a * (1 - w) + b * w;
      if (a[0] == b[0]) {
        p[0] = a[0];
      } else {
        p[1] = a[1];
      }
      square.push_back(p);
    }
  }
  insert_loop(square, -1, {});
  // The holes, sampled at the raised parts' edge target.
  std::list<Kernel::Point_2> seeds;
  for (std::size_t h = 0; h < holes.size(); ++h) {
    const Curve2& rim = holes[h].rim;
    const double per = perimeter(rim);
    const int n = std::max(8, static_cast<int>(std::lround(per / holes[h].edge)));
    const std::vector<double> angles = equal_arc_angles(rim, n, 0.0);
    std::vector<Vec2d> pts;
    for (double a : angles) pts.push_back(rim(a));
    insert_loop(pts, static_cast<int>(h), angles);
    seeds.emplace_back(holes[h].inside[0], holes[h].inside[1]);
  }
  const auto size_at = [&layout](double x, double y) { return layout.edge_bound(Vec2d(x, y)); };
  CGAL::refine_Delaunay_mesh_2(cdt, seeds.begin(), seeds.end(),
                               GradedSizeCriteria<Cdt, decltype(size_at)>(0.125, size_at));

  // Faces in the domain, CCW seen from +z; vertices numbered as first met.
  std::vector<Cdt::Vertex_handle> vertex_of;  // soup index - first -> vertex
  const int first = static_cast<int>(soup.points.size());
  const std::size_t first_tri = soup.tris.size();
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    if (!f->is_in_domain()) continue;
    Tri t;
    for (int k = 0; k < 3; ++k) {
      auto v = f->vertex(k);
      if (v->info().index < 0) {
        const auto& p = v->point();
        v->info().index = soup.add(Vec3d(p.x(), p.y(), height(p.x(), p.y())));
        vertex_of.push_back(v);
      }
      t[k] = v->info().index;
    }
    soup.tris.push_back(t);
  }

  // Rims: walk each hole's loop of boundary edges (edges of one domain face).
  std::map<std::pair<int, int>, int> directed;
  for (std::size_t f = first_tri; f < soup.tris.size(); ++f) {
    const Tri& t = soup.tris[f];
    for (int k = 0; k < 3; ++k) directed[{t[k], t[(k + 1) % 3]}] = 1;
  }
  std::map<int, int> next_on_boundary;
  for (const auto& [e, one] : directed) {
    if (!directed.count({e.second, e.first})) next_on_boundary[e.first] = e.second;
  }
  std::vector<AngularRing> rims(holes.size());
  std::vector<char> done(holes.size(), 0);
  for (const auto& [start, unused] : next_on_boundary) {
    const auto& info = vertex_of[start - first]->info();
    if (info.hole < 0 || done[info.hole]) continue;
    done[info.hole] = 1;
    std::vector<int> loop;
    for (int v = start; loop.empty() || v != start; v = next_on_boundary.at(v)) loop.push_back(v);
    // Angles: sampled vertices keep theirs, split points interpolate by distance.
    const int n = static_cast<int>(loop.size());
    std::vector<double> angle(n);
    std::vector<int> known;
    for (int i = 0; i < n; ++i) {
      if (vertex_of[loop[i] - first]->info().hole == info.hole) known.push_back(i);
    }
    auto xy_dist = [&](int i, int j) {
      const Vec3d d = soup.points[loop[i]] - soup.points[loop[j]];
      return std::hypot(d[0], d[1]);
    };
    for (std::size_t q = 0; q < known.size(); ++q) {
      const int i0 = known[q], i1 = known[(q + 1) % known.size()];
      const double a0 = vertex_of[loop[i0] - first]->info().angle;
      const double a1 = vertex_of[loop[i1] - first]->info().angle;
      const double turn = std::remainder(a1 - a0, kTwoPi);
      double total = 0;
      for (int i = i0; i != i1; i = (i + 1) % n) total += xy_dist(i, (i + 1) % n);
      angle[i0] = a0;
      double run = 0;
      for (int i = i0; (i + 1) % n != i1; i = (i + 1) % n) {
        run += xy_dist(i, (i + 1) % n);
        const double a = a0 + turn * run / total;
        angle[(i + 1) % n] = a - kTwoPi * std::floor(a / kTwoPi);
      }
    }
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return angle[a] < angle[b]; });
    AngularRing& rim = rims[info.hole];
    for (int i : order) rim.ids.push_back(loop[i]), rim.angles.push_back(angle[i]);
  }
  for (std::size_t h = 0; h < holes.size(); ++h) {
    if (!done[h]) throw InternalError("built-in proxy: the rim of skirt hole " + std::to_string(h) + " was lost");
  }
  return rims;
}

double flat(double, double) { return 0.0; }

// ------------------------------------------------------------------ proxies

Proxy finish(const std::string& name, const Soup& soup, int genus) {
  Proxy proxy;
  proxy.name = name;
  proxy.genus = genus;
  proxy.mesh = to_mesh(soup, "built-in proxy '" + name + "'");
  TriMesh& mesh = proxy.mesh;
  // Planar UVs, per corner: the central tile [-1, 1]^2, which holds the raised
  // part, onto [0, 1]^2; the outer skirt runs past [0, 1] (skin, not scale).
  mesh.request_halfedge_texcoords2D();
  for (auto h : mesh.halfedges()) {
    const Vec3d& p = mesh.point(mesh.to_vertex_handle(h));
    mesh.set_texcoord2D(h, Vec2d(0.5 * (p[0] + 1.0), 0.5 * (p[1] + 1.0)));
  }
  proxy.has_uv = true;
  return proxy;
}

Curve2 ellipse(Vec2d centre, double a, double b) {
  return [=](double t) { return Vec2d(centre[0] + a * std::cos(t), centre[1] + b * std::sin(t)); };
}

//! An overlapping fish scale: a shingle over an ellipse that rises gently
//! from its -y end to a crest near +y and falls back to the skirt at +y; a
//! shear y += lean * z tilts the crest back over the next scale.
Proxy plate(const SkirtLayout& layout) {
  const Vec2d c(0, -0.1);
  const double a = 0.58, b = 0.72, height = 0.22, lean = 0.6;
  // z = k (1 - r^2) ((1 + v) / 2)^1.5 over the unit disk peaks at v = r = 3/7.
  const double crest = (1.0 - 9.0 / 49.0) * std::pow(5.0 / 7.0, 1.5);
  Soup soup;
  const auto rims = skirt(soup, {{ellipse(c, a, b), c}}, flat, layout);
  loft(soup, [=](double t, double q) {
    const double r = 1.0 - t, u = r * std::cos(q), v = r * std::sin(q);
    const double z = height / crest * (1.0 - r * r) * std::pow(0.5 * (1.0 + v), 1.5);
    return Vec3d(a * u, c[1] + b * v + lean * z, z);
  }, rims[0], nullptr);
  return finish("plate", soup, 0);
}

//! A cone on an ellipse, its apex leaning to +y.
Proxy spike(const SkirtLayout& layout) {
  const Vec2d c(0, -0.05);
  const double a = 0.24, b = 0.32;
  const Vec3d apex(0, 0.1, 0.75);
  Soup soup;
  const auto rims = skirt(soup, {{ellipse(c, a, b), c}}, flat, layout);
  loft(soup, [=](double t, double q) {
    const Vec3d base(c[0] + a * std::cos(q), c[1] + b * std::sin(q), 0.0);
    return base * (1.0 - t) + apex * t;
  }, rims[0], nullptr);
  return finish("spike", soup, 0);
}

//! A tall thin spine on an axis tilted back towards +y (horizontal slices).
Proxy spine_long(const SkirtLayout& layout) {
  const Vec2d c(0, -0.35);
  const double a = 0.13, b = 0.3, height = 1.3, sweep = 0.75;
  Soup soup;
  const auto rims = skirt(soup, {{ellipse(c, a, b), c}}, flat, layout);
  loft(soup, [=](double t, double q) {
    // The blade-like base section turns round towards the tip, so that the
    // apex is not a needle (a cone's apex angles sum to 2 pi sin(half-angle)).
    const double r = 1.0 - t, w = std::pow(t, 1.5), rx = r * (a + (b - a) * 0.5 * w), ry = r * (b + (a - b) * 0.5 * w);
    return Vec3d(rx * std::cos(q), c[1] + sweep * t + ry * std::sin(q), height * t);
  }, rims[0], nullptr);
  return finish("spine_long", soup, 0);
}

//! A shorter blade-like spine whose back (+y) edge carries saw teeth.
Proxy spine_serrated(const SkirtLayout& layout) {
  const Vec2d c(0, -0.3);
  const double a = 0.085, b = 0.36, height = 0.8, sweep = 0.3, tooth = 0.13;
  const int teeth = 4;
  Soup soup;
  const auto rims = skirt(soup, {{ellipse(c, a, b), c}}, flat, layout);
  loft(soup, [=](double t, double q) {
    const double r = 1.0 - t, w = std::pow(t, 1.5), rx = r * (a + (b - a) * 0.5 * w), ry = r * (b + (a - b) * 0.5 * w);
    // Each tooth grows slowly with height and falls back fast: points up and back.
    const double u = teeth * t - std::floor(teeth * t);
    const double saw = u < 0.7 ? u / 0.7 : (1.0 - u) / 0.3;
    const double back = std::pow(std::max(0.0, std::sin(q)), 6.0);
    const double extra = tooth * saw * std::sqrt(r) * back;
    return Vec3d(rx * std::cos(q), c[1] + sweep * t * t + ry * std::sin(q) + extra, height * t);
  }, rims[0], nullptr);
  return finish("spine_serrated", soup, 0);
}

//! Paper Fig. 1: a low dome with four horns that lean back and out.
Proxy four_prong(const SkirtLayout& layout) {
  const double a = 0.62, b = 0.78, dome = 0.16, foot = 0.1, rise = 0.4;
  auto height = [=](double x, double y) {
    const double r2 = (x / a) * (x / a) + (y / b) * (y / b);
    return r2 < 1.0 ? dome * (1.0 - r2) * (1.0 - r2) : 0.0;
  };
  const Vec2d feet[4] = {{-0.23, -0.25}, {0.23, -0.25}, {-0.23, 0.3}, {0.23, 0.3}};
  std::vector<Hole> holes;
  for (const Vec2d& f : feet) holes.push_back({ellipse(f, foot, foot), f});
  Soup soup;
  const auto rims = skirt(soup, holes, height, layout);
  for (int k = 0; k < 4; ++k) {
    const Vec2d f = feet[k];
    const Vec3d base(f[0], f[1], height(f[0], f[1]));
    const double out = f[0] < 0 ? -0.1 : 0.1;
    loft(soup, [=](double t, double q) {
      const double x = f[0] + foot * std::cos(q), y = f[1] + foot * std::sin(q);
      const Vec3d rim(x, y, height(x, y));
      const Vec3d axis = base + Vec3d(out * t, 0.12 * t * t, rise * t);
      return axis + (rim - base) * (1.0 - t);
    }, rims[k], nullptr);
  }
  return finish("four_prong", soup, 0);
}

//! Paper Fig. 11: a genus-1 scale, a strap arching over the skirt from one
//! foot to the other along y, with a hole under it.
Proxy ring(const SkirtLayout& layout) {
  const double feet = 0.42, arch = 0.5, wide = 0.2, thick = 0.13;
  // The strap's cross-section moves along the arch (0, -feet cos, arch sin),
  // turning with it; at t = 1 it runs the foot at +y the other way round.
  const Surface strap = [=](double t, double q) {
    const double phi = kPi * t;
    const Vec3d centre(0, -feet * std::cos(phi), arch * std::sin(phi));
    const Vec3d tangent = Vec3d(0, feet * std::sin(phi), arch * std::cos(phi)).normalized();
    const Vec3d normal(0, tangent[2], -tangent[1]);
    Vec3d p = centre + Vec3d(wide * std::cos(q), 0, 0) + normal * (thick * std::sin(q));
    if (t == 0.0 || t == 1.0) p[2] = 0.0;  // the feet lie exactly on the skirt
    return p;
  };
  auto foot = [&](double t) {
    return Curve2([=](double q) {
      const Vec3d p = strap(t, q);
      return Vec2d(p[0], p[1]);
    });
  };
  Soup soup;
  const auto rims = skirt(soup, {{foot(0.0), Vec2d(0, -feet)}, {foot(1.0), Vec2d(0, feet)}}, flat, layout);
  loft(soup, strap, rims[0], &rims[1]);
  return finish("ring", soup, 1);
}

//! The shape of an imbricate scale (shingle, keeled_shingle), in proxy units
//! (a plate's cell is about 1.2 across); see builtin_proxy_params for each.
struct ShingleShape {
  double length = 1.6;     //!< along x, from the anchored front edge to the free rear tip
  double width = 0.62;     //!< half width across (y)
  double overhang = 0.3;   //!< fraction of the length that may lie past the scale's cell
  double lift_deg = 14;    //!< angle of the chord from the anchor to the rear tip
  double thickness = 0.1;  //!< of the plate at its anchor; it thins towards the tip
  double rim = 0.5;        //!< the free rim's cross-section: 0.5 elliptic, smaller blunter
  double keel = 0;         //!< height of a ridge along the top's centre line (0: none)
  double point = 0.7;      //!< outline exponent: 0.5 round (cycloid), 1 pointed (ctenoid/snake)
  double edge = 0.13;      //!< the plate's edge target: nearly flat across, it needs less than the bumps' kRaisedEdge
};

//! The plate's geometry as the loft's surface P(t, q): t runs from the
//! anchor (u = 0, the slot in the skirt) to the rear tip (u = 1), q round the
//! cross-section (top for sin q > 0). The mid-line rises steeply from the
//! slot and flattens towards the tip (slopes 1.6 and 0.4 times the chord's),
//! so that the rear lies low over the next scale's front, which rises
//! steeply: stacked rows clear each other by about the row spacing times the
//! difference of those slopes. The cross-section's plane turns from the
//! skirt's (at the slot, so the rim lies at z = 0) to the mid-line's normal
//! over the first fifth of the length.
class Shingle {
public:
  explicit Shingle(const ShingleShape& s)
      : s_(s), front_(-0.5 * (1.0 - s.overhang) * s.length), steep_(1.6 * std::tan(s.lift_deg * kPi / 180)),
        gentle_(0.4 * std::tan(s.lift_deg * kPi / 180)) {}

  //! Height of the mid-line at u.
  double mid_z(double u) const { return s_.length * (steep_ * u - 0.5 * (steep_ - gentle_) * u * u); }
  //! The height above which the plate may reach past its cell: that of its
  //! underside where the overhanging part begins, so that the part the fit
  //! keeps within the cell ends there.
  double reach_above() const {
    const double u = 1.0 - s_.overhang;
    return std::max(0.5 * mid_z(u), mid_z(u) - 0.5 * s_.thickness * taper(u));
  }
  //! The slot's centre in xy, inside the skirt's hole.
  Vec2d anchor() const { return Vec2d(front_, 0); }

  Vec3d operator()(double t, double q) const {
    // u(t) makes the width fall linearly in t at the tip (w ~ (1 - u)^point
    // there): the loft's last rings then close evenly instead of in slivers.
    const double u = 1 - std::pow(1 - t, 1 / s_.point);
    const double slope = steep_ * (1 - u) + gentle_ * u;
    const double w = half_width(u), thin = taper(u);
    // The cross-section turns upright over `turn` of the length, slower when
    // the plate rises little for its thickness, and never so far that its
    // underside dips below the skirt.
    const double turn = std::clamp(1.5 * (s_.thickness + s_.keel) / (s_.length * steep_), kTurn, 0.6);
    const double upright = smoothstep(std::min(1.0, u / turn)) * (0.5 * kPi - std::atan(slope));
    const double lowest = 0.9 * mid_z(u) / (0.5 * s_.thickness * thin);
    const double beta = std::min(upright, std::asin(std::min(1.0, lowest)));
    const Vec3d across(-std::cos(beta), 0, std::sin(beta));  // thickness direction
    const double v = std::cos(q), side = std::sin(q);
    double offset = 0.5 * s_.thickness * thin * signed_power(side, s_.rim);
    if (side > 0) offset += s_.keel * thin * sq(1 - std::abs(v)) * side;
    Vec3d p(front_ + u * s_.length, w * v, mid_z(u));
    p += offset * across;
    if (t == 0.0) p[2] = 0.0;  // the rim lies exactly on the skirt
    return p;
  }

private:
  //! The outline: an ellipse about u = kCentre across the length, cut off by
  //! the slot in front; `point` = 1 makes the rear end a point.
  double half_width(double u) const {
    const double e = (u - kCentre) / (1 - kCentre);
    return s_.width * std::pow(std::max(0.0, 1 - e * e), s_.point);
  }
  //! The thickness falls to 0 with the width at the tip.
  double taper(double u) const { return std::min(1.0, std::sqrt(half_width(u) / half_width(0.0))); }

  static constexpr double kCentre = 0.35;  // the outline's widest point, as a fraction of the length
  static constexpr double kTurn = 0.2;     // the cross-section has turned upright by this fraction
  static double sq(double x) { return x * x; }
  static double smoothstep(double x) { return x * x * (3 - 2 * x); }
  static double signed_power(double x, double p) { return std::copysign(std::pow(std::abs(x), p), x); }

  ShingleShape s_;
  double front_, steep_, gentle_;
};

Proxy shingle(const SkirtLayout& layout, const std::string& name, const ShingleShape& shape) {
  const Shingle plate(shape);
  Soup soup;
  const auto rims = skirt(soup, {{[&](double q) {
                                    const Vec3d p = plate(0.0, q);
                                    return Vec2d(p[0], p[1]);
                                  },
                                  plate.anchor(), shape.edge}},
                          flat, layout);
  const auto spacing = [](double t) {
    const double x = std::clamp(std::min(t, 1 - t) / kShingleEnds, 0.0, 1.0);
    return 1 + (kShingleRingSpacing - 1) * x * x * (3 - 2 * x);
  };
  loft(soup, plate, rims[0], nullptr, RingSampling::on_rims, spacing, shape.edge);
  Proxy proxy = finish(name, soup, 0);
  proxy.reach_above = plate.reach_above();
  return proxy;
}

// ---------------------------------------------------------------- footprint

//! The skirt layout for a proxy whose raised part is that of `mesh` (its
//! faces with a vertex above z = 0). The rule: with c the raised part's
//! area centroid in xy (where the fit first puts a region's centroid) and r
//! the largest xy distance from c to the raised part, the footprint is
//! [-R, R]^2 with R = max(|c_x|, |c_y|) + kReach r. A region scaled about c
//! to enclose the disk of radius r stays within (its outer radius / its inner
//! radius) r of c: sqrt(10) = 3.16 for a 3:1 rhombus, 1.15 for a hexagon.
SkirtLayout footprint_for(const Proxy& proxy) {
  const TriMesh& mesh = proxy.mesh;
  const bool overhangs = std::isfinite(proxy.reach_above);
  Vec2d c(0, 0);
  double area = 0;
  std::vector<Vec2d> raised;
  std::vector<Kernel::Point_2> kept, base;
  for (auto f : mesh.faces()) {
    Vec3d p[3];
    int k = 0;
    bool up = false;
    for (auto v : mesh.fv_range(f)) p[k] = mesh.point(v), up = up || p[k][2] > 0, ++k;
    if (!up) continue;
    const double a = 0.5 * ((p[1] - p[0]) % (p[2] - p[0])).norm();
    const Vec3d m = (p[0] + p[1] + p[2]) / 3.0;
    c += a * Vec2d(m[0], m[1]);
    area += a;
    for (const Vec3d& q : p) {
      raised.emplace_back(q[0], q[1]);
      if (q[2] <= proxy.reach_above) kept.emplace_back(q[0], q[1]);
      if (overhangs && q[2] <= 0) base.emplace_back(q[0], q[1]);
    }
  }
  if (!(area > 0)) throw InternalError("built-in proxy: no raised part to size the footprint by");
  c /= area;
  double r = 0;
  for (const Vec2d& p : raised) r = std::max(r, (p - c).norm());

  SkirtLayout layout;
  // Rounded up to 0.05: plain numbers in the files and the docs.
  layout.half_width = std::ceil(20.0 * (std::max(std::abs(c[0]), std::abs(c[1])) + kReach * r)) / 20.0;
  auto hull_of = [](const std::vector<Kernel::Point_2>& pts) {
    std::vector<Kernel::Point_2> hull;
    CGAL::convex_hull_2(pts.begin(), pts.end(), std::back_inserter(hull));  // CCW
    std::vector<Vec2d> out;
    for (const auto& p : hull) out.emplace_back(p.x(), p.y());
    return out;
  };
  layout.raised_hull = hull_of(kept);
  layout.base_hull = hull_of(base);
  return layout;
}

using Builder = std::function<Proxy(const SkirtLayout&)>;

//! Two passes: the first, on the unit square with a uniform skirt, measures
//! the raised part (which depends on the rims alone); the second lays the
//! graded skirt out around it.
Proxy build(const Builder& builder) { return builder(footprint_for(builder(SkirtLayout{}))); }

ShapeParam real_param(const std::string& name, double def, double lo, double hi, bool lo_exclusive,
                      const std::string& doc) {
  return {name, def, lo, hi, lo_exclusive, false, doc};
}

//! The parameters shingle and keeled_shingle share (ShingleShape's fields).
std::vector<ShapeParam> shingle_params(const ShingleShape& d) {
  return {real_param("length", d.length, 0.4, 4.0, false, "from the anchored front edge to the free rear tip, along x (a cell is about 1.2)"),
          real_param("width", d.width, 0.1, 2.0, false, "half width across (y)"),
          real_param("overhang", d.overhang, 0.0, 0.7, false,
                     "fraction of the length that may lie past the scale's cell, over the next scale"),
          real_param("lift_deg", d.lift_deg, 2.0, 40.0, false, "angle from the anchor to the rear tip, degrees"),
          real_param("thickness", d.thickness, 0.01, 0.3, false, "of the plate at its anchor; it thins towards the tip"),
          real_param("rim", d.rim, 0.1, 1.0, false, "roundness of the free rim: 0.5 elliptic, smaller blunter"),
          real_param("keel", d.keel, 0.0, 0.3, false, "height of a ridge along the top's centre line (0: none)"),
          real_param("point", d.point, 0.3, 1.5, false, "outline exponent: 0.5 round (a cycloid fish scale), 1 pointed"),
          real_param("edge", d.edge, 0.04, 0.3, false,
                     "edge length the plate is meshed at (proxy units); smaller for close-ups without subdivision")};
}

ShingleShape keeled_defaults() {
  ShingleShape d;
  d.length = 1.7;
  d.width = 0.5;
  d.lift_deg = 12;
  d.keel = 0.05;
  d.point = 1.0;
  return d;
}

ShingleShape shingle_shape(const std::map<std::string, double>& v) {
  ShingleShape s;
  s.length = v.at("length");
  s.width = v.at("width");
  s.overhang = v.at("overhang");
  s.lift_deg = v.at("lift_deg");
  s.thickness = v.at("thickness");
  s.rim = v.at("rim");
  s.keel = v.at("keel");
  s.point = v.at("point");
  s.edge = v.at("edge");
  return s;
}

// ------------------------------------------------------------------- checks

std::string position(const Vec3d& p) {
  std::ostringstream s;
  s << "(" << p[0] << ", " << p[1] << ", " << p[2] << ")";
  return s.str();
}

//! Boundary loops as lists of boundary halfedges.
std::vector<std::vector<HalfedgeHandle>> boundary_loops(const TriMesh& mesh) {
  std::vector<std::vector<HalfedgeHandle>> loops;
  std::vector<char> seen(mesh.n_halfedges(), 0);
  for (auto h : mesh.halfedges()) {
    if (!mesh.is_boundary(h) || seen[h.idx()]) continue;
    std::vector<HalfedgeHandle> loop;
    for (auto c = h; !seen[c.idx()]; c = mesh.next_halfedge_handle(c)) {
      seen[c.idx()] = 1;
      loop.push_back(c);
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

int count_components(const TriMesh& mesh) {
  std::vector<char> seen(mesh.n_faces(), 0);
  int components = 0;
  std::vector<FaceHandle> stack;
  for (auto f : mesh.faces()) {
    if (seen[f.idx()]) continue;
    ++components;
    seen[f.idx()] = 1;
    stack.assign(1, f);
    while (!stack.empty()) {
      const auto g = stack.back();
      stack.pop_back();
      for (auto n : mesh.ff_range(g)) {
        if (!seen[n.idx()]) seen[n.idx()] = 1, stack.push_back(n);
      }
    }
  }
  return components;
}

}  // namespace

Proxy make_lofted_proxy(const std::string& name, const std::vector<RaisedPart>& parts, double half_width) {
  auto make = [&](const SkirtLayout& layout) {
    std::vector<Hole> holes;
    for (const RaisedPart& part : parts) {
      const auto surface = part.surface;
      holes.push_back({[surface](double a) {
                         const Vec3d p = surface(0.0, a);
                         return Vec2d(p[0], p[1]);
                       },
                       part.inside});
    }
    Soup soup;
    const auto rims = skirt(soup, holes, flat, layout);
    for (std::size_t k = 0; k < parts.size(); ++k) loft(soup, parts[k].surface, rims[k], nullptr);
    return finish(name, soup, 0);
  };
  SkirtLayout layout = footprint_for(make(SkirtLayout{half_width, {}, {}}));
  layout.half_width = half_width;
  return make(layout);
}

const std::vector<std::string>& builtin_proxy_names() {
  static const std::vector<std::string> names = {"plate", "spike", "four_prong", "ring", "spine_long",
                                                 "spine_serrated", "shingle", "keeled_shingle"};
  return names;
}

const std::vector<ShapeParam>& builtin_proxy_params(const std::string& name) {
  static const std::vector<ShapeParam> none;
  static const std::vector<ShapeParam> shingle = shingle_params(ShingleShape{});
  static const std::vector<ShapeParam> keeled = shingle_params(keeled_defaults());
  if (name == "shingle") return shingle;
  if (name == "keeled_shingle") return keeled;
  return none;
}

namespace {

Proxy build_builtin_proxy(const std::string& name, const std::map<std::string, double>& values) {
  if (name == "plate") return build(plate);
  if (name == "spike") return build(spike);
  if (name == "four_prong") return build(four_prong);
  if (name == "ring") return build(ring);
  if (name == "spine_long") return build(spine_long);
  if (name == "spine_serrated") return build(spine_serrated);
  if (name == "shingle" || name == "keeled_shingle") {
    const ShingleShape shape = shingle_shape(values);
    return build([&](const SkirtLayout& layout) { return shingle(layout, name, shape); });
  }
  std::string valid;
  for (const auto& n : builtin_proxy_names()) valid += (valid.empty() ? "" : ", ") + n;
  throw ConfigError("unknown built-in proxy '" + name + "'; valid: " + valid);
}

}  // namespace

Proxy make_builtin_proxy(const std::string& name, const std::map<std::string, double>& params) {
  const auto values =
      resolve_shape_params(builtin_proxy_params(name), params, "params.", "built-in proxy '" + name + "'");
  // Built once per (name, resolved parameters); the lock is held while one
  // builds, which the other threads would only repeat.
  static std::mutex mutex;
  static std::map<std::pair<std::string, std::map<std::string, double>>, Proxy> built;
  const std::lock_guard<std::mutex> lock(mutex);
  auto key = std::make_pair(name, values);
  auto it = built.find(key);
  if (it == built.end()) it = built.emplace(std::move(key), build_builtin_proxy(name, values)).first;
  return it->second;
}

void check_proxy(const Proxy& proxy, double safety_height, const std::string& where) {
  const TriMesh& mesh = proxy.mesh;
  auto fail = [&](const std::string& what) { throw InvalidInput(where + ": " + what); };
  if (mesh.n_faces() == 0) fail("the proxy has no faces");

  Vec3d lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (auto v : mesh.vertices()) {
    const Vec3d& p = mesh.point(v);
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      fail("vertex " + std::to_string(v.idx()) + " has a NaN or infinite coordinate");
    if (mesh.is_isolated(v)) fail("vertex " + std::to_string(v.idx()) + " " + position(p) + " is in no face");
    lo.minimize(p);
    hi.maximize(p);
  }
  for (auto f : mesh.faces()) {
    if (mesh.valence(f) != 3)
      fail("face " + std::to_string(f.idx()) + " has " + std::to_string(mesh.valence(f)) + " corners, not 3");
  }
  int non_manifold = 0, first_bad = -1;
  for (auto v : mesh.vertices()) {
    if (!mesh.is_manifold(v)) ++non_manifold, first_bad = first_bad < 0 ? v.idx() : first_bad;
  }
  if (non_manifold > 0) {
    fail(std::to_string(non_manifold) + " non-manifold vertices (the first: vertex " + std::to_string(first_bad) +
         " " + position(mesh.point(VertexHandle(first_bad))) + ")");
  }
  const int components = count_components(mesh);
  if (components != 1) fail("has " + std::to_string(components) + " connected components; a proxy must be one piece");

  const auto loops = boundary_loops(mesh);
  if (loops.empty()) fail("is closed: a proxy needs one open boundary loop at z = 0 (its outer rim)");
  if (loops.size() > 1) {
    fail("has " + std::to_string(loops.size()) +
         " boundary loops; a proxy must have exactly one, its outer rim at z = 0 (holes in the skirt are not allowed)");
  }
  const double size = (hi - lo).norm();
  const double tol = 1e-9 * size;
  for (auto h : loops[0]) {
    const auto v = mesh.from_vertex_handle(h);
    const Vec3d& p = mesh.point(v);
    if (std::abs(p[2]) > tol)
      fail("boundary vertex " + std::to_string(v.idx()) + " " + position(p) + " is not at z = 0: the rim must lie in the xy-plane");
  }
  if (lo[2] < -tol) {
    for (auto v : mesh.vertices()) {
      if (mesh.point(v)[2] < -tol)
        fail("vertex " + std::to_string(v.idx()) + " " + position(mesh.point(v)) +
             " is below z = 0: a proxy must protrude from the xy-plane upwards");
    }
  }
  if (hi[2] <= tol) fail("is flat: no vertex is above z = 0, there is no raised part");

  // The faces run their rim counter-clockwise seen from +z exactly when their
  // normals point up/out; the boundary halfedges run it the other way.
  double rim_area = 0;
  for (auto h : loops[0]) {
    const Vec3d& p = mesh.point(mesh.from_vertex_handle(h));
    const Vec3d& q = mesh.point(mesh.to_vertex_handle(h));
    rim_area += p[0] * q[1] - p[1] * q[0];
  }
  if (rim_area > 0) {
    fail("is oriented upside down: its face normals point down (-z); the raised side must be the +z (outside) "
         "side, flip the faces");
  }

  // A proxy that intersects itself makes every scale intersect itself.
  const auto crossing = validate_mesh(mesh, true).self_intersections;
  if (crossing > 0) {
    fail("intersects itself (" + std::to_string(crossing) +
         " pairs of faces cross): every scale made from it would too; fix the model");
  }

  double lowest = std::numeric_limits<double>::infinity();
  for (auto f : mesh.faces()) {
    double top = -std::numeric_limits<double>::infinity();
    for (auto v : mesh.fv_range(f)) top = std::max(top, mesh.point(v)[2]);
    lowest = std::min(lowest, top);
    if (top <= safety_height) return;
  }
  std::ostringstream s;
  s << "has no safe face: every face has a vertex above the safety height " << safety_height
    << " (the lowest face reaches z = " << lowest << "); the skirt at z = 0 must be wider";
  fail(s.str());
}

void rotate_proxy(Proxy& proxy, double degrees) {
  const double a = degrees * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  for (auto v : proxy.mesh.vertices()) {
    const Vec3d p = proxy.mesh.point(v);
    proxy.mesh.set_point(v, Vec3d(c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]));
  }
}

Proxy load_proxy(const std::filesystem::path& file, double safety_height) {
  MeshData data = read_mesh(file);
  Proxy proxy;
  proxy.name = file.stem().string();
  proxy.mesh = std::move(data.mesh);
  proxy.has_uv = proxy.mesh.has_halfedge_texcoords2D();
  check_proxy(proxy, safety_height, file.string());
  // One component with one boundary loop: chi = 1 - 2 g.
  const int chi = static_cast<int>(proxy.mesh.n_vertices()) - static_cast<int>(proxy.mesh.n_edges()) +
                  static_cast<int>(proxy.mesh.n_faces());
  proxy.genus = (1 - chi) / 2;
  return proxy;
}

}  // namespace scales
