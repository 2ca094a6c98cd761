#include "graph/assembler.h"

#include "engine/core/errors.h"
#include "engine/core/scale_random.h"
#include "engine/mesh/mesh_builder.h"
#include "engine/system/memory.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <string>

namespace scales {

MeshAssembler::MeshAssembler(const Regions& regions, std::uint64_t seed)
    : regions_(regions), seed_(seed), patches_(regions.size()), failures_(regions.size()) {}

void MeshAssembler::add(ScalePatch patch) {
  const int id = patch.region_id;
  if (id < 0 || id >= static_cast<int>(patches_.size()))
    throw InternalError("assembler: scale for unknown region " + std::to_string(id));
  patches_[id] = std::move(patch);
  finished_.fetch_add(1, std::memory_order_relaxed);
}

void MeshAssembler::add_failure(RegionFailure failure) {
  const int id = failure.region_id;
  if (id < 0 || id >= static_cast<int>(failures_.size()))
    throw InternalError("assembler: failure for unknown region " + std::to_string(id));
  failures_[id] = std::move(failure);
  finished_.fetch_add(1, std::memory_order_relaxed);
}

std::vector<RegionFailure> MeshAssembler::failures() const {
  std::vector<RegionFailure> out;
  for (const auto& f : failures_)
    if (f) out.push_back(*f);
  return out;
}

const ScalePatch* MeshAssembler::patch(int region) const {
  if (region < 0 || region >= static_cast<int>(patches_.size()))
    throw InternalError("assembler: no region " + std::to_string(region));
  return patches_[region] ? &*patches_[region] : nullptr;
}

void MeshAssembler::replace(ScalePatch patch) {
  const int id = patch.region_id;
  if (id < 0 || id >= static_cast<int>(patches_.size()) || !patches_[id])
    throw InternalError("assembler: no scale to replace in region " + std::to_string(id));
  // The weld reads only the boundary's ids: they must be the same, in order.
  const std::vector<int>& before = patches_[id]->global_id;
  auto next_welded = [](const std::vector<int>& ids, std::size_t& i) {
    while (i < ids.size() && ids[i] < 0) ++i;
    return i < ids.size() ? ids[i++] : -1;
  };
  std::size_t i = 0, j = 0;
  for (;;) {
    const int a = next_welded(before, i), b = next_welded(patch.global_id, j);
    if (a != b)
      throw InternalError("assembler: the replacement scale of region " + std::to_string(id) +
                          " has another boundary");
    if (a < 0) break;
  }
  patches_[id] = std::move(patch);
}

void MeshAssembler::fall_back(RegionFailure failure) {
  const int id = failure.region_id;
  if (id < 0 || id >= static_cast<int>(patches_.size()) || !patches_[id])
    throw InternalError("assembler: no scale to take back in region " + std::to_string(id));
  patches_[id].reset();
  failures_[id] = std::move(failure);
}

std::vector<int> MeshAssembler::number_shared_vertices(int& count) const {
  const TriMesh& surface = regions_.surface;
  // The surface faces that stay: outside the growth region, or of a failed region.
  auto keeps_surface_face = [&](int f) {
    const int r = regions_.face_region[f];
    return r < 0 || !patches_[r];
  };
  std::vector<int> surface_to_out(surface.n_vertices(), -1);
  for (auto f : surface.faces())
    if (keeps_surface_face(f.idx()))
      for (auto v : surface.fv_range(f)) surface_to_out[v.idx()] = 0;
  for (const auto& patch : patches_)
    if (patch)
      for (int g : patch->global_id)
        if (g >= 0) surface_to_out[g] = 0;
  count = 0;
  for (int& id : surface_to_out)
    if (id == 0) id = count++;
  return surface_to_out;
}

WeldedMesh MeshAssembler::weld() const {
  const TriMesh& surface = regions_.surface;
  const int n_regions = static_cast<int>(regions_.size());
  const int n_surface_vertices = static_cast<int>(surface.n_vertices());
  for (int r = 0; r < n_regions; ++r)
    if (!patches_[r] && !failures_[r])
      throw InternalError("assembler: region " + std::to_string(r) + " never finished");

  // 1-2. The surface vertices the output uses, numbered first.
  int n_out_vertices = 0;
  const std::vector<int> surface_to_out = number_shared_vertices(n_out_vertices);
  const int n_shared = n_out_vertices;

  // 3. Where each region's own vertices and faces go: prefix sums in region
  //    order, after the shared vertices and after the surface kept outside the
  //    growth region. Every region then writes its own ranges, in parallel.
  std::vector<int> outside_faces;
  for (auto f : surface.faces())
    if (regions_.face_region[f.idx()] < 0) outside_faces.push_back(f.idx());
  std::vector<int> vertex_offset(n_regions + 1, n_shared);
  std::vector<int> face_offset(n_regions + 1, static_cast<int>(outside_faces.size()));
  WeldedMesh out;
  for (int r = 0; r < n_regions; ++r) {
    int own = 0, faces = 0;
    if (patches_[r]) {
      for (int g : patches_[r]->global_id) own += g < 0;
      faces = static_cast<int>(patches_[r]->triangles.size());
      ++out.scales_placed;
      out.genus_added += patches_[r]->genus;
    } else {
      faces = static_cast<int>(regions_[r].faces.size());  // fallback: its surface patch
      ++out.scales_failed;
    }
    vertex_offset[r + 1] = vertex_offset[r] + own;
    face_offset[r + 1] = face_offset[r] + faces;
  }
  n_out_vertices = vertex_offset[n_regions];
  const int n_out_faces = face_offset[n_regions];

  // UVs are written only when some scale or the kept surface carries them.
  bool any_uv = !regions_.surface_has_uv.empty();
  for (const auto& patch : patches_) any_uv = any_uv || (patch && !patch->face_uv.empty());
  FaceAttributes& attributes = out.attributes;
  assign_huge(attributes.scale_id, n_out_faces, -1);
  assign_huge<std::uint8_t>(attributes.proxy_id, n_out_faces, kSurfaceProxyId);
  assign_huge<float>(attributes.scale_rand, n_out_faces, 0.0f);
  assign_huge<float>(attributes.vertex_height, n_out_vertices, 0.0f);
  if (any_uv) {
    assign_huge(attributes.face_uv, n_out_faces, CornerUvs{});
    assign_huge<char>(attributes.has_uv, n_out_faces, 0);
  }

  std::vector<std::array<int, 3>>& triangles = out.mesh.triangles;
  assign_huge<std::array<int, 3>>(triangles, n_out_faces);
  auto surface_triangle = [&](int f) {
    std::array<int, 3> t;
    int i = 0;
    for (auto fv : surface.fv_range(FaceHandle(f))) t[i++] = surface_to_out[fv.idx()];
    return t;
  };
  // A kept surface face: its corners in the surface's order, its input UVs.
  const bool surface_uvs = !regions_.surface_has_uv.empty();
  auto keep_surface_face = [&](int f, int face) {
    triangles[face] = surface_triangle(f);
    if (surface_uvs && regions_.surface_has_uv[f]) {
      attributes.face_uv[face] = regions_.surface_uv[f];
      attributes.has_uv[face] = 1;
    }
  };
  // Output vertex of a scale's point i: its welded surface vertex, or the
  // next of the region's own vertices (in point order, from vertex_offset).
  auto number_scale_points = [&](int r, std::vector<int>& local) {
    const ScalePatch& patch = *patches_[r];
    local.resize(patch.points.size());
    int next = vertex_offset[r];
    for (size_t i = 0; i < patch.points.size(); ++i)
      local[i] = patch.global_id[i] >= 0 ? surface_to_out[patch.global_id[i]] : next++;
  };
  // 4. Faces: kept surface first (surface order), then region by region.
  for (size_t i = 0; i < outside_faces.size(); ++i) keep_surface_face(outside_faces[i], static_cast<int>(i));
  tbb::parallel_for(tbb::blocked_range<int>(0, n_regions, 16), [&](const tbb::blocked_range<int>& range) {
    std::vector<int> local;
    for (int r = range.begin(); r != range.end(); ++r) {
      int face = face_offset[r];
      if (!patches_[r]) {
        for (int f : regions_[r].faces) keep_surface_face(f, face++);
        continue;
      }
      const ScalePatch& patch = *patches_[r];
      number_scale_points(r, local);
      const bool has_uv = patch.face_uv.size() == patch.triangles.size();
      const float scale_rand = static_cast<float>(scale_uniform(seed_, r, ScaleDraw::shading));
      for (size_t i = 0; i < patch.height.size(); ++i)
        if (patch.global_id[i] < 0) attributes.vertex_height[local[i]] = patch.height[i];
      for (size_t t = 0; t < patch.triangles.size(); ++t, ++face) {
        const Tri& tri = patch.triangles[t];
        triangles[face] = {local[tri[0]], local[tri[1]], local[tri[2]]};
        attributes.scale_id[face] = r;
        attributes.proxy_id[face] = patch.proxy_id;
        attributes.scale_rand[face] = scale_rand;
        if (any_uv && has_uv) {
          attributes.face_uv[face] = patch.face_uv[t];  // the face circulates its corners in this order
          attributes.has_uv[face] = 1;
        }
      }
    }
  });

  // 5. Points: the shared surface vertices, then every region's own, each
  //    region in parallel.
  std::vector<Vec3d>& points = out.mesh.points;
  assign_huge(points, n_out_vertices);
  for (int v = 0; v < n_surface_vertices; ++v)
    if (surface_to_out[v] >= 0) points[surface_to_out[v]] = surface.point(VertexHandle(v));
  tbb::parallel_for(tbb::blocked_range<int>(0, n_regions, 16), [&](const tbb::blocked_range<int>& range) {
    for (int r = range.begin(); r != range.end(); ++r) {
      if (!patches_[r]) continue;
      const ScalePatch& patch = *patches_[r];
      int next = vertex_offset[r];
      for (size_t i = 0; i < patch.points.size(); ++i)
        if (patch.global_id[i] < 0) points[next++] = patch.points[i];
    }
  });
  return out;
}

AssembledMesh MeshAssembler::assemble() const {
  WeldedMesh welded = weld();
  AssembledMesh out;
  static_cast<AssemblyFigures&>(out) = welded;
  // The direct builder declines what is not an oriented 2-manifold; add_face
  // then either finds the first face it cannot add, or builds what it can
  // represent (a pinched vertex), which validation reports.
  if (const int f = fill_trimesh(welded.mesh, out.mesh); f >= 0) {
    const int scale = welded.attributes.scale_id[f];
    throw InternalError("assembler: the welded mesh is not manifold at a face of " +
                        (scale >= 0 ? "the scale of region " + std::to_string(scale) : std::string("the kept surface")));
  }
  out.attributes = std::move(welded.attributes);
  return out;
}

void MeshAssembler::release_scales() {
  for (auto& patch : patches_) patch.reset();
}

}  // namespace scales
