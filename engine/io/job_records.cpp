// The engine's types as binary records, field by field (never a struct's
// bytes, whose padding is undefined), so that the same state gives the same
// bytes; every reader checks what it reads against the record.

#include "engine/io/job_records.h"

#include "engine/mesh/mesh_arrays.h"
#include "engine/mesh/mesh_builder.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace scales {
namespace {

//! Every id in `ids` in [lo, hi).
template <typename Ids>
bool ids_within(const Ids& ids, int lo, std::size_t hi) {
  return std::all_of(ids.begin(), ids.end(), [&](int id) { return id >= lo && (id < 0 || static_cast<std::size_t>(id) < hi); });
}

//! Every corner of every triangle in [0, n).
bool triangles_within(const std::vector<Tri>& triangles, std::size_t n) {
  return std::all_of(triangles.begin(), triangles.end(), [&](const Tri& t) { return ids_within(t, 0, n); });
}

//! Every coordinate finite: what the geometry reads (a NaN would pass every
//! comparison, and its cast to an integer is undefined).
bool finite(const std::vector<Vec3d>& points) {
  return std::all_of(points.begin(), points.end(),
                     [](const Vec3d& p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); });
}

[[noreturn]] void damaged(const ByteReader& r, const std::string& what) {
  throw InvalidInput(r.name() + ": damaged (" + what + ")");
}

}  // namespace

void write(ByteWriter& w, const Frame& f) {
  w.pod(f.ox);
  w.pod(f.oy);
  w.pod(f.oz);
}
Frame read_frame(ByteReader& r) {
  Frame f;
  f.ox = r.pod<Vec3d>();
  f.oy = r.pod<Vec3d>();
  f.oz = r.pod<Vec3d>();
  return f;
}

void write(ByteWriter& w, const Site& s) {
  w.pod(s.position);
  write(w, s.frame);
  w.pod<std::uint8_t>(s.lateral);
  w.pod<std::int32_t>(s.line);
  w.pod(s.size);
}
Site read_site(ByteReader& r) {
  Site s;
  s.position = r.pod<Vec3d>();
  s.frame = read_frame(r);
  s.lateral = r.pod<std::uint8_t>() != 0;
  s.line = r.pod<std::int32_t>();
  s.size = r.pod<double>();
  if (!finite({s.position, s.frame.ox, s.frame.oy, s.frame.oz}) || !std::isfinite(s.size))
    damaged(r, "a site that is not finite");
  return s;
}

void write(ByteWriter& w, const Topology& t) {
  for (const int v : {t.vertices, t.edges, t.faces, t.boundary_edges, t.boundary_loops, t.components, t.euler, t.genus})
    w.pod<std::int32_t>(v);
  w.pod<std::uint8_t>(t.closed);
  w.pod<std::uint8_t>(t.manifold);
  w.pod(t.bbox_min);
  w.pod(t.bbox_max);
}
Topology read_topology(ByteReader& r) {
  Topology t;
  for (int* v : {&t.vertices, &t.edges, &t.faces, &t.boundary_edges, &t.boundary_loops, &t.components, &t.euler, &t.genus})
    *v = r.pod<std::int32_t>();
  t.closed = r.pod<std::uint8_t>() != 0;
  t.manifold = r.pod<std::uint8_t>() != 0;
  t.bbox_min = r.pod<std::array<double, 3>>();
  t.bbox_max = r.pod<std::array<double, 3>>();
  return t;
}

