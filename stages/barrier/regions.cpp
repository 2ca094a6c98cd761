//! Region extraction and disk repair for the restricted Voronoi diagram.

#include "stages/barrier/regions.h"

#include "engine/core/errors.h"
#include "engine/system/interrupt.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <deque>
#include <limits>
#include <map>
#include <string>

namespace scales {

namespace {

//! What is wrong with one region, if anything.
struct Diagnosis {
  int components = 0;
  int loops = 0;
  bool pinched = false;
  int euler = 0;
  bool disk() const { return components == 1 && loops == 1 && !pinched && euler == 1; }
};

//! The number of connected runs formed by a set of edges (joined at shared vertices).
int contiguous_runs(const std::vector<std::pair<int, int>>& edges) {
  std::vector<int> verts;
  for (const auto& [a, b] : edges) {
    verts.push_back(a);
    verts.push_back(b);
  }
  std::sort(verts.begin(), verts.end());
  verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
  std::vector<int> parent(verts.size());
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto id = [&](int v) {
    return static_cast<int>(std::lower_bound(verts.begin(), verts.end(), v) - verts.begin());
  };
  int runs = static_cast<int>(verts.size());
  for (const auto& [a, b] : edges) {
    const int x = find(id(a)), y = find(id(b));
    if (x != y) {
      parent[x] = y;
      --runs;
    }
  }
  return runs;
}

//! Per-thread scratch for the per-region passes: vertex marks stamped per use
//! (no clearing), and buffers that keep their capacity from region to region.
struct Scratch {
  explicit Scratch(std::size_t n_vertices) : vertex_stamp(n_vertices, 0), vertex_slot(n_vertices, 0) {}
  std::vector<int> vertex_stamp, vertex_slot;
  int stamp = 0;
  std::vector<int> stack, boundary;
  std::vector<char> seen;
};

class RegionBuilder {
public:
  RegionBuilder(const TriMesh& mesh, std::vector<int>& face_region, int n_sites)
      : m_(mesh), fr_(face_region), ns_(n_sites),
        face_mark_(mesh.n_faces(), -1), vertex_stamp_(mesh.n_vertices(), -1),
        face_stamp_(mesh.n_faces(), -1) {}

  //! Faces per region (CSR, ascending face ids).
  void index_faces() {
    start_.assign(ns_ + 1, 0);
    for (int r : fr_)
      if (r >= 0) ++start_[r + 1];
    for (int s = 0; s < ns_; ++s) start_[s + 1] += start_[s];
    faces_.resize(start_[ns_]);
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (int f = 0; f < static_cast<int>(fr_.size()); ++f)
      if (fr_[f] >= 0) faces_[fill[fr_[f]]++] = f;
  }

  int count(int r) const { return start_[r + 1] - start_[r]; }

  bool in(HalfedgeHandle h, int r) const {
    const auto f = m_.face_handle(h);
    return f.is_valid() && fr_[f.idx()] == r;
  }

  //! The region boundary halfedge that follows `h` (both with region r on the left).
  HalfedgeHandle next_boundary(HalfedgeHandle h, int r) const {
    auto g = m_.next_halfedge_handle(h);
    while (in(m_.opposite_halfedge_handle(g), r))
      g = m_.next_halfedge_handle(m_.opposite_halfedge_handle(g));
    return g;
  }

  //! Region r's boundary halfedges (region on their left), in face order.
  void boundary_halfedges(int r, std::vector<int>& b) const {
    b.clear();
    for (int k = start_[r]; k < start_[r + 1]; ++k)
      for (auto h : m_.fh_range(FaceHandle(faces_[k])))
        if (!in(m_.opposite_halfedge_handle(h), r)) b.push_back(h.idx());
  }

  //! The number of boundary loops, by walking from each halfedge not yet seen;
  //! `b` sorted, so that halfedges are found by bisection (a pinched boundary,
  //! where a vertex starts two boundary halfedges and slots cannot be used).
  int count_loops_sorted(int r, std::vector<int> b) const {
    std::sort(b.begin(), b.end());
    std::vector<char> seen(b.size(), 0);
    int loops = 0;
    for (std::size_t i = 0; i < b.size(); ++i) {
      if (seen[i]) continue;
      ++loops;
      HalfedgeHandle h(b[i]);
      for (std::size_t steps = 0; steps <= b.size(); ++steps) {
        const auto it = std::lower_bound(b.begin(), b.end(), h.idx());
        if (it == b.end() || *it != h.idx() || seen[it - b.begin()]) break;
        seen[it - b.begin()] = 1;
        h = next_boundary(h, r);
      }
    }
    return loops;
  }

