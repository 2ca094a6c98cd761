#include "engine/subdivision.h"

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
    std::size_t max_valence = 0;
    for (auto v : mesh.vertices()) max_valence = std::max<std::size_t>(max_valence, mesh.valence(v));
    OpenMesh::Subdivider::Uniform::LoopT<TriMesh, double> loop;
    loop.init_weights(std::max<std::size_t>(50, max_valence + 1));
    const std::size_t n_old = mesh.n_faces();
    loop.attach(mesh);
    loop(1);
    loop.detach();
    follow_children(attributes.scale_id, n_old, mesh.n_faces());
    follow_children(attributes.proxy_id, n_old, mesh.n_faces());
  }
}

}  // namespace scales
