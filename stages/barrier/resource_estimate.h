#pragma once
//! The resource estimate of a run, made before anything big is allocated:
//! after the input mesh is loaded and its growth faces selected, before the
//! growth stage refines the surface (the refinement is itself what explodes
//! with a tiny cvt.edge_length or scales.gamma). A pure function of explicit
//! inputs, so that it can be tested without running anything.
//!
//! The model (constants calibrated on the shipped configs, see the .cpp):
//!  - sites: a hexagonal packing of local spacing gamma * f over the growth
//!    area, A_w / (sqrt(3)/2 gamma^2) with A_w = the area integral of 1/f^2;
//!  - refined faces: the faces outside the growth region as they are, and
//!    each growth face bisected until its edges are below
//!    edge_length * gamma * f (its least corner factor): the more of its
//!    area over that of the target's triangle, and of its share of its
//!    edges' bisections (each adds 2 faces, an edge is in 2 faces);
//!  - output faces: each site's scale is about its proxy's faces, the kept
//!    surface outside the growth region as it is; x4 per subdivision level;
//!  - peak memory: a base plus bytes per refined face, per site and per
//!    output face (the refined surface, the sites' structures and the
//!    assembled and subdivided output are the big arrays of a run).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace scales {

//! What the estimate reads; all of it is known before the growth stage.
struct ResourceInputs {
  //! Per growth face of the input mesh: its area (model units squared).
  std::vector<double> growth_face_area;
  //! Per growth face: the mean of 1 / f^2 over its corners, f the sizing
  //! factor clamped to [min, max]; empty = no sizing field (f = 1).
  std::vector<double> growth_face_inv_f2;
  //! Per growth face: the least sizing factor of its corners; empty = 1.
  std::vector<double> growth_face_min_f;
  //! Per growth face: its edges' lengths; empty = the area alone counts. An
  //! edge longer than the target is bisected into a power of 2 of pieces
  //! even in a face too thin for its area to say so (the steep saddle).
  std::vector<std::array<double, 3>> growth_face_edges;
  std::int64_t input_faces = 0;          //!< all faces of the input mesh
  double gamma = 0.1;                    //!< scales.gamma
  double edge_length = 0.25;             //!< cvt.edge_length (a fraction of gamma)
  double lateral_length = 0;             //!< summed length of the lateral lines when known, else 0
  std::int64_t lateral_proxy_faces = 0;  //!< faces of proxies.lateral
  std::int64_t other_proxy_faces = 0;    //!< faces of proxies.other
  int subdivision_levels = 0;            //!< output.subdivision_levels
};

//! The estimated figures of a run (doubles: an absurd config overflows no
//! integer, and the estimate is what says so).
struct ResourceEstimate {
  bool valid = false;         //!< false until estimated (a run stopped before the growth stage)
  double sites = 0;           //!< scale-sites (report: sites.total)
  double refined_faces = 0;   //!< faces of the refined surface (report: growth.refined_faces)
  double output_faces = 0;    //!< faces written, after subdivision (report: output.faces)
  double peak_bytes = 0;      //!< peak resident memory (report: peak_memory_kb)
};

//! The estimate of a run from `inputs` (see the model above).
ResourceEstimate estimate_resources(const ResourceInputs& inputs);

//! Which config key moves the estimate most, for the message that refuses a
//! run: "output.subdivision_levels" when the subdivided output dominates the
//! peak, "cvt.edge_length" when the refined surface does, else "scales.gamma".
std::string dominant_key(const ResourceInputs& inputs, const ResourceEstimate& estimate);

}  // namespace scales
