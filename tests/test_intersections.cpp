// Intersections between scales (paper section 5, Fig. 12): the per-scale
// detection (stages/region/intersections.h) and its resolution
// (graph/resolve_intersections.h). The independent check is CGAL's
// PMP::self_intersections on the whole assembled mesh (validate_mesh).

#include "engine/config/config.h"
#include "engine/core/errors.h"
#include "engine/mesh/validation.h"
#include "engine/proxies/builtin_shapes.h"
#include "engine_fixtures.h"
#include "graph/flow_graph.h"
#include "graph/region_chain.h"
#include "graph/resolve_intersections.h"
#include "graph/run_state.h"
#include "stages/region/intersections.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <random>

namespace scales {
namespace {

using Corners = std::array<Vec3d, 3>;
using Ids = std::array<std::int64_t, 3>;

// ------------------------------------------------------------------ config

const std::string kMinimal = "mesh: builtin:sphere\nlateral_line:\n  polyline: [[0, 0, 1], [0, 1, 1]]\n";

std::string config_error(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_config(text, "/nonexistent-base", overrides, "t.yaml");
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.exit_code(), 78);
    return e.what();
  }
  ADD_FAILURE() << "parsed fine:\n" << text;
  return {};
}

TEST(IntersectionConfig, DefaultsAndValues) {
  const Config d = parse_config(kMinimal, "/nonexistent-base");
  EXPECT_TRUE(d.resolve.enabled);
  EXPECT_EQ(d.resolve.max_rounds, 8);
  EXPECT_DOUBLE_EQ(d.resolve.height_factor, 0.75);
  EXPECT_DOUBLE_EQ(d.resolve.max_lift, 3.0);
  EXPECT_DOUBLE_EQ(d.resolve.lift_factor, 1.75);
  EXPECT_EQ(d.validation.self_intersections, ValidationSpec::SelfIntersections::neighbours);
  const Config c = parse_config(kMinimal +
                                    "resolve: {enabled: false, max_rounds: 3, height_factor: 0.5, max_lift: 1.5, lift_factor: 1.2}\n"
                                    "validation: {self_intersections: full}\n",
                                "/nonexistent-base");
  EXPECT_FALSE(c.resolve.enabled);
  EXPECT_EQ(c.resolve.max_rounds, 3);
  EXPECT_DOUBLE_EQ(c.resolve.height_factor, 0.5);
  EXPECT_DOUBLE_EQ(c.resolve.max_lift, 1.5);
  EXPECT_DOUBLE_EQ(c.resolve.lift_factor, 1.2);
  EXPECT_EQ(c.validation.self_intersections, ValidationSpec::SelfIntersections::full);
  const Config off = parse_config(kMinimal, "/nonexistent-base", {"validation.self_intersections=off"});
  EXPECT_EQ(off.validation.self_intersections, ValidationSpec::SelfIntersections::off);
}

TEST(IntersectionConfig, ErrorsNameKeyLineAndColumn) {
  EXPECT_EQ(config_error(kMinimal + "resolve: {height_factor: 1}\n"),
            "t.yaml:4:26: resolve.height_factor: must be in (0, 1) (got 1)");
  EXPECT_EQ(config_error(kMinimal + "resolve: {max_rounds: -1}\n"),
            "t.yaml:4:23: resolve.max_rounds: must be in 0..64 (got -1)");
  EXPECT_EQ(config_error(kMinimal + "resolve: {enabled: maybe}\n"),
            "t.yaml:4:20: resolve.enabled: expected true or false (got 'maybe')");
  EXPECT_EQ(config_error(kMinimal + "validation: {self_intersections: ful}\n"),
            "t.yaml:4:34: validation.self_intersections: unknown mode 'ful' (did you mean 'full'?)");
  EXPECT_EQ(config_error(kMinimal + "resolve: {rounds: 2}\n"),
            "t.yaml:4:11: resolve.rounds: unknown key (valid: enabled, max_rounds, height_factor, max_lift, lift_factor, shrink_rounds)");
  EXPECT_EQ(config_error(kMinimal + "resolve: {lift_factor: 1}\n"),
            "t.yaml:4:24: resolve.lift_factor: must be in (1, 8] (got 1)");
  EXPECT_EQ(config_error(kMinimal + "resolve: {max_lift: 0.5}\n"),
            "t.yaml:4:21: resolve.max_lift: must be in [1, 8] (got 0.5)");
  EXPECT_EQ(config_error(kMinimal + "resolve: {max_lift: 9}\n"),
            "t.yaml:4:21: resolve.max_lift: must be in [1, 8] (got 9)");
  EXPECT_EQ(config_error(kMinimal + "resolve: {shrink_rounds: 9}\n"),
            "t.yaml:4:26: resolve.shrink_rounds: must be in 0..8 (got 9)");
  EXPECT_EQ(parse_config(kMinimal + "resolve: {shrink_rounds: 0}\n", "/nonexistent-base").resolve.shrink_rounds, 0);
}

// ---------------------------------------------------------------- face pairs

TEST(FacesIntersect, CrossingTrianglesIntersect) {
  const Corners a{Vec3d(0, 0, 0), Vec3d(2, 0, 0), Vec3d(0, 2, 0)};
  const Corners b{Vec3d(0.5, 0.5, -1), Vec3d(0.5, 0.5, 1), Vec3d(3, 3, 0.5)};
  EXPECT_TRUE(faces_intersect(a, {0, 1, 2}, b, {3, 4, 5}));
  EXPECT_TRUE(faces_intersect(b, {3, 4, 5}, a, {0, 1, 2}));
}

TEST(FacesIntersect, DisjointTrianglesDoNotIntersect) {
  const Corners a{Vec3d(0, 0, 0), Vec3d(2, 0, 0), Vec3d(0, 2, 0)};
  const Corners b{Vec3d(0, 0, 0.1), Vec3d(2, 0, 0.1), Vec3d(0, 2, 0.1)};  // parallel, above
  EXPECT_FALSE(faces_intersect(a, {0, 1, 2}, b, {3, 4, 5}));
  const Corners c{Vec3d(3, 3, -1), Vec3d(3, 3, 1), Vec3d(4, 4, 0)};  // crosses the plane outside a
  EXPECT_FALSE(faces_intersect(a, {0, 1, 2}, c, {3, 4, 5}));
}

TEST(FacesIntersect, TouchingAtASharedVertexOnlyIsNoIntersection) {
  // Two faces of a fan around vertex 0 (one id): they meet at that point only.
  const Corners a{Vec3d(0, 0, 0), Vec3d(1, 0, 0), Vec3d(0, 1, 0)};
  const Corners b{Vec3d(0, 0, 0), Vec3d(-1, 0, 0.3), Vec3d(0, -1, 0.2)};
  EXPECT_FALSE(faces_intersect(a, {0, 1, 2}, b, {0, 3, 4}));
  // The same corner, but a different vertex (no shared id): the triangles touch, which counts.
  EXPECT_TRUE(faces_intersect(a, {0, 1, 2}, b, {5, 3, 4}));
}

