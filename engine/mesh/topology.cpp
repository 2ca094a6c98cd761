// Topological figures of a triangle mesh: counts, boundary loops, connected
// components, Euler characteristic, genus, closedness, manifoldness, bounds.

#include "engine/mesh/topology.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <vector>

namespace scales {

Topology compute_topology(const TriMesh& mesh) {
  Topology t;

  // Components by faces: vertices joined through the faces they share.
  // Isolated vertices belong to no component.
  std::vector<int> parent(mesh.n_vertices());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const FaceHandle fh : mesh.faces()) {
    ++t.faces;
    int first = -1;
    for (const VertexHandle vh : mesh.fv_range(fh)) {
      if (first < 0) first = find(vh.idx());
      else parent[find(vh.idx())] = first;
    }
  }

  // Per component: V, E, F and boundary loops, for its own Euler characteristic.
  struct Figures {
    long long v = 0, e = 0, f = 0, b = 0;
  };
  std::vector<int> component(mesh.n_vertices(), -1);
  std::vector<Figures> figures;
  auto component_of = [&](VertexHandle vh) {
    const int root = find(vh.idx());
    if (component[root] < 0) {
      component[root] = static_cast<int>(figures.size());
      figures.emplace_back();
    }
    return component[root];
  };

  constexpr double inf = std::numeric_limits<double>::infinity();
  t.bbox_min = {inf, inf, inf};
  t.bbox_max = {-inf, -inf, -inf};
  for (const VertexHandle vh : mesh.vertices()) {
    ++t.vertices;
    const Vec3d& p = mesh.point(vh);
    for (int k = 0; k < 3; ++k) {
      t.bbox_min[k] = std::min(t.bbox_min[k], p[k]);
      t.bbox_max[k] = std::max(t.bbox_max[k], p[k]);
    }
    if (!mesh.is_isolated(vh)) ++figures[component_of(vh)].v;
    if (!mesh.is_manifold(vh)) t.manifold = false;
  }
  if (t.vertices == 0) t.bbox_min = t.bbox_max = {0, 0, 0};

  for (const EdgeHandle eh : mesh.edges()) {
    ++t.edges;
    if (mesh.is_boundary(eh)) ++t.boundary_edges;
    ++figures[component_of(mesh.from_vertex_handle(mesh.halfedge_handle(eh, 0)))].e;
  }
  for (const FaceHandle fh : mesh.faces()) ++figures[component_of(*mesh.cfv_begin(fh))].f;

  // Boundary loops: cycles of boundary halfedges along next_halfedge.
  std::vector<char> seen(mesh.n_halfedges(), 0);
  for (const HalfedgeHandle start : mesh.halfedges()) {
    if (seen[start.idx()] || !mesh.is_boundary(start)) continue;
    ++t.boundary_loops;
    ++figures[component_of(mesh.from_vertex_handle(start))].b;
    HalfedgeHandle h = start;
    for (std::size_t steps = 0; !seen[h.idx()] && steps <= mesh.n_halfedges(); ++steps) {
      seen[h.idx()] = 1;
      h = mesh.next_halfedge_handle(h);
    }
  }

  t.components = static_cast<int>(figures.size());
  t.euler = t.vertices - t.edges + t.faces;
  for (const Figures& c : figures) t.genus += static_cast<int>((2 - (c.v - c.e + c.f) - c.b) / 2);
  t.closed = t.faces > 0 && t.boundary_edges == 0;
  return t;
}

}  // namespace scales
