#include "engine/core/sizing_field.h"

namespace scales {

double SizingField::at(const TriMesh& surface, const SurfacePoint& p) const {
  if (factor.empty()) return 1.0;
  double f = 0;
  int k = 0;
  for (auto v : surface.fv_range(p.face)) f += p.barycentric[k++] * factor[v.idx()];
  return f;
}

}  // namespace scales