TEST(FacesIntersect, SharedVertexWithTheOppositeEdgePiercingIntersects) {
  // b shares vertex 0 with a and its opposite edge passes through a's interior.
  const Corners a{Vec3d(0, 0, 0), Vec3d(2, 0, 0), Vec3d(0, 2, 0)};
  const Corners b{Vec3d(0, 0, 0), Vec3d(0.5, 0.5, -1), Vec3d(0.5, 0.5, 1)};
  EXPECT_TRUE(faces_intersect(a, {0, 1, 2}, b, {0, 3, 4}));
  EXPECT_TRUE(faces_intersect(b, {0, 3, 4}, a, {0, 1, 2}));
}

TEST(FacesIntersect, SharedEdgeIntersectsOnlyWhenFolded) {
  const Corners a{Vec3d(0, 0, 0), Vec3d(1, 0, 0), Vec3d(0.5, 1, 0)};
  // Flat continuation across the edge 0-1: coplanar, opposite sides.
  const Corners flat{Vec3d(1, 0, 0), Vec3d(0, 0, 0), Vec3d(0.5, -1, 0)};
  EXPECT_FALSE(faces_intersect(a, {0, 1, 2}, flat, {1, 0, 3}));
  // A dihedral angle: not coplanar.
  const Corners bent{Vec3d(1, 0, 0), Vec3d(0, 0, 0), Vec3d(0.5, 0.5, 0.5)};
  EXPECT_FALSE(faces_intersect(a, {0, 1, 2}, bent, {1, 0, 3}));
  // Folded flat onto a: coplanar, the same side of the edge: they overlap.
  const Corners fold{Vec3d(1, 0, 0), Vec3d(0, 0, 0), Vec3d(0.3, 0.5, 0)};
  EXPECT_TRUE(faces_intersect(a, {0, 1, 2}, fold, {1, 0, 3}));
  EXPECT_TRUE(faces_intersect(fold, {1, 0, 3}, a, {0, 1, 2}));
}

TEST(FacesIntersect, CoplanarOverlapIntersects) {
  const Corners a{Vec3d(0, 0, 0), Vec3d(2, 0, 0), Vec3d(0, 2, 0)};
  const Corners b{Vec3d(0.5, 0.5, 0), Vec3d(3, 0.5, 0), Vec3d(0.5, 3, 0)};
  EXPECT_TRUE(faces_intersect(a, {0, 1, 2}, b, {3, 4, 5}));
  const Corners apart{Vec3d(3, 3, 0), Vec3d(4, 3, 0), Vec3d(3, 4, 0)};
  EXPECT_FALSE(faces_intersect(a, {0, 1, 2}, apart, {3, 4, 5}));
}

TEST(FacesIntersect, DegenerateFaces) {
  EXPECT_TRUE(face_degenerate({Vec3d(0, 0, 0), Vec3d(1, 1, 1), Vec3d(2, 2, 2)}));
  EXPECT_FALSE(face_degenerate({Vec3d(0, 0, 0), Vec3d(1, 1, 1), Vec3d(2, 2, 2.000001)}));
}

TEST(FacesIntersect, FilterAgreesWithTheExactPredicates) {
  // Near-coplanar pairs, the filter's hard case: neighbours on a gently bent
  // sheet (shared edge, shared vertex, none), some folded or crossing, with
  // coordinates far from the origin. The filtered answer must be the exact one.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  int intersecting = 0, shared_kinds[3] = {0, 0, 0};
  for (int i = 0; i < 20000; ++i) {
    const double bend = (i % 4 == 0) ? 0 : std::pow(10.0, -1 - (i % 13));
    const Vec3d offset(100 + u(rng), -50 + u(rng), 25 * u(rng));
    auto sheet = [&](double x, double y) { return offset + Vec3d(x, y, bend * (x * x - 0.5 * y * y)); };
    std::array<Vec3d, 6> q;
    for (auto& p : q) p = sheet(u(rng), u(rng));
    const int kind = i % 3;  // corners shared: 2 - kind
    Corners a{q[0], q[1], q[2]}, b{q[3], q[4], q[5]};
    Ids ia{0, 1, 2}, ib{3, 4, 5};
    if (kind == 0) {  // shared edge 0-1
      b[0] = a[1], b[1] = a[0], ib[0] = 1, ib[1] = 0;
    } else if (kind == 1) {  // shared vertex 0
      b[0] = a[0], ib[0] = 0;
    }
    ++shared_kinds[kind];
    const bool exact = faces_intersect(a, ia, b, ib, false);
    EXPECT_EQ(faces_intersect(a, ia, b, ib), exact) << i;
    EXPECT_EQ(faces_intersect(b, ib, a, ia), exact) << i;
    intersecting += exact;
  }
  EXPECT_GT(intersecting, 1000);  // both answers are well represented
  EXPECT_LT(intersecting, 19000);
}

// ------------------------------------------------- detection on a tiny mesh

//! A 2 x 1 strip of unit squares in z = 0 (vertices 0 1 2 / 3 4 5), two
//! triangles per square; `left` and `right` say which squares are regions
//! (region 0 the left square, then the right one), the others stay surface.
//! `fold` (radians) turns the right square up about the edge x = 1.
Regions strip(bool left, bool right, double fold = 0) {
  Regions regions;
  TriMesh& m = regions.surface;
  std::vector<VertexHandle> v;
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x)
      v.push_back(m.add_vertex(x < 2 ? Vec3d(x, y, 0) : Vec3d(1 + std::cos(fold), y, std::sin(fold))));
  m.add_face(v[0], v[1], v[4]);
  m.add_face(v[0], v[4], v[3]);
  m.add_face(v[1], v[2], v[5]);
  m.add_face(v[1], v[5], v[4]);
  regions.face_region = {-1, -1, -1, -1};
  auto add = [&](std::vector<int> faces, std::vector<int> boundary) {
    Region r;
    r.id = static_cast<int>(regions.size());
    for (int f : faces) regions.face_region[f] = r.id;
    r.faces = std::move(faces);
    r.boundary = std::move(boundary);
    regions.list.push_back(std::move(r));
  };
  if (left) add({0, 1}, {0, 1, 4, 3});
  if (right) add({2, 3}, {1, 2, 5, 4});
  return regions;
}

//! A pyramid over region `id`'s boundary loop (welded by id) with its apex at `apex`.
ScalePatch pyramid(const Regions& regions, int id, const Vec3d& apex) {
  ScalePatch p;
  p.region_id = id;
  const std::vector<int>& loop = regions[id].boundary;
  for (int g : loop) {
    p.points.push_back(regions.surface.point(VertexHandle(g)));
    p.global_id.push_back(g);
  }
  p.points.push_back(apex);
  p.global_id.push_back(-1);
  const int n = static_cast<int>(loop.size());
  for (int i = 0; i < n; ++i) p.triangles.push_back({i, (i + 1) % n, n});
  return p;
}

//! The whole-mesh CGAL count on the assembled mesh of these scales.
std::int64_t whole_mesh_count(const Regions& regions, const std::vector<ScalePatch>& patches) {
  MeshAssembler assembler(regions);
  for (const auto& p : patches) assembler.add(p);
  return validate_mesh(assembler.assemble().mesh).self_intersections;
}

