#pragma once
//! A read-only CGAL vertex-point property map over a TriMesh: CGAL algorithms
//! run on the OpenMesh mesh directly (through
//! CGAL/boost/graph/graph_traits_TriMesh_ArrayKernelT.h), reading its double
//! points as CGAL points. (The adaptor's own map would write points as floats.)
//! Include only from .cpp files that already use CGAL: this pulls in CGAL headers.

#include "engine/core/mesh.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/boost/graph/graph_traits_TriMesh_ArrayKernelT.h>

namespace scales {

using CgalKernel = CGAL::Exact_predicates_inexact_constructions_kernel;

struct CgalPointMap {
  using key_type = boost::graph_traits<TriMesh>::vertex_descriptor;
  using value_type = CgalKernel::Point_3;
  using reference = CgalKernel::Point_3;
  using category = boost::readable_property_map_tag;
  const TriMesh* mesh = nullptr;
  friend CgalKernel::Point_3 get(const CgalPointMap& map, key_type v) {
    const Vec3d& p = map.mesh->point(v);
    return {p[0], p[1], p[2]};
  }
};

}  // namespace scales