  //! Safe to run for different regions at once (each with its own scratch):
  //! it writes face_mark_ only on r's faces.
  Diagnosis diagnose(int r, Scratch& w) {
    Diagnosis d;
    const int nf = count(r);
    if (nf == 0) return d;
    // Components: flood fill across edges inside r.
    for (int k = start_[r]; k < start_[r + 1]; ++k) face_mark_[faces_[k]] = -1;
    std::vector<int>& stack = w.stack;
    for (int k = start_[r]; k < start_[r + 1]; ++k) {
      if (face_mark_[faces_[k]] >= 0) continue;
      face_mark_[faces_[k]] = d.components;
      stack.assign(1, faces_[k]);
      while (!stack.empty()) {
        const FaceHandle f(stack.back());
        stack.pop_back();
        for (auto h : m_.fh_range(f)) {
          const auto g = m_.face_handle(m_.opposite_halfedge_handle(h));
          if (g.is_valid() && fr_[g.idx()] == r && face_mark_[g.idx()] < 0) {
            face_mark_[g.idx()] = d.components;
            stack.push_back(g.idx());
          }
        }
      }
      ++d.components;
    }
    // Euler characteristic: vertices counted once each (stamped), edges from
    // the face corners and the boundary halfedges.
    const int corner_stamp = ++w.stamp;
    int n_verts = 0;
    for (int k = start_[r]; k < start_[r + 1]; ++k)
      for (auto v : m_.fv_range(FaceHandle(faces_[k])))
        if (w.vertex_stamp[v.idx()] != corner_stamp) {
          w.vertex_stamp[v.idx()] = corner_stamp;
          ++n_verts;
        }
    std::vector<int>& b = w.boundary;
    boundary_halfedges(r, b);
    const int n_b = static_cast<int>(b.size());
    const int n_edges = (3 * nf + n_b) / 2;
    d.euler = n_verts - n_edges + nf;
    // Pinched: a vertex that starts two boundary halfedges. Otherwise each
    // boundary vertex names its one outgoing boundary halfedge (its slot in b).
    const int from_stamp = ++w.stamp;
    for (int i = 0; i < n_b; ++i) {
      const int v = m_.from_vertex_handle(HalfedgeHandle(b[i])).idx();
      if (w.vertex_stamp[v] == from_stamp) d.pinched = true;
      w.vertex_stamp[v] = from_stamp;
      w.vertex_slot[v] = i;
    }
    if (d.pinched) {
      d.loops = count_loops_sorted(r, b);
      return d;
    }
    // Loops: walk each one from a halfedge not yet seen.
    w.seen.assign(n_b, 0);
    for (int i = 0; i < n_b; ++i) {
      if (w.seen[i]) continue;
      ++d.loops;
      HalfedgeHandle h(b[i]);
      for (int steps = 0; steps <= n_b; ++steps) {
        const int v = m_.from_vertex_handle(h).idx();
        if (w.vertex_stamp[v] != from_stamp) break;
        const int slot = w.vertex_slot[v];
        if (b[slot] != h.idx() || w.seen[slot]) break;
        w.seen[slot] = 1;
        h = next_boundary(h, r);
      }
    }
    return d;
  }

  //! Keeps the disk grown from the face nearest the site; hands the rest on.
  //! Returns the number of faces reassigned; adds orphans to `orphaned` and
  //! the regions that received faces to `touched`.
  int repair(int r, const Vec3d& site, int& orphaned, std::vector<int>& touched) {
    ++stamp_;
    int seed = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int k = start_[r]; k < start_[r + 1]; ++k) {
      if (fr_[faces_[k]] != r) continue;  // handed on by an earlier repair of this round
      const double d = (m_.calc_face_centroid(FaceHandle(faces_[k])) - site).sqrnorm();
      if (d < best) {
        best = d;
        seed = faces_[k];
      }
    }
    if (seed < 0) return 0;
    std::deque<int> queue;
    auto accept = [&](int f) {
      face_stamp_[f] = stamp_;
      for (auto v : m_.fv_range(FaceHandle(f))) vertex_stamp_[v.idx()] = stamp_;
      for (auto h : m_.fh_range(FaceHandle(f))) {
        const auto g = m_.face_handle(m_.opposite_halfedge_handle(h));
        if (g.is_valid() && fr_[g.idx()] == r && face_stamp_[g.idx()] != stamp_)
          queue.push_back(g.idx());
      }
    };
    accept(seed);
    while (!queue.empty()) {
      const int f = queue.front();
      queue.pop_front();
      if (face_stamp_[f] == stamp_) continue;
      int shared = 0;
      HalfedgeHandle shared_h;
      for (auto h : m_.fh_range(FaceHandle(f))) {
        const auto g = m_.face_handle(m_.opposite_halfedge_handle(h));
        if (g.is_valid() && face_stamp_[g.idx()] == stamp_) {
          ++shared;
          shared_h = h;
        }
      }
      if (shared == 3) continue;  // would close the surface
      if (shared == 1) {
        // Joining along one edge keeps a disk only with a new third vertex.
        const auto c = m_.to_vertex_handle(m_.next_halfedge_handle(shared_h));
        if (vertex_stamp_[c.idx()] == stamp_) continue;
      }
      accept(f);  // shared == 2 fills the notch at the common vertex: still a disk
    }