TEST(DetectIntersections, PyramidOnTheSurfaceIsClean) {
  const Regions regions = strip(true, false);
  const std::vector<ScalePatch> patches{pyramid(regions, 0, Vec3d(0.5, 0.5, 0.5))};
  const IntersectionResult result = detect_intersections(regions, {&patches[0]});
  EXPECT_EQ(result.scales_checked, 1);
  EXPECT_TRUE(result.records.empty());
  EXPECT_EQ(whole_mesh_count(regions, patches), 0);
}

TEST(DetectIntersections, ScaleAgainstTheKeptSurface) {
  const Regions regions = strip(true, false);
  // The face over edge 1-4 split by a point B under the kept right square:
  // faces (4, A, B) and (A, 1, B) pass through the kept square.
  std::vector<ScalePatch> dive{pyramid(regions, 0, Vec3d(0.5, 0.5, 0.5))};
  {
    ScalePatch& p = dive[0];
    p.points.push_back(Vec3d(1.6, 0.5, -0.3));
    p.global_id.push_back(-1);
    const int a = 4, b = 5;
    p.triangles[1] = {1, 2, b};  // was (1, 4, A): corners 1 and 2 are the surface vertices 1 and 4
    p.triangles.push_back({2, a, b});
    p.triangles.push_back({a, 1, b});
  }
  const IntersectionResult result = detect_intersections(regions, {&dive[0]});
  ASSERT_EQ(result.records.size(), 1u);
  EXPECT_EQ(result.records[0].scale, 0);
  EXPECT_EQ(result.records[0].other, kKeptSurface);
  EXPECT_GT(result.records[0].face_pairs, 0);
  EXPECT_EQ(result.face_pairs(), whole_mesh_count(regions, dive));

  // The apex lies in the kept square itself: the face over edge 1-4 folds
  // flat onto the kept faces (a shared edge, coplanar, the same side), and
  // the flattened pyramid folds over itself.
  const std::vector<ScalePatch> fold{pyramid(regions, 0, Vec3d(1.5, 0.5, 0))};
  const IntersectionResult folded = detect_intersections(regions, {&fold[0]});
  ASSERT_EQ(folded.records.size(), 2u);
  EXPECT_EQ(folded.records[0].other, kKeptSurface);
  EXPECT_EQ(folded.records[1].other, 0);
  EXPECT_EQ(folded.face_pairs(), whole_mesh_count(regions, fold));
}

TEST(DetectIntersections, ScaleAgainstScaleCountedOnce) {
  const Regions regions = strip(true, true);
  // The left apex leans over into the right pyramid.
  const std::vector<ScalePatch> patches{pyramid(regions, 0, Vec3d(1.6, 0.5, 0.3)),
                                        pyramid(regions, 1, Vec3d(1.5, 0.5, 0.8))};
  const std::vector<const ScalePatch*> ptr{&patches[0], &patches[1]};
  const IntersectionResult all = detect_intersections(regions, ptr);
  ASSERT_EQ(all.records.size(), 1u);
  EXPECT_EQ(all.records[0].scale, 0);
  EXPECT_EQ(all.records[0].other, 1);
  EXPECT_EQ(all.face_pairs(), whole_mesh_count(regions, patches));
  EXPECT_GT(all.face_pairs(), 0);
  // Checking either scale alone finds the same pair, once.
  for (int only = 0; only < 2; ++only) {
    std::vector<char> check{only == 0, only == 1};
    const IntersectionResult one = detect_intersections(regions, ptr, check);
    ASSERT_EQ(one.records.size(), 1u) << only;
    EXPECT_EQ(one.records[0].scale, only);
    EXPECT_EQ(one.records[0].other, 1 - only);
    EXPECT_EQ(one.records[0].face_pairs, all.records[0].face_pairs);
  }
  // Once region 1 keeps its surface, the left scale meets the kept surface only.
  const IntersectionResult kept = detect_intersections(regions, {&patches[0], nullptr});
  for (const auto& r : kept.records) EXPECT_EQ(r.other, kKeptSurface);
}

TEST(DetectIntersections, EmbeddedNeighboursAreCertifiedAsAPair) {
  const Regions regions = strip(true, true);
  std::vector<ScalePatch> patches{pyramid(regions, 0, Vec3d(0.5, 0.5, 0.4)),
                                  pyramid(regions, 1, Vec3d(1.5, 0.5, 0.6))};
  for (ScalePatch& p : patches) p.certified_embedded = scale_embedding(p);
  ASSERT_EQ(patches[0].certified_embedded, Embedding::whole);
  ASSERT_EQ(patches[1].certified_embedded, Embedding::whole);
  const IntersectionResult found = detect_intersections(regions, {&patches[0], &patches[1]});
  EXPECT_EQ(found.pairs_embedded, 1);
  EXPECT_TRUE(found.records.empty());
  EXPECT_EQ(whole_mesh_count(regions, patches), 0);

  // Apexes close to the shared edge, each still over its own square: the
  // faces next to it stand nearly upright, yet both project along z.
  std::vector<ScalePatch> steep{pyramid(regions, 0, Vec3d(0.999, 0.5, 3)), pyramid(regions, 1, Vec3d(1.001, 0.5, 3))};
  for (ScalePatch& p : steep) p.certified_embedded = scale_embedding(p);
  const IntersectionResult close = detect_intersections(regions, {&steep[0], &steep[1]});
  EXPECT_EQ(close.pairs_embedded, 1);
  EXPECT_TRUE(close.records.empty());
  EXPECT_EQ(whole_mesh_count(regions, steep), 0);

  // The right square folded up by 120 degrees: the normals leave no common
  // direction, and the pair gets the test; its pyramid, standing on the
  // folded square, reaches into the left one.
  const double fold = 2 * M_PI / 3;
  const Regions folded = strip(true, true, fold);
  const Vec3d centre(1 + 0.5 * std::cos(fold), 0.5, 0.5 * std::sin(fold)), normal(-std::sin(fold), 0, std::cos(fold));
  std::vector<ScalePatch> bent{pyramid(folded, 0, Vec3d(0.5, 0.5, 0.6)), pyramid(folded, 1, centre + 0.9 * normal)};
  for (ScalePatch& p : bent) p.certified_embedded = scale_embedding(p);
  ASSERT_EQ(bent[1].certified_embedded, Embedding::whole);
  const IntersectionResult tested = detect_intersections(folded, {&bent[0], &bent[1]});
  EXPECT_EQ(tested.pairs_embedded, 0);
  EXPECT_GT(tested.face_pairs(), 0);
  EXPECT_EQ(tested.face_pairs(), whole_mesh_count(folded, bent));

  // Unknown certificates: the detection certifies the scales itself.
  for (ScalePatch& p : patches) p.certified_embedded = Embedding::unknown;
  const IntersectionResult unknown = detect_intersections(regions, {&patches[0], &patches[1]});
  EXPECT_EQ(unknown.pairs_embedded, 1);
  EXPECT_TRUE(unknown.records.empty());
  const IntersectionResult off = detect_intersections(regions, {&patches[0], &patches[1]}, {}, nullptr, false);
  EXPECT_EQ(off.pairs_embedded, 0);
  EXPECT_GT(off.face_tests, unknown.face_tests);
}

