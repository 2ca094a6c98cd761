// From polygon soup to TriMesh: validation with messages in the file's own
// numbering, ear-clipping triangulation, removal of degenerate triangles and
// unreferenced vertices.
//
// The checks run on the soup, not on the TriMesh, because OpenMesh's add_face
// silently refuses the faces that would make the mesh non-manifold: by the
// time the mesh exists, the evidence is gone.

#include "engine/mesh/polygon_soup.h"

#include "engine/core/errors.h"
#include "engine/mesh/mesh_builder.h"
#include "engine/system/memory.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <numeric>
#include <string>
#include <tuple>
#include <utility>

namespace scales::detail {

std::string format_double(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string format_point(const Vec3d& p) {
  return "(" + format_double(p[0]) + ", " + format_double(p[1]) + ", " + format_double(p[2]) + ")";
}

long long PolygonList::corner_value(std::size_t i) const {
  if (corners_[i] != kWide) return corners_[i];
  const auto it = std::lower_bound(wide_.begin(), wide_.end(), std::make_pair(i, LLONG_MIN));
  return it->second;
}

void PolygonList::reserve(std::size_t polygons, std::size_t corners) {
  corners_.reserve(corners);
  advise_huge_pages(corners_);
  if (corners != 3 * polygons) starts_.reserve(polygons + 1);
}

void PolygonList::materialize_starts() {
  // Called at the first polygon that is not a triangle: the ones before were.
  starts_.reserve(count_ + 2);
  for (std::size_t f = 0; f <= count_; ++f) starts_.push_back(3 * f);
}

namespace {

//! How many offending elements a message lists by name.
constexpr std::size_t kListed = 5;

//! The triangles of a soup: corners, and the soup polygon each comes from.
//! While triangle t comes from polygon t (`identity`), `polygon` stays empty,
//! which spares a copy per face of meshes that are clean triangle meshes.
struct Triangles {
  std::vector<std::array<int, 3>> v;
  std::vector<int> polygon;
  bool identity = true;
  //! When the soup has corner UVs: per triangle, its corners' positions in
  //! the soup's flat corner array (where their UVs are).
  std::vector<std::array<std::size_t, 3>> flat;
  std::size_t size() const { return v.size(); }
  int source(std::size_t t) const { return identity ? static_cast<int>(t) : polygon[t]; }
  void push(const std::array<int, 3>& corners, std::size_t from) {
    if (identity && from != v.size()) {
      identity = false;
      polygon.resize(v.size());
      std::iota(polygon.begin(), polygon.end(), 0);
    }
    if (!identity) polygon.push_back(static_cast<int>(from));
    v.push_back(corners);
  }
};

//! Builds the messages of one soup: file prefix, vertex and face names.
class Reporter {
public:
  explicit Reporter(const PolygonSoup& soup) : soup_(soup) {}

  [[noreturn]] void fail(const std::string& what) const { throw InvalidInput(soup_.file + ": " + what); }

  std::string vertex(std::size_t i) const {
    std::string out = soup_.numbered_vertices ? "vertex " + std::to_string(i + soup_.index_base) : "vertex";
    if (!soup_.point_lines.empty()) out += " (line " + std::to_string(soup_.point_lines[i]) + ")";
    return out + " at " + format_point(soup_.points[i]);
  }
  std::string vertex_number(std::size_t i) const {
    return soup_.numbered_vertices ? std::to_string(i + soup_.index_base) : format_point(soup_.points[i]);
  }
  std::string face(std::size_t f) const {
    std::string out = "face " + std::to_string(f + soup_.index_base);
    if (!soup_.polygon_lines.empty()) out += " (line " + std::to_string(soup_.polygon_lines[f]) + ")";
    return out;
  }
  //! "; and N more" when `total` exceeds what was listed.
  static std::string more(std::size_t total) {
    return total > kListed ? "; and " + std::to_string(total - kListed) + " more" : "";
  }
  static std::string plural(std::size_t n, const std::string& one, const std::string& many) {
    return std::to_string(n) + " " + (n == 1 ? one : many);
  }

private:
  const PolygonSoup& soup_;
};

void check_coordinates(const PolygonSoup& soup, const Reporter& report) {
  std::size_t bad = 0;
  std::string listed;
  for (std::size_t i = 0; i < soup.points.size(); ++i) {
    const Vec3d& p = soup.points[i];
    if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) continue;
    if (bad++ < kListed) listed += (listed.empty() ? "" : "; ") + report.vertex(i);
  }
  if (bad > 0)
    report.fail(Reporter::plural(bad, "vertex has", "vertices have") +
                " a non-finite coordinate (NaN or Inf): " + listed + Reporter::more(bad));
  // Far out, squared lengths and areas overflow, and faces would be taken
  // for degenerate.
  for (std::size_t i = 0; i < soup.points.size(); ++i) {
    const Vec3d& p = soup.points[i];
    if (std::abs(p[0]) <= kMaxCoordinate && std::abs(p[1]) <= kMaxCoordinate && std::abs(p[2]) <= kMaxCoordinate)
      continue;
    if (bad++ < kListed) listed += (listed.empty() ? "" : "; ") + report.vertex(i);
  }
  if (bad > 0)
    report.fail(Reporter::plural(bad, "vertex has", "vertices have") + " a coordinate beyond +-" +
                format_double(kMaxCoordinate) + " (scale the model down): " + listed + Reporter::more(bad));
}

void check_indices(const PolygonSoup& soup, const Reporter& report) {
  const auto n = static_cast<long long>(soup.points.size());
  std::size_t bad = 0;
  std::string listed;
  const PolygonList& polygons = soup.polygons;
  const int* corners = polygons.corners();
  const std::size_t n_corners = polygons.corner_count();
  // The common case, no bad index, in one pass over the flat corners.
  std::size_t i = 0;
  while (i < n_corners && corners[i] >= 0 && corners[i] < n) ++i;
  if (i == n_corners) return;
  for (std::size_t f = 0; f < polygons.size(); ++f)
    for (std::size_t c = polygons.begin_of(f); c < polygons.end_of(f); ++c) {
      const long long index = polygons.corner_value(c);
      if (index >= 0 && index < n) continue;
      if (bad++ < kListed)
        listed += (listed.empty() ? "" : "; ") + report.face(f) + " refers to vertex " +
                  std::to_string(index + soup.index_base);
    }
  std::string range = n == 0 ? "the file has no vertices"
                             : "the file has " + Reporter::plural(n, "vertex", "vertices") + ", numbered " +
                                   std::to_string(soup.index_base) + " to " +
                                   std::to_string(n - 1 + soup.index_base);
  report.fail(Reporter::plural(bad, "face corner refers", "face corners refer") +
              " to a vertex index out of range (" + range + "): " + listed + Reporter::more(bad));
}

//! Zero area up to rounding: the largest angle is straight (or an edge has no
//! length). Measured at the corner opposite the longest edge, whose edges are
//! the two shortest, so that needles (one tiny angle) are kept.
bool is_degenerate(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d p[3] = {a, b, c};
  int k = 0;  // corner opposite the longest edge
  double longest = -1;
  for (int i = 0; i < 3; ++i) {
    const double l = (p[(i + 1) % 3] - p[(i + 2) % 3]).sqrnorm();
    if (l > longest) longest = l, k = i;
  }
  const Vec3d e1 = p[(k + 1) % 3] - p[k], e2 = p[(k + 2) % 3] - p[k];
  const double scale = e1.norm() * e2.norm();
  if (!(scale > 0)) return true;
  return (e1 % e2).norm() <= 1e-12 * scale;  // sine of the largest angle
}

//! Triangulates every polygon; counts and drops the degenerate pieces, and
//! lists the first kListed of their polygons in `where` (Reporter::face).
//! Indices are in range (check_indices ran).
Triangles triangulate(const PolygonSoup& soup, const Reporter& report, int& degenerate, std::string& where) {
  auto note = [&](std::size_t f) {
    if (degenerate++ < static_cast<int>(kListed)) where += (where.empty() ? "" : "; ") + report.face(f);
  };
  const PolygonList& polygons = soup.polygons;
  const int* flat = polygons.corners();
  const bool with_uvs = !soup.corner_uvs.empty();
  Triangles triangles;
  triangles.v.reserve(polygons.all_triangles() ? polygons.size() : polygons.corner_count());
  advise_huge_pages(triangles.v);
  auto degenerate_triangle = [&](const std::array<int, 3>& t) {
    return t[0] == t[1] || t[1] == t[2] || t[2] == t[0] ||
           is_degenerate(soup.points[t[0]], soup.points[t[1]], soup.points[t[2]]);
  };
  if (polygons.all_triangles()) {
    // A triangle with a repeated corner has fewer than three distinct corners
    // (counted once, as below); otherwise it is its own triangulation. The
    // tests run in parallel, one flag per face; the triangles follow in order.
    const std::size_t n = polygons.size();
    std::vector<char> dropped(n, 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 16384), [&](const auto& range) {
      for (std::size_t f = range.begin(); f != range.end(); ++f)
        dropped[f] = degenerate_triangle({flat[3 * f], flat[3 * f + 1], flat[3 * f + 2]});
    });
    for (std::size_t f = 0; f < n; ++f) {
      if (dropped[f]) {
        note(f);
        continue;
      }
      triangles.push({flat[3 * f], flat[3 * f + 1], flat[3 * f + 2]}, f);
      if (with_uvs) triangles.flat.push_back({3 * f, 3 * f + 1, 3 * f + 2});
    }
    return triangles;
  }
  std::vector<int> corners;
  std::vector<std::size_t> corner_at;  // each corner's position in the flat array
  std::vector<Vec3d> positions;
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    // Corners without consecutive repeats (cyclically): "f 1 2 2 3" is a triangle.
    corners.clear();
    corner_at.clear();
    for (std::size_t c = polygons.begin_of(f); c < polygons.end_of(f); ++c)
      if (corners.empty() || corners.back() != flat[c]) corners.push_back(flat[c]), corner_at.push_back(c);
    while (corners.size() > 1 && corners.back() == corners.front()) corners.pop_back(), corner_at.pop_back();
    if (corners.size() < 3) {
      note(f);
      continue;
    }
    positions.clear();
    for (const int c : corners) positions.push_back(soup.points[c]);
    for (const auto& t : triangulate_polygon(positions)) {
      const std::array<int, 3> tri{corners[t[0]], corners[t[1]], corners[t[2]]};
      if (degenerate_triangle(tri)) {
        note(f);
        continue;
      }
      triangles.push(tri, f);
      if (with_uvs) triangles.flat.push_back({corner_at[t[0]], corner_at[t[1]], corner_at[t[2]]});
    }
  }
  return triangles;
}

