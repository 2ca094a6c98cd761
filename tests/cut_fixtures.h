#pragma once
//! Fixtures of test_cut and test_stitch: a proxy built in code (a flat,
//! triangulated square skirt with a raised bump in the middle, optionally with
//! a handle), regions built from a polygon, and checks of what a cut or a
//! stitched scale must be (an oriented 2-manifold with one boundary loop).

#include "engine/core/scale_types.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <utility>
#include <vector>

namespace scales::test {

inline double cross2(const Vec2d& a, const Vec2d& b) { return a[0] * b[1] - a[1] * b[0]; }
inline Vec2d xy_of(const Vec3d& p) { return Vec2d(p[0], p[1]); }

//! The proxy's texture: a linear function of xy, so interpolated UVs can be checked exactly.
inline Vec2d grid_uv(const Vec2d& p) { return Vec2d(0.25 * p[0] + 0.5, 0.125 * p[1] - 0.25 * p[0] + 0.5); }

//! A grid proxy on [-half, half]^2 with `cells` x `cells` squares, each split
//! along its (+1, +1) diagonal, CCW from +z. The vertices with |x|, |y| <= 0.25
//! are raised (0.3 at the centre, 0.15 around it), every other at z = 0; a face
//! is safe when none of its vertices is above 0.05. With cells = 16 and half = 2
//! the spacing is 0.25: every grid coordinate is exact in binary.
//! With `handle`, two unsafe faces are replaced by a tube joining their holes:
//! a genus-1 proxy that is not a height field.
inline PreparedProxy grid_proxy(bool handle = false, int cells = 16, double half = 2.0) {
  PreparedProxy p;
  p.name = handle ? "grid_handle" : "grid";
  p.genus = handle ? 1 : 0;
  const double h = 2 * half / cells;
  auto id = [cells](int i, int j) { return j * (cells + 1) + i; };
  for (int j = 0; j <= cells; ++j) {
    for (int i = 0; i <= cells; ++i) {
      const double x = -half + i * h, y = -half + j * h;
      double z = 0;
      if (std::abs(x) <= 0.25 && std::abs(y) <= 0.25) z = (x == 0 && y == 0) ? 0.3 : 0.15;
      p.points.emplace_back(x, y, z);
    }
  }
  for (int j = 0; j < cells; ++j) {
    for (int i = 0; i < cells; ++i) {
      p.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      p.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  if (handle) {
    // Faces to open: two raised faces with no vertex in common (and none at
    // z = 0, so that every tube face is unsafe): the upper triangle of the
    // cell at (-0.25, 0) and the lower one of the cell at (0, -0.25).
    auto cell_face = [&](double x, double y, int upper) {
      const int i = static_cast<int>(std::lround((x + half) / h)), j = static_cast<int>(std::lround((y + half) / h));
      return 2 * (j * cells + i) + upper;
    };
    const int fa = cell_face(-0.25, 0.0, 1), fb = cell_face(0.0, -0.25, 0);
    const Tri a = p.triangles[fa], b = p.triangles[fb];
    std::vector<Tri> kept;
    for (int f = 0; f < static_cast<int>(p.triangles.size()); ++f) {
      if (f != fa && f != fb) kept.push_back(p.triangles[f]);
    }
    // The tube holds a0->a1->a2 and b0->b1->b2 (the removed faces' own edges),
    // pairing a_k with b_{-k}: an orientable handle.
    for (int k = 0; k < 3; ++k) {
      const int a0 = a[k], a1 = a[(k + 1) % 3];
      const int b0 = b[(3 - k) % 3], b1 = b[(3 - (k + 1) % 3) % 3];
      kept.push_back({a0, a1, b1});
      kept.push_back({a0, b1, b0});
    }
    p.triangles = std::move(kept);
  }
  for (const Tri& t : p.triangles) {
    std::array<Vec2d, 3> uv{};
    bool safe = true;
    for (int k = 0; k < 3; ++k) {
      uv[k] = grid_uv(xy_of(p.points[t[k]]));
      safe = safe && p.points[t[k]][2] <= 0.05;
    }
    p.face_uv.push_back(uv);
    p.face_safe.push_back(safe ? 1 : 0);
  }
  p.bbox_min = Vec2d(-half, -half);
  p.bbox_max = Vec2d(half, half);
  p.face_neighbor = compute_face_neighbors(p.triangles);
  return p;
}

//! A region whose uv is the polygon (CCW) around a centre vertex at the origin.
inline FlatRegion polygon_region(const std::vector<Vec2d>& polygon, int region_id = 7) {
  FlatRegion r;
  r.region_id = region_id;
  r.uv.push_back(Vec2d(0, 0));
  r.positions.emplace_back(0, 0, 0);
  r.global_ids.push_back(1000);
  const int n = static_cast<int>(polygon.size());
  for (int i = 0; i < n; ++i) {
    r.uv.push_back(polygon[i]);
    r.positions.emplace_back(polygon[i][0], polygon[i][1], 0);
    r.global_ids.push_back(2000 + i);
    r.boundary.push_back(i + 1);
    r.triangles.push_back({0, i + 1, (i + 1) % n + 1});
  }
  return r;
}

inline std::vector<Vec2d> fitted_polygon(const FlatRegion& r, const Similarity2& fit) {
  std::vector<Vec2d> out;
  for (const int v : r.boundary) out.push_back(fit.apply(r.uv[v]));
  return out;
}

inline double polygon_area(const std::vector<Vec2d>& poly) {
  double a = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) a += cross2(poly[i], poly[(i + 1) % poly.size()]);
  return 0.5 * a;
}

inline double xy_area(const ScaleMesh& m, const Tri& t) {
  return 0.5 * cross2(xy_of(m.points[t[1]]) - xy_of(m.points[t[0]]), xy_of(m.points[t[2]]) - xy_of(m.points[t[0]]));
}

//! The smallest angle of triangle t of m in xy, in degrees (0 without area).
inline double smallest_angle_xy(const ScaleMesh& m, const Tri& t) {
  double smallest = 180;
  for (int k = 0; k < 3; ++k) {
    const Vec2d a = xy_of(m.points[t[k]]);
    const Vec2d u = xy_of(m.points[t[(k + 1) % 3]]) - a, v = xy_of(m.points[t[(k + 2) % 3]]) - a;
    const double nu = u.norm(), nv = v.norm();
    if (!(nu > 0) || !(nv > 0)) return 0;
    smallest = std::min(smallest, std::atan2(std::abs(cross2(u, v)), u | v) * 180 / 3.14159265358979323846);
  }
  return smallest;
}

//! Topological figures of a ScaleMesh, checked to be an oriented 2-manifold
//! (edge- and vertex-manifold) whose boundary half-edges form exactly the loop
//! m.boundary, in its order.
struct Figures {
  int vertices = 0, edges = 0, faces = 0, euler = 0;
};

inline Figures check_oriented_disk_like(const ScaleMesh& m) {
  Figures fig;
  const int nv = static_cast<int>(m.points.size());
  fig.vertices = nv;
  fig.faces = static_cast<int>(m.triangles.size());
  EXPECT_EQ(m.source_face.size(), m.triangles.size());
  EXPECT_EQ(m.boundary.size(), m.boundary_region_index.size());
  std::map<std::pair<int, int>, int> half;  // directed edge -> face
  std::vector<int> used(nv, 0);
  for (int f = 0; f < fig.faces; ++f) {
    const Tri& t = m.triangles[f];
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(t[k] >= 0 && t[k] < nv) << "face " << f;
      if (t[k] < 0 || t[k] >= nv) return fig;
      used[t[k]] = 1;
    }
    EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[2] != t[0]) << "face " << f << " repeats a vertex";
    for (int k = 0; k < 3; ++k) {
      const bool fresh = half.emplace(std::make_pair(t[k], t[(k + 1) % 3]), f).second;
      EXPECT_TRUE(fresh) << "directed edge " << t[k] << "->" << t[(k + 1) % 3] << " twice (not an oriented manifold)";
    }
  }
  for (int v = 0; v < nv; ++v) EXPECT_TRUE(used[v]) << "vertex " << v << " is in no face";
  std::set<std::pair<int, int>> undirected;
  std::map<int, int> boundary_next;  // boundary half-edges, from -> to
  for (const auto& [e, f] : half) {
    undirected.insert({std::min(e.first, e.second), std::max(e.first, e.second)});
    if (!half.count({e.second, e.first})) {
      EXPECT_FALSE(boundary_next.count(e.first)) << "vertex " << e.first << " has two boundary out-edges";
      boundary_next[e.first] = e.second;
    }
  }
  fig.edges = static_cast<int>(undirected.size());
  fig.euler = fig.vertices - fig.edges + fig.faces;
  // One boundary loop, equal to m.boundary.
  EXPECT_EQ(boundary_next.size(), m.boundary.size()) << "boundary half-edges vs the boundary loop";
  for (std::size_t i = 0; i < m.boundary.size(); ++i) {
    const int a = m.boundary[i], b = m.boundary[(i + 1) % m.boundary.size()];
    auto it = boundary_next.find(a);
    EXPECT_TRUE(it != boundary_next.end() && it->second == b) << "boundary entry " << i << " (" << a << "->" << b << ")";
  }
  // Vertex-manifold: the faces around each vertex form one fan.
  std::vector<std::vector<int>> incident(nv);
  for (int f = 0; f < fig.faces; ++f) {
    for (int k = 0; k < 3; ++k) incident[m.triangles[f][k]].push_back(f);
  }
  for (int v = 0; v < nv; ++v) {
    if (incident[v].empty()) continue;
    std::set<int> fan;
    auto other = [&](int f, int offset) {
      const Tri& t = m.triangles[f];
      const int k = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
      return t[(k + offset) % 3];
    };
    int f = incident[v][0];
    while (f >= 0 && fan.insert(f).second) {  // counter-clockwise: across v -> prev
      auto it = half.find({v, other(f, 2)});
      f = it == half.end() ? -1 : it->second;
    }
    f = incident[v][0];
    while (f >= 0) {  // clockwise: across next -> v
      auto it = half.find({other(f, 1), v});
      f = it == half.end() ? -1 : it->second;
      if (f >= 0 && !fan.insert(f).second) break;
    }
    EXPECT_EQ(fan.size(), incident[v].size()) << "vertex " << v << " is not manifold";
  }
  return fig;
}