//! A scale over square region `id` of the strip: its skin, the square less
//! a slot a fifth of its size about its centre, and a pyramid on the slot
//! whose apex is `apex` (past the slot: an overhang over its own skin, so
//! that the scale is certified sheet by sheet, not whole).
ScalePatch slotted_pyramid(const Regions& regions, int id, const Vec3d& apex) {
  ScalePatch p;
  p.region_id = id;
  const std::vector<int>& loop = regions[id].boundary;
  Vec3d centre(0, 0, 0);
  for (int g : loop) {
    p.points.push_back(regions.surface.point(VertexHandle(g)));
    p.global_id.push_back(g);
    centre += p.points.back() / 4.0;
  }
  for (int k = 0; k < 4; ++k) p.points.push_back(centre + 0.2 * (p.points[k] - centre));
  p.points.push_back(apex);
  p.global_id.resize(p.points.size(), -1);
  p.height.assign(p.points.size(), 0.0f);
  p.height.back() = 1.0f;
  for (int k = 0; k < 4; ++k) {
    const int c = k, c1 = (k + 1) % 4, h = 4 + k, h1 = 4 + (k + 1) % 4;
    p.triangles.push_back({c, c1, h1});
    p.triangles.push_back({c, h1, h});
    p.triangles.push_back({h, h1, 8});
  }
  return p;
}

TEST(DetectIntersections, NeighboursWithOverhangsAreTestedOutsideTheirSkinsOnly) {
  const Regions regions = strip(true, true);
  // Each overhang leans to +x; the left one reaches over the right skin,
  // high above it and short of the right pyramid.
  std::vector<ScalePatch> clear{slotted_pyramid(regions, 0, Vec3d(1.2, 0.5, 0.8)),
                                slotted_pyramid(regions, 1, Vec3d(2.2, 0.5, 0.8))};
  for (ScalePatch& p : clear) {
    p.certified_embedded = scale_embedding(p);
    ASSERT_EQ(p.certified_embedded, Embedding::sheets);
  }
  const IntersectionResult spared = detect_intersections(regions, {&clear[0], &clear[1]});
  // The two skins, each with its slot a hole, are embedded together: only
  // the pyramids are tested against the other scale.
  EXPECT_EQ(spared.pairs_embedded, 0);
  EXPECT_EQ(spared.pairs_embedded_by_parts, 1);
  EXPECT_TRUE(spared.records.empty());
  EXPECT_EQ(whole_mesh_count(regions, clear), 0);
  const IntersectionResult all = detect_intersections(regions, {&clear[0], &clear[1]}, {}, nullptr, false);
  EXPECT_EQ(all.pairs_embedded_by_parts, 0);
  EXPECT_TRUE(all.records.empty());
  EXPECT_LT(spared.face_tests, all.face_tests);

  // The left apex low over the right slot: it pierces the right pyramid,
  // which the tests outside the skins find, as many pairs as CGAL does.
  std::vector<ScalePatch> piercing{slotted_pyramid(regions, 0, Vec3d(1.5, 0.5, 0.05)),
                                   slotted_pyramid(regions, 1, Vec3d(2.2, 0.5, 0.8))};
  for (ScalePatch& p : piercing) p.certified_embedded = scale_embedding(p);
  ASSERT_EQ(piercing[0].certified_embedded, Embedding::sheets);
  const IntersectionResult found = detect_intersections(regions, {&piercing[0], &piercing[1]});
  EXPECT_EQ(found.pairs_embedded_by_parts, 1);
  ASSERT_EQ(found.records.size(), 1u);
  EXPECT_EQ(found.records[0].scale, 0);
  EXPECT_EQ(found.records[0].other, 1);
  EXPECT_GT(found.face_pairs(), 0);
  EXPECT_EQ(found.face_pairs(), whole_mesh_count(regions, piercing));
  const IntersectionResult tested = detect_intersections(regions, {&piercing[0], &piercing[1]}, {}, nullptr, false);
  EXPECT_EQ(tested.records, found.records);

  // A welded vertex inside a skin, which a neighbour's boundary could run
  // through: the pair is tested in full.
  std::vector<ScalePatch> inner = clear;
  {
    ScalePatch& p = inner[0];
    const int extra = static_cast<int>(p.points.size());
    p.points.push_back(Vec3d(0.2, 0.5, 0));
    p.global_id.push_back(99);
    p.height.push_back(0.0f);
    // The skin face (c3, c0, h0) split at it.
    for (Tri& t : p.triangles)
      if (t == Tri{3, 0, 4}) t = {3, 0, extra};
    p.triangles.push_back({0, 4, extra});
    p.triangles.push_back({4, 3, extra});
    p.certified_embedded = scale_embedding(p);
    ASSERT_EQ(p.certified_embedded, Embedding::sheets);
  }
  const IntersectionResult declined = detect_intersections(regions, {&inner[0], &inner[1]});
  EXPECT_EQ(declined.pairs_embedded_by_parts, 0);
  EXPECT_TRUE(declined.records.empty());
}

TEST(DetectIntersections, KeptBoxesGiveTheSameRecordsAsFreshOnes) {
  const Regions regions = strip(true, true);
  std::vector<ScalePatch> patches{pyramid(regions, 0, Vec3d(1.6, 0.5, 0.3)),
                                  pyramid(regions, 1, Vec3d(1.5, 0.5, 0.8))};
  const std::vector<const ScalePatch*> ptr{&patches[0], &patches[1]};
  DetectionCache boxes;
  const IntersectionResult first = detect_intersections(regions, ptr, {}, &boxes);
  ASSERT_EQ(boxes.scales.size(), 2u);
  EXPECT_EQ(first.records, detect_intersections(regions, ptr).records);
  EXPECT_GT(first.face_pairs(), 0);
  // Scale 0 stands up again (a changed scale is checked): its new box is used,
  // and the lean into scale 1 is gone as a fresh detection says.
  patches[0] = pyramid(regions, 0, Vec3d(0.5, 0.5, 0.3));
  const std::vector<char> changed{1, 0};
  const IntersectionResult again = detect_intersections(regions, ptr, changed, &boxes);
  EXPECT_EQ(again.records, detect_intersections(regions, ptr, changed).records);
  EXPECT_TRUE(again.records.empty());
  EXPECT_EQ(boxes.scales[0][3], 1.0);  // x max: the upright pyramid stays over region 0 (it leaned to 1.6)
}

TEST(DetectIntersections, FoldedScaleIntersectsItself) {
  const Regions regions = strip(true, false);
  ScalePatch p = pyramid(regions, 0, Vec3d(0.5, 0.5, 0.5));
  // A second apex layer: a face through the pyramid (own vertices only).
  p.points.push_back(Vec3d(0.5, -0.5, 0.25));
  p.points.push_back(Vec3d(0.5, 1.5, 0.25));
  p.points.push_back(Vec3d(0.6, 0.5, 0.9));
  p.global_id.insert(p.global_id.end(), {-1, -1, -1});
  p.triangles.push_back({5, 6, 7});
  const IntersectionResult result = detect_intersections(regions, {&p});
  ASSERT_FALSE(result.records.empty());
  EXPECT_EQ(result.records[0].other, 0);
  std::int64_t whole = 0;
  {
    // The extra face is a separate component; CGAL's count is still the oracle.
    MeshAssembler assembler(regions);
    assembler.add(p);
    whole = validate_mesh(assembler.assemble().mesh).self_intersections;
  }
  EXPECT_EQ(result.face_pairs(), whole);
}