//! Every undirected edge must have at most two faces, and two faces on an
//! edge must traverse it in opposite directions. `triangles` are numbered
//! after the dropping of unreferenced points: soup point kept[v] (or v when
//! `kept` is empty), which keeps the order of the points.
void check_edges(const Triangles& triangles, const std::vector<int>& kept, const Reporter& report) {
  auto original = [&](int v) { return kept.empty() ? v : kept[v]; };
  struct Use {
    int lo, hi, triangle;
    bool forward;  // traversed lo -> hi
  };
  std::vector<Use> uses;
  uses.reserve(3 * triangles.size());
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = triangles.v[t][k], b = triangles.v[t][(k + 1) % 3];
      uses.push_back({std::min(a, b), std::max(a, b), static_cast<int>(t), a < b});
    }
  std::sort(uses.begin(), uses.end(), [](const Use& x, const Use& y) {
    return std::tie(x.lo, x.hi, x.triangle) < std::tie(y.lo, y.hi, y.triangle);
  });

  std::size_t bad = 0;
  std::string listed;
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i;
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) ++j;
    const std::size_t count = j - i;
    const bool same_direction = count == 2 && uses[i].forward == uses[i + 1].forward;
    if (count > 2 || same_direction) {
      if (bad++ < kListed) {
        std::vector<int> faces;
        for (std::size_t k = i; k < j; ++k) faces.push_back(triangles.source(uses[k].triangle));
        faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
        std::string names;
        for (std::size_t k = 0; k < faces.size() && k < kListed; ++k)
          names += (k == 0 ? "" : ", ") + report.face(faces[k]);
        if (faces.size() > kListed) names += ", ...";
        listed += (listed.empty() ? "" : "; ") + std::string("the edge between ") + report.vertex(original(uses[i].lo)) +
                  " and " + report.vertex(original(uses[i].hi)) +
                  (same_direction ? " is traversed in the same direction by two faces (inconsistent orientation): "
                                  : " is shared by " + std::to_string(count) + " faces: ") +
                  names;
      }
    }
    i = j;
  }
  if (bad > 0)
    report.fail(Reporter::plural(bad, "non-manifold edge", "non-manifold edges") +
                " (an edge shared by more than two faces, or traversed twice in the same direction by faces of inconsistent "
                "orientation): " + listed +
                Reporter::more(bad));
}