    // Leftover pieces go to the neighbour sharing the most edges with them.
    int reassigned = 0;
    std::vector<int> piece, stack;
    for (int k = start_[r]; k < start_[r + 1]; ++k) {
      const int f0 = faces_[k];
      if (face_stamp_[f0] == stamp_ || fr_[f0] != r) continue;
      piece.clear();
      stack.assign(1, f0);
      face_stamp_[f0] = stamp_;  // claimed by this piece
      // Per neighbouring region, the edges it shares with the piece.
      std::map<int, std::vector<std::pair<int, int>>> shared;
      while (!stack.empty()) {
        const int f = stack.back();
        stack.pop_back();
        piece.push_back(f);
        for (auto h : m_.fh_range(FaceHandle(f))) {
          const auto g = m_.face_handle(m_.opposite_halfedge_handle(h));
          if (!g.is_valid()) continue;
          const int rg = fr_[g.idx()];
          if (rg == r) {
            if (face_stamp_[g.idx()] != stamp_) {
              face_stamp_[g.idx()] = stamp_;
              stack.push_back(g.idx());
            }
          } else if (rg >= 0) {
            shared[rg].push_back({m_.from_vertex_handle(h).idx(), m_.to_vertex_handle(h).idx()});
          }
        }
      }
      // Prefer a neighbour that touches the piece along one contiguous run of
      // edges: joining there cannot close a loop (a strip cut from an annulus
      // touches its old region along both sides, and must not go back to it).
      int target = -1, most = 0;
      bool target_single = false;
      for (const auto& [rg, edges] : shared) {  // ascending ids: ties go to the lower one
        const bool single = contiguous_runs(edges) == 1;
        const int n = static_cast<int>(edges.size());
        if ((single && !target_single) || (single == target_single && n > most)) {
          most = n;
          target = rg;
          target_single = single;
        }
      }
      for (int f : piece) fr_[f] = target;
      if (target >= 0) touched.push_back(target);
      if (target < 0) orphaned += static_cast<int>(piece.size());
      else reassigned += static_cast<int>(piece.size());
    }
    return reassigned;
  }

  //! Region r's boundary loop as vertex ids, from its smallest vertex id.
  std::vector<int> loop(int r, Scratch& w) const {
    std::vector<int>& b = w.boundary;
    boundary_halfedges(r, b);
    if (b.empty()) return {};
    HalfedgeHandle start(b.front());
    for (int h : b)
      if (m_.from_vertex_handle(HalfedgeHandle(h)).idx() <
          m_.from_vertex_handle(start).idx())
        start = HalfedgeHandle(h);
    std::vector<int> out;
    out.reserve(b.size());
    HalfedgeHandle h = start;
    do {
      out.push_back(m_.from_vertex_handle(h).idx());
      h = next_boundary(h, r);
    } while (h != start && out.size() <= b.size());
    return out;
  }

  const std::vector<int>& faces() const { return faces_; }
  const std::vector<int>& start() const { return start_; }

private:
  const TriMesh& m_;
  std::vector<int>& fr_;
  int ns_;
  std::vector<int> start_, faces_;
  std::vector<int> face_mark_, vertex_stamp_, face_stamp_;
  int stamp_ = 0;
};

}  // namespace

