// Hexagonal spawning of scale-sites (paper 3.1), breadth-first from the
// lateral line, with re-seeding of the parts the expansion does not reach.

#include "stages/barrier/spawn.h"

#include "engine/core/errors.h"
#include "engine/system/interrupt.h"
#include "engine/core/tangent.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <optional>
#include <string>
#include <unordered_map>

namespace scales {
namespace {

//! Normals this opposed (cos below it) belong to the two sides of a thin part.
constexpr double kOppositeCos = -0.5;

//! v rotated about unit axis k by the angle with cosine c and sine s (Rodrigues).
Vec3d rotate(const Vec3d& v, const Vec3d& k, double c, double s) {
  return v * c + OpenMesh::cross(k, v) * s + k * (OpenMesh::dot(k, v) * (1 - c));
}

//! The parent's frame carried to a point with normal n (paper 3.1): rotation
//! about o_z x n by the angle between them, then exact orthonormalisation.
Frame carry_frame(const Frame& parent, const Vec3d& n) {
  const Vec3d axis = OpenMesh::cross(parent.oz, n);
  const double s = axis.norm();
  const double c = OpenMesh::dot(parent.oz, n);
  Vec3d ox = parent.ox;
  if (s > 1e-12)
    ox = rotate(parent.ox, axis / s, c, s);
  // s == 0 and c < 0 (n = -o_z): half a turn about o_x leaves o_x unchanged.
  Frame f;
  f.oz = n;
  f.ox = tangent_unit(ox, n);
  if (f.ox.sqrnorm() == 0) f.ox = any_tangent(n);
  f.oy = OpenMesh::cross(n, f.ox);
  return f;
}

//! Uniform hash grid of site positions, cell size gamma (with a sizing field:
//! gamma times the geometric mean of the smallest and largest factor, which
//! bounds both the sites per cell where f is small and the cells searched
//! where f is large by the square root of the factor range).
class SiteGrid {
public:
  SiteGrid(double cell, const std::vector<Site>& sites) : inv_(1.0 / cell), sites_(sites) {}

  void insert(int id) { cells_[key(cell_of(sites_[id].position))].push_back(id); }

  //! True when a site within `radius` of p has a normal not opposite to n.
  bool blocked(const Vec3d& p, const Vec3d& n, double radius) const {
    const auto c = cell_of(p);
    const double r2 = radius * radius;
    // Cells within `radius`: one ring when radius <= cell (always without a sizing field).
    const int k = std::max(1, static_cast<int>(std::ceil(radius * inv_ - 1e-9)));
    for (int dx = -k; dx <= k; ++dx)
      for (int dy = -k; dy <= k; ++dy)
        for (int dz = -k; dz <= k; ++dz) {
          const auto it = cells_.find(key({c[0] + dx, c[1] + dy, c[2] + dz}));
          if (it == cells_.end()) continue;
          for (int id : it->second) {
            const Site& s = sites_[id];
            if ((s.position - p).sqrnorm() < r2 && OpenMesh::dot(s.frame.oz, n) >= kOppositeCos)
              return true;
          }
        }
    return false;
  }

private:
  std::array<std::int64_t, 3> cell_of(const Vec3d& p) const {
    return {static_cast<std::int64_t>(std::floor(p[0] * inv_)),
            static_cast<std::int64_t>(std::floor(p[1] * inv_)),
            static_cast<std::int64_t>(std::floor(p[2] * inv_))};
  }
  static std::uint64_t key(const std::array<std::int64_t, 3>& c) {
    // 21 bits per axis (cells clamped to +-2^20): plenty for any gamma that passes max_sites.
    std::uint64_t k = 0;
    for (int i = 0; i < 3; ++i) {
      const std::int64_t v = std::clamp<std::int64_t>(c[i], -(1 << 20), (1 << 20) - 1) + (1 << 20);
      k = (k << 21) | static_cast<std::uint64_t>(v);
    }
    return k;
  }