// ------------------------------------------- the embedded-scale certificate

//! A patch of own vertices only (no weld): a grid strip of `n` quads along
//! the curve c(s), s in [0, 1], of width w across it (in the xy-plane), lifted
//! by z(s); triangles oriented counter-clockwise seen from +z.
template <class Curve>
ScalePatch ribbon(int n, double w, Curve c) {
  ScalePatch p;
  for (int i = 0; i <= n; ++i) {
    const double s = static_cast<double>(i) / n;
    const Vec3d at = c(s), ahead = c(std::min(1.0, s + 1e-4)) - c(std::max(0.0, s - 1e-4));
    Vec3d side(-ahead[1], ahead[0], 0);
    side /= side.norm();
    p.points.push_back(at - 0.5 * w * side);
    p.points.push_back(at + 0.5 * w * side);
  }
  p.global_id.assign(p.points.size(), -1);
  for (int i = 0; i < n; ++i) {
    const int a = 2 * i, b = 2 * i + 1, c2 = 2 * i + 2, d = 2 * i + 3;
    p.triangles.push_back({a, c2, d});
    p.triangles.push_back({a, d, b});
  }
  return p;
}

//! A straight ribbon with one more vertex on a long side, between two others
//! and fanned from the far corner: that face is degenerate (collinear).
ScalePatch straight_with_degenerate() {
  ScalePatch p = ribbon(2, 0.2, [](double s) { return Vec3d(4 * s, 0, 0); });
  // Quad 0 is (0, 2, 3) + (0, 3, 1); split edge 0-2 at its midpoint m: (0, m, 3) + (m, 2, 3) + (m, 0, ... ).
  const int m = static_cast<int>(p.points.size());
  p.points.push_back(0.5 * (p.points[0] + p.points[2]));
  p.global_id.push_back(-1);
  p.triangles[0] = {0, m, 3};
  p.triangles.push_back({m, 2, 3});
  p.triangles.push_back({0, 2, m});  // collinear: 0, m and 2 lie on one line
  return p;
}

//! CGAL's count on the patch alone, as its own mesh.
std::int64_t patch_self_intersections(const ScalePatch& p) {
  TriMesh m;
  for (const Vec3d& x : p.points) m.add_vertex(x);
  for (const Tri& t : p.triangles) m.add_face(VertexHandle(t[0]), VertexHandle(t[1]), VertexHandle(t[2]));
  return validate_mesh(m).self_intersections;
}

TEST(EmbeddedCertificate, PyramidAndStraightRibbonAreCertified) {
  const Regions regions = strip(true, false);
  EXPECT_TRUE(scale_certainly_embedded(pyramid(regions, 0, Vec3d(0.5, 0.5, 0.5))));
  // A leaning apex still projects one to one along the mean normal.
  EXPECT_TRUE(scale_certainly_embedded(pyramid(regions, 0, Vec3d(0.9, 0.5, 0.3))));
  // Collinear boundary runs (every vertex of the long sides is on a line): the
  // turn at each is straight ahead, not back.
  const ScalePatch straight = ribbon(20, 0.2, [](double s) { return Vec3d(4 * s, 0, 0); });
  EXPECT_TRUE(scale_certainly_embedded(straight));
  EXPECT_EQ(patch_self_intersections(straight), 0);
}

TEST(EmbeddedCertificate, DeclinesWhatItCannotProve) {
  const Regions regions = strip(true, false);
  // The apex pulled through the base: faces flip.
  EXPECT_FALSE(scale_certainly_embedded(pyramid(regions, 0, Vec3d(1.5, 0.5, 0))));
  // A flat spiral of 1.5 turns overlaps itself: the projected boundary crosses
  // itself, and the faces really intersect (coplanar overlaps).
  auto spiral = [](double rise) {
    return [rise](double s) {
      const double a = 3 * M_PI * s, r = 1.0 + 0.1 * s;
      return Vec3d(r * std::cos(a), r * std::sin(a), rise * s);
    };
  };
  const ScalePatch flat = ribbon(60, 0.3, spiral(0.0));
  EXPECT_FALSE(scale_certainly_embedded(flat));
  EXPECT_GT(patch_self_intersections(flat), 0);
  // The same spiral rising as it turns is embedded, but its projection is
  // not one to one: the certificate declines and the full test finds nothing.
  const ScalePatch ramp = ribbon(60, 0.3, spiral(1.0));
  EXPECT_FALSE(scale_certainly_embedded(ramp));
  EXPECT_EQ(patch_self_intersections(ramp), 0);
  // Two boundary loops (a second, separate face) are not a disk.
  ScalePatch two = pyramid(regions, 0, Vec3d(0.5, 0.5, 0.5));
  two.points.insert(two.points.end(), {Vec3d(3, 0, 0), Vec3d(4, 0, 0), Vec3d(3, 1, 0)});
  two.global_id.insert(two.global_id.end(), {-1, -1, -1});
  two.triangles.push_back({5, 6, 7});
  EXPECT_FALSE(scale_certainly_embedded(two));
  // One face reversed: its edges are used twice in one direction.
  ScalePatch reversed = pyramid(regions, 0, Vec3d(0.5, 0.5, 0.5));
  std::swap(reversed.triangles[0][1], reversed.triangles[0][2]);
  EXPECT_FALSE(scale_certainly_embedded(reversed));
  // A degenerate face (a corner on the opposite edge) is never certified.
  ScalePatch degenerate = straight_with_degenerate();
  EXPECT_FALSE(scale_certainly_embedded(degenerate));
}

TEST(EmbeddedCertificate, AFlatAnnulusIsCertifiedWhole) {
  // A square with a square hole: one counter-clockwise loop, one clockwise.
  ScalePatch p;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) p.points.push_back(Vec3d(i, j, 0.1 * i * j));
  p.global_id.assign(p.points.size(), -1);
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      if (i == 1 && j == 1) continue;  // the hole
      const int a = 4 * j + i;
      p.triangles.push_back({a, a + 1, a + 5});
      p.triangles.push_back({a, a + 5, a + 4});
    }
  EXPECT_TRUE(scale_certainly_embedded(p));
  EXPECT_EQ(scale_embedding(p), Embedding::whole);
}

