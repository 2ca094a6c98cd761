// The resource estimate of a run (see resource_estimate.h). The constants are
// measured: `scales run CONFIG --report r.json` on the shipped configs and on
// refinement- and subdivision-heavy variants of them (the calibration table
// is in the commit that introduced this file and in the run report's
// `estimate` section, estimate beside actual).

#include "stages/barrier/resource_estimate.h"

#include <algorithm>
#include <cmath>

namespace scales {
namespace {

const double kSqrt3 = std::sqrt(3.0);

//! Sites per hexagonal-packing site: the spawning steps by gamma along the
//! front and the CVT keeps the count (measured 0.8 .. 1.2 on the configs).
constexpr double kSitesPerPacking = 1.0;
//! Refined faces of a face bisected to edges below L, per equilateral
//! triangle of side L in its area: Rivara bisection ends with edges between
//! L / 2 and L (measured ~2.4 on the sphere and saddle configs).
constexpr double kRefinedPerEquilateral = 2.4;
//! Output faces of a scale per face of its proxy, before subdivision (the
//! proxy cut to its region, plus the stitch strip; measured 0.85 .. 1.8).
constexpr double kOutputPerProxyFace = 1.0;
//! Peak resident memory: a base (the program, TBB's arenas, the proxies)
//! plus the larger of the two phases, since the barrier data is freed when
//! the region phase starts (release_barrier_data): the barriers hold the
//! refined surface, its query tree, the field, the Voronoi labels and the
//! regions' meshes (bytes per refined face) and the sites' structures; the
//! region phase and the post stages hold the scales, the assembled mesh, its
//! attributes and the output bytes (bytes per output face), and with
//! subdivision the subdivided copy.
constexpr double kBaseBytes = 24.0 * (1 << 20);
constexpr double kBytesPerRefinedFace = 600.0;
constexpr double kBytesPerSite = 8192.0;
constexpr double kBytesPerOutputFace = 160.0;

}  // namespace

ResourceEstimate estimate_resources(const ResourceInputs& in) {
  ResourceEstimate e;
  e.valid = true;
  const double gamma = in.gamma;
  const std::size_t n = in.growth_face_area.size();
  const bool graded = in.growth_face_inv_f2.size() == n && in.growth_face_min_f.size() == n && n > 0;
  double weighted_area = 0, refined_growth = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double area = in.growth_face_area[i];
    weighted_area += area * (graded ? in.growth_face_inv_f2[i] : 1.0);
    const double edge = in.edge_length * gamma * (graded ? in.growth_face_min_f[i] : 1.0);
    const double equilateral = kSqrt3 / 4 * edge * edge;
    double by_edges = 1;
    if (in.growth_face_edges.size() == n)
      for (const double length : in.growth_face_edges[i])
        if (length > edge) by_edges += std::exp2(std::ceil(std::log2(length / edge))) - 1;
    refined_growth += std::max({1.0, kRefinedPerEquilateral * area / equilateral, by_edges});
  }
  const double outside = static_cast<double>(in.input_faces) - static_cast<double>(n);
  e.sites = std::max(1.0, kSitesPerPacking * weighted_area / (kSqrt3 / 2 * gamma * gamma));
  e.refined_faces = std::max(0.0, outside) + refined_growth;

  const double lateral_sites = std::min(e.sites, in.lateral_length / gamma);
  const double scale_faces = lateral_sites * static_cast<double>(in.lateral_proxy_faces) +
                             (e.sites - lateral_sites) * static_cast<double>(in.other_proxy_faces);
  const double before = kOutputPerProxyFace * scale_faces + std::max(0.0, outside);
  e.output_faces = before * std::pow(4.0, in.subdivision_levels);

  const double barriers = kBytesPerRefinedFace * e.refined_faces + kBytesPerSite * e.sites;
  e.peak_bytes = kBaseBytes + std::max(barriers, kBytesPerOutputFace * e.output_faces);
  return e;
}

std::string dominant_key(const ResourceInputs& inputs, const ResourceEstimate& e) {
  const double output = kBytesPerOutputFace * e.output_faces;
  const double refined = kBytesPerRefinedFace * e.refined_faces;
  if (inputs.subdivision_levels > 0 && output >= refined + kBytesPerSite * e.sites) return "output.subdivision_levels";
  // The refinement is finer than the sites need: edge_length is what to raise.
  if (refined > output && inputs.edge_length < 0.25) return "cvt.edge_length";
  return "scales.gamma";
}

}  // namespace scales