//! The faces around every vertex must form a single fan (edges are manifold
//! by now, so the link of a vertex is a set of paths and cycles).
void check_vertices(const Triangles& triangles, const std::vector<int>& kept, const Reporter& report) {
  auto original = [&](int v) { return kept.empty() ? v : kept[v]; };
  struct Corner {
    int vertex, a, b;  // the triangle's other two vertices: an edge of the link
  };
  std::vector<Corner> corners;
  corners.reserve(3 * triangles.size());
  for (const auto& t : triangles.v)
    for (int k = 0; k < 3; ++k) corners.push_back({t[k], t[(k + 1) % 3], t[(k + 2) % 3]});
  std::sort(corners.begin(), corners.end(), [](const Corner& x, const Corner& y) { return x.vertex < y.vertex; });

  std::size_t bad = 0;
  std::string listed;
  std::vector<int> link;
  std::vector<int> parent;
  for (std::size_t i = 0; i < corners.size();) {
    std::size_t j = i;
    while (j < corners.size() && corners[j].vertex == corners[i].vertex) ++j;
    link.clear();
    for (std::size_t k = i; k < j; ++k) {
      link.push_back(corners[k].a);
      link.push_back(corners[k].b);
    }
    std::sort(link.begin(), link.end());
    link.erase(std::unique(link.begin(), link.end()), link.end());
    parent.resize(link.size());
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&](int x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    auto slot = [&](int v) { return static_cast<int>(std::lower_bound(link.begin(), link.end(), v) - link.begin()); };
    std::size_t fans = link.size();
    for (std::size_t k = i; k < j; ++k) {
      const int ra = find(slot(corners[k].a)), rb = find(slot(corners[k].b));
      if (ra != rb) {
        parent[ra] = rb;
        --fans;
      }
    }
    if (fans > 1 && bad++ < kListed)
      listed += (listed.empty() ? "" : "; ") + report.vertex(original(corners[i].vertex)) + " joins " + std::to_string(fans) +
                " separate fans of faces";
    i = j;
  }
  if (bad > 0)
    report.fail(Reporter::plural(bad, "non-manifold vertex", "non-manifold vertices") +
                " (the faces around each form more than one fan, e.g. two sheets touching at a point): " + listed +
                Reporter::more(bad));
}

}  // namespace