//! A skin square (height 0) with a flap hinged on its edge x = 1 that rises
//! and folds back over it, its far end at height `end_z` above the skin
//! (below 0: through it), all 4 units above the strip surface of strip().
ScalePatch folded_flap(double end_z) {
  const int n = 5, m = 4;  // skin columns (x) and rows (y)
  std::vector<std::pair<double, double>> columns;  // (x, z)
  for (int i = 0; i <= n; ++i) columns.push_back({static_cast<double>(i) / n, 0.0});
  columns.push_back({1.05, 0.1});
  for (double x : {0.9, 0.7, 0.5}) columns.push_back({x, 0.2});
  columns.push_back({0.3, end_z});
  ScalePatch p;
  for (const auto& [x, z] : columns)
    for (int j = 0; j <= m; ++j) {
      p.points.push_back(Vec3d(x, static_cast<double>(j) / m, 4 + z));
      p.height.push_back(z == 0 && x <= 1 ? 0.0f : 0.5f);
    }
  p.global_id.assign(p.points.size(), -1);
  for (std::size_t c = 0; c + 1 < columns.size(); ++c)
    for (int j = 0; j < m; ++j) {
      const int a = static_cast<int>(c) * (m + 1) + j, b = a + m + 1;
      p.triangles.push_back({a, b, b + 1});
      p.triangles.push_back({a, b + 1, a + 1});
    }
  return p;
}

TEST(EmbeddedCertificate, AFlapFoldedOverItsSkinIsCertifiedSheetBySheet) {
  const Regions regions = strip(true, false);
  // Above the skin: no projection of the whole is one to one, each sheet's
  // is (the skin, the rising hinge row, the folded-back flap), and nothing meets.
  const ScalePatch clear = folded_flap(0.15);
  EXPECT_FALSE(scale_certainly_embedded(clear));
  EXPECT_EQ(scale_embedding(clear), Embedding::sheets);
  const IntersectionResult none = detect_intersections(regions, {&clear});
  EXPECT_EQ(none.scales_embedded_by_sheets, 1);
  EXPECT_TRUE(none.records.empty());
  EXPECT_EQ(patch_self_intersections(clear), 0);
  // Its far end dips through the skin: the test between the sheets finds
  // every pair CGAL finds in the patch.
  const ScalePatch dipping = folded_flap(-0.1);
  EXPECT_EQ(scale_embedding(dipping), Embedding::sheets);
  const IntersectionResult found = detect_intersections(regions, {&dipping});
  ASSERT_EQ(found.records.size(), 1u);
  EXPECT_EQ(found.records[0].other, 0);
  EXPECT_GT(found.records[0].face_pairs, 0);
  EXPECT_EQ(found.records[0].face_pairs, patch_self_intersections(dipping));
  // The flap flattened into the skin's plane over it: coplanar overlaps,
  // which the sheets' certificates allow and their test counts like CGAL.
  const ScalePatch flattened = folded_flap(0.0);
  const IntersectionResult flat = detect_intersections(regions, {&flattened});
  ASSERT_EQ(flat.records.size(), 1u);
  EXPECT_EQ(flat.records[0].face_pairs, patch_self_intersections(flattened));
}

// ------------------------------------------------------------- real runs

//! The built-in saddle with spike proxies, gamma large against the curvature
//! (configs/saddle.yaml, paper Fig. 12).
std::string saddle_yaml() {
  return test::read_bytes(test::source_path("configs/saddle.yaml"));
}

//! A run's state up to the end of the region phase, kept for inspection.
struct Squamated {
  Config config;
  RunOptions options;
  PipelineHooks hooks;
  std::unique_ptr<RunState> state;
  std::unique_ptr<MeshAssembler> assembler;
};

std::unique_ptr<Squamated> squamate(const Config& config) {
  auto s = std::make_unique<Squamated>();
  s->config = config;
  s->options.progress = false;
  s->state = std::make_unique<RunState>(s->config, s->options, s->hooks);
  spdlog::set_level(spdlog::level::err);
  run_squamation(*s->state);
  build_and_run_graph(*s->state, s->assembler, GraphStart::regions);
  return s;
}

std::vector<const ScalePatch*> patches_of(const Squamated& s) {
  std::vector<const ScalePatch*> out;
  for (int r = 0; r < static_cast<int>(s.state->regions.size()); ++r) out.push_back(s.assembler->patch(r));
  return out;
}

//! On a real run: every scale certified whole is clean by CGAL's test on it
//! alone, and the count within every scale certified sheet by sheet (only
//! pairs of faces of different sheets tested) is CGAL's on it alone; the
//! certificates spared at least `min_certified` scales the full test, of
//! them at least `min_by_sheets` by their sheets.
void expect_certificates_sound(const Regions& regions, const std::vector<const ScalePatch*>& patches,
                               const IntersectionResult& found, int min_certified, int min_by_sheets = 0) {
  int whole = 0, by_sheets = 0;
  for (int r = 0; r < static_cast<int>(patches.size()); ++r) {
    if (!patches[r]) continue;
    // The region chain stored the certificate with the scale.
    const Embedding embedding = scale_embedding(*patches[r]);
    EXPECT_EQ(patches[r]->certified_embedded, embedding) << "region " << r;
    EXPECT_EQ(scale_certainly_embedded(*patches[r]), embedding == Embedding::whole) << "region " << r;
    if (embedding == Embedding::none) continue;
    std::int64_t within = 0;
    for (const auto& rec : found.records)
      if (rec.scale == r && rec.other == r) within = rec.face_pairs;
    EXPECT_EQ(within, patch_self_intersections(*patches[r])) << "region " << r;
    if (embedding == Embedding::whole) {
      ++whole;
      EXPECT_EQ(within, 0) << "region " << r;
    } else {
      ++by_sheets;
    }
  }
  EXPECT_EQ(found.scales_embedded, whole);
  EXPECT_EQ(found.scales_embedded_by_sheets, by_sheets);
  EXPECT_GE(whole + by_sheets, min_certified);
  EXPECT_GE(by_sheets, min_by_sheets);
  EXPECT_LE(whole + by_sheets, static_cast<int>(regions.size()));
}

//! The lowering's rounds: every round but the last cleared scales or face
//! pairs (against what the one before it, or the lifting, left); the last
//! is round max_rounds, or left no pair, or cleared nothing.
void expect_lowering_stops_when_it_stalls(const ResolveOutcome& out, int max_rounds) {
  std::int64_t pairs = out.found.face_pairs;
  int scales = out.found.scales;
  if (!out.lift_rounds.empty()) {
    pairs = out.lift_rounds.back().outcome.face_pairs_left;
    scales = out.lift_rounds.back().outcome.scales_left;
  }
  ASSERT_LE(out.rounds.size(), static_cast<std::size_t>(max_rounds));
  for (std::size_t k = 0; k < out.rounds.size(); ++k) {
    const RoundOutcome& after = out.rounds[k].outcome;
    const bool better = after.scales_left < scales || after.face_pairs_left < pairs;
    if (k + 1 < out.rounds.size()) {
      EXPECT_TRUE(better) << "lowering round " << k + 1 << " cleared nothing, yet another followed";
    } else if (static_cast<int>(k + 1) < max_rounds && after.face_pairs_left > 0) {
      EXPECT_FALSE(better) << "the lowering stopped after round " << k + 1 << ", which cleared pairs";
    }
    pairs = after.face_pairs_left;
    scales = after.scales_left;
  }
}

