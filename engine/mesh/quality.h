#pragma once
//! Triangle shape figures of a mesh: how thin its thinnest triangles are.
//! Slivers spoil shading normals, subdivision and displacement downstream, so
//! the run report and the tests carry these next to the topology.

#include "engine/core/mesh.h"
#include "engine/mesh/mesh_arrays.h"

namespace scales {

struct AngleFigures {
  double min_degrees = 0;     //!< the smallest angle of any triangle
  double p1_min_degrees = 0;  //!< 1st percentile of the per-triangle smallest angle
  double median_min_degrees = 0;
  long below_1_degree = 0;    //!< triangles whose smallest angle is under 1 degree
  long below_10_degrees = 0;  //!< ... under 10 degrees
};

//! The figures of `mesh`'s triangles (all zero for a mesh without faces). A
//! triangle with a zero-length edge counts as 0 degrees.
AngleFigures angle_figures(const TriMesh& mesh);
//! The same figures of flat arrays' triangles (each corner a valid index).
AngleFigures angle_figures(const MeshArrays& mesh);

}  // namespace scales