namespace {

//! Everything but the surface itself, which the callers copy or move in.
RegionsResult extract(const RestrictedVoronoi& rvd, const std::vector<Site>& sites) {
  const TriMesh& mesh = rvd.mesh;
  if (rvd.face_region.size() != mesh.n_faces())
    throw InvalidInput("extract_regions: face_region has " + std::to_string(rvd.face_region.size()) +
                       " entries for a mesh of " + std::to_string(mesh.n_faces()) + " faces");
  const int ns = static_cast<int>(sites.size());
  for (std::size_t f = 0; f < rvd.face_region.size(); ++f)
    if (rvd.face_region[f] < -1 || rvd.face_region[f] >= ns)
      throw InvalidInput("extract_regions: face " + std::to_string(f) + " names site " +
                         std::to_string(rvd.face_region[f]) + " of " + std::to_string(ns));

  RegionsResult out;
  std::vector<int> fr = rvd.face_region;
  RegionBuilder builder(mesh, fr, ns);
  tbb::enumerable_thread_specific<Scratch> scratch([&] { return Scratch(mesh.n_vertices()); });
  std::vector<Diagnosis> diag(ns);
  // Regions to diagnose, ascending: all at first, then those a repair changed
  // (the others are disks and kept their faces).
  std::vector<int> check(ns);
  for (int s = 0; s < ns; ++s) check[s] = s;
  constexpr int kMaxRounds = 32;
  for (int round = 0;; ++round) {
    throw_if_interrupted("regions");
    builder.index_faces();
    tbb::parallel_for(tbb::blocked_range<int>(0, static_cast<int>(check.size()), 8),
                      [&](const tbb::blocked_range<int>& r) {
                        Scratch& w = scratch.local();
                        for (int i = r.begin(); i != r.end(); ++i) diag[check[i]] = builder.diagnose(check[i], w);
                      });
    std::vector<int> bad;
    for (int s : check)
      if (builder.count(s) > 0 && !diag[s].disk()) bad.push_back(s);
    if (bad.empty()) break;
    if (round == kMaxRounds) {
      const Diagnosis& d = diag[bad.front()];
      throw InternalError("extract_regions: region of site " + std::to_string(bad.front()) +
                          " is still not a disk after " + std::to_string(kMaxRounds) +
                          " repair rounds (" + std::to_string(d.components) + " pieces, " +
                          std::to_string(d.loops) + " boundary loops, euler " +
                          std::to_string(d.euler) + (d.pinched ? ", pinched" : "") + "); " +
                          std::to_string(bad.size()) + " such regions");
    }
    out.repair_rounds = round + 1;
    for (int s : bad) {
      const Diagnosis& d = diag[s];
      if (d.components > 1) ++out.split_components;
      else if (d.pinched) ++out.pinched;
      else if (d.loops != 1) ++out.annuli;
      else ++out.bad_euler;
    }
    // Serial, in site order: a repair reads the regions the previous ones changed.
    check = bad;
    for (int s : bad)
      out.faces_reassigned += builder.repair(s, sites[s].position, out.orphaned_faces, check);
    std::sort(check.begin(), check.end());
    check.erase(std::unique(check.begin(), check.end()), check.end());
  }

  // Dense ids in site order over the sites that keep faces.
  std::vector<int> id_of(ns, -1);
  Regions& regions = out.regions;
  for (int s = 0; s < ns; ++s) {
    if (builder.count(s) == 0) {
      ++out.empty_dropped;
      continue;
    }
    id_of[s] = static_cast<int>(regions.size());
    Region reg;
    reg.id = id_of[s];
    reg.site = sites[s];
    regions.list.push_back(std::move(reg));
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, ns, 8), [&](const tbb::blocked_range<int>& r) {
    Scratch& w = scratch.local();
    for (int s = r.begin(); s != r.end(); ++s) {
      if (id_of[s] < 0) continue;
      Region& reg = regions[id_of[s]];
      reg.faces.assign(builder.faces().begin() + builder.start()[s],
                       builder.faces().begin() + builder.start()[s + 1]);
      reg.boundary = builder.loop(s, w);
    }
  });
  regions.face_region.resize(fr.size());
  for (std::size_t f = 0; f < fr.size(); ++f) regions.face_region[f] = fr[f] < 0 ? -1 : id_of[fr[f]];
  return out;
}

}  // namespace

RegionsResult extract_regions(const RestrictedVoronoi& rvd, const std::vector<Site>& sites) {
  RegionsResult out = extract(rvd, sites);
  out.regions.surface = rvd.mesh;
  return out;
}

}  // namespace scales
