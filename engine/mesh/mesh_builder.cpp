#include "engine/mesh/mesh_builder.h"

#include "engine/system/memory.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <climits>

namespace scales {
namespace {

// Face half-edge h = 3 f + k runs from corner k of face f to corner k + 1.
inline int next_in_face(int h) { return h % 3 == 2 ? h - 2 : h + 1; }
inline int prev_in_face(int h) { return h % 3 == 0 ? h + 2 : h - 1; }

constexpr std::size_t kGrain = 4096;

}  // namespace

bool build_trimesh_connectivity(std::size_t n_vertices, const std::vector<std::array<int, 3>>& triangles,
                                TriMesh& mesh) {
  mesh.clear();
  const std::size_t n_faces = triangles.size();
  if (n_vertices >= INT_MAX || n_faces >= INT_MAX / 6) return false;
  const int nv = static_cast<int>(n_vertices);
  const int nh = static_cast<int>(3 * n_faces);
  auto from = [&](int h) { return triangles[h / 3][h % 3]; };
  auto to = [&](int h) { return triangles[h / 3][(h % 3 + 1) % 3]; };

  std::atomic<bool> ok{true};
  auto fail = [&] { ok.store(false, std::memory_order_relaxed); };

  // 1. Every corner in range, no repeated corner.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_faces, kGrain), [&](const auto& range) {
    for (std::size_t f = range.begin(); f != range.end(); ++f) {
      const auto& t = triangles[f];
      for (int c : t)
        if (c < 0 || c >= nv) fail();
      if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) fail();
    }
  });
  if (!ok) return false;

  // Memory: a mesh of millions of faces makes every array here tens of MB,
  // and fresh memory costs more to fault in than the work on it. So the
  // tables are released, or reused for the next one, as soon as they are
  // done with, and OpenMesh's arrays are allocated only once the vertex
  // tables are gone (glibc hands their memory to the first arrays of resize).

  // 2. Outgoing half-edges per vertex (a counting sort: each list in
  //    half-edge order, so everything below is independent of scheduling).
  std::vector<int> out_start = huge_vector<int>(n_vertices + 1, 0);
  for (int h = 0; h < nh; ++h) ++out_start[from(h) + 1];
  for (int v = 0; v < nv; ++v) out_start[v + 1] += out_start[v];
  std::vector<int> out_list = huge_vector<int>(nh), out_to = huge_vector<int>(nh);  // the half-edge, and where it goes (searched below)
  std::vector<int> last_out(out_start.begin(), out_start.end() - 1);  // the fill cursor, then v's last outgoing half-edge
  for (int h = 0; h < nh; ++h) {
    const int slot = last_out[from(h)]++;
    out_list[slot] = h;
    out_to[slot] = to(h);
  }

  // 3. Opposite of every face half-edge: the one half-edge b -> a of a -> b.
  //    An edge used twice in one direction, or by three faces, is not manifold.
  std::vector<int> opposite = huge_vector<int>(nh, -1);
  tbb::parallel_for(tbb::blocked_range<int>(0, nh, kGrain), [&](const auto& range) {
    for (int h = range.begin(); h != range.end(); ++h) {
      const int a = from(h), b = to(h);
      for (int i = out_start[a]; i < out_start[a + 1]; ++i)
        if (out_to[i] == b && out_list[i] != h) fail();
      int found = -1;
      for (int i = out_start[b]; i < out_start[b + 1]; ++i) {
        if (out_to[i] != a) continue;
        if (found >= 0) fail();
        found = out_list[i];
      }
      opposite[h] = found;
    }
  });
  if (!ok) return false;

  // 4. Per vertex: the unpaired face half-edge that ends at it (a boundary
  //    vertex has exactly one, an interior vertex none), one fan only, and its
  //    last outgoing half-edge (-1: isolated).
  std::vector<int> boundary_in = huge_vector<int>(n_vertices, -1);
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, kGrain), [&](const auto& range) {
    for (int v = range.begin(); v != range.end(); ++v) {
      const int begin = out_start[v], end = out_start[v + 1];
      last_out[v] = begin < end ? out_list[end - 1] : -1;
      if (begin == end) continue;  // isolated
      int unpaired_out = -1, unpaired_in = -1, n_out = 0, n_in = 0;
      for (int i = begin; i < end; ++i) {
        const int h = out_list[i];
        if (opposite[h] < 0) unpaired_out = h, ++n_out;
        if (opposite[prev_in_face(h)] < 0) unpaired_in = prev_in_face(h), ++n_in;
      }
      if (n_out != n_in || n_out > 1) {
        fail();
        continue;
      }
      boundary_in[v] = unpaired_in;
      // Walk the fan from the boundary (or anywhere): h -> opposite(prev(h)).
      const int start = n_out == 1 ? unpaired_out : out_list[begin];
      int steps = 0;
      for (int h = start; h >= 0 && steps <= end - begin;) {
        ++steps;
        h = opposite[prev_in_face(h)];
        if (h == start) break;
      }
      if (steps != end - begin) fail();
    }
  });
  if (!ok) return false;
  std::vector<int>().swap(out_start);
  std::vector<int>().swap(out_list);

  // 5. Edges in half-edge order: h owns its edge when it has no opposite or
  //    comes first; its OpenMesh half-edge is 2e, the opposite one 2e + 1.
  //    (In out_to's memory, which step 3 was the last to read.)
  std::vector<int> edge_of = std::move(out_to);
  int n_edges = 0;
  for (int h = 0; h < nh; ++h) edge_of[h] = opposite[h] < 0 || h < opposite[h] ? n_edges++ : -1;
  auto mesh_halfedge = [&](int h) {
    return HalfedgeHandle(edge_of[h] >= 0 ? 2 * edge_of[h] : 2 * edge_of[opposite[h]] + 1);
  };
  auto boundary_halfedge = [&](int h) { return HalfedgeHandle(2 * edge_of[h] + 1); };  // h unpaired

  // 6. Fill OpenMesh's arrays; every element is written by one task.
  mesh.resize(n_vertices, static_cast<std::size_t>(n_edges), n_faces);
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, kGrain), [&](const auto& range) {
    for (int v = range.begin(); v != range.end(); ++v) {
      const VertexHandle vh(v);
      if (boundary_in[v] >= 0) {
        mesh.set_halfedge_handle(vh, boundary_halfedge(boundary_in[v]));  // OpenMesh: boundary first
      } else if (last_out[v] >= 0) {
        // Its last face's, as add_face leaves it: circulators start in the same place.
        mesh.set_halfedge_handle(vh, mesh_halfedge(last_out[v]));
      }
    }
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, static_cast<int>(n_faces), kGrain), [&](const auto& range) {
    for (int f = range.begin(); f != range.end(); ++f) {
      const FaceHandle fh(f);
      for (int k = 0; k < 3; ++k) {
        const int h = 3 * f + k;
        const HalfedgeHandle he = mesh_halfedge(h);
        mesh.set_vertex_handle(he, VertexHandle(to(h)));
        mesh.set_face_handle(he, fh);
        mesh.set_next_halfedge_handle(he, mesh_halfedge(next_in_face(h)));
        if (opposite[h] < 0) {
          // The boundary half-edge b -> a continues with the boundary half-edge out of a.
          const HalfedgeHandle border = boundary_halfedge(h);
          mesh.set_vertex_handle(border, VertexHandle(from(h)));
          mesh.set_next_halfedge_handle(border, boundary_halfedge(boundary_in[from(h)]));
        }
      }
      // add_face(a, b, c) stores c -> a, so the face circulates a, b, c.
      mesh.set_halfedge_handle(fh, mesh_halfedge(3 * f + 2));
    }
  });
  return true;
}

