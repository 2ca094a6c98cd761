#pragma once
//! Merging a stitched scale onto its region of the surface (paper 4.2): a
//! shell map over the region that generalises the paper's similarity to a
//! curved region and keeps its two fixed rings, or the paper's Laplacian
//! deformation with implicit optimisation [SCOL*04] itself.

#include "engine/core/scale_types.h"

#include <cstddef>

namespace scales {

struct DeformParams {
  //! shell (default, the pipeline's): a shell map. Every point of the
  //! stitched scale goes to a smooth base surface under its scale-space
  //! position plus its height along the base's normal, the height limited
  //! below the region's focal distance; see deform(). No solve: the scale
  //! bends with the surface, a plate keeps its thickness and a point over
  //! another stays over it. On a planar region it is the paper's
  //! similarity-mapped scale, and both rings lie where the paper's
  //! constraints hold them.
  //! laplacian: the paper's 4.2 as written, the similarity-mapped scale
  //! deformed by a Laplacian solve with the two rings held (energy,
  //! rotation_rounds and pin_skirt apply to it alone). It keeps the raised
  //! part rigid, so it folds where the surface bends within the region (a
  //! cap of 69 degrees: its top at a tenth of the scale's height, its rim
  //! 0.13 radii inside the sphere; test_deform), and it is kept for that
  //! comparison and the tests that pin the paper's constraints.
  enum class Method { shell, laplacian };
  Method method = Method::shell;
  //! Rounds of the implicit optimisation [SCOL*04]: the Laplacian coordinates
  //! are turned by the per-vertex rotation (normal to normal) of the previous
  //! solve and solved again with the same factorisation. 0 (default): plain
  //! Laplacian editing of the similarity-mapped scale. Rounds tilt the skirt
  //! where ring 2 is pinned through the foot of the raised part and push it
  //! out of the surface, into the neighbouring scales.
  int rotation_rounds = 0;
  //! membrane (default): L_ff x_f = delta_f - L_fc x_c on the free vertices.
  //! Its correction to the mapped scale is discrete-harmonic (maximum
  //! principle: a ring-2 mismatch spreads without overshoot, no skirt face
  //! flips), but on a curved region the skirt's interior stays nearly flat
  //! and the scale stands lower than its height.
  //! least_squares: SCOL*04's min over all vertices of |L x - delta|^2 (L^T L
  //! on the free vertices, a bi-Laplacian): carries the surface's curvature
  //! across the two rings, but overshoots a ring-2 mismatch and costs more.
  enum class Energy { membrane, least_squares };
  Energy energy = Energy::membrane;
  //! Factor on the stitched scale's height (proxy z) before the mapping; 1
  //! keeps the proxy's proportions. The resolution of intersections
  //! (graph/resolve_intersections.h) lowers a scale with it; the two fixed
  //! rings do not move.
  double height_scale = 1.0;
  //! The seeded variation's lean (proxies.variation.tilt_deg), in radians, in
  //! (-pi/2, pi/2): the stitched scale is sheared in proxy coordinates,
  //! x += z height_scale tan(tilt_rad), before the mapping, so that it leans
  //! towards o_x (away from it when negative) by that angle whatever its
  //! height. Points at z = 0 (the skirt, both fixed rings) do not move, so
  //! the weld and the skirt are those of the unleaned scale.
  double tilt_rad = 0;
  //! Factor (>= 1) on the height above proxy.reach_above: z -> H + f (z - H)
  //! for z > H, before height_scale. It raises an imbricate scale's free rear
  //! off the neighbour it lies over and leaves everything below H (the
  //! anchored part, the skirt, the rings) where it was; the resolution of
  //! intersections uses it before lowering, which would drive the rear into
  //! that neighbour. No effect on a proxy without reach_above.
  double overhang_lift = 1.0;
  //! true: every flat skirt point (proxy z = 0, not under an overhang) is held
  //! on the surface at its image through the flattened region, like ring 2,
  //! and only the raised part is solved, so the skirt cannot fold where the
  //! surface bends strongly within the region.
  bool pin_skirt = false;
};

//! Deforms `stitched` (proxy coordinates, from stitch) onto the surface region
//! `region` was flattened from (paper 4.2).
//!
//! The scale is mapped back to scale space: xy by fit.invert after the tilt's
//! shear, z times height_scale / fit.scale, times the scale of the best
//! similarity (Umeyama) of (uv, 0) onto the region's positions.
//!
//! Method::shell: a point (uv, h) goes to B(uv) + f(h) N(uv). B is the
//! quadratic Q fitted to the region plus ring 2's residuals from it (ring 2
//! at its barycentric image on the surface) interpolated by mean value
//! coordinates: smooth, through ring 2, and continued past it over an
//! overhang's neighbour; the surface itself where flatten used its fallback.
//! N is Q's unit normal; f(h) = h (1 + (2h / F)^4)^(-1/4), F the focal
//! distance of Q's strongest curvature towards that side.
//!
//! Method::laplacian: the scale is mapped through that similarity. Then the uniform Laplacian L = D - A
//! of the stitched mesh, with the mapped scale's Laplacian coordinates, is
//! solved (DeformParams::energy) with ring 1 (the first
//! region.boundary.size() points) held at the region's boundary vertices and
//! ring 2 (stitched.ring2) at their barycentric images in the flattened
//! triangles. Overhang points (stitched.point_over) are left out of the
//! Laplacian and follow the ground layer's correction.
//!
//! \pre stitched's first region.boundary.size() points are the region's
//!      boundary vertices in loop order; ring2 lists distinct other points.
//! \post ring-1 points equal the surface positions bit for bit and carry their
//!       global ids; every other point has global_id -1. Triangles keep the
//!       stitched order, which is oriented like the surface. On a planar
//!       region the result is the similarity-mapped scale, by either method.
//! \throw RegionError (stage "deform") on an inconsistent stitched mesh, a
//!        degenerate region, a failed factorisation or non-finite results.
ScalePatch deform(const ScaleMesh& stitched, const FlatRegion& region, const Similarity2& fit,
                  const PreparedProxy& proxy, const DeformParams& params = {});

//! The sums of the shell's mean value interpolation (Method::shell's R(uv))
//! at (u, v) over a polygon of n points (px, py) with residuals (rx, ry,
//! rz): sums = (sum w_i rx_i, sum w_i ry_i, sum w_i rz_i, sum w_i), with
//! w_i = (t_i-1 + t_i) / r_i, r_i = |p_i - (u, v)| and t_i = 2 tan(alpha_i /
//! 2) = (r_i r_i+1 - D_i) / A_i (D_i, A_i the dot and cross product of
//! p_i - (u, v) and p_i+1 - (u, v)). `scratch` holds 4 (n + 1) doubles.
//! It runs for every point of every scale: its loops vectorise, and on
//! x86-64 GCC builds an AVX2 copy chosen at load time. Every copy gives the
//! bits of the plain loop (the same operations in the same order in every
//! lane, no FMA), so farm nodes with and without AVX2 write the same bytes.
void mean_value_sums(std::size_t n, const double* px, const double* py, const double* rx, const double* ry,
                     const double* rz, double u, double v, double* scratch, double* sums);

//! The surface point of scale-space point `uv`: barycentric interpolation of
//! region.positions in the flattened triangle containing it (the nearest
//! triangle when it lies in none). Linear in the triangle count: for tests;
//! deform uses a grid.
Vec3d map_to_surface(const FlatRegion& region, const Vec2d& uv);

}  // namespace scales