void write(ByteWriter& w, const PreparedProxy& p) {
  w.pod<std::int32_t>(p.id);
  w.text(p.name);
  w.pod<std::int32_t>(p.genus);
  w.pods(p.points);
  w.pods(p.triangles);
  w.pods(p.face_uv);
  w.pods(p.face_safe);
  w.pods(p.face_ground);
  w.pods(p.point_over);
  w.pod<std::uint8_t>(p.has_overhang);
  w.pod(p.reach_above);
  w.pods(p.safety_boundary);
  w.pod(p.safety_centroid);
  w.pod(p.bbox_min);
  w.pod(p.bbox_max);
  w.pods(p.safety_hull);
  w.pods(p.outline);
  w.pods(p.outline_vertices);
  w.pods(p.face_neighbor);
}
PreparedProxy read_proxy(ByteReader& r) {
  PreparedProxy p;
  p.id = r.pod<std::int32_t>();
  p.name = r.text();
  p.genus = r.pod<std::int32_t>();
  p.points = r.pods<Vec3d>();
  p.triangles = r.pods<Tri>();
  p.face_uv = r.pods<std::array<Vec2d, 3>>();
  p.face_safe = r.pods<char>();
  p.face_ground = r.pods<char>();
  p.point_over = r.pods<char>();
  p.has_overhang = r.pod<std::uint8_t>() != 0;
  p.reach_above = r.pod<double>();
  p.safety_boundary = r.pods<std::array<Vec2d, 2>>();
  p.safety_centroid = r.pod<Vec2d>();
  p.bbox_min = r.pod<Vec2d>();
  p.bbox_max = r.pod<Vec2d>();
  p.safety_hull = r.pods<Vec2d>();
  p.outline = r.pods<Vec2d>();
  p.outline_vertices = r.pods<int>();
  p.face_neighbor = r.pods<std::array<int, 3>>();
  const std::size_t nt = p.triangles.size(), np = p.points.size();
  const bool ok = finite(p.points) && triangles_within(p.triangles, np) && (p.face_uv.empty() || p.face_uv.size() == nt) &&
                  p.face_safe.size() == nt && p.face_ground.size() == nt && p.point_over.size() == np &&
                  ids_within(p.outline_vertices, 0, np) && (p.face_neighbor.empty() || p.face_neighbor.size() == nt) &&
                  std::all_of(p.face_neighbor.begin(), p.face_neighbor.end(), [&](const auto& n) { return ids_within(n, -1, nt); });
  if (!ok) damaged(r, "proxy '" + p.name + "'");
  return p;
}

void write(ByteWriter& w, const Regions& regions) {
  const TriMesh& surface = regions.surface;
  std::vector<Vec3d> points(surface.n_vertices());
  for (const auto v : surface.vertices()) points[v.idx()] = surface.point(v);
  std::vector<std::array<int, 3>> faces(surface.n_faces());
  for (const auto f : surface.faces()) {
    int k = 0;
    for (const auto v : surface.fv_range(f)) faces[f.idx()][k++] = v.idx();
  }
  w.pods(points);
  w.pods(faces);
  w.pods(regions.face_region);
  w.pods(regions.surface_uv);
  w.pods(regions.surface_has_uv);
  w.pod<std::uint64_t>(regions.list.size());
  for (const Region& region : regions.list) {
    w.pod<std::int32_t>(region.id);
    write(w, region.site);
    w.pod(region.proxy);
    w.pods(region.faces);
    w.pods(region.boundary);
  }
}
Regions read_regions(ByteReader& r) {
  Regions regions;
  MeshArrays arrays;
  arrays.points = r.pods<Vec3d>();
  arrays.triangles = r.pods<std::array<int, 3>>();
  if (!finite(arrays.points)) damaged(r, "a surface point that is not finite");
  if (!triangles_within(arrays.triangles, arrays.points.size())) damaged(r, "a face of the surface names no vertex");
  if (const int f = fill_trimesh(arrays, regions.surface); f >= 0)
    damaged(r, "face " + std::to_string(f) + " of the surface is not manifold");
  regions.face_region = r.pods<int>();
  regions.surface_uv = r.pods<CornerUvs>();
  regions.surface_has_uv = r.pods<char>();
  // A region's record is at least 130 bytes: id, site, proxy, two lengths.
  const std::uint64_t n = r.length(130, "the region list");
  regions.list.resize(n);
  const std::size_t n_vertices = arrays.points.size(), n_faces = arrays.triangles.size();
  for (std::uint64_t i = 0; i < n; ++i) {
    Region& region = regions.list[i];
    region.id = r.pod<std::int32_t>();
    region.site = read_site(r);
    region.proxy = r.pod<std::uint8_t>();
    region.faces = r.pods<int>();
    region.boundary = r.pods<int>();
    if (region.id != static_cast<int>(i) || !ids_within(region.faces, 0, n_faces) ||
        !ids_within(region.boundary, 0, n_vertices))
      damaged(r, "region " + std::to_string(i) + " names a face or vertex not on the surface");
  }
  const bool per_face = regions.face_region.size() == n_faces && ids_within(regions.face_region, -1, n) &&
                        (regions.surface_uv.empty() || regions.surface_uv.size() == n_faces) &&
                        regions.surface_has_uv.size() == regions.surface_uv.size();
  if (!per_face) damaged(r, "the surface's face regions or UVs");
  // Each region's faces are those that face_region gives it, each once: the
  // assembler numbers a failed region's patch by them.
  std::vector<std::size_t> owned(n, 0);
  for (const int region : regions.face_region)
    if (region >= 0) ++owned[region];
  for (const Region& region : regions.list) {
    const bool own = region.faces.size() == owned[region.id] &&
                     std::all_of(region.faces.begin(), region.faces.end(),
                                 [&](int f) { return regions.face_region[f] == region.id; });
    if (!own) damaged(r, "region " + std::to_string(region.id) + "'s faces are not those the surface gives it");
  }
  return regions;
}

