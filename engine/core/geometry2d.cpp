#include "engine/core/geometry2d.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

namespace scales {

int orient2d(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  return static_cast<int>(CGAL::orientation(K::Point_2(a[0], a[1]), K::Point_2(b[0], b[1]), K::Point_2(c[0], c[1])));
}

}  // namespace scales
