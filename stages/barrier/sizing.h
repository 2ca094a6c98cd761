#pragma once
//! The sizing field of paper section 6 ("a sizing field and a weighted CVT"):
//! a factor f > 0 per vertex of the surface, interpolated barycentrically,
//! such that the local scale spacing is gamma * f. The spawning (3.1) steps
//! by gamma * f, and the CVT (3.3) weights its measure by rho = f^-4, the
//! density whose centroidal Voronoi cells have diameter ~ rho^(-1/4) in 2D
//! (Du, Faber & Gunzburger 1999, "Centroidal Voronoi tessellations", 5.2:
//! a CVT's cell size goes as rho^(-1/(d+2))), i.e. ~ f.

#include "engine/config/config.h"
#include "engine/core/mesh.h"
#include "engine/core/sizing_field.h"
#include "engine/core/squamation.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/surface_query.h"

#include <filesystem>
#include <vector>

namespace scales {

//! What the kinds need besides the spec (unused ones may be null).
struct SizingInputs {
  //! vertex_attribute: the value per vertex of the surface (read_sizing_attribute,
  //! carried through the refinement by RefineResult::vertex_scale).
  const std::vector<double>* vertex_values = nullptr;
  //! lateral_distance, and `t` of an expression: the lateral line(s).
  const std::vector<LateralLine>* lines = nullptr;
};

//! The `scales.sizing.property` values per vertex of `data.mesh`, from
//! `spec.file` when set (a PLY with the same vertex count), else from `data`
//! (read from `mesh_file`, used only to name it in errors).
//! \throw ConfigError naming scales.sizing.property, the file and the
//! properties present when the property is absent.
//! \throw InvalidInput naming the file when the vertex counts differ, or the
//! property and the vertex when a value is not a finite number > 0.
std::vector<double> read_sizing_attribute(const MeshData& data, const SizingSpec& spec,
                                          const std::filesystem::path& mesh_file);

//! The lateral-line parameter per vertex: the arc length of the nearest point
//! of the nearest line (CGAL AABB tree of the lines' segments) over that
//! line's length, in [0, 1]. Parallel over vertices, deterministic.
//! \pre lines is not empty and each has at least one point.
std::vector<double> lateral_parameter(const TriMesh& surface, const std::vector<LateralLine>& lines);

//! Evaluates the factor per vertex of `surface` and clamps it to [min, max]:
//! vertex_attribute: inputs.vertex_values; lateral_distance: from + (to - from) t
//! with t = lateral_parameter; expression: at (x, y, z) of the vertex, with t.
//! Kind none gives an inactive field.
//! \throw InvalidInput when an input the kind needs is missing or has the wrong size.
//! \throw ConfigError naming scales.sizing.expression and the vertex when the
//! expression is not a finite number there.
SizingField build_sizing_field(const TriMesh& surface, const std::vector<char>& growth_faces,
                               const SizingSpec& spec, const SizingInputs& inputs);

//! The number of sites of a hexagonal packing of local spacing gamma * f over
//! the growth region: sum over growth faces of area / (sqrt(3)/2 gamma^2 f^2),
//! with 1/f^2 averaged over the face's corners (f = 1 when inactive).
double hexagonal_site_count(const TriMesh& surface, const std::vector<char>& growth_faces,
                            const SizingField& field, double gamma);

}  // namespace scales