//! No two points at the same position.
inline void expect_no_duplicate_points(const ScaleMesh& m) {
  std::vector<Vec3d> p = m.points;
  std::sort(p.begin(), p.end(), [](const Vec3d& a, const Vec3d& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  for (std::size_t i = 1; i < p.size(); ++i) {
    EXPECT_FALSE(p[i] == p[i - 1]) << "duplicate point (" << p[i][0] << ", " << p[i][1] << ", " << p[i][2] << ")";
  }
}

//! q lies strictly inside the simple polygon `poly` (crossing number, and off its edges).
inline bool strictly_inside(const std::vector<Vec2d>& poly, const Vec2d& q) {
  bool inside = false;
  for (std::size_t i = 0, n = poly.size(); i < n; ++i) {
    const Vec2d& a = poly[i];
    const Vec2d& b = poly[(i + 1) % n];
    const Vec2d ab = b - a;
    const double s = std::clamp(((q - a) | ab) / (ab | ab), 0.0, 1.0);
    if ((q - (a + s * ab)).norm() == 0) return false;
    if ((a[1] > q[1]) != (b[1] > q[1]) && q[0] < a[0] + (q[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0])) {
      inside = !inside;
    }
  }
  return inside;
}

//! Distance from q to the segment a-b.
inline double segment_distance(const Vec2d& q, const Vec2d& a, const Vec2d& b) {
  const Vec2d ab = b - a;
  const double s = std::clamp(((q - a) | ab) / (ab | ab), 0.0, 1.0);
  return (q - (a + s * ab)).norm();
}

}  // namespace scales::test
