//! Flattening of a region to scale space (paper 4). The projection along o_z
//! is what the paper uses; a local parameterization (CGAL's ARAP started
//! from LSCM, then LSCM alone, then a mean-value map on a circle, which
//! cannot fold) replaces it when it folds.

#include "stages/region/flatten.h"

#include "engine/core/geometry2d.h"

#include "engine/core/region_error.h"

#define CGAL_EIGEN3_ENABLED 1
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_parameterization/ARAP_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/Circular_border_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/LSCM_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/Mean_value_coordinates_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/Two_vertices_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/parameterize.h>
#include <CGAL/Polygon_2_algorithms.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>

namespace scales {
namespace {

namespace SMP = CGAL::Surface_mesh_parameterization;
using Epick = CGAL::Exact_predicates_inexact_constructions_kernel;
using SK = CGAL::Simple_cartesian<double>;
using SMesh = CGAL::Surface_mesh<SK::Point_3>;


double tri_area2(const std::vector<Vec2d>& uv, const Tri& t) {
  return cross2(uv[t[1]] - uv[t[0]], uv[t[2]] - uv[t[0]]);
}

double bbox_diagonal(const std::vector<Vec2d>& uv) {
  if (uv.empty()) return 0;
  Vec2d lo = uv[0], hi = uv[0];
  for (const Vec2d& p : uv) {
    lo.minimize(p);
    hi.maximize(p);
  }
  return (hi - lo).norm();
}

[[noreturn]] void fail(const Region& region, const std::string& reason) {
  throw RegionError(region.id, "flatten", reason);
}

//! Checks that the triangles form an oriented disk whose boundary is exactly
//! `boundary`, in its direction (Euler characteristic 1, one boundary loop).
void check_disk(const Region& region, const FlatRegion& flat) {
  const std::size_t nb = flat.boundary.size();
  if (nb < 3) fail(region, "boundary loop has " + std::to_string(nb) + " vertices (needs at least 3)");
  // Directed edges as (undirected key, direction bit), sorted: a counting
  // sort on the smaller end (a local id), then each end's few keys.
  const std::size_t nv = flat.global_ids.size();
  std::vector<int> start(nv + 2, 0);
  for (const Tri& t : flat.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (a == b) fail(region, "a face has a repeated vertex");
      ++start[std::min(a, b) + 2];
    }
  }
  for (std::size_t v = 2; v < start.size(); ++v) start[v] += start[v - 1];
  std::vector<std::uint64_t> edges(3 * flat.triangles.size());
  for (const Tri& t : flat.triangles) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = static_cast<std::uint32_t>(t[k]), b = static_cast<std::uint32_t>(t[(k + 1) % 3]);
      const std::uint64_t lo = std::min(a, b), hi = std::max(a, b);
      edges[start[lo + 1]++] = (lo << 33) | (hi << 1) | (a < b ? 0u : 1u);
    }
  }
  for (std::size_t v = 0; v < nv; ++v) std::sort(edges.begin() + start[v], edges.begin() + start[v + 1]);
  std::vector<std::uint64_t> boundary_edges;  // directed, same encoding
  std::size_t n_edges = 0;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && (edges[j] >> 1) == (edges[i] >> 1)) ++j;
    ++n_edges;
    if (j - i == 1) {
      boundary_edges.push_back(edges[i]);
    } else if (j - i > 2 || (edges[i] & 1) == (edges[i + 1] & 1)) {
      fail(region, "faces are not an oriented 2-manifold (an edge is used " + std::to_string(j - i) +
                       " times or twice in the same direction)");
    }
    i = j;
  }
  if (boundary_edges.size() != nb) {
    fail(region, "the faces have " + std::to_string(boundary_edges.size()) + " boundary edges but the loop has " +
                     std::to_string(nb) + " (not a disk bounded by the loop)");
  }
  for (std::size_t i = 0; i < nb; ++i) {
    const std::uint32_t a = static_cast<std::uint32_t>(flat.boundary[i]),
                        b = static_cast<std::uint32_t>(flat.boundary[(i + 1) % nb]);
    const std::uint64_t lo = std::min(a, b), hi = std::max(a, b);
    const std::uint64_t key = (lo << 33) | (hi << 1) | (a < b ? 0u : 1u);
    if (!std::binary_search(boundary_edges.begin(), boundary_edges.end(), key)) {
      fail(region, "boundary edge " + std::to_string(i) + " (vertices " + std::to_string(flat.global_ids[a]) + ", " +
                       std::to_string(flat.global_ids[b]) +
                       ") is not a boundary edge of the faces in the loop's direction");
    }
  }
  const long euler = static_cast<long>(flat.global_ids.size()) - static_cast<long>(n_edges) +
                     static_cast<long>(flat.triangles.size());
  if (euler != 1) fail(region, "the faces are not a disk (Euler characteristic " + std::to_string(euler) + ")");
}

enum class Parameterizer { arap, lscm, mean_value };

