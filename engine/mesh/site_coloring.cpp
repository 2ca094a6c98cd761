//! The nearest-site colouring of a surface's vertices (paper 3.3; Teichmann &
//! Teller 1997): a uniform grid over the sites' segments, searched in rings.

#include "engine/mesh/site_coloring.h"

#include "engine/core/errors.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>

namespace scales {

void check_face_flags(const TriMesh& surface, const std::vector<char>& growth_faces,
                      const char* what) {
  if (growth_faces.size() != surface.n_faces())
    throw InvalidInput(std::string(what) + ": the growth-region flags have " +
                       std::to_string(growth_faces.size()) + " entries for a mesh of " +
                       std::to_string(surface.n_faces()) + " faces");
}

double site_distance(const Vec3d& x, const Site& site, double alpha) {
  const Vec3d d = x - site.position;
  const double a = alpha * site.size;  // size 1 (no sizing field): exactly alpha
  const double t = std::clamp(OpenMesh::dot(d, site.frame.oy), -a, a);
  return (d - t * site.frame.oy).norm();
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

//! A uniform grid over the sites' segments: each site is listed in every cell
//! its segment's bounding box touches, so that a ring search around a query
//! point can stop as soon as the best distance is below the ring's radius.
class SegmentGrid {
public:
  SegmentGrid(const TriMesh& surface, const std::vector<Site>& sites, double alpha, double cell)
      : sites_(sites), alpha_(alpha) {
    Vec3d lo(kInf, kInf, kInf), hi(-kInf, -kInf, -kInf);
    auto grow = [&](const Vec3d& p) {
      lo.minimize(p);
      hi.maximize(p);
    };
    for (const auto& s : sites) {
      grow(s.position - alpha * s.size * s.frame.oy);
      grow(s.position + alpha * s.size * s.frame.oy);
    }
    // Every query point must lie inside the grid for the ring bound to hold.
    for (auto v : surface.vertices()) grow(surface.point(v));
    const Vec3d extent = hi - lo;
    cell = std::max(cell, 1e-12 * std::max(1.0, extent.max()));
    // Cap the number of cells (memory, and empty-ring scanning).
    constexpr double kMaxCells = 1 << 22;
    for (;;) {
      for (int i = 0; i < 3; ++i) dims_[i] = std::max(1, static_cast<int>(std::ceil(extent[i] / cell)));
      if (static_cast<double>(dims_[0]) * dims_[1] * dims_[2] <= kMaxCells) break;
      cell *= 1.5;
    }
    origin_ = lo;
    cell_ = cell;
    const std::size_t n_cells = static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
    start_.assign(n_cells + 1, 0);
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<int> fill;
      if (pass == 1) {
        for (std::size_t c = 0; c < n_cells; ++c) start_[c + 1] += start_[c];
        entries_.resize(start_[n_cells]);
        fill.assign(start_.begin(), start_.end() - 1);
      }
      for (int s = 0; s < static_cast<int>(sites.size()); ++s) {
        const auto a = cell_of(sites[s].position - alpha * sites[s].size * sites[s].frame.oy);
        const auto b = cell_of(sites[s].position + alpha * sites[s].size * sites[s].frame.oy);
        for (int z = std::min(a[2], b[2]); z <= std::max(a[2], b[2]); ++z)
          for (int y = std::min(a[1], b[1]); y <= std::max(a[1], b[1]); ++y)
            for (int x = std::min(a[0], b[0]); x <= std::max(a[0], b[0]); ++x) {
              const std::size_t c = index(x, y, z);
              if (pass == 0) ++start_[c + 1];
              else entries_[fill[c]++] = s;
            }
      }
    }
  }

  //! The nearest site to `x` (ties: lower id); when `guard` is set, sites
  //! whose o_z opposes `normal` are skipped. Returns -1 when every site is
  //! skipped. When `lower` is given, it receives a lower bound on the distance
  //! from `x` to every other site, skipped ones included (IncrementalColoring).
  int nearest(const Vec3d& x, const Vec3d& normal, bool guard, double& best_d,
              double* lower = nullptr) const {
    const auto c0 = cell_of(x);
    const int max_ring = std::max({dims_[0], dims_[1], dims_[2]});
    int best = -1;
    best_d = kInf;
    double second = kInf;
    for (int r = 0; r <= max_ring; ++r) {
      const int z0 = std::max(0, c0[2] - r), z1 = std::min(dims_[2] - 1, c0[2] + r);
      const int y0 = std::max(0, c0[1] - r), y1 = std::min(dims_[1] - 1, c0[1] + r);
      const int x0 = std::max(0, c0[0] - r), x1 = std::min(dims_[0] - 1, c0[0] + r);
      for (int z = z0; z <= z1; ++z)
        for (int y = y0; y <= y1; ++y) {
          const bool inner = std::abs(z - c0[2]) < r && std::abs(y - c0[1]) < r;
          // Only the shell of ring r: inside rows, just the two end cells.
          const int step = inner ? std::max(1, 2 * r) : 1;
          for (int xx = inner ? c0[0] - r : x0; xx <= x1; xx += step) {
            if (xx < x0) continue;
            const std::size_t c = index(xx, y, z);
            for (int k = start_[c]; k < start_[c + 1]; ++k) {
              const int s = entries_[k];
              const Site& site = sites_[s];
              const bool opposed = guard && OpenMesh::dot(normal, site.frame.oz) < kOpposingNormal;
              if (opposed && !lower) continue;
              const double d = site_distance(x, site, alpha_);
              if (!opposed && (d < best_d || (d == best_d && s < best))) {
                if (best >= 0) second = std::min(second, best_d);
                best_d = d;
                best = s;
              } else if (s != best) {
                second = std::min(second, d);
              }
            }
          }
        }
      // Everything outside the visited cube is at least r cells away.
      if (best >= 0 && best_d <= r * cell_) {
        second = std::min(second, r * cell_);
        break;
      }
    }
    if (lower) *lower = second;
    return best;
  }

  double cell() const { return cell_; }
  //! A margin for rounding in distances and cell indices: far below any gap that matters.
  double slack() const { return 1e-9 * std::max({1.0, cell_ * dims_[0], cell_ * dims_[1], cell_ * dims_[2]}); }

  //! Records each site's displacement (`delta`, per site) as, per cell, the
  //! largest displacement of a site listed in that cell or in one of its 26
  //! neighbours: every site within one cell of a point in the cell is there.
  void set_moves(const std::vector<double>& delta) {
    const std::size_t n_cells = start_.size() - 1;
    near_move_.assign(n_cells, 0.0);
    for (std::size_t c = 0; c < n_cells; ++c)
      for (int k = start_[c]; k < start_[c + 1]; ++k)
        near_move_[c] = std::max(near_move_[c], delta[entries_[k]]);
    // The 3x3x3 maximum, one axis at a time.
    std::vector<double> line;
    const std::size_t stride[3] = {1, static_cast<std::size_t>(dims_[0]),
                                   static_cast<std::size_t>(dims_[0]) * dims_[1]};
    for (int axis = 0; axis < 3; ++axis) {
      const int n = dims_[axis];
      if (n == 1) continue;
      line.resize(n);
      for (std::size_t c = 0; c < n_cells; ++c) {
        if ((c / stride[axis]) % n != 0) continue;  // start of a line along `axis`
        for (int i = 0; i < n; ++i) line[i] = near_move_[c + i * stride[axis]];
        for (int i = 0; i < n; ++i) {
          double m = line[i];
          if (i > 0) m = std::max(m, line[i - 1]);
          if (i + 1 < n) m = std::max(m, line[i + 1]);
          near_move_[c + i * stride[axis]] = m;
        }
      }
    }
  }
  //! The largest displacement of a site within one cell of `x` (after set_moves).
  double near_move(const Vec3d& x) const {
    const auto c = cell_of(x);
    return near_move_[index(c[0], c[1], c[2])];
  }

private:
  std::array<int, 3> cell_of(const Vec3d& p) const {
    std::array<int, 3> c;
    for (int i = 0; i < 3; ++i)
      c[i] = std::clamp(static_cast<int>(std::floor((p[i] - origin_[i]) / cell_)), 0, dims_[i] - 1);
    return c;
  }
  std::size_t index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0] + x;
  }

  const std::vector<Site>& sites_;
  double alpha_;
  Vec3d origin_;
  double cell_ = 1;
  std::array<int, 3> dims_{1, 1, 1};
  std::vector<int> start_;
  std::vector<int> entries_;
  std::vector<double> near_move_;
};