TEST(IntersectionsOnRuns, SaddleCountEqualsTheWholeMeshCheckAndResolvesToZero) {
  auto s = squamate(test::config_from_yaml(saddle_yaml()));
  const Regions& regions = s->state->regions;
  const std::vector<const ScalePatch*> patches = patches_of(*s);
  for (const auto* p : patches) ASSERT_NE(p, nullptr);  // no region failed: no kept surface at all

  // Before resolution: the per-scale count is CGAL's on the whole mesh.
  const IntersectionResult found = detect_intersections(regions, patches);
  EXPECT_EQ(found.scales_checked, static_cast<int>(regions.size()));
  EXPECT_GT(found.face_pairs(), 50);
  // The saddle's spikes: most are certified; those that meet themselves are not.
  expect_certificates_sound(regions, patches, found, static_cast<int>(regions.size()) / 2);
  // Without the stored certificates the detection makes them itself: the same records.
  std::vector<ScalePatch> unknown;
  for (const auto* p : patches) unknown.push_back(*p);
  std::vector<const ScalePatch*> unknown_ptr;
  for (auto& p : unknown) {
    p.certified_embedded = Embedding::unknown;
    unknown_ptr.push_back(&p);
  }
  const IntersectionResult fresh = detect_intersections(regions, unknown_ptr);
  EXPECT_EQ(fresh.records, found.records);
  EXPECT_EQ(fresh.scales_embedded, found.scales_embedded);
  EXPECT_EQ(fresh.scales_embedded_by_sheets, found.scales_embedded_by_sheets);
  EXPECT_EQ(fresh.face_tests, found.face_tests);
  const AssembledMesh before = s->assembler->assemble();
  EXPECT_EQ(found.face_pairs(), validate_mesh(before.mesh).self_intersections);

  // Re-synthesis at full height is the region phase's scale, bit for bit
  // (with the chain's own parameters: the config's, the fit's room for the
  // strip and the cut's band, all from synthesis_params).
  const SynthesisParams params = synthesis_params(s->config);
  const int r0 = found.records.front().scale;
  const ScalePatch again = synthesize_region(regions.surface, regions[r0],
                                             s->state->proxies[static_cast<int>(regions[r0].proxy)], params);
  EXPECT_EQ(again.points, patches[r0]->points);
  EXPECT_EQ(again.triangles, patches[r0]->triangles);

  // After: none, by the per-scale count and by CGAL's.
  const ResolveOutcome resolved = resolve_intersections(*s->state, *s->assembler);
  EXPECT_EQ(resolved.face_pairs_found, found.face_pairs());
  EXPECT_EQ(resolved.face_pairs_left, 0);
  EXPECT_GT(resolved.lowered, 0);
  EXPECT_EQ(resolved.flattened, 0);
  ASSERT_GE(resolved.rounds.size(), 1u);  // the saddle's spikes are lowered, each round clearing pairs
  expect_lowering_stops_when_it_stalls(resolved, s->config.resolve.max_rounds);
  EXPECT_TRUE(detect_intersections(regions, patches_of(*s)).records.empty());
  const AssembledMesh after = s->assembler->assemble();
  const MeshValidation v = validate_mesh(after.mesh);
  EXPECT_EQ(v.self_intersections, 0);
  EXPECT_TRUE(v.manifold);
  EXPECT_EQ(v.components, 1);
  EXPECT_EQ(v.euler, 1);  // an open disk, like the input
  EXPECT_EQ(after.mesh.n_faces(), before.mesh.n_faces());  // same topology: scales lowered, none taken back
}

TEST(IntersectionsOnRuns, SaddleRunReportsAndIsThreadIndependent) {
  const Config config = test::config_from_yaml(saddle_yaml());
  test::TempDir dir;
  const test::EngineRun one = test::run_engine(config, dir, "one", 1);
  const test::EngineRun two = test::run_engine(config, dir, "two", 2);
  EXPECT_EQ(test::read_bytes(one.output), test::read_bytes(two.output));
  const Topology input = compute_topology(make_builtin_shape("saddle", config.mesh.params));
  test::expect_sound_output(two, input);
  const test::JsonValue& x = two.report["intersections"];
  EXPECT_GT(x["found"]["face_pairs"].integer(), 50);
  EXPECT_EQ(x["face_pairs_left"].integer(), 0);
  EXPECT_GT(x["adjusted"].integer(), 0);
  EXPECT_FALSE(x["rounds"].array().empty());
  EXPECT_EQ(two.report["validation"]["self_intersections"].integer(), 0);
  EXPECT_EQ(two.report["validation"]["self_intersections_check"].string(), "neighbours");
  EXPECT_EQ(one.report["intersections"]["found"]["face_pairs"].integer(), x["found"]["face_pairs"].integer());

  // The whole-mesh check on the written mesh agrees.
  EXPECT_EQ(validate_mesh(read_mesh(two.output).mesh).self_intersections, 0);
}

TEST(IntersectionsOnRuns, ResolutionOffKeepsThePairsAndFullValidationCountsThem) {
  const Config config =
      test::config_from_yaml(saddle_yaml(), {"resolve.enabled=false", "validation.self_intersections=full"});
  test::TempDir dir;
  const test::EngineRun run = test::run_engine(config, dir, "off", 2);
  const std::int64_t whole = run.report["validation"]["self_intersections"].integer();
  EXPECT_GT(whole, 50);
  EXPECT_EQ(run.report["validation"]["self_intersections_check"].string(), "full");
  EXPECT_FALSE(run.report["intersections"].has("found"));  // nothing asked for the per-scale count
  // neighbours without resolution: the same count, from the per-scale detection.
  const Config counted = test::config_from_yaml(saddle_yaml(), {"resolve.enabled=false"});
  const test::EngineRun n = test::run_engine(counted, dir, "n", 2);
  EXPECT_EQ(n.report["validation"]["self_intersections"].integer(), whole);
  EXPECT_EQ(n.report["intersections"]["found"]["face_pairs"].integer(), whole);
}

TEST(IntersectionsOnRuns, PlatesOnTheSphereAreCertifiedAndMatchTheWholeMeshCheck) {
  auto s = squamate(load_config(test::source_path("configs/example_sphere.yaml")));
  const IntersectionResult found = detect_intersections(s->state->regions, patches_of(*s));
  EXPECT_EQ(found.face_pairs(), validate_mesh(s->assembler->assemble().mesh).self_intersections);
  // Plates on a smooth sphere: nearly all of them.
  const int n = static_cast<int>(s->state->regions.size());
  expect_certificates_sound(s->state->regions, patches_of(*s), found, n * 9 / 10);
  // And most pairs of neighbours together: the same records as testing every pair.
  EXPECT_GE(found.pairs_embedded, 2 * n);
  const IntersectionResult all_pairs = detect_intersections(s->state->regions, patches_of(*s), {}, nullptr, false);
  EXPECT_EQ(all_pairs.pairs_embedded, 0);
  EXPECT_EQ(all_pairs.records, found.records);
  EXPECT_GT(all_pairs.face_tests, found.face_tests);
}

TEST(IntersectionsOnRuns, ExampleSphereHasNoPairsAfterResolution) {
  const Config config = load_config(test::source_path("configs/example_sphere.yaml"), {"validation.self_intersections=full"});
  test::TempDir dir;
  const test::EngineRun run = test::run_engine(config, dir, "sphere", 2);
  EXPECT_EQ(run.report["validation"]["self_intersections"].integer(), 0);
  EXPECT_EQ(run.report["intersections"]["face_pairs_left"].integer(), 0);
}