std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<Vec3d>& corners) {
  const int n = static_cast<int>(corners.size());
  std::vector<std::array<int, 3>> out;
  if (n < 3) return out;
  out.reserve(n - 2);
  auto fan = [&](const std::vector<int>& ring) {
    for (std::size_t i = 1; i + 1 < ring.size(); ++i) out.push_back({ring[0], ring[i], ring[i + 1]});
  };
  std::vector<int> ring(n);
  std::iota(ring.begin(), ring.end(), 0);
  if (n == 3) {
    fan(ring);
    return out;
  }

  // Project onto the plane of the Newell normal, counter-clockwise.
  Vec3d normal(0, 0, 0);
  for (int i = 0; i < n; ++i) {
    const Vec3d& p = corners[i];
    const Vec3d& q = corners[(i + 1) % n];
    normal[0] += (p[1] - q[1]) * (p[2] + q[2]);
    normal[1] += (p[2] - q[2]) * (p[0] + q[0]);
    normal[2] += (p[0] - q[0]) * (p[1] + q[1]);
  }
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(normal[k]) > std::abs(normal[axis])) axis = k;
  if (!(std::abs(normal[axis]) > 0) || !std::isfinite(normal[axis])) {
    fan(ring);  // no plane: the pieces are degenerate and will be dropped
    return out;
  }
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  const double flip = normal[axis] > 0 ? 1.0 : -1.0;
  std::vector<std::array<double, 2>> p(n);
  for (int i = 0; i < n; ++i) p[i] = {corners[i][u], flip * corners[i][v]};
  auto cross = [&](int a, int b, int c) {
    return (p[b][0] - p[a][0]) * (p[c][1] - p[a][1]) - (p[b][1] - p[a][1]) * (p[c][0] - p[a][0]);
  };

  // Ear clipping. Starting at corner 1 and staying in place after a cut makes
  // a convex polygon come out as the fan around corner 0.
  std::size_t k = 1, misses = 0;
  while (ring.size() > 3) {
    const std::size_t m = ring.size();
    k %= m;
    const int a = ring[(k + m - 1) % m], b = ring[k], c = ring[(k + 1) % m];
    bool ear = cross(a, b, c) > 0;
    for (std::size_t i = 0; ear && i < m; ++i) {
      const int q = ring[i];
      if (q == a || q == b || q == c || p[q] == p[a] || p[q] == p[b] || p[q] == p[c]) continue;
      if (cross(a, b, q) >= 0 && cross(b, c, q) >= 0 && cross(c, a, q) >= 0) ear = false;
    }
    if (ear) {
      out.push_back({a, b, c});
      ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(k));
      misses = 0;
    } else if (++misses > m) {
      break;  // self-intersecting or degenerate: fan the rest
    } else {
      ++k;
    }
  }
  fan(ring);
  return out;
}

