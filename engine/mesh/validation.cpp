// Mesh validation: with CGAL, run directly on the OpenMesh mesh through
// CGAL's BGL adaptor; and the same figures from flat arrays.

#include "engine/mesh/cgal_point_map.h"
#include "engine/mesh/mesh_builder.h"
#include "engine/mesh/validation.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/boost/graph/graph_traits_TriMesh_ArrayKernelT.h>
#include <CGAL/boost/graph/helpers.h>

#include <boost/property_map/vector_property_map.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <atomic>
#include <functional>
#include <limits>
#include <iterator>
#include <vector>

namespace scales {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
namespace PMP = CGAL::Polygon_mesh_processing;

//! Counts and discards the output of PMP::self_intersections.
struct CountingOutput {
  std::int64_t* count;
  CountingOutput& operator*() { return *this; }
  CountingOutput& operator++() { return *this; }
  CountingOutput operator++(int) { return *this; }
  template <typename Pair>
  CountingOutput& operator=(const Pair&) {
    ++*count;
    return *this;
  }
};

std::int64_t count_self_intersections(const TriMesh& mesh) {
  std::int64_t count = 0;
  PMP::self_intersections<CGAL::Parallel_if_available_tag>(
      mesh, CountingOutput{&count}, CGAL::parameters::vertex_point_map(CgalPointMap{&mesh}));
  return count;
}

// ------------------------------------------------------------ flat arrays

bool valid_face(const std::array<int, 3>& t, int n_vertices) {
  for (int c : t)
    if (c < 0 || c >= n_vertices) return false;
  return t[0] != t[1] && t[1] != t[2] && t[2] != t[0];
}

//! The corners h = 3 f + k of the valid faces grouped by their vertex: a
//! counting sort, so each vertex's corners are in increasing order and
//! everything below is the same for any thread count.
struct CornerTable {
  std::vector<int> start;   //!< per vertex, its first entry in `corner`; then the end
  std::vector<int> corner;
};

CornerTable corner_table(const MeshArrays& mesh) {
  const int nv = static_cast<int>(mesh.points.size());
  const int nf = static_cast<int>(mesh.triangles.size());
  CornerTable table;
  table.start.assign(static_cast<std::size_t>(nv) + 1, 0);
  std::vector<int>& start = table.start;
  for (const auto& t : mesh.triangles)
    if (valid_face(t, nv))
      for (int c : t) ++start[c];
  for (int v = 0; v < nv; ++v) start[v + 1] += start[v];  // start[v]: the end of v's corners
  table.corner.resize(static_cast<std::size_t>(start[nv]));
  for (int f = nf - 1; f >= 0; --f) {  // backwards, so each list ends up increasing
    const auto& t = mesh.triangles[f];
    if (!valid_face(t, nv)) continue;
    for (int k = 2; k >= 0; --k) table.corner[--start[t[k]]] = 3 * f + k;
  }
  return table;
}

//! A vertex a's corners: per corner, its face, and the keys (w << 32 | corner)
//! of its edges a -> next and prev -> a, each list sorted (insertion sorts:
//! a vertex has a handful), so that the corners of an edge are adjacent.
//! Reused from vertex to vertex.
struct Star {
  std::vector<int> face;
  std::vector<std::uint64_t> next, prev;
  std::vector<int> succ;  //!< per corner: the corner across its prev edge (the face with a -> prev), or -1
};

void gather_star(const MeshArrays& mesh, const CornerTable& table, int v, Star& star) {
  const int begin = table.start[v], n = table.start[v + 1] - begin;
  star.face.resize(n), star.next.resize(n), star.prev.resize(n), star.succ.assign(n, -1);
  for (int i = 0; i < n; ++i) {
    const int h = table.corner[begin + i], f = h / 3, k = h % 3;
    const auto& t = mesh.triangles[f];
    star.face[i] = f;
    star.next[i] = static_cast<std::uint64_t>(t[(k + 1) % 3]) << 32 | static_cast<std::uint32_t>(i);
    star.prev[i] = static_cast<std::uint64_t>(t[(k + 2) % 3]) << 32 | static_cast<std::uint32_t>(i);
  }
  for (std::vector<std::uint64_t>* keys : {&star.next, &star.prev}) {
    std::vector<std::uint64_t>& x = *keys;
    for (int i = 1; i < n; ++i) {
      const std::uint64_t key = x[i];
      int m = i;
      for (; m > 0 && x[m - 1] > key; --m) x[m] = x[m - 1];
      x[m] = key;
    }
  }
}

//! A union-find over the faces that many threads join at once (TBB, Boost
//! and CGAL have only serial ones): a root is linked under a smaller one by
//! compare-and-swap, finds halve their paths. Which sets result does not
//! depend on the order of the joins.
class ConcurrentUnionFind {
public:
  explicit ConcurrentUnionFind(std::size_t n) : parent_(n) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 16), [&](const auto& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i) parent_[i].store(static_cast<int>(i), std::memory_order_relaxed);
    });
  }
  int find(int x) {
    for (;;) {
      const int p = parent_[x].load(std::memory_order_acquire);
      if (p == x) return x;
      const int g = parent_[p].load(std::memory_order_acquire);
      if (g != p) parent_[x].store(g, std::memory_order_release);  // x is no root: only finds write it
      x = g;
    }
  }
  void unite(int a, int b) {
    for (;;) {
      a = find(a), b = find(b);
      if (a == b) return;
      if (a < b) std::swap(a, b);
      int expected = a;
      if (parent_[a].compare_exchange_strong(expected, b, std::memory_order_acq_rel)) return;
    }
  }
  bool is_root(int x) const { return parent_[x].load(std::memory_order_relaxed) == x; }