TEST(IntersectionsOnRuns, SpikesOnTheSphereMatchTheWholeMeshCheck) {
  // A second shape and proxy: spine_long on the sphere at a coarse spacing.
  const Config config = load_config(test::source_path("configs/example_sphere.yaml"),
                                    {"proxies.other=builtin:spine_long", "proxies.lateral=builtin:spine_long",
                                     "scales.gamma=0.35"});
  auto s = squamate(config);
  const IntersectionResult found = detect_intersections(s->state->regions, patches_of(*s));
  EXPECT_EQ(found.face_pairs(), validate_mesh(s->assembler->assemble().mesh).self_intersections);
  // Long spines lean far past their base: the full test runs for them.
  expect_certificates_sound(s->state->regions, patches_of(*s), found, 0);
  resolve_intersections(*s->state, *s->assembler);
  EXPECT_EQ(validate_mesh(s->assembler->assemble().mesh).self_intersections, 0);
}

TEST(IntersectionsOnRuns, ShinglesAreCertifiedSheetBySheetAndMatchTheWholeMeshCheck) {
  // An imbricate scale's overhang lies over its own skirt: no projection of
  // it is one to one, but those of its skin, its top and its underside are.
  const Config config = load_config(test::source_path("configs/example_sphere.yaml"),
                                    {"proxies.other=builtin:keeled_shingle", "proxies.lateral=builtin:shingle"});
  auto s = squamate(config);
  const IntersectionResult found = detect_intersections(s->state->regions, patches_of(*s));
  EXPECT_EQ(found.face_pairs(), validate_mesh(s->assembler->assemble().mesh).self_intersections);
  const int n = static_cast<int>(s->state->regions.size());
  EXPECT_EQ(found.scales_embedded, 0);
  expect_certificates_sound(s->state->regions, patches_of(*s), found, n * 9 / 10, n * 9 / 10);
  // Most pairs of neighbours have their skins certified embedded together
  // (about 3 per scale: each pair counted once), which spares their skins'
  // tests (measured: 53 % of the tests left) and finds the same records.
  EXPECT_GT(found.pairs_embedded_by_parts, 2 * n);
  const IntersectionResult tested = detect_intersections(s->state->regions, patches_of(*s), {}, nullptr, false);
  EXPECT_EQ(tested.records, found.records);
  EXPECT_LT(5 * found.face_tests, 3 * tested.face_tests);
}

//! How far the upper half of a scale (normalised height > 0.5) reaches from its site.
double reach_of(const ScalePatch& p, const Region& region) {
  double far = 0;
  for (std::size_t i = 0; i < p.points.size(); ++i)
    if (p.height[i] > 0.5f) far = std::max(far, (p.points[i] - region.site.position).norm());
  return far;
}

TEST(IntersectionsOnRuns, ShinglesOnTheBentCylinderShrinkBeforeTheyGoBare) {
  // Thin shingles on the bend: lowering would press them onto their own
  // skirts, so imbricate scales are not lowered, and some pairs are left
  // after the lift; smaller scales in the same cell, at full height, clear
  // them before the fallback.
  const Config config = load_config(test::source_path("configs/bent_cylinder.yaml"),
                                    {"proxies.other=builtin:shingle", "proxies.lateral=builtin:shingle"});
  auto s = squamate(config);
  const ResolveOutcome out = resolve_intersections(*s->state, *s->assembler);
  EXPECT_TRUE(out.rounds.empty());
  EXPECT_TRUE(out.pin_rounds.empty());  // nothing lowered: under the shell the round would change nothing
  for (double h : out.heights) EXPECT_EQ(h, 1.0);
  ASSERT_GE(out.shrink_rounds.size(), 1u);
  ASSERT_LE(out.shrink_rounds.size(), static_cast<std::size_t>(config.resolve.shrink_rounds));
  // Each round's footprint three quarters of the last's. A scale kept in
  // one round may be in a pair again once a neighbour's candidate is put
  // back, and kept again in a later one: the rounds keep at least as many.
  int shrunk = 0;
  for (std::size_t k = 0; k < out.shrink_rounds.size(); ++k) {
    EXPECT_DOUBLE_EQ(out.shrink_rounds[k].footprint_factor, std::pow(0.75, k + 1));
    shrunk += out.shrink_rounds[k].shrunk;
  }
  EXPECT_GT(out.footprint_shrunk, 0);
  EXPECT_EQ(out.footprint_shrunk, static_cast<int>(out.shrunk_regions.size()));
  EXPECT_GE(shrunk, out.footprint_shrunk);
  EXPECT_EQ(out.face_pairs_left, 0);
  EXPECT_EQ(out.flattened, 0);  // every scale left after the lowering was kept smaller
  // Each kept smaller scale is its region's scale at full height and a
  // smaller footprint: its raised part reaches less far from the site than
  // the full-size scale's does, and its height factor is 1.
  const SynthesisParams params = synthesis_params(s->config);
  for (int r : out.shrunk_regions) {
    const Region& region = s->state->regions[r];
    const ScalePatch full = synthesize_region(s->state->regions.surface, region, s->state->proxies[region.proxy], params);
    const ScalePatch* kept = s->assembler->patch(r);
    ASSERT_NE(kept, nullptr) << "region " << r;
    EXPECT_LT(reach_of(*kept, region), 0.9 * reach_of(full, region)) << "region " << r;
    EXPECT_EQ(out.heights[r], 1.0) << "region " << r;
    // It is the chain's scale at one of the rounds' footprints, bit for bit.
    bool found = false;
    for (const ShrinkRound& round : out.shrink_rounds) {
      SynthesisParams smaller = params;
      smaller.fit.footprint_factor *= round.footprint_factor;
      smaller.deform.overhang_lift = out.lifts[r];
      const ScalePatch again = synthesize_region(s->state->regions.surface, region, s->state->proxies[region.proxy], smaller);
      found = found || again.points == kept->points;
    }
    EXPECT_TRUE(found) << "region " << r;
  }
  // The whole mesh, by CGAL: closed, the input's Euler characteristic, no pairs.
  const AssembledMesh mesh = s->assembler->assemble();
  // The assembler takes a scale of another cut in place of a region's (its
  // boundary ids the same, in order), and refuses one of another boundary.
  {
    const int r = out.shrunk_regions.front();
    const Region& region = s->state->regions[r];
    ScalePatch full = synthesize_region(s->state->regions.surface, region, s->state->proxies[region.proxy], params);
    ASSERT_NE(full.triangles.size(), s->assembler->patch(r)->triangles.size());
    ScalePatch other = full;
    std::swap(other.global_id[0], other.global_id[1]);
    EXPECT_THROW(s->assembler->replace(std::move(other)), InternalError);
    s->assembler->replace(std::move(full));
    EXPECT_GT(reach_of(*s->assembler->patch(r), region), 0);
  }
  const MeshValidation v = validate_mesh(mesh.mesh);
  EXPECT_TRUE(v.closed);
  EXPECT_EQ(v.euler, 2);
  EXPECT_EQ(v.self_intersections, 0);
}

}  // namespace
}  // namespace scales