namespace {

//! The values of the kept elements (all when `kept` is empty: moved, not copied).
template <class T>
std::vector<T> select(std::vector<T>&& values, const std::vector<int>& kept) {
  if (kept.empty()) return std::move(values);
  std::vector<T> out;
  out.reserve(kept.size());
  for (const int i : kept) out.push_back(values[i]);
  return out;
}

//! PLY vertex properties that are texture coordinates (s/t, u/v,
//! texture_u/texture_v: the pairs PLY writers use), when the corners have
//! none of their own: each corner takes its vertex's. \pre indices checked.
void vertex_uvs_to_corners(PolygonSoup& soup) {
  if (!soup.corner_uvs.empty()) return;
  static const std::pair<const char*, const char*> kPairs[] = {{"s", "t"}, {"u", "v"}, {"texture_u", "texture_v"}};
  for (const auto& [u_name, v_name] : kPairs) {
    const auto u = soup.point_properties.find(u_name), v = soup.point_properties.find(v_name);
    if (u == soup.point_properties.end() || v == soup.point_properties.end()) continue;
    if (u->second.size() != soup.points.size() || v->second.size() != soup.points.size()) continue;
    const PolygonList& polygons = soup.polygons;
    soup.corner_uvs.resize(polygons.corner_count());
    for (std::size_t c = 0; c < polygons.corner_count(); ++c) {
      const int vertex = polygons.corner(c);
      soup.corner_uvs[c] = Vec2f(static_cast<float>(u->second[vertex]), static_cast<float>(v->second[vertex]));
    }
    soup.polygon_has_uv.assign(polygons.size(), 1);
    return;
  }
}

}  // namespace