private:
  std::vector<std::atomic<int>> parent_;
};

struct EdgeCounts {
  long long edges = 0, boundary = 0, non_manifold_edges = 0, non_manifold_vertices = 0;
  EdgeCounts& operator+=(const EdgeCounts& o) {
    edges += o.edges, boundary += o.boundary, non_manifold_edges += o.non_manifold_edges;
    non_manifold_vertices += o.non_manifold_vertices;
    return *this;
  }
};

//! Whether a vertex's faces form one fan, given that each of its edges is
//! used at most once in each direction: the walk across prev edges from
//! `start` (the corner whose a -> next edge no face uses backwards, if any)
//! covers them all.
bool single_fan(const Star& star, int start) {
  const int n = static_cast<int>(star.succ.size());
  int steps = 1;
  for (int i = star.succ[start]; i >= 0 && i != start && steps <= n; i = star.succ[i]) ++steps;
  return steps == n;
}

//! Vertex a's edges a -- w, each neighbour w once (a merge of the sorted
//! keys): counted at its smaller end, as boundary when one face uses it,
//! non-manifold when two use it in one direction (as on an edge of three
//! faces); its faces joined in `faces`. Then a's fan, when its edges allow one.
void check_vertex(int a, Star& star, EdgeCounts& counts, ConcurrentUnionFind& faces) {
  const std::size_t n = star.face.size();
  constexpr std::uint64_t kEnd = ~std::uint64_t(0);
  auto corner = [](std::uint64_t key) { return static_cast<int>(key & 0xffffffffu); };
  bool edges_manifold = true;
  int open = 0, start = 0;
  for (std::size_t i = 0, j = 0; i < n || j < n;) {
    const std::uint64_t w = std::min(i < n ? star.next[i] >> 32 : kEnd, j < n ? star.prev[j] >> 32 : kEnd);
    const std::size_t i0 = i, j0 = j;
    while (i < n && star.next[i] >> 32 == w) ++i;
    while (j < n && star.prev[j] >> 32 == w) ++j;
    const std::size_t out = i - i0, in = j - j0;
    const bool bad = out > 1 || in > 1;
    edges_manifold = edges_manifold && !bad;
    if (out == 1 && in == 1) star.succ[corner(star.prev[j0])] = corner(star.next[i0]);
    if (out == 1 && in == 0) ++open, start = corner(star.next[i0]);
    if (a > static_cast<int>(w)) continue;
    ++counts.edges;
    counts.boundary += out + in == 1;
    counts.non_manifold_edges += bad;
    // The faces on the edge, joined (CGAL's components: faces that share an edge).
    const int first = star.face[corner(out > 0 ? star.next[i0] : star.prev[j0])];
    for (std::size_t k = i0; k < i; ++k) faces.unite(first, star.face[corner(star.next[k])]);
    for (std::size_t k = j0; k < j; ++k) faces.unite(first, star.face[corner(star.prev[k])]);
  }
  if (n > 0 && edges_manifold && (open > 1 || !single_fan(star, start))) ++counts.non_manifold_vertices;
}

}  // namespace