  double inv_;
  const std::vector<Site>& sites_;
  std::unordered_map<std::uint64_t, std::vector<int>> cells_;
};

//! Connected components of the growth faces (through shared edges); -1 outside.
std::vector<int> growth_components(const TriMesh& mesh, const std::vector<char>& in, int* count) {
  std::vector<int> parent(mesh.n_faces());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const int a = mesh.face_handle(mesh.halfedge_handle(e, 0)).idx();
    const int b = mesh.face_handle(mesh.halfedge_handle(e, 1)).idx();
    if (in[a] && in[b]) {
      const int ra = find(a), rb = find(b);
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
  }
  std::vector<int> comp(mesh.n_faces(), -1);
  std::vector<int> id_of_root(mesh.n_faces(), -1);
  int n = 0;
  for (size_t f = 0; f < comp.size(); ++f) {
    if (!in[f]) continue;
    const int r = find(static_cast<int>(f));
    if (id_of_root[r] < 0) id_of_root[r] = n++;
    comp[f] = id_of_root[r];
  }
  *count = n;
  return comp;
}

//! The centroid of face f as a surface point (the re-seeding's test point).
SurfacePoint face_centre(const TriMesh& mesh, FaceHandle f) {
  SurfacePoint at;
  at.face = f;
  at.barycentric = Vec3d(1.0 / 3, 1.0 / 3, 1.0 / 3);
  for (auto v : mesh.fv_range(f)) at.point += mesh.point(v) / 3.0;
  return at;
}

class Spawner {
public:
  Spawner(const SurfaceQuery& surface, const std::vector<char>& in, const SpawnParams& params,
          double grid_factor, SpawnResult& result)
      : surface_(surface), in_(in), factor_(params.factor), gamma_(params.gamma),
        min_dist_(params.gamma * (1 - params.epsilon)), max_sites_(params.max_sites),
        result_(result), grid_(params.gamma * grid_factor, result.sites) {}

  //! The sizing factor at a surface point (1 without a field).
  double factor_at(const SurfacePoint& p) const {
    if (!factor_) return 1.0;
    double f = 0;
    int k = 0;
    for (auto v : surface_.mesh().fv_range(p.face)) f += p.barycentric[k++] * (*factor_)[v.idx()];
    return f;
  }

  //! Adds a site (already accepted) and queues it for expansion.
  void add(const Site& site) {
    if (static_cast<int>(result_.sites.size()) >= max_sites_)
      throw ConfigError("gamma: more than " + std::to_string(max_sites_) +
                        " sites spawned; gamma is too small for this mesh");
    result_.sites.push_back(site);
    const int id = static_cast<int>(result_.sites.size()) - 1;
    grid_.insert(id);
    queue_.push_back(id);
  }

  //! Breadth-first expansion until the queue is empty, a wave at a time: the
  //! queue's sites (one BFS level) project their six candidates in parallel
  //! (a projection depends on its parent alone), then the candidates are
  //! tested and added serially in the FIFO's order (parent, then k), so the
  //! sites and their order are those of a one-by-one FIFO expansion.
  void expand() {
    while (!queue_.empty()) {
      throw_if_interrupted("sites (spawning)");
      std::vector<int> wave(queue_.begin(), queue_.end());
      queue_.clear();
      std::vector<Candidate> candidates(6 * wave.size());
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, wave.size(), 16), [&](const auto& range) {
        for (std::size_t i = range.begin(); i != range.end(); ++i)
          for (int k = 0; k < 6; ++k) candidates[6 * i + k] = candidate(result_.sites[wave[i]], k);
      });
      for (std::size_t i = 0; i < wave.size(); ++i) {
        const Site parent = result_.sites[wave[i]];  // copy: add() may reallocate
        for (int k = 0; k < 6; ++k) {
          const Candidate& c = candidates[6 * i + k];
          if (!c.inside) {
            ++result_.rejected_outside;
            continue;
          }
          if (grid_.blocked(c.at.point, c.normal, min_dist_ * c.size)) {
            ++result_.rejected_close;
            continue;
          }
          Site child;
          child.position = c.at.point;
          child.frame = carry_frame(parent.frame, c.normal);
          child.size = c.size;
          add(child);
          ++result_.spawned;
        }
      }
    }
  }

