//! Helpers for the plain per-region types.

#include "engine/core/scale_types.h"

#include <algorithm>
#include <cstdint>

namespace scales {

std::vector<std::array<int, 3>> compute_face_neighbors(const std::vector<Tri>& triangles) {
  // Sort the half-edges by their undirected edge; an edge with exactly two
  // opposite half-edges pairs them, anything else stays a boundary (-1).
  struct HalfEdge {
    std::uint64_t key;  // (min vertex, max vertex)
    int face, corner;
  };
  std::vector<HalfEdge> half;
  half.reserve(triangles.size() * 3);
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::uint32_t>(triangles[f][k]);
      const auto b = static_cast<std::uint32_t>(triangles[f][(k + 1) % 3]);
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      half.push_back({key, static_cast<int>(f), k});
    }
  }
  std::sort(half.begin(), half.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  });
  std::vector<std::array<int, 3>> out(triangles.size(), {-1, -1, -1});
  for (std::size_t i = 0; i < half.size();) {
    std::size_t j = i;
    while (j < half.size() && half[j].key == half[i].key) ++j;
    if (j - i == 2) {
      const HalfEdge& x = half[i];
      const HalfEdge& y = half[i + 1];
      // Opposite directions only: a consistently oriented pair.
      if (triangles[x.face][x.corner] == triangles[y.face][(y.corner + 1) % 3]) {
        out[x.face][x.corner] = y.face;
        out[y.face][y.corner] = x.face;
      }
    }
    i = j;
  }
  return out;
}

}  // namespace scales