//! Parameterizes the region with CGAL: ARAP (`arap_iterations` local/global
//! rounds from LSCM's map), LSCM, or a mean-value map with the boundary on a
//! circle. Empty on solver failure.
std::vector<Vec2d> parameterize(const FlatRegion& flat, Parameterizer method, int arap_iterations) {
  SMesh sm;
  std::vector<SMesh::Vertex_index> vs;
  vs.reserve(flat.positions.size());
  for (const Vec3d& p : flat.positions) vs.push_back(sm.add_vertex(SK::Point_3(p[0], p[1], p[2])));
  for (const Tri& t : flat.triangles) {
    if (sm.add_face(vs[t[0]], vs[t[1]], vs[t[2]]) == SMesh::null_face()) return {};
  }
  SMesh::Halfedge_index border;
  for (auto h : sm.halfedges()) {
    if (sm.is_border(h)) {
      border = h;
      break;
    }
  }
  if (border == SMesh::null_halfedge()) return {};
  auto uvmap = sm.add_property_map<SMesh::Vertex_index, SK::Point_2>("v:uv").first;
  SMP::Error_code err;
  if (method == Parameterizer::arap) {
    using Arap = SMP::ARAP_parameterizer_3<SMesh>;
    const Arap arap(Arap::Border_parameterizer(), Arap::Solver_traits(), /*lambda, CGAL's default*/ 1000.,
                    static_cast<unsigned>(arap_iterations));
    err = SMP::parameterize(sm, arap, border, uvmap);
  } else if (method == Parameterizer::lscm) {
    err = SMP::parameterize(sm, SMP::LSCM_parameterizer_3<SMesh>(), border, uvmap);
  } else {
    err = SMP::parameterize(sm, SMP::Mean_value_coordinates_parameterizer_3<SMesh>(), border, uvmap);
  }
  if (err != SMP::OK) return {};
  std::vector<Vec2d> uv(vs.size());
  for (std::size_t i = 0; i < vs.size(); ++i) {
    const auto& q = uvmap[vs[i]];
    uv[i] = Vec2d(q.x(), q.y());
    if (!std::isfinite(uv[i][0]) || !std::isfinite(uv[i][1])) return {};
  }
  return uv;
}

//! Maps `param` onto the frame: mirrored if it is clockwise, rotated onto the
//! projection `target` (least squares), scaled to the region's 3D area.
void align_to_frame(const FlatRegion& flat, std::vector<Vec2d>& param, const std::vector<Vec2d>& target) {
  double area_param = 0, area_3d = 0;
  for (const Tri& t : flat.triangles) {
    area_param += 0.5 * tri_area2(param, t);
    area_3d += 0.5 * ((flat.positions[t[1]] - flat.positions[t[0]]) % (flat.positions[t[2]] - flat.positions[t[0]])).norm();
  }
  if (area_param < 0) {
    for (Vec2d& p : param) p[0] = -p[0];
    area_param = -area_param;
  }
  using C = std::complex<double>;
  const double n = static_cast<double>(param.size());
  C zm(0, 0), wm(0, 0);
  for (std::size_t i = 0; i < param.size(); ++i) {
    zm += C(param[i][0], param[i][1]);
    wm += C(target[i][0], target[i][1]);
  }
  zm /= n;
  wm /= n;
  C a(0, 0);
  for (std::size_t i = 0; i < param.size(); ++i) {
    a += std::conj(C(param[i][0], param[i][1]) - zm) * (C(target[i][0], target[i][1]) - wm);
  }
  const C rot = std::abs(a) > 0 ? a / std::abs(a) : C(1, 0);
  const double s = area_param > 0 ? std::sqrt(area_3d / area_param) : 1.0;
  const C m = rot * s;
  const C b = wm - m * zm;
  for (Vec2d& p : param) {
    const C w = m * C(p[0], p[1]) + b;
    p = Vec2d(w.real(), w.imag());
  }
}

//! A per-thread map from surface vertex ids to one region's local ids: an
//! epoch stamp per vertex, so that a region (about 100 of the fish's 161,580
//! vertices) neither clears the map nor searches its sorted ids.
class LocalIds {
public:
  //! The calling thread's map, emptied, for vertex ids below n.
  static LocalIds& fresh(std::size_t n) {
    thread_local LocalIds ids;
    if (ids.slots_.size() < n) ids.slots_.assign(n, Slot{});
    if (++ids.epoch_ == 0) {  // wrapped: old stamps would read as current
      std::fill(ids.slots_.begin(), ids.slots_.end(), Slot{});
      ids.epoch_ = 1;
    }
    return ids;
  }
  //! Marks g as in the region; true the first time.
  bool insert(int g) {
    Slot& slot = slots_[g];
    if (slot.epoch == epoch_) return false;
    slot = Slot{epoch_, -1};
    return true;
  }
  void set(int g, int local) { slots_[g].local = local; }
  //! g's local id, -1 when g is not in the region.
  int get(int g) const { return g >= 0 && static_cast<std::size_t>(g) < slots_.size() && slots_[g].epoch == epoch_ ? slots_[g].local : -1; }

private:
  struct Slot {
    std::uint32_t epoch = 0;
    int local = -1;
  };
  std::vector<Slot> slots_;
  std::uint32_t epoch_ = 0;
};

