// Sampling of the per-vertex direction field (paper 3.2).

#include "engine/core/surface_field.h"
#include "engine/core/tangent.h"

#include <array>

namespace scales {
namespace {

}  // namespace

Vec3d sample_field(const TriMesh& surface, const SurfaceField& field, const SurfacePoint& at,
                   const Vec3d& normal) {
  std::array<Vec3d, 3> corner;
  int i = 0;
  for (auto fv : surface.fv_range(at.face)) corner[i++] = field.directions[fv.idx()];

  Vec3d blend(0, 0, 0);
  double blended_length = 0;
  int best = -1;
  int present = 0;
  for (int k = 0; k < 3; ++k) {
    const double w = at.barycentric[k];
    if (corner[k].sqrnorm() == 0) continue;
    ++present;
    blend += w * corner[k];
    blended_length += w * corner[k].norm();
    if (best < 0 || w > at.barycentric[best]) best = k;
  }
  if (best < 0) return Vec3d(0, 0, 0);
  if (present == 3) {
    const Vec3d t = tangent_unit(blend, normal);
    // A blend much shorter than its parts means the corners point in nearly
    // opposite directions (a singularity of the field): no reliable average.
    if (t.sqrnorm() > 0 && blend.norm() >= 0.25 * blended_length) return t;
  }
  const Vec3d t = tangent_unit(corner[best], normal);
  if (t.sqrnorm() > 0) return t;
  return tangent_unit(blend, normal);
}

}  // namespace scales
