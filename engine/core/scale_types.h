#pragma once
//! The plain types handed from one per-region stage to the next (paper
//! section 4): flatten -> fit -> cut -> stitch -> deform. Everything here is
//! local to one region: compact arrays, no OpenMesh, so that thousands of
//! regions can run in parallel without touching shared data.

#include "engine/core/mesh.h"
#include "engine/core/squamation.h"

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace scales {

using Tri = std::array<int, 3>;

//! A proxy prepared once per run for the region stages (4.1).
struct PreparedProxy {
  int id = 0;                              //!< proxy_id written to the output
  std::string name;
  int genus = 0;
  std::vector<Vec3d> points;               //!< proxy coordinates (raised part on +z)
  std::vector<Tri> triangles;              //!< CCW seen from +z
  std::vector<std::array<Vec2d, 3>> face_uv;  //!< per triangle corner; empty when the proxy has none
  //! 1: may be cut: no vertex above the safety height, CCW seen from +z and
  //! nothing of the proxy below it (the ground layer, under any overhang)
  std::vector<char> face_safe;
  //! 1: nothing of the proxy lies below the face (it faces up): the ground
  //! layer, whose projection to the xy-plane is one to one
  std::vector<char> face_ground;
  //! Per point: 1 when another part of the proxy lies below it (an overhang:
  //! a roof tile's underside, a horn bent over the skirt)
  std::vector<char> point_over;
  bool has_overhang = false;               //!< some point is over another part
  //! Proxy::reach_above: what lies above this height may reach past the
  //! cell, over the neighbours (an imbricate scale's free rear); infinity: none.
  double reach_above = std::numeric_limits<double>::infinity();
  std::vector<std::array<Vec2d, 2>> safety_boundary;  //!< xy segments bounding the unsafe part
  Vec2d safety_centroid{0, 0};             //!< area centroid of the unsafe (protruding) part in xy
  Vec2d bbox_min{0, 0}, bbox_max{0, 0};    //!< xy bounding box of the proxy
  //! Convex hull (CCW, xy) of every vertex of a face that may not be cut:
  //! what a fitted boundary must enclose so that nothing protruding is cut
  //! (4.1) and every overhang lies over this scale's own skirt.
  std::vector<Vec2d> safety_hull;
  //! The proxy's outer boundary loop in xy (CCW): the footprint a fitted
  //! boundary must stay inside so that the cut does not fall off the proxy.
  std::vector<Vec2d> outline;
  std::vector<int> outline_vertices;       //!< the outline's vertices (indices into points)
  //! Per triangle and edge k (corner k -> corner k+1): the triangle across
  //! that edge, -1 on the proxy's boundary (see compute_face_neighbors). The
  //! cut walks the proxy with it; it computes it itself when this is empty.
  std::vector<std::array<int, 3>> face_neighbor;
};

//! Edge adjacency of a consistently oriented triangle list: per triangle and
//! edge k (corner k -> k+1) the triangle holding the opposite half-edge, -1
//! where there is none (a boundary edge, or an edge of more than two faces).
std::vector<std::array<int, 3>> compute_face_neighbors(const std::vector<Tri>& triangles);

//! A region mapped to scale space (4): x = (v - p).o_x, y = (v - p).o_y.
struct FlatRegion {
  int region_id = -1;
  Vec3d origin{0, 0, 0};                   //!< the site p
  Frame frame;
  std::vector<int> global_ids;             //!< local vertex -> refined-surface vertex id
  std::vector<Vec3d> positions;            //!< local vertex -> 3D position on the surface
  std::vector<Vec2d> uv;                   //!< local vertex -> scale-space coordinates
  std::vector<Tri> triangles;              //!< local ids, CCW in uv
  std::vector<int> boundary;               //!< local ids; the region's boundary loop, CCW in uv,
                                           //!< same order as Region::boundary
  bool used_fallback = false;              //!< the projection folded: a local parameterization was used
};

//! The similarity from scale space into proxy coordinates found by the fit
//! (4.1): q = scale * uv + translation (no rotation: o_y is the proxy's y).
struct Similarity2 {
  double scale = 1;
  Vec2d translation{0, 0};
  Vec2d apply(const Vec2d& uv) const { return uv * scale + translation; }
  Vec2d invert(const Vec2d& q) const { return (q - translation) / scale; }
};

//! A mesh in proxy coordinates whose outer boundary is given explicitly.
//! Used for the cut proxy (4.1, Fig. 9 bottom left) and the stitched scale
//! (Fig. 9 bottom right).
struct ScaleMesh {
  std::vector<Vec3d> points;               //!< proxy coordinates
  std::vector<Tri> triangles;              //!< CCW seen from +z
  std::vector<int> source_face;            //!< per triangle: proxy face it came from, -1 for ring faces
  //! Per point: the proxy's point_over (0 for points the cut or stitch made);
  //! empty when the proxy has no overhang
  std::vector<char> point_over;
  std::vector<std::array<Vec2d, 3>> face_uv;  //!< per triangle corner; empty when the proxy has none
  std::vector<int> boundary;               //!< the outer boundary loop, CCW seen from +z
  //! Per entry of `boundary`: index into FlatRegion::boundary of the region
  //! boundary vertex it is, or -1 for a vertex that is not one (an edge split).
  std::vector<int> boundary_region_index;
  //! After stitch only: the second ring (the shrunk cut boundary), vertex ids.
  std::vector<int> ring2;
};

//! Where a placed scale's proxy sits as a rigid, uncut instance: what a
//! renderer's instancer needs (the instancing point set, --instances). The
//! proxy point (x, y, z) goes to position + pscale (x frame.ox + y frame.oy +
//! z frame.oz): the similarity of the fit, in the tangent plane at the site.
struct ScaleInstance {
  Vec3d position{0, 0, 0};   //!< the proxy's origin, model space
  Frame frame;               //!< the proxy's +x, +y, +z axes, model space
  double pscale = 1;         //!< model units per proxy unit
};

//! How much of a scale a certificate proved free of self-intersections
//! (see scale_embedding): nothing, the whole scale, or each of its sheets
//! on its own (then only pairs of faces of different sheets are tested).
enum class Embedding : std::int8_t { unknown = -1, none = 0, whole = 1, sheets = 2 };

//! The synthesized scale of one region, on the surface: what the assembler welds.
struct ScalePatch {
  int region_id = -1;
  std::uint8_t proxy_id = 0;
  int genus = 0;                           //!< genus of the kept part of the proxy
  std::vector<Vec3d> points;
  //! Per point: the refined-surface vertex id for the region's boundary
  //! vertices (welded by id), -1 for vertices new to this scale.
  std::vector<int> global_id;
  std::vector<Tri> triangles;              //!< oriented like the surface
  std::vector<CornerUvs> face_uv;          //!< per triangle corner; empty when the proxy has none
  //! Per point: its height above the skin, normalised to [0, 1] over the
  //! scale (the stitched scale's proxy z over its highest); 0 on the weld.
  std::vector<float> height;
  ScaleInstance instance;                  //!< the uncut proxy's placement
  //! The seeded variation's height factor of this scale (proxies.variation.height;
  //! 1 without it). Not the intersection resolution's lowering, which multiplies it.
  double height_factor = 1;
  //! The seeded variation's lean towards the frame's o_x, in radians
  //! (proxies.variation.tilt_deg; 0 without it): x += z tan(tilt_rad) in proxy coordinates.
  double tilt_rad = 0;
  //! What scale_embedding (stages/region/intersections.h) certified, as the
  //! region chain found it right after the deform; unknown: the detection
  //! then decides. Stale once the points change.
  Embedding certified_embedded = Embedding::unknown;
};

//! Why a region could not be synthesised; the engine then keeps its surface patch.
struct RegionFailure {
  int region_id = -1;
  std::string stage;    //!< flatten, fit, cut, stitch or deform
  std::string reason;
};

//! The vertex identity the assembler welds by: a refined-surface vertex
//! (global id g >= 0) is g, vertex i new to the scale of region r is negative
//! and unique to (r, i). Faces that share an identity share that vertex.
inline std::int64_t weld_key(int region, int local, int global_id) {
  return global_id >= 0 ? static_cast<std::int64_t>(global_id)
                        : -1 - ((static_cast<std::int64_t>(region) << 32) | static_cast<std::uint32_t>(local));
}

}  // namespace scales