MeshData build_mesh(PolygonSoup&& soup, BuildPath path) {
  const Reporter report(soup);
  if (soup.points.size() > static_cast<std::size_t>(INT_MAX / 2)) report.fail("too many vertices");
  check_coordinates(soup, report);
  if (soup.polygons.empty())
    report.fail("the file has no faces (" + Reporter::plural(soup.points.size(), "vertex", "vertices") +
                ", 0 faces)");
  check_indices(soup, report);
  vertex_uvs_to_corners(soup);
  MeshData data;
  Triangles triangles = triangulate(soup, report, data.removed_degenerate_faces, data.degenerate_faces_where);
  if (data.removed_degenerate_faces > static_cast<int>(kListed))
    data.degenerate_faces_where += Reporter::more(static_cast<std::size_t>(data.removed_degenerate_faces));
  if (triangles.v.empty())
    report.fail("no faces left: all " + Reporter::plural(soup.polygons.size(), "face is", "faces are") +
                " degenerate (zero area or repeated vertices)");

  // Keep the referenced points, in file order, and number the triangles'
  // corners by them. `kept` stays empty when every point is used (the usual
  // case), and the soup's arrays are then taken over as they are.
  std::vector<int> kept;
  {
    std::vector<int> new_index;
    new_index.reserve(soup.points.size());
    advise_huge_pages(new_index);
    new_index.assign(soup.points.size(), -1);
    for (const auto& t : triangles.v)
      for (const int v : t) new_index[v] = 0;
    int n = 0;
    for (int& x : new_index)
      if (x == 0) x = n++;
    if (static_cast<std::size_t>(n) != soup.points.size()) {
      kept.resize(n);
      for (std::size_t i = 0; i < new_index.size(); ++i)
        if (new_index[i] >= 0) kept[new_index[i]] = static_cast<int>(i);
      for (auto& t : triangles.v)
        for (int& v : t) v = new_index[v];
    }
  }
  const std::size_t n_kept = kept.empty() ? soup.points.size() : kept.size();

  TriMesh& mesh = data.mesh;
  bool built = false;
  if (path == BuildPath::fast) {
    if (kept.empty()) {
      built = build_trimesh(soup.points, triangles.v, mesh);
    } else {
      std::vector<Vec3d> points;
      points.reserve(kept.size());
      advise_huge_pages(points);
      for (const int i : kept) points.push_back(soup.points[i]);
      built = build_trimesh(points, triangles.v, mesh);
    }
  }
  if (!built) {
    // Not an oriented 2-manifold (or the general path asked for): the checks
    // name the defect; should they find none, add_face builds the mesh.
    check_edges(triangles, kept, report);
    check_vertices(triangles, kept, report);
    mesh.clear();
    mesh.reserve(n_kept, n_kept + triangles.size(), triangles.size());
    for (std::size_t i = 0; i < n_kept; ++i) mesh.add_vertex(soup.points[kept.empty() ? i : kept[i]]);
    for (std::size_t f = 0; f < triangles.size(); ++f) {
      const auto& t = triangles.v[f];
      const FaceHandle fh = mesh.add_face(VertexHandle(t[0]), VertexHandle(t[1]), VertexHandle(t[2]));
      // The checks above rule this out; keep the promise of an error over a hole.
      if (!fh.is_valid())
        report.fail(report.face(triangles.source(f)) + " cannot be added to the mesh (non-manifold configuration)");
    }
  }

  if (!soup.corner_uvs.empty()) {
    // In each face's own vertex order (where its circulation starts is the
    // mesh builder's choice): corner k of the face is the triangle's corner
    // with the same vertex.
    data.face_uv.resize(triangles.size());
    data.has_uv.resize(triangles.size());
    for (const FaceHandle fh : mesh.faces()) {
      const std::size_t f = static_cast<std::size_t>(fh.idx());
      data.has_uv[f] = soup.polygon_has_uv[triangles.source(f)];
      int k = 0;
      for (const VertexHandle vh : mesh.fv_range(fh)) {
        int corner = 0;
        while (corner < 2 && triangles.v[f][corner] != vh.idx()) ++corner;
        data.face_uv[f][k++] = soup.corner_uvs[triangles.flat[f][corner]];
      }
    }
  }
  if (soup.colors.size() == soup.points.size()) data.vertex_colors = select(std::move(soup.colors), kept);
  for (auto& [name, values] : soup.point_properties) {
    if (values.size() != soup.points.size()) continue;
    data.vertex_properties[name] = select(std::move(values), kept);
  }
  for (auto& [name, values] : soup.polygon_properties) {
    if (values.size() != soup.polygons.size()) continue;
    auto& out = data.face_properties[name];
    if (triangles.identity) {  // triangle t is polygon t: the first values are the triangles'
      values.resize(triangles.size());
      out = std::move(values);
      continue;
    }
    out.reserve(triangles.size());
    for (const int polygon : triangles.polygon) out.push_back(values[polygon]);
  }
  if (soup.polygon_group.size() == soup.polygons.size())
    for (std::size_t f = 0; f < triangles.size(); ++f) {
      const int group = soup.polygon_group[triangles.source(f)];
      if (group < 0) continue;
      for (const std::string& name : soup.group_sets[group]) data.face_groups[name].push_back(static_cast<int>(f));
    }
  return data;
}

}  // namespace scales::detail