Vec3d face_area_normal(const TriMesh& m, FaceHandle f) {
  auto h = m.halfedge_handle(f);
  const Vec3d a = m.point(m.from_vertex_handle(h));
  const Vec3d b = m.point(m.to_vertex_handle(h));
  const Vec3d c = m.point(m.to_vertex_handle(m.next_halfedge_handle(h)));
  return OpenMesh::cross(b - a, c - a);  // twice the area, along the normal
}

}  // namespace

IncrementalColoring::IncrementalColoring(const TriMesh& surface, const std::vector<char>& growth_faces,
                                         double alpha)
    : surface_(surface), growth_faces_(growth_faces), alpha_(alpha) {
  check_face_flags(surface, growth_faces, "color_vertices");
  const int nv = static_cast<int>(surface.n_vertices());
  coloring_.site.assign(nv, -1);
  coloring_.distance.assign(nv, 0.0);
  normal_.assign(nv, Vec3d(0, 0, 0));
  guard_.assign(nv, 0);
  touches_.assign(nv, 0);
  lower_.assign(nv, 0.0);
  fallback_.assign(nv, 0);
  // Every face's area normal once (a vertex's fan would compute each thrice).
  const int nf = static_cast<int>(surface.n_faces());
  std::vector<Vec3d> face_normal(nf);
  tbb::parallel_for(tbb::blocked_range<int>(0, nf, 4096), [&](const tbb::blocked_range<int>& r) {
    for (int f = r.begin(); f != r.end(); ++f)
      if (!surface.status(FaceHandle(f)).deleted()) face_normal[f] = face_area_normal(surface, FaceHandle(f));
  });
  for (auto f : surface.faces())
    if (growth_faces[f.idx()]) area_ += 0.5 * face_normal[f.idx()].norm();
  // Per vertex, once: whether it is coloured, and its normal for the guard.
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 1024), [&](const tbb::blocked_range<int>& r) {
    for (int i = r.begin(); i != r.end(); ++i) {
      Vec3d n(0, 0, 0);
      for (auto f : surface.vf_range(VertexHandle(i))) {
        touches_[i] = touches_[i] || growth_faces[f.idx()];
        n += face_normal[f.idx()];
      }
      const double len = n.norm();
      guard_[i] = len > 0;
      normal_[i] = guard_[i] ? n / len : n;
    }
  });
}

