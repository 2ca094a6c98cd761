// Mesh validation with CGAL, run directly on the OpenMesh mesh through
// CGAL's BGL adaptor.

#include "engine/mesh/cgal_point_map.h"
#include "engine/mesh/validation.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/boost/graph/graph_traits_TriMesh_ArrayKernelT.h>
#include <CGAL/boost/graph/helpers.h>

#include <boost/property_map/vector_property_map.hpp>
#include <tbb/parallel_invoke.h>

#include <iterator>
#include <vector>

namespace scales {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
namespace PMP = CGAL::Polygon_mesh_processing;

//! Counts and discards the output of PMP::self_intersections.
struct CountingOutput {
  std::int64_t* count;
  CountingOutput& operator*() { return *this; }
  CountingOutput& operator++() { return *this; }
  CountingOutput operator++(int) { return *this; }
  template <typename Pair>
  CountingOutput& operator=(const Pair&) {
    ++*count;
    return *this;
  }
};

}  // namespace

MeshValidation validate_mesh(const TriMesh& mesh, bool self_intersections) {
  MeshValidation out;
  // The checks only read the mesh: each is serial, so they run side by side.
  // (On a const OpenMesh mesh CGAL's dynamic property maps are vectors of
  // their own, properties_OpenMesh.h, so none of them adds a mesh property.)
  tbb::parallel_invoke(
      [&] {
        out.closed = CGAL::is_closed(mesh);
        for (auto e : mesh.edges()) out.boundary_edges += mesh.is_boundary(e);
      },
      [&] {
        std::vector<boost::graph_traits<TriMesh>::halfedge_descriptor> pinched;
        PMP::non_manifold_vertices(mesh, std::back_inserter(pinched));
        out.manifold = pinched.empty();
      },
      [&] {
        std::vector<std::size_t> component(mesh.n_faces());
        auto face_index = get(boost::face_index, mesh);
        auto component_map = boost::make_iterator_property_map(component.begin(), face_index);
        out.components = static_cast<int>(PMP::connected_components(mesh, component_map));
      });
  out.euler = static_cast<int>(mesh.n_vertices()) - static_cast<int>(mesh.n_edges()) +
              static_cast<int>(mesh.n_faces());

  if (self_intersections) {
    std::int64_t count = 0;
    PMP::self_intersections<CGAL::Parallel_if_available_tag>(
        mesh, CountingOutput{&count}, CGAL::parameters::vertex_point_map(CgalPointMap{&mesh}));
    out.self_intersections = count;
  } else {
    out.self_intersections = -1;
  }
  return out;
}

}  // namespace scales
