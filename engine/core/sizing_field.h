#pragma once
//! The sizing field of paper section 6 as the stages hand it on: a factor
//! f > 0 per surface vertex, the local scale spacing being gamma * f
//! (stages/barrier/sizing evaluates it).

#include "engine/core/mesh.h"
#include "engine/mesh/surface_query.h"

#include <vector>

namespace scales {

//! The factor per surface vertex and its range over the growth region.
struct SizingField {
  std::vector<double> factor;   //!< per vertex; empty: kind none (f = 1 everywhere)
  double min_factor = 1;        //!< over the vertices of growth faces
  double max_factor = 1;
  bool active() const { return !factor.empty(); }
  //! f at a surface point (barycentric in the face's circulation order); 1 when inactive.
  double at(const TriMesh& surface, const SurfacePoint& p) const {
    if (factor.empty()) return 1.0;
    double f = 0;
    int k = 0;
    for (auto v : surface.fv_range(p.face)) f += p.barycentric[k++] * factor[v.idx()];
    return f;
  }
};

}  // namespace scales
