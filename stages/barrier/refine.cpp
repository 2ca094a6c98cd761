//! Longest-edge bisection of the growth region (M.-C. Rivara, "Algorithms for
//! refining triangular grids suitable for adaptive and multigrid techniques",
//! IJNME 1984), in place on an OpenMesh copy of the input.

#include "stages/barrier/refine.h"

#include "engine/core/errors.h"
#include "engine/system/interrupt.h"

#include <cmath>
#include <queue>
#include <string>
#include <utility>

namespace scales {

RefineResult refine_surface(const TriMesh& input, const std::vector<char>& growth_faces,
                            double max_edge_length) {
  return refine_surface(input, growth_faces, max_edge_length, nullptr);
}

RefineResult refine_surface(const TriMesh& input, const std::vector<char>& growth_faces,
                            double max_edge_length, const std::vector<double>* vertex_scale) {
  if (growth_faces.size() != input.n_faces())
    throw InvalidInput("refine_surface: the growth-region flags have " +
                       std::to_string(growth_faces.size()) + " entries for a mesh of " +
                       std::to_string(input.n_faces()) + " faces");
  if (!(max_edge_length > 0) || !std::isfinite(max_edge_length))
    throw InvalidInput("refine_surface: the target edge length must be > 0 (got " +
                       std::to_string(max_edge_length) + ")");

  if (vertex_scale) {
    if (vertex_scale->size() != input.n_vertices())
      throw InvalidInput("refine_surface: the vertex scale has " + std::to_string(vertex_scale->size()) +
                         " entries for a mesh of " + std::to_string(input.n_vertices()) + " vertices");
    for (double v : *vertex_scale)
      if (!(v > 0) || !std::isfinite(v)) throw InvalidInput("refine_surface: vertex scales must be > 0");
  }

  RefineResult out;
  TriMesh& m = out.mesh;
  m = input;
  std::vector<double>& scale = out.vertex_scale;
  if (vertex_scale) scale = *vertex_scale;

  // Input faces to refine: the growth faces and those sharing a vertex with one,
  // so that the region's boundary edges and their neighbourhood are fine too.
  std::vector<char> vertex_touch(input.n_vertices(), 0);
  for (auto f : input.faces())
    if (growth_faces[f.idx()])
      for (auto v : input.fv_range(f)) vertex_touch[v.idx()] = 1;
  std::vector<char> origin_refined(input.n_faces(), 0);
  for (auto f : input.faces())
    for (auto v : input.fv_range(f)) origin_refined[f.idx()] |= vertex_touch[v.idx()];

  // The origin travels with split_copy, which copies face properties to new faces.
  OpenMesh::FPropHandleT<int> origin;
  m.add_property(origin);
  for (auto f : m.faces()) m.property(origin, f) = f.idx();

  const double limit2 = max_edge_length * max_edge_length;
  auto eligible = [&](EdgeHandle e) {
    for (int i = 0; i < 2; ++i) {
      const auto f = m.face_handle(m.halfedge_handle(e, i));
      if (f.is_valid() && origin_refined[m.property(origin, f)]) return true;
    }
    return false;
  };
  // Max-heap on squared length; ties by lower edge id for determinism.
  using Entry = std::pair<double, int>;
  auto cmp = [](const Entry& a, const Entry& b) {
    return a.first < b.first || (a.first == b.first && a.second > b.second);
  };
  std::priority_queue<Entry, std::vector<Entry>, decltype(cmp)> heap(cmp);
  //! The squared length limit of an edge: uniform, or graded by its ends' scale.
  auto limit_of = [&](EdgeHandle e) {
    if (!vertex_scale) return limit2;
    const auto h = m.halfedge_handle(e, 0);
    const double s = std::min(scale[m.from_vertex_handle(h).idx()], scale[m.to_vertex_handle(h).idx()]);
    return limit2 * s * s;
  };
  auto push = [&](EdgeHandle e) {
    const double l2 = m.calc_edge_sqr_length(e);
    if (l2 > limit_of(e) && eligible(e)) heap.push({l2, e.idx()});
  };
  for (auto e : m.edges()) push(e);

  // Rivara's conformity rule: an edge is bisected only once it is the longest
  // edge of both its triangles; a longer edge of a neighbour (outside the
  // region, say) is bisected first, so no triangle is split off-longest.
  auto longest_other = [&](EdgeHandle e) {
    EdgeHandle best;
    double best_l2 = m.calc_edge_sqr_length(e);
    for (int i = 0; i < 2; ++i) {
      const auto f = m.face_handle(m.halfedge_handle(e, i));
      if (!f.is_valid()) continue;
      for (auto fe : m.fe_range(f)) {
        const double l2 = m.calc_edge_sqr_length(fe);
        if (l2 > best_l2) {  // strictly longer: the walk terminates
          best_l2 = l2;
          best = fe;
        }
      }
    }
    return best;
  };
  std::vector<EdgeHandle> chain;
  auto bisect = [&](EdgeHandle e) {
    const auto h = m.halfedge_handle(e, 0);
    const Vec3d mid = 0.5 * (m.point(m.from_vertex_handle(h)) + m.point(m.to_vertex_handle(h)));
    if (vertex_scale)
      scale.push_back(0.5 * (scale[m.from_vertex_handle(h).idx()] + scale[m.to_vertex_handle(h).idx()]));
    const auto v = m.add_vertex(mid);
    m.split_copy(e, v);
    ++out.splits;
    for (auto ve : m.ve_range(v)) push(ve);
  };
  InterruptPoll poll("growth (surface refinement)");
  while (!heap.empty()) {
    poll.tick();
    const auto [l2, idx] = heap.top();
    heap.pop();
    const EdgeHandle e(idx);
    if (m.calc_edge_sqr_length(e) != l2) continue;  // stale: the edge was split meanwhile
    // Walk to the longest edge of the neighbourhood (lengths grow strictly), split back.
    chain.assign(1, e);
    while (!chain.empty()) {
      const EdgeHandle longer = longest_other(chain.back());
      if (longer.is_valid()) {
        chain.push_back(longer);
        continue;
      }
      bisect(chain.back());
      chain.pop_back();
    }
  }

  out.face_origin.resize(m.n_faces());
  out.growth_faces.resize(m.n_faces());
  for (auto f : m.faces()) {
    const int o = m.property(origin, f);
    out.face_origin[f.idx()] = o;
    out.growth_faces[f.idx()] = growth_faces[o];
    if (growth_faces[o])
      for (auto e : m.fe_range(f))
        out.max_edge_in_region = std::max(out.max_edge_in_region, m.calc_edge_length(e));
  }
  m.remove_property(origin);
  return out;
}

}  // namespace scales
