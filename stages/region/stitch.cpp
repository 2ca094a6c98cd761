//! The stitch of Landreneau & Schaefer, "Scales and Scale-like Structures",
//! section 4.1 and Fig. 9 (bottom right): shrink the cut proxy, connect each
//! region boundary vertex to its own copy on the shrunk cut boundary and the
//! remaining cut-boundary vertices to the closest region boundary vertex.

#include "stages/region/stitch.h"

#include "stages/region/region_error.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <string>

namespace scales {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

bool ccw(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  return CGAL::orientation(K::Point_2(a[0], a[1]), K::Point_2(b[0], b[1]), K::Point_2(c[0], c[1])) ==
         CGAL::LEFT_TURN;
}

double dist2_xy(const Vec3d& a, const Vec3d& b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1];
  return dx * dx + dy * dy;
}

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
  if (n < 3 || static_cast<int>(cut.boundary_region_index.size()) != m) {
    fail("the cut boundary does not match the region's boundary");
  }

  // Where each region boundary vertex sits on the cut boundary; they must come in loop order.
  std::vector<int> match(n, -1);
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

  ScaleMesh out;
  out.points.reserve(n + cut.points.size());
  for (int i = 0; i < n; ++i) {
    const Vec2d q = fit.apply(region.uv[region.boundary[i]]);
    out.points.emplace_back(q[0], q[1], 0.0);
  }
  const Vec2d c = fit.apply(Vec2d(0, 0));  // the scale-site
  const double s = params.shrink;
  for (const Vec3d& p : cut.points) {
    out.points.emplace_back(c[0] + s * (p[0] - c[0]), c[1] + s * (p[1] - c[1]), p[2]);
  }

  const std::size_t ring_faces = static_cast<std::size_t>(n) + m;
  out.triangles.reserve(cut.triangles.size() + ring_faces);
  out.source_face.reserve(cut.triangles.size() + ring_faces);
  for (const Tri& t : cut.triangles) out.triangles.push_back({t[0] + n, t[1] + n, t[2] + n});
  out.source_face = cut.source_face;
  out.source_face.resize(cut.triangles.size(), -1);

  // UV of each cut-boundary vertex: its corner in the first cut face that has it.
  const bool uv = !cut.face_uv.empty();
  std::vector<Vec2d> ring_uv;
  if (uv) {
    out.face_uv = cut.face_uv;
    std::vector<int> pos(cut.points.size(), -1);
    for (int j = 0; j < m; ++j) pos[cut.boundary[j]] = j;
    ring_uv.assign(m, Vec2d(0, 0));
    std::vector<char> seen(m, 0);
    for (std::size_t f = 0; f < cut.triangles.size(); ++f) {
      for (int k = 0; k < 3; ++k) {
        const int j = pos[cut.triangles[f][k]];
        if (j >= 0 && !seen[j]) {
          seen[j] = 1;
          ring_uv[j] = cut.face_uv[f][k];
        }
      }
    }
  }
  auto inner = [&](int j) { return n + cut.boundary[j % m]; };
  auto add_face = [&](int a, int b, int d, int ja, int jb, int jd) {
    out.triangles.push_back({a, b, d});
    out.source_face.push_back(-1);
    if (uv) out.face_uv.push_back({ring_uv[ja % m], ring_uv[jb % m], ring_uv[jd % m]});
  };

  // The strip between region vertices i, i+1 and their copies j0 .. j1 on the
  // shrunk cut boundary: inner vertices j0 .. split go to b_i, split .. j1 to b_{i+1}.
  for (int i = 0; i < n; ++i) {
    const int i1 = (i + 1) % n;
    const int j0 = match[i];
    const int j1 = j0 + (match[i1] - match[i] + m) % m;  // unwrapped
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
    while (split + 1 < j1 && dist2_xy(out.points[inner(split + 1)], bi) <= dist2_xy(out.points[inner(split + 1)], bi1)) {
      ++split;
    }
    if (!strip_ok(split)) {
      int found = -1;
      for (int k = j0; k <= j1 && found < 0; ++k) {
        if (strip_ok(k)) found = k;
      }
      if (found < 0) {
        fail("the ring between region boundary vertices " + std::to_string(i) + " and " + std::to_string(i1) +
             " folds (the boundary is not star-shaped about the scale-site)");
      }
      split = found;
    }
    for (int j = j0; j < j1; ++j) {
      const int b = j < split ? i : i1;
      add_face(inner(j + 1), inner(j), b, j + 1, j, j < split ? j0 : j1);
    }
    add_face(i, i1, inner(split), j0, j1, split);
  }

  out.boundary.resize(n);
  out.boundary_region_index.resize(n);
  for (int i = 0; i < n; ++i) out.boundary[i] = out.boundary_region_index[i] = i;
  out.ring2.reserve(m);
  for (const int v : cut.boundary) out.ring2.push_back(v + n);
  return out;
}

}  // namespace scales
