//! Per-scale intersection detection (the limit of paper section 5, Fig. 12):
//! CGAL Box_intersection_d at two levels (scale boxes, then face boxes of one
//! scale against its own faces and those near it) and the narrow phase of
//! CGAL's PMP::self_intersections (internal::do_faces_intersect, CGAL 5.5),
//! with the faces' shared vertices taken from the weld identities instead of
//! a halfedge structure.

#include "stages/region/intersections.h"

#include "engine/errors.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <numeric>
#include <utility>

namespace scales {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Segment = Kernel::Segment_3;
//! A face box; info is the face's index in its list. Ids from the box
//! address, as in PMP::self_intersections: boxes stay put, the algorithm
//! reorders pointers to them.
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, int, CGAL::Box_intersection_d::ID_FROM_BOX_ADDRESS>;

//! One face with its corners and their weld identities; owner is the scale's
//! region id or kKeptSurface.
struct Face {
  std::array<Point, 3> p;
  std::array<std::int64_t, 3> id;
  int owner = kKeptSurface;
};

Point point(const Vec3d& v) { return Point(v[0], v[1], v[2]); }

CGAL::Bbox_3 bbox(const std::array<Point, 3>& p) { return p[0].bbox() + p[1].bbox() + p[2].bbox(); }

//! CGAL 5.5 internal::do_faces_intersect on explicit corners and identities.
bool intersect(const std::array<Point, 3>& h, const std::array<std::int64_t, 3>& hv, const std::array<Point, 3>& g,
               const std::array<std::int64_t, 3>& gv) {
  int shared = 0, hi = -1, gj = -1;
  bool h_shared[3] = {false, false, false}, g_shared[3] = {false, false, false};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (hv[i] == gv[j]) {
        if (shared == 0) hi = i, gj = j;
        ++shared;
        h_shared[i] = g_shared[j] = true;
      }
  if (shared >= 3) return true;  // the same face twice (not in a manifold mesh)
  if (shared == 2) {
    // A shared edge (p, q): only a fold onto the other face intersects: the
    // four points coplanar and both opposite vertices on one side of pq.
    const int r = !h_shared[0] ? 0 : !h_shared[1] ? 1 : 2;
    const int s = !g_shared[0] ? 0 : !g_shared[1] ? 1 : 2;
    const Point& p = h[(r + 1) % 3];
    const Point& q = h[(r + 2) % 3];
    return CGAL::coplanar(p, q, h[r], g[s]) && CGAL::coplanar_orientation(p, q, h[r], g[s]) == CGAL::POSITIVE;
  }
  const Triangle th(h[0], h[1], h[2]), tg(g[0], g[1], g[2]);
  if (shared == 1) {
    // A shared vertex: the opposite edge of either face must meet the other face.
    const Segment sh(h[(hi + 1) % 3], h[(hi + 2) % 3]);
    const Segment sg(g[(gj + 1) % 3], g[(gj + 2) % 3]);
    return CGAL::do_intersect(th, sg) || CGAL::do_intersect(tg, sh);
  }
  return CGAL::do_intersect(th, tg);
}

//! Compressed lists: items of key k are items[start[k] .. start[k+1]).
struct Csr {
  std::vector<int> start, items;
  //! From (key, item) pairs; keys in [0, n). Items sorted per key (deterministic).
  static Csr from_pairs(std::vector<std::pair<int, int>> pairs, int n) {
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    Csr out;
    out.start.assign(n + 1, 0);
    for (const auto& [k, v] : pairs) ++out.start[k + 1];
    std::partial_sum(out.start.begin(), out.start.end(), out.start.begin());
    out.items.reserve(pairs.size());
    for (const auto& pair : pairs) out.items.push_back(pair.second);
    return out;
  }
  template <typename F>
  void for_each(int k, F&& f) const {
    for (int i = start[k]; i < start[k + 1]; ++i) f(items[i]);
  }
};

//! The corners of triangle t of scale `patch` as a Face.
Face scale_face(const ScalePatch& patch, int region, const Tri& t) {
  Face f;
  f.owner = region;
  for (int k = 0; k < 3; ++k) {
    f.p[k] = point(patch.points[t[k]]);
    f.id[k] = weld_key(region, t[k], patch.global_id[t[k]]);
  }
  return f;
}

Face surface_face(const TriMesh& surface, int face) {
  Face f;
  int k = 0;
  for (auto v : surface.fv_range(FaceHandle(face))) {
    f.p[k] = point(surface.point(v));
    f.id[k] = v.idx();
    ++k;
  }
  return f;
}

std::vector<const Box*> pointers(const std::vector<Box>& boxes) {
  std::vector<const Box*> out;
  out.reserve(boxes.size());
  for (const Box& b : boxes) out.push_back(&b);
  return out;
}

//! Small point sets are compared pairwise below this size (CGAL's cutoff).
constexpr std::ptrdiff_t kCutoff = 64;

//! The checks of one scale (see detect_intersections). Appends its records.
class ScaleCheck {
public:
  ScaleCheck(const Regions& regions, const std::vector<const ScalePatch*>& patches, const std::vector<char>& check,
             const std::vector<CGAL::Bbox_3>& scale_box, const Csr& scale_neighbours, const Csr& near_kept)
      : regions_(regions), patches_(patches), check_(check), scale_box_(scale_box),
        scale_neighbours_(scale_neighbours), near_kept_(near_kept) {}

