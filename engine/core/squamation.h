#pragma once
//! The plain types the global stages of section 3 hand on: scale-sites with
//! their frames, and the regions that section 4 fills with scales.

#include "engine/core/mesh.h"

#include <array>
#include <cstdint>
#include <vector>

namespace scales {

//! An orthonormal frame on the surface: o_x in the tangent plane (the scale's
//! orientation), o_z the surface normal, o_y = o_z x o_x (paper section 3).
struct Frame {
  Vec3d ox{1, 0, 0};
  Vec3d oy{0, 1, 0};
  Vec3d oz{0, 0, 1};
};

//! A scale-site: a point on the surface with its frame.
struct Site {
  Vec3d position{0, 0, 0};
  Frame frame;
  bool lateral = false;   //!< on a lateral line: never moves, direction held fixed
  int line = -1;          //!< index of the lateral line that seeded it (-1: other seed)
  //! The sizing factor f at the site (paper section 6; 1 without a sizing
  //! field): its anisotropic segment is p -/+ alpha * size * o_y, so that a
  //! small scale keeps the aspect ratio of a large one.
  double size = 1;
};

//! A lateral line resolved onto the surface (paper 3.1): a dense polyline of
//! surface points in drawing order, with its cumulative arc length and the
//! unit curve derivative at each point (not yet projected to the tangent plane).
struct LateralLine {
  std::vector<Vec3d> points;
  std::vector<double> arc_length;   //!< arc_length[0] = 0, non-decreasing
  std::vector<Vec3d> tangents;
  double length() const { return arc_length.empty() ? 0.0 : arc_length.back(); }
};

//! The Delaunay graph of the sites, dual of the restricted Voronoi diagram
//! (paper 3.2): triangles are triples of sites whose regions meet at a
//! Voronoi vertex; edges are pairs of adjacent sites, each once, smaller id first.
struct SiteGraph {
  std::vector<std::array<int, 3>> triangles;
  std::vector<std::array<int, 2>> edges;
};

//! One scale region: a topological disk of the refined surface.
struct Region {
  int id = -1;
  Site site;
  //! The region's proxy: an index into the run's proxies (the lateral mix's,
  //! then the other mix's; stages/barrier/proxy_choice.h), its proxy_id.
  std::uint8_t proxy = 0;
  std::vector<int> faces;      //!< face ids of the refined surface
  std::vector<int> boundary;   //!< closed loop of global vertex ids, CCW seen from outside
};

//! The result of the squamation: what section 4 receives.
//! Reads as the list of its regions: regions[id], regions.size(), a range.
struct Regions {
  TriMesh surface;                  //!< the refined surface (region boundaries along its edges)
  std::vector<int> face_region;     //!< per face of `surface`: region id, -1 outside the growth region
  std::vector<Region> list;         //!< indexed by region id
  //! Per face of `surface`, the input mesh's texture coordinates at its
  //! corners (in the face's vertex order) and whether it has them: what the
  //! surface the output keeps carries. Empty when the input has no UVs.
  std::vector<CornerUvs> surface_uv;
  std::vector<char> surface_has_uv;

  std::size_t size() const { return list.size(); }
  const Region& operator[](std::size_t id) const { return list[id]; }
  Region& operator[](std::size_t id) { return list[id]; }
  std::vector<Region>::const_iterator begin() const { return list.begin(); }
  std::vector<Region>::const_iterator end() const { return list.end(); }
};

//! The discrete restricted Voronoi diagram of the sites (paper 3, after
//! [TT97]). First the colouring (engine/mesh/site_coloring): per vertex, the
//! nearest site and its distance.
struct VoronoiColoring {
  std::vector<int> site;          //!< per vertex: site id, -1 for vertices touching no growth face
  std::vector<double> distance;   //!< per vertex: anisotropic distance to that site (0 where -1)
  int fallback_vertices = 0;      //!< vertices where every site opposed the normal (nearest taken)
};

//! Then the subdivision of the surface in which every face belongs to one
//! site (stages/barrier/voronoi).
struct RestrictedVoronoi {
  TriMesh mesh;                   //!< the input's vertices first (same ids), split vertices appended
  std::vector<int> face_region;   //!< per face of `mesh`: site id, -1 outside the growth region
  std::vector<int> vertex_site;   //!< per vertex of `mesh`: site id (split vertices: the lower of
                                  //!< the sites they separate), -1 outside the growth region
  int split_edges = 0;            //!< bicoloured edges split
  int centre_vertices = 0;        //!< tricoloured faces given a centre vertex
};

}  // namespace scales
