#pragma once
//! Topological figures of a triangle mesh, as `scales info` prints them and
//! the tests and validation check them.

#include "engine/core/mesh.h"

#include <array>

namespace scales {

struct Topology {
  int vertices = 0, edges = 0, faces = 0;
  int boundary_edges = 0;
  int boundary_loops = 0;
  int components = 0;
  int euler = 0;                 //!< V - E + F
  int genus = 0;                 //!< sum over components of (2 - chi_c - b_c) / 2
  bool closed = false;           //!< no boundary edges
  bool manifold = true;          //!< edge- and vertex-manifold
  std::array<double, 3> bbox_min{0, 0, 0}, bbox_max{0, 0, 0};
};

//! Computes the figures of `mesh` (a connected component is counted by faces).
Topology compute_topology(const TriMesh& mesh);

}  // namespace scales