void write(ByteWriter& w, const ScalePatch& p) {
  w.pod<std::int32_t>(p.region_id);
  w.pod(p.proxy_id);
  w.pod<std::int32_t>(p.genus);
  w.pods(p.points);
  w.pods(p.global_id);
  w.pods(p.triangles);
  w.pods(p.face_uv);
  w.pods(p.height);
  w.pod(p.instance.position);
  write(w, p.instance.frame);
  w.pod(p.instance.pscale);
  w.pod(p.height_factor);
  w.pod(p.tilt_rad);
  w.pod(static_cast<std::int8_t>(p.certified_embedded));
}
ScalePatch read_patch(ByteReader& r) {
  ScalePatch p;
  p.region_id = r.pod<std::int32_t>();
  p.proxy_id = r.pod<std::uint8_t>();
  p.genus = r.pod<std::int32_t>();
  p.points = r.pods<Vec3d>();
  p.global_id = r.pods<int>();
  p.triangles = r.pods<Tri>();
  p.face_uv = r.pods<CornerUvs>();
  p.height = r.pods<float>();
  p.instance.position = r.pod<Vec3d>();
  p.instance.frame = read_frame(r);
  p.instance.pscale = r.pod<double>();
  p.height_factor = r.pod<double>();
  p.tilt_rad = r.pod<double>();
  const auto embedded = r.pod<std::int8_t>();
  if (embedded < -1 || embedded > 2) damaged(r, "the scale of region " + std::to_string(p.region_id));
  p.certified_embedded = static_cast<Embedding>(embedded);
  const bool ok = finite(p.points) && p.global_id.size() == p.points.size() && p.height.size() == p.points.size() &&
                  (p.face_uv.empty() || p.face_uv.size() == p.triangles.size()) &&
                  triangles_within(p.triangles, p.points.size());
  if (!ok) damaged(r, "the scale of region " + std::to_string(p.region_id));
  return p;
}

void write(ByteWriter& w, const RegionFailure& f) {
  w.pod<std::int32_t>(f.region_id);
  w.text(f.stage);
  w.text(f.reason);
}
RegionFailure read_failure(ByteReader& r) {
  RegionFailure f;
  f.region_id = r.pod<std::int32_t>();
  f.stage = r.text();
  f.reason = r.text();
  return f;
}

}  // namespace scales
