#include "graph/assembler.h"

#include "engine/errors.h"


#include <string>

namespace scales {

MeshAssembler::MeshAssembler(const Regions& regions)
    : regions_(regions), patches_(regions.regions.size()), failures_(regions.regions.size()) {}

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

AssembledMesh MeshAssembler::assemble() const {
  const TriMesh& surface = regions_.surface;
  const int n_regions = static_cast<int>(regions_.regions.size());
  const int n_surface_vertices = static_cast<int>(surface.n_vertices());
  for (int r = 0; r < n_regions; ++r)
    if (!patches_[r] && !failures_[r])
      throw InternalError("assembler: region " + std::to_string(r) + " never finished");

  // 1. The surface faces that stay: outside the growth region, or of a failed region.
  auto keeps_surface_face = [&](int f) {
    const int r = regions_.face_region[f];
    return r < 0 || !patches_[r];
  };

  // 2. Which surface vertices the output uses: those of kept faces and every
  //    scale's boundary (welded by id). Numbered in surface id order.
  std::vector<int> surface_to_out(n_surface_vertices, -1);
  for (auto f : surface.faces())
    if (keeps_surface_face(f.idx()))
      for (auto v : surface.fv_range(f)) surface_to_out[v.idx()] = 0;
  for (const auto& patch : patches_)
    if (patch)
      for (int g : patch->global_id)
        if (g >= 0) surface_to_out[g] = 0;
  int n_out_vertices = 0;
  for (int& id : surface_to_out)
    if (id == 0) id = n_out_vertices++;
  const int n_shared = n_out_vertices;

  // 3. Offsets of each scale's own vertices, by a prefix sum in region order.
  std::vector<int> vertex_offset(n_regions + 1, 0);
  for (int r = 0; r < n_regions; ++r) {
    int own = 0;
    if (patches_[r])
      for (int g : patches_[r]->global_id) own += g < 0;
    vertex_offset[r + 1] = vertex_offset[r] + own;
  }
  n_out_vertices += vertex_offset[n_regions];

  AssembledMesh out;
  TriMesh& mesh = out.mesh;
  mesh.reserve(n_out_vertices, 3 * n_out_vertices, 2 * n_out_vertices);
  std::vector<VertexHandle> handles(n_out_vertices);
  for (int v = 0; v < n_surface_vertices; ++v)
    if (surface_to_out[v] >= 0) handles[surface_to_out[v]] = mesh.add_vertex(surface.point(VertexHandle(v)));
  for (int r = 0; r < n_regions; ++r) {
    if (!patches_[r]) continue;
    const ScalePatch& patch = *patches_[r];
    int next = n_shared + vertex_offset[r];
    for (size_t i = 0; i < patch.points.size(); ++i)
      if (patch.global_id[i] < 0) handles[next++] = mesh.add_vertex(patch.points[i]);
  }

  // UVs are written only when some scale carries them.
  bool any_uv = false;
  for (const auto& patch : patches_) any_uv = any_uv || (patch && !patch->face_uv.empty());
  const std::array<Vec2d, 3> no_uv{};
  auto add_face = [&](VertexHandle a, VertexHandle b, VertexHandle c, int scale_id, std::uint8_t proxy,
                      const std::array<Vec2d, 3>* uv) {
    const FaceHandle f = mesh.add_face(a, b, c);
    if (!f.is_valid())
      throw InternalError("assembler: the welded mesh is not manifold at a face of region " +
                          std::to_string(scale_id));
    out.attributes.scale_id.push_back(scale_id);
    out.attributes.proxy_id.push_back(proxy);
    if (!any_uv) return;
    // Store the corners in the order the writers walk the face's vertices.
    std::array<Vec2d, 3> corners = no_uv;
    if (uv) {
      const VertexHandle start = *mesh.fv_range(f).begin();
      const int shift = start == a ? 0 : start == b ? 1 : 2;
      for (int k = 0; k < 3; ++k) corners[k] = (*uv)[(k + shift) % 3];
    }
    out.attributes.face_uv.push_back(corners);
    out.attributes.has_uv.push_back(uv != nullptr);
  };

  // 4. Faces: kept surface first (surface order), then region by region.
  for (auto f : surface.faces()) {
    if (regions_.face_region[f.idx()] >= 0) continue;
    std::array<VertexHandle, 3> v;
    int i = 0;
    for (auto fv : surface.fv_range(f)) v[i++] = handles[surface_to_out[fv.idx()]];
    add_face(v[0], v[1], v[2], -1, 0, nullptr);
  }
  for (int r = 0; r < n_regions; ++r) {
    if (patches_[r]) {
      const ScalePatch& patch = *patches_[r];
      std::vector<VertexHandle> local(patch.points.size());
      int next = n_shared + vertex_offset[r];
      for (size_t i = 0; i < patch.points.size(); ++i)
        local[i] = patch.global_id[i] >= 0 ? handles[surface_to_out[patch.global_id[i]]] : handles[next++];
      const bool has_uv = patch.face_uv.size() == patch.triangles.size();
      for (size_t t = 0; t < patch.triangles.size(); ++t) {
        const Tri& tri = patch.triangles[t];
        add_face(local[tri[0]], local[tri[1]], local[tri[2]], r, patch.proxy_id,
                 has_uv ? &patch.face_uv[t] : nullptr);
      }
      ++out.scales_placed;
      out.genus_added += patch.genus;
    } else {
      // Fallback: the region keeps its surface patch, so the output stays watertight.
      for (int f : regions_.regions[r].faces) {
        std::array<VertexHandle, 3> v;
        int i = 0;
        for (auto fv : surface.fv_range(FaceHandle(f))) v[i++] = handles[surface_to_out[fv.idx()]];
        add_face(v[0], v[1], v[2], -1, 0, nullptr);
      }
      ++out.scales_failed;
    }
  }
  return out;
}

}  // namespace scales