  bool covered(const Vec3d& p, const Vec3d& n, double size) const { return grid_.blocked(p, n, gamma_ * size); }

private:
  //! A candidate site: its surface point, the normal and sizing factor there,
  //! and whether it lies on the growth region.
  struct Candidate {
    SurfacePoint at;
    Vec3d normal{0, 0, 0};
    double size = 1;
    bool inside = false;
  };

  //! The k-th of a parent's six candidates (paper 3.1), projected onto the surface.
  Candidate candidate(const Site& parent, int k) const {
    const double spacing = gamma_ * parent.size;  // the local spacing (size 1: gamma)
    const double a = k * M_PI / 3.0;
    const Vec3d c = parent.position + spacing * (std::cos(a) * parent.frame.ox + std::sin(a) * parent.frame.oy);
    Candidate out;
    const std::optional<SurfacePoint> projected = project(c, parent.frame.oz, spacing);
    if (!projected || !in_[projected->face.idx()]) return out;
    out.at = *projected;
    out.normal = surface_.normal_at(out.at);
    out.size = factor_at(out.at);
    out.inside = true;
    return out;
  }

  //! The candidate's surface point: along the parent's normal both ways,
  //! keeping the nearest hit within gamma whose normal agrees with o_z, else
  //! the closest point (missed line, or only the opposite side of a thin part).
  //! None when that closest point lies on a boundary edge of an open mesh
  //! away from the candidate: the candidate fell off the surface's edge, and
  //! clamping it onto the border would break the lattice there.
  std::optional<SurfacePoint> project(const Vec3d& c, const Vec3d& oz, double spacing) const {
    std::optional<SurfacePoint> best;
    for (const Vec3d& dir : {oz, -oz}) {
      auto hit = surface_.ray_hit(c, dir);
      if (!hit || hit->distance > spacing) continue;
      if (OpenMesh::dot(surface_.normal_at(*hit), oz) <= 0) continue;
      if (!best || hit->distance < best->distance) best = hit;
    }
    if (best) return best;
    SurfacePoint q = surface_.closest_point(c);
    if (q.distance > 1e-6 * gamma_ && on_boundary(q)) return std::nullopt;
    return q;
  }

  //! True when p lies on a boundary edge of its face (barycentric coordinate
  //! of the opposite corner ~ 0).
  bool on_boundary(const SurfacePoint& p) const {
    const TriMesh& mesh = surface_.mesh();
    // Both circulations start at the face's halfedge: corner k is to_vertex of
    // the k-th halfedge, which runs from corner k-1 to corner k.
    int k = 0;
    for (auto h : mesh.fh_range(p.face)) {
      const int opposite = (k + 1) % 3;
      if (mesh.is_boundary(mesh.opposite_halfedge_handle(h)) && p.barycentric[opposite] < 1e-9)
        return true;
      ++k;
    }
    return false;
  }

  const SurfaceQuery& surface_;
  const std::vector<char>& in_;
  const std::vector<double>* factor_;
  double gamma_, min_dist_;
  int max_sites_;
  SpawnResult& result_;
  SiteGrid grid_;
  std::vector<int> queue_;  // the next wave, in FIFO order
};

}  // namespace