  void run(int s, std::vector<IntersectionRecord>& records, std::int64_t& tests) const {
    const ScalePatch& patch = *patches_[s];
    const CGAL::Bbox_3& box_s = scale_box_[s];

    // (a) The scale against itself. A degenerate face counts once, like PMP.
    std::vector<Face> own;
    own.reserve(patch.triangles.size());
    std::int64_t self = 0;
    for (const Tri& t : patch.triangles) {
      Face f = scale_face(patch, s, t);
      if (CGAL::collinear(f.p[0], f.p[1], f.p[2])) {
        ++self;
      } else {
        own.push_back(std::move(f));
      }
    }
    std::vector<Box> own_boxes;
    own_boxes.reserve(own.size());
    for (std::size_t i = 0; i < own.size(); ++i) own_boxes.emplace_back(bbox(own[i].p), static_cast<int>(i));
    std::vector<const Box*> own_ptr = pointers(own_boxes);
    CGAL::box_self_intersection_d(
        own_ptr.begin(), own_ptr.end(),
        [&](const Box* a, const Box* b) {
          ++tests;
          const Face& fa = own[a->info()];
          const Face& fb = own[b->info()];
          if (intersect(fa.p, fa.id, fb.p, fb.id)) ++self;
        },
        kCutoff);
    if (self > 0) records.push_back({s, s, self});

    // (b) The overlapping scales, each pair once; (c) the kept surface near it.
    std::vector<Face> other;
    scale_neighbours_.for_each(s, [&](int t) {
      if (t == s || (check_[t] && t < s)) return;
      const ScalePatch& pt = *patches_[t];
      for (const Tri& tri : pt.triangles) {
        Face f = scale_face(pt, t, tri);
        if (!CGAL::do_overlap(bbox(f.p), box_s) || CGAL::collinear(f.p[0], f.p[1], f.p[2])) continue;
        other.push_back(std::move(f));
      }
    });
    near_kept_.for_each(s, [&](int face) {
      Face f = surface_face(regions_.surface, face);
      if (!CGAL::collinear(f.p[0], f.p[1], f.p[2])) other.push_back(std::move(f));
    });
    if (other.empty() || own.empty()) return;
    std::vector<Box> other_boxes;
    other_boxes.reserve(other.size());
    for (std::size_t i = 0; i < other.size(); ++i) other_boxes.emplace_back(bbox(other[i].p), static_cast<int>(i));
    std::vector<const Box*> other_ptr = pointers(other_boxes);
    std::vector<std::pair<int, std::int64_t>> counts;  // (owner, face pairs)
    CGAL::box_intersection_d(
        own_ptr.begin(), own_ptr.end(), other_ptr.begin(), other_ptr.end(),
        [&](const Box* a, const Box* b) {
          ++tests;
          const Face& fa = own[a->info()];
          const Face& fb = other[b->info()];
          if (!intersect(fa.p, fa.id, fb.p, fb.id)) return;
          for (auto& c : counts)
            if (c.first == fb.owner) {
              ++c.second;
              return;
            }
          counts.emplace_back(fb.owner, 1);
        },
        kCutoff);
    for (const auto& [owner, n] : counts) records.push_back({s, owner, n});
  }

private:
  const Regions& regions_;
  const std::vector<const ScalePatch*>& patches_;
  const std::vector<char>& check_;
  const std::vector<CGAL::Bbox_3>& scale_box_;
  const Csr& scale_neighbours_;
  const Csr& near_kept_;
};

}  // namespace

