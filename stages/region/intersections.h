#pragma once
//! Intersections between scales, detected per scale (the limit of paper
//! section 5: "we do not explicitly detect intersections between scales ...
//! some scales may protrude into adjacent regions", Fig. 12). Each scale is
//! tested against itself (a folded deformation), against the scales whose
//! bounding boxes overlap its own, and against the kept surface faces near it,
//! never against the whole mesh: CGAL's Box_intersection_d for the broad phase
//! and the exact EPICK predicates for the narrow phase, with CGAL
//! self_intersections' rules for faces that share vertices, so the counts equal
//! those of PMP::self_intersections on the assembled mesh restricted to pairs
//! that involve a scale face.

#include "engine/core/mesh.h"
#include "engine/core/scale_types.h"
#include "engine/core/squamation.h"

#include <array>
#include <cstdint>
#include <vector>

namespace scales {

//! The `other` of a record against the surface kept outside the growth region
//! or in a region that keeps its surface patch.
inline constexpr int kKeptSurface = -1;

//! Intersecting face pairs between scale `scale` and `other`: a scale id
//! (`other == scale`: within the scale), or kKeptSurface.
struct IntersectionRecord {
  int scale = -1;
  int other = kKeptSurface;
  std::int64_t face_pairs = 0;
  bool operator==(const IntersectionRecord& o) const {
    return scale == o.scale && other == o.other && face_pairs == o.face_pairs;
  }
};

struct IntersectionResult {
  //! Sorted by (scale, other); one record per intersecting (scale, other)
  //! pair with face_pairs > 0. A pair of two scales is listed once, under the
  //! scale that was checked (under the smaller id when both were).
  std::vector<IntersectionRecord> records;
  int scales_checked = 0;
  std::int64_t face_tests = 0;   //!< narrow-phase tests run (box pairs)
  int scales_embedded = 0;            //!< checked scales certified embedded as a whole (see scale_embedding)
  int scales_embedded_by_sheets = 0;  //!< checked scales certified sheet by sheet
  int pairs_embedded = 0;             //!< overlapping pairs of two such scales certified embedded together
  //! overlapping pairs whose certified parts (a scale whole or its skin
  //! sheet) are embedded together, tested only outside them
  int pairs_embedded_by_parts = 0;
  std::int64_t face_pairs() const;
};

//! Whether two non-degenerate faces of one mesh intersect, by the rules of
//! CGAL's PMP::self_intersections (EPICK, exact predicates):
//!  - sharing an edge (two ids): only if the four points are coplanar and the
//!    two opposite vertices lie on the same side of the edge (a fold);
//!  - sharing one vertex: only if the edge of either face opposite the shared
//!    vertex meets the other face;
//!  - sharing none: if the closed triangles meet.
//! `ids` are the weld identities of the corners (see weld_key). False when
//! either face is degenerate (PMP gives such a face no box, see below).
//! A floating-point filter decides the certainly disjoint pairs first (it
//! only ever answers "disjoint" where the exact predicates would); `filter`
//! false runs the exact predicates alone, for the tests that check this.
bool faces_intersect(const std::array<Vec3d, 3>& a, const std::array<std::int64_t, 3>& a_ids,
                     const std::array<Vec3d, 3>& b, const std::array<std::int64_t, 3>& b_ids, bool filter = true);

//! Whether a face is degenerate (collinear corners): PMP::self_intersections
//! reports such a face as intersecting itself and tests it no further; so does
//! detect_intersections (one face pair of the scale with itself).
bool face_degenerate(const std::array<Vec3d, 3>& p);

//! Whether the scale certainly does not intersect itself, by a certificate
//! that costs a fraction of the test: its directed edges are each used once,
//! every face projects with a certainly positive orientation along one
//! direction (the area-weighted normal), and the projected boundary is
//! certainly a set of disjoint simple polygons of which exactly one runs
//! counter-clockwise (the others are holes in it). The projection is then
//! injective (a point's preimages number the winding of the projected
//! boundary around it: 0 or 1), so no two faces meet beyond the corners and
//! edges they share and none is degenerate. False whenever a condition is
//! not certain in floating point; it never says true of a scale that
//! PMP::self_intersections would find a pair in.
bool scale_certainly_embedded(const ScalePatch& patch);

//! The certificate above on the whole scale (Embedding::whole), else on each
//! of its sheets on its own (Embedding::sheets): the faces on the skin
//! (every corner at height 0), and the raised faces facing along the
//! scale's area-weighted normal and against it. An imbricate scale, whose
//! overhang's underside lies over its own skirt, is never embedded as a
//! whole along one direction but usually sheet by sheet; its test is then
//! only between faces of different sheets. Embedding::none when neither
//! holds. The region chain stores it in ScalePatch::certified_embedded,
//! which the detection then uses.
Embedding scale_embedding(const ScalePatch& patch);

//! Detects the intersecting face pairs that involve the scales marked in
//! `check` (all scales when `check` is empty).
//!
//! `patches[r]` is region r's scale, or nullptr when the region keeps its
//! surface patch: its faces of `regions.surface` then belong to the kept
//! surface, as do the faces outside the growth region (face_region < 0). The
//! scale of region s (when checked) is tested against
//!  - itself (every pair of its faces, and its degenerate faces), unless
//!    scale_embedding says it need not be (the pairs of faces of two
//!    different sheets when it certified the sheets),
//!  - every scale t whose bounding box overlaps its own, except a checked t < s
//!    (that pair is found from t): this includes every region adjacent to s,
//!    which shares boundary vertices with it, and whatever a tall scale reaches
//!    beyond its neighbours; unless both are certified embedded as a whole
//!    (scale_embedding) and are certainly embedded together
//!    (all their faces positive along one direction within both normal
//!    cones, the boundary of their union simple loops along it, one
//!    counter-clockwise); where only their certified parts are (the whole
//!    scale, or the skin sheet of one certified sheet by sheet), only the
//!    pairs with a face outside the parts,
//!  - every kept surface face whose box overlaps its bounding box.
//! So the records hold every intersecting pair that involves a checked scale,
//! exactly once; pairs of two unchecked scales are not looked at.
//! Parallel over the checked scales (TBB), each into its own slot: the result
//! does not depend on the thread count.
//! \pre patches.size() == regions.size(); every scale is welded to
//!      the surface by global id as the assembler does.
//!
//! `cache`, when given, keeps from one detection to the next over the same
//! regions, as the rounds of the resolution run them (a round rechecks a
//! dozen scales of thousands): the scales' bounding boxes, of which only the
//! checked scales' are recomputed, so every scale whose patch changed since
//! the last call must be checked (an empty cache is filled whole); and the
//! boxes of the kept surface faces, made again when the set of regions
//! without a scale changes.
using ScaleBoxes = std::vector<std::array<double, 6>>;  //!< (min xyz, max xyz) per region
struct DetectionCache {
  ScaleBoxes scales;
  bool kept_made = false;          //!< the kept boxes below were made
  std::vector<char> kept_regions;  //!< regions without a scale when the kept boxes were made
  std::vector<int> kept_faces;     //!< the kept surface faces
  ScaleBoxes kept_boxes;           //!< their boxes
};
//!
//! `pair_certificates` false tests every overlapping pair of scales (the
//! same records, for the tests that check this).
IntersectionResult detect_intersections(const Regions& regions, const std::vector<const ScalePatch*>& patches,
                                        const std::vector<char>& check = {}, DetectionCache* cache = nullptr,
                                        bool pair_certificates = true);

//! detect_intersections on an assembled (e.g. Loop-subdivided) output
//! rather than on the scales the assembler holds: `mesh` is split back into
//! its scales by `scale_id` (per face, the region whose scale it belongs
//! to, < 0 for the kept surface; `regions` regions), each a patch welded to
//! the rest by the mesh's vertex ids wherever a vertex is shared with a
//! face of another scale or of the kept surface, and the faces with
//! scale_id < 0 are the kept surface. The records are those of
//! PMP::self_intersections on `mesh` restricted to the pairs that involve
//! a scale face (pairs within the kept surface are not looked at).
//! \pre scale_id.size() == mesh.n_faces(), every id < regions.
IntersectionResult detect_subdivided_intersections(const TriMesh& mesh, const std::vector<int>& scale_id,
                                                   int regions);

}  // namespace scales
