#include "engine/mesh/subdivision.h"
#include "engine/system/interrupt.h"

#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>

#include <algorithm>

namespace scales {
namespace {

//! LoopT keeps each face as the middle child and appends its three corner
//! children in face order: child i >= n_old belongs to parent (i - n_old) / 3.
template <typename T>
void follow_children(std::vector<T>& values, std::size_t n_old, std::size_t n_new) {
  if (values.empty()) return;
  values.resize(n_new);
  for (std::size_t i = n_old; i < n_new; ++i) values[i] = values[(i - n_old) / 3];
}

}  // namespace

void loop_subdivide(TriMesh& mesh, FaceAttributes& attributes, int levels) {
  for (int level = 0; level < levels; ++level) {
    throw_if_interrupted("subdivision");
    std::size_t max_valence = 0;
    for (auto v : mesh.vertices()) max_valence = std::max<std::size_t>(max_valence, mesh.valence(v));
    OpenMesh::Subdivider::Uniform::LoopT<TriMesh, double> loop;
    loop.init_weights(std::max<std::size_t>(50, max_valence + 1));
    const std::size_t n_old = mesh.n_faces();
    const int n_old_vertices = static_cast<int>(mesh.n_vertices());
    // For the UVs: each old face's corners, and each old edge's end vertices
    // (LoopT appends one vertex per edge, in edge order).
    std::vector<std::array<int, 3>> parent_corners;
    std::vector<std::array<int, 2>> edge_ends;
    if (!attributes.has_uv.empty()) {
      for (auto f : mesh.faces()) {
        std::array<int, 3> c;
        int i = 0;
        for (auto v : mesh.fv_range(f)) c[i++] = v.idx();
        parent_corners.push_back(c);
      }
    }
    if (!attributes.has_uv.empty() || !attributes.vertex_height.empty()) {
      for (auto e : mesh.edges())
        edge_ends.push_back({mesh.from_vertex_handle(mesh.halfedge_handle(e, 0)).idx(),
                             mesh.to_vertex_handle(mesh.halfedge_handle(e, 0)).idx()});
    }
    loop.attach(mesh);
    loop(1);
    loop.detach();
    follow_children(attributes.scale_id, n_old, mesh.n_faces());
    follow_children(attributes.proxy_id, n_old, mesh.n_faces());
    follow_children(attributes.scale_rand, n_old, mesh.n_faces());
    // Heights, like UVs, are linear along the parent edges: LoopT keeps the
    // old vertices' ids and appends one per edge. (Loop moves the points;
    // the attribute stays the parametric value, 0 on the weld.)
    if (!attributes.vertex_height.empty()) {
      attributes.vertex_height.resize(mesh.n_vertices());
      for (std::size_t e = 0; e < edge_ends.size(); ++e)
        attributes.vertex_height[n_old_vertices + e] =
            0.5f * (attributes.vertex_height[edge_ends[e][0]] + attributes.vertex_height[edge_ends[e][1]]);
    }
    if (!attributes.has_uv.empty()) {
      std::vector<CornerUvs> parent_uv = attributes.face_uv;
      follow_children(attributes.has_uv, n_old, mesh.n_faces());
      attributes.face_uv.resize(mesh.n_faces());
      for (auto f : mesh.faces()) {
        const std::size_t parent = f.idx() < static_cast<int>(n_old) ? f.idx() : (f.idx() - n_old) / 3;
        if (!attributes.has_uv[f.idx()]) continue;
        const std::array<int, 3>& pc = parent_corners[parent];
        auto corner_uv = [&](int vertex) {
          for (int k = 0; k < 3; ++k)
            if (pc[k] == vertex) return parent_uv[parent][k];
          return Vec2f(0, 0);
        };
        int i = 0;
        for (auto v : mesh.fv_range(f)) {
          const int id = v.idx();
          attributes.face_uv[f.idx()][i++] =
              id < n_old_vertices ? corner_uv(id)
                                  : (corner_uv(edge_ends[id - n_old_vertices][0]) +
                                     corner_uv(edge_ends[id - n_old_vertices][1])) * 0.5f;
        }
      }
    }
  }
}

}  // namespace scales