std::int64_t IntersectionResult::face_pairs() const {
  std::int64_t n = 0;
  for (const auto& r : records) n += r.face_pairs;
  return n;
}

bool faces_intersect(const std::array<Vec3d, 3>& a, const std::array<std::int64_t, 3>& a_ids,
                     const std::array<Vec3d, 3>& b, const std::array<std::int64_t, 3>& b_ids) {
  const std::array<Point, 3> pa{point(a[0]), point(a[1]), point(a[2])};
  const std::array<Point, 3> pb{point(b[0]), point(b[1]), point(b[2])};
  return intersect(pa, a_ids, pb, b_ids);
}

bool face_degenerate(const std::array<Vec3d, 3>& p) { return CGAL::collinear(point(p[0]), point(p[1]), point(p[2])); }

IntersectionResult detect_intersections(const Regions& regions, const std::vector<const ScalePatch*>& patches,
                                        const std::vector<char>& check_in) {
  const int n = static_cast<int>(regions.regions.size());
  if (static_cast<int>(patches.size()) != n)
    throw InternalError("detect_intersections: " + std::to_string(patches.size()) + " patches for " +
                        std::to_string(n) + " regions");
  if (!check_in.empty() && static_cast<int>(check_in.size()) != n)
    throw InternalError("detect_intersections: the check mask does not match the regions");
  std::vector<char> check(n, 0);
  for (int r = 0; r < n; ++r) check[r] = patches[r] && (check_in.empty() || check_in[r]);

  // Scale boxes (over the points the triangles use).
  std::vector<CGAL::Bbox_3> scale_box(n);
  std::vector<Box> boxes, checked_boxes;
  for (int r = 0; r < n; ++r) {
    if (!patches[r] || patches[r]->triangles.empty()) continue;
    CGAL::Bbox_3 b;
    for (const Tri& t : patches[r]->triangles)
      for (int k = 0; k < 3; ++k) b += point(patches[r]->points[t[k]]).bbox();
    scale_box[r] = b;
    boxes.emplace_back(b, r);
    if (check[r]) checked_boxes.emplace_back(b, r);
  }

  // Which scales overlap which (each pair once from box_self_intersection_d,
  // stored both ways for the checked ones).
  std::vector<std::pair<int, int>> pairs;
  {
    std::vector<const Box*> ptr = pointers(boxes);
    CGAL::box_self_intersection_d(ptr.begin(), ptr.end(), [&](const Box* a, const Box* b) {
      const int s = a->info(), t = b->info();
      if (check[s]) pairs.emplace_back(s, t);
      if (check[t]) pairs.emplace_back(t, s);
    });
  }
  const Csr scale_neighbours = Csr::from_pairs(std::move(pairs), n);

  // The kept surface faces near each checked scale.
  std::vector<Box> kept_boxes;
  for (auto f : regions.surface.faces()) {
    const int r = regions.face_region[f.idx()];
    if (r >= 0 && patches[r]) continue;
    const Face face = surface_face(regions.surface, f.idx());
    kept_boxes.emplace_back(bbox(face.p), f.idx());
  }
  pairs.clear();
  {
    std::vector<const Box*> a = pointers(checked_boxes), b = pointers(kept_boxes);
    CGAL::box_intersection_d(a.begin(), a.end(), b.begin(), b.end(),
                             [&](const Box* s, const Box* f) { pairs.emplace_back(s->info(), f->info()); });
  }
  const Csr near_kept = Csr::from_pairs(std::move(pairs), n);

  // The checked scales in parallel, one slot each, concatenated in order.
  std::vector<int> order;
  for (int r = 0; r < n; ++r)
    if (check[r]) order.push_back(r);
  std::vector<std::vector<IntersectionRecord>> slots(order.size());
  std::vector<std::int64_t> tests(order.size(), 0);
  const ScaleCheck scale_check(regions, patches, check, scale_box, scale_neighbours, near_kept);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, order.size(), 1), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) scale_check.run(order[i], slots[i], tests[i]);
  });

  IntersectionResult result;
  result.scales_checked = static_cast<int>(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    std::sort(slots[i].begin(), slots[i].end(),
              [](const IntersectionRecord& a, const IntersectionRecord& b) { return a.other < b.other; });
    result.records.insert(result.records.end(), slots[i].begin(), slots[i].end());
    result.face_tests += tests[i];
  }
  return result;
}

}  // namespace scales