const VoronoiColoring& IncrementalColoring::update(const std::vector<Site>& sites) {
  const int nv = static_cast<int>(surface_.n_vertices());
  searched_ = 0;
  if (std::find(touches_.begin(), touches_.end(), 1) == touches_.end()) return coloring_;
  if (sites.empty())
    throw InvalidInput("color_vertices: no scale-sites for a non-empty growth region");
  // The grid's cell: about one site spacing.
  const double spacing = std::sqrt(area_ / static_cast<double>(sites.size()));
  SegmentGrid grid(surface_, sites, alpha_, spacing);
  const bool incremental = previous_.size() == sites.size();
  if (incremental) {
    // How far each site's segment moved: the larger endpoint displacement.
    std::vector<double> delta(sites.size());
    for (std::size_t s = 0; s < sites.size(); ++s) {
      const Site &a = previous_[s], &b = sites[s];
      const double la = alpha_ * a.size, lb = alpha_ * b.size;  // half-lengths (a size change moves the ends too)
      delta[s] = std::max((b.position - lb * b.frame.oy - (a.position - la * a.frame.oy)).norm(),
                          (b.position + lb * b.frame.oy - (a.position + la * a.frame.oy)).norm());
    }
    grid.set_moves(delta);
  }
  const double slack = grid.slack();
  const double reach = grid.cell() - slack;  // a kept site must be nearer than one cell
  std::atomic<long> searched{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 256), [&](const tbb::blocked_range<int>& r) {
    long local = 0;
    for (int i = r.begin(); i != r.end(); ++i) {
      if (!touches_[i]) continue;
      const Vec3d x = surface_.point(VertexHandle(i));
      if (incremental && !fallback_[i]) {
        const Site& own = sites[coloring_.site[i]];
        if (!guard_[i] || OpenMesh::dot(normal_[i], own.frame.oz) >= kOpposingNormal) {
          const double d = site_distance(x, own, alpha_);
          const double bound = lower_[i] - grid.near_move(x) - slack;
          if (d < bound && d < reach) {  // no other site can be as near: keep it
            coloring_.distance[i] = d;
            lower_[i] = std::min(bound, reach);
            continue;
          }
        }
      }
      ++local;
      double d = 0;
      int s = grid.nearest(x, normal_[i], guard_[i], d, &lower_[i]);
      fallback_[i] = s < 0;
      if (s < 0) s = grid.nearest(x, normal_[i], false, d);
      coloring_.site[i] = s;
      coloring_.distance[i] = d;
    }
    searched += local;
  });
  searched_ = searched;
  coloring_.fallback_vertices = static_cast<int>(std::count(fallback_.begin(), fallback_.end(), 1));
  previous_ = sites;
  return coloring_;
}

VoronoiColoring color_vertices(const TriMesh& surface, const std::vector<char>& growth_faces,
                               const std::vector<Site>& sites, double alpha) {
  IncrementalColoring coloring(surface, growth_faces, alpha);
  return coloring.update(sites);
}

}  // namespace scales