SpawnResult spawn_sites(const SurfaceQuery& surface, const std::vector<char>& growth_faces,
                        std::vector<Site> seeds, const SpawnParams& params) {
  if (!(params.gamma > 0)) throw ConfigError("gamma must be > 0");
  const TriMesh& mesh = surface.mesh();

  if (params.factor && params.factor->size() != mesh.n_vertices())
    throw InvalidInput("spawn_sites: the sizing field has " + std::to_string(params.factor->size()) +
                       " values for a mesh of " + std::to_string(mesh.n_vertices()) + " vertices");
  SpawnResult result;
  double weighted_area = 0, grid_factor = 1;  // area / f^2 (corner mean); the grid cell / gamma
  for (auto f : mesh.faces())
    if (growth_faces[f.idx()]) {
      const double area = mesh.calc_face_area(f);
      result.region_area += area;
      if (params.factor) {
        double inv2 = 0;
        for (auto v : mesh.fv_range(f)) {
          const double x = (*params.factor)[v.idx()];
          inv2 += 1.0 / (3 * x * x);
        }
        weighted_area += area * inv2;
      }
    }
  if (params.factor) {
    double lo = std::numeric_limits<double>::infinity(), hi = 0;
    for (double x : *params.factor) {
      if (!(x > 0) || !std::isfinite(x)) throw InvalidInput("spawn_sites: sizing factors must be > 0");
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    if (hi > 0) grid_factor = std::sqrt(lo * hi);
  } else {
    weighted_area = result.region_area;
  }
  const double estimate = weighted_area / (std::sqrt(3.0) / 2 * params.gamma * params.gamma);
  if (estimate > params.max_sites)
    throw ConfigError("gamma: " + std::to_string(params.gamma) + " would need about " +
                      std::to_string(static_cast<long long>(estimate)) + " sites (limit " +
                      std::to_string(params.max_sites) + ")");

  int n_components = 0;
  const std::vector<int> comp = growth_components(mesh, growth_faces, &n_components);
  result.components = n_components;
  std::vector<char> comp_has_site(n_components, 0);

  result.sites.reserve(seeds.size() + static_cast<size_t>(estimate * 1.2) + 16);
  result.lateral_seeds = static_cast<int>(seeds.size());
  Spawner spawner(surface, growth_faces, params, grid_factor, result);
  for (Site& s : seeds) {
    const SurfacePoint at = surface.closest_point(s.position);
    const int f = at.face.idx();
    if (comp[f] >= 0) comp_has_site[comp[f]] = 1;
    if (params.factor) s.size = spawner.factor_at(at);  // a seed spawns at its own local spacing
    spawner.add(s);
  }
  spawner.expand();

  // Re-seed wherever a growth face is farther than gamma from every site,
  // in face order. Sites are only added, so a face covered now stays
  // covered: the faces are tested against the expanded sites in parallel
  // first, and only those not covered then are tested again in the scan.
  const int nf = static_cast<int>(mesh.n_faces());
  std::vector<char> covered(nf, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, nf, 1024), [&](const tbb::blocked_range<int>& range) {
    for (int f = range.begin(); f != range.end(); ++f) {
      if (!growth_faces[f]) continue;
      const SurfacePoint at = face_centre(mesh, FaceHandle(f));
      covered[f] = spawner.covered(at.point, surface.normal_at(at), spawner.factor_at(at));
    }
  });
  for (auto f : mesh.faces()) {
    if (!growth_faces[f.idx()] || covered[f.idx()]) continue;
    const SurfacePoint at = face_centre(mesh, f);
    const Vec3d n = surface.normal_at(at);
    const double size = spawner.factor_at(at);
    if (spawner.covered(at.point, n, size)) continue;
    if (!comp_has_site[comp[f.idx()]]) {
      comp_has_site[comp[f.idx()]] = 1;
      ++result.reseeded_components;
    }
    Site s;
    s.position = at.point;
    s.frame.oz = n;
    s.frame.ox = any_tangent(n);
    s.frame.oy = OpenMesh::cross(n, s.frame.ox);
    s.size = size;
    spawner.add(s);
    ++result.reseeds;
    spawner.expand();
  }
  return result;
}

}  // namespace scales