bool build_trimesh(const std::vector<Vec3d>& points, const std::vector<std::array<int, 3>>& triangles,
                   TriMesh& mesh) {
  if (!build_trimesh_connectivity(points.size(), triangles, mesh)) return false;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), kGrain), [&](const auto& range) {
    for (std::size_t v = range.begin(); v != range.end(); ++v) mesh.set_point(VertexHandle(static_cast<int>(v)), points[v]);
  });
  return true;
}

int fill_trimesh(const MeshArrays& arrays, TriMesh& mesh) {
  if (build_trimesh(arrays.points, arrays.triangles, mesh)) return -1;
  mesh.clear();
  mesh.reserve(arrays.points.size(), 3 * arrays.triangles.size() / 2, arrays.triangles.size());
  for (const Vec3d& p : arrays.points) mesh.add_vertex(p);
  const int n_vertices = static_cast<int>(arrays.points.size());
  for (std::size_t f = 0; f < arrays.triangles.size(); ++f) {
    const auto& t = arrays.triangles[f];
    for (int c : t)
      if (c < 0 || c >= n_vertices) return static_cast<int>(f);
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) return static_cast<int>(f);
    if (!mesh.add_face(VertexHandle(t[0]), VertexHandle(t[1]), VertexHandle(t[2])).is_valid())
      return static_cast<int>(f);
  }
  return -1;
}

}  // namespace scales