MeshValidation validate_mesh_arrays(const MeshArrays& mesh, bool self_intersections) {
  MeshValidation out;
  const int nv = static_cast<int>(mesh.points.size());
  const int nf = static_cast<int>(mesh.triangles.size());
  const CornerTable table = corner_table(mesh);
  const int valid_faces = table.start[nv] / 3;
  out.invalid_faces = nf - valid_faces;
  ConcurrentUnionFind faces(static_cast<std::size_t>(nf));
  const EdgeCounts counts = tbb::parallel_reduce(
      tbb::blocked_range<int>(0, nv, 4096), EdgeCounts{},
      [&](const tbb::blocked_range<int>& range, EdgeCounts sum) {
        Star star;
        for (int v = range.begin(); v != range.end(); ++v) {
          gather_star(mesh, table, v, star);
          check_vertex(v, star, sum, faces);
        }
        return sum;
      },
      [](EdgeCounts x, const EdgeCounts& y) { return x += y; });
  out.components = tbb::parallel_reduce(
      tbb::blocked_range<int>(0, nf, 1 << 16), 0,
      [&](const tbb::blocked_range<int>& range, int sum) {
        for (int f = range.begin(); f != range.end(); ++f)
          sum += faces.is_root(f) && valid_face(mesh.triangles[f], nv);
        return sum;
      },
      std::plus<int>());
  out.boundary_edges = static_cast<int>(counts.boundary);
  out.non_manifold_edges = static_cast<int>(counts.non_manifold_edges);
  out.non_manifold_vertices = static_cast<int>(counts.non_manifold_vertices);
  out.closed = counts.boundary == 0;
  out.manifold = out.non_manifold_edges == 0 && out.non_manifold_vertices == 0 && out.invalid_faces == 0;
  out.euler = static_cast<int>(nv - counts.edges + valid_faces);
  out.self_intersections = -1;
  if (self_intersections) {
    TriMesh built;  // CGAL's test runs on a mesh: built only for it
    if (fill_trimesh(mesh, built) < 0) out.self_intersections = count_self_intersections(built);
  }
  return out;
}

MeshValidation validate_mesh(const TriMesh& mesh, bool self_intersections) {
  MeshValidation out;
  // The checks only read the mesh: each is serial, so they run side by side.
  // (On a const OpenMesh mesh CGAL's dynamic property maps are vectors of
  // their own, properties_OpenMesh.h, so none of them adds a mesh property.)
  tbb::parallel_invoke(
      [&] {
        out.closed = CGAL::is_closed(mesh);
        for (auto e : mesh.edges()) out.boundary_edges += mesh.is_boundary(e);
      },
      [&] {
        std::vector<boost::graph_traits<TriMesh>::halfedge_descriptor> pinched;
        PMP::non_manifold_vertices(mesh, std::back_inserter(pinched));
        out.manifold = pinched.empty();
        std::vector<int> vertices;  // one half-edge per fan of each such vertex
        for (auto h : pinched) vertices.push_back(static_cast<int>(target(h, mesh).idx()));
        std::sort(vertices.begin(), vertices.end());
        out.non_manifold_vertices = static_cast<int>(std::unique(vertices.begin(), vertices.end()) - vertices.begin());
      },
      [&] {
        std::vector<std::size_t> component(mesh.n_faces());
        auto face_index = get(boost::face_index, mesh);
        auto component_map = boost::make_iterator_property_map(component.begin(), face_index);
        out.components = static_cast<int>(PMP::connected_components(mesh, component_map));
      });
  out.euler = static_cast<int>(mesh.n_vertices()) - static_cast<int>(mesh.n_edges()) +
              static_cast<int>(mesh.n_faces());

  out.self_intersections = self_intersections ? count_self_intersections(mesh) : -1;
  return out;
}

}  // namespace scales
