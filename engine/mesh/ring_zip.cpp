// Contour stitching between two closed angular rings (see ring_zip.h).

#include "engine/mesh/ring_zip.h"

#include <cassert>
#include <cmath>
#include <cstddef>
#include <limits>

namespace scales {

void zip_rings(const AngularRing& a, const AngularRing& b, std::vector<std::array<int, 3>>& out) {
  const int na = static_cast<int>(a.ids.size());
  const int nb = static_cast<int>(b.ids.size());
  assert(na >= 1 && nb >= 1 && (na > 1 || nb > 1));
  assert(a.angles.size() == a.ids.size() && b.angles.size() == b.ids.size());
  if (na == 1) {
    for (int j = 0; j < nb; ++j) out.push_back({a.ids[0], b.ids[j], b.ids[(j + 1) % nb]});
    return;
  }
  if (nb == 1) {
    for (int i = 0; i < na; ++i) out.push_back({a.ids[i], b.ids[0], a.ids[(i + 1) % na]});
    return;
  }
  constexpr double two_pi = 2.0 * M_PI;
  // Start `b` at its vertex angularly closest to a_0, unwrapped next to it.
  const double a0 = a.angles[0];
  int j0 = 0;
  double best = std::numeric_limits<double>::infinity();
  for (int j = 0; j < nb; ++j) {
    const double d = std::abs(std::remainder(b.angles[j] - a0, two_pi));
    if (d < best) best = d, j0 = j;
  }
  const double b0 = a0 + std::remainder(b.angles[j0] - a0, two_pi);
  auto wrap = [&](double x) {
    x = std::fmod(x, two_pi);
    return x < 0 ? x + two_pi : x;
  };
  auto angle_a = [&](int i) { return i < na ? a.angles[i] : a0 + two_pi; };
  auto angle_b = [&](int k) {
    return k < nb ? b0 + wrap(b.angles[(j0 + k) % nb] - b.angles[j0]) : b0 + two_pi;
  };
  auto id_a = [&](int i) { return a.ids[i % na]; };
  auto id_b = [&](int k) { return b.ids[(j0 + k) % nb]; };

  int i = 0, k = 0;
  while (i < na || k < nb) {
    bool advance_a;
    if (i == na) advance_a = false;
    else if (k == nb) advance_a = true;
    else advance_a = std::abs(angle_a(i + 1) - angle_b(k)) < std::abs(angle_b(k + 1) - angle_a(i));
    if (advance_a) {
      out.push_back({id_a(i), id_b(k), id_a(i + 1)});
      ++i;
    } else {
      out.push_back({id_a(i), id_b(k), id_b(k + 1)});
      ++k;
    }
  }
}

}  // namespace scales