//! Whether the projection leaves some triangle less than `fraction` of its
//! surface area (FlattenParams::squash_area_fraction).
bool squashes(const FlatRegion& flat, double fraction) {
  if (!(fraction > 0)) return false;
  for (const Tri& t : flat.triangles) {
    const Vec3d& a = flat.positions[t[0]];
    const Vec3d& b = flat.positions[t[1]];
    const Vec3d& c = flat.positions[t[2]];
    if (tri_area2(flat.uv, t) < fraction * ((b - a) % (c - a)).norm()) return true;
  }
  return false;
}

}  // namespace

bool is_embedding(const FlatRegion& flat, double fold_area_epsilon) {
  const double diag = bbox_diagonal(flat.uv);
  const double eps = 2.0 * fold_area_epsilon * diag * diag;  // tri_area2 is twice the area
  for (const Tri& t : flat.triangles) {
    if (!(tri_area2(flat.uv, t) > eps)) return false;
  }
  std::vector<Epick::Point_2> poly;
  poly.reserve(flat.boundary.size());
  for (int v : flat.boundary) poly.emplace_back(flat.uv[v][0], flat.uv[v][1]);
  return CGAL::is_simple_2(poly.begin(), poly.end(), Epick());
}

FlatRegion flatten(const TriMesh& surface, const Region& region, const FlattenParams& params) {
  return flatten(surface, region, region.site.frame, params);
}

FlatRegion flatten(const TriMesh& surface, const Region& region, const Frame& frame, const FlattenParams& params) {
  FlatRegion flat;
  flat.region_id = region.id;
  flat.origin = region.site.position;
  flat.frame = frame;
  if (region.faces.empty()) fail(region, "the region has no faces");

  // Local vertex ids: the sorted global ids of the region's faces.
  const int n_faces_surface = static_cast<int>(surface.n_faces());
  std::vector<int>& ids = flat.global_ids;
  ids.reserve(region.boundary.size() + region.faces.size() / 2 + 8);  // Euler: V ~ F/2 + B/2
  LocalIds& map = LocalIds::fresh(surface.n_vertices());
  for (int f : region.faces) {
    if (f < 0 || f >= n_faces_surface) fail(region, "face id " + std::to_string(f) + " is not a face of the surface");
    for (auto v : surface.fv_range(FaceHandle(f)))
      if (map.insert(v.idx())) ids.push_back(v.idx());
  }
  std::sort(ids.begin(), ids.end());
  for (std::size_t i = 0; i < ids.size(); ++i) map.set(ids[i], static_cast<int>(i));
  auto local = [&](int g) { return map.get(g); };

  flat.triangles.reserve(region.faces.size());
  for (int f : region.faces) {
    Tri t{};
    int k = 0;
    for (auto v : surface.fv_range(FaceHandle(f))) {
      if (k < 3) t[k] = local(v.idx());
      ++k;
    }
    if (k != 3) fail(region, "face " + std::to_string(f) + " is not a triangle");
    flat.triangles.push_back(t);
  }
  flat.boundary.reserve(region.boundary.size());
  for (int g : region.boundary) {
    const int l = local(g);
    if (l < 0) fail(region, "boundary vertex " + std::to_string(g) + " is not a vertex of the region's faces");
    flat.boundary.push_back(l);
  }
  {
    std::vector<int> sorted = flat.boundary;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
      fail(region, "the boundary loop visits a vertex twice");
    }
  }
  check_disk(region, flat);

  // The paper's projection onto the site's tangent plane.
  flat.positions.reserve(ids.size());
  flat.uv.reserve(ids.size());
  const Frame& fr = flat.frame;
  for (int g : ids) {
    const Vec3d& p = surface.point(VertexHandle(g));
    flat.positions.push_back(p);
    const Vec3d d = p - flat.origin;
    flat.uv.emplace_back(d | fr.ox, d | fr.oy);
  }
  if (!params.force_fallback && !squashes(flat, params.squash_area_fraction) &&
      is_embedding(flat, params.fold_area_epsilon)) {
    return flat;
  }

  // The projection folds or squashes: parameterize locally, then put it back in the frame.
  flat.used_fallback = true;
  const std::vector<Vec2d> projected = flat.uv;
  for (Parameterizer method : {Parameterizer::arap, Parameterizer::lscm, Parameterizer::mean_value}) {
    if (method == Parameterizer::arap && params.arap_iterations <= 0) continue;
    std::vector<Vec2d> uv = parameterize(flat, method, params.arap_iterations);
    if (uv.empty()) continue;
    align_to_frame(flat, uv, projected);
    flat.uv = std::move(uv);
    if (is_embedding(flat, params.fold_area_epsilon)) return flat;
  }
  fail(region, "the projection along o_z folds and so do the ARAP, LSCM and mean-value parameterizations");
}

}  // namespace scales
