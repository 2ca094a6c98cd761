#pragma once
//! The lateral line (paper 3.1): the artist's stroke resolved onto the surface,
//! and the scale-sites placed along it every gamma of arc length. These sites
//! seed the hexagonal spawning and are held fixed by the field and the CVT.

#include "engine/config/config.h"
#include "engine/core/squamation.h"
#include "engine/mesh/surface_query.h"

#include <vector>

namespace scales {

//! Projects a screen-space stroke onto the surface through the spec's pinhole
//! camera: pixel (0,0) is the top-left corner of the image, (width, height) the
//! bottom-right, so (width/2, height/2) looks along eye -> target; fov_y_deg is
//! the vertical field of view. Each pixel casts a ray from the eye and keeps
//! its first hit. Pixels whose ray misses are dropped; their number is stored
//! in `*dropped` when it is not null (the caller warns).
//! \return the hits, in stroke order.
//! \throw ConfigError naming `lateral_line.stroke` when the stroke is empty or
//! misses the surface entirely, `lateral_line.camera...` when the camera is degenerate.
std::vector<Vec3d> project_stroke(const SurfaceQuery& surface, const LateralLineSpec& spec,
                                  int* dropped);

//! Resolves a model-space polyline onto the surface: every point is snapped
//! to its closest surface point, then each segment is refined by recursive
//! midpoint subdivision, every midpoint snapped again, until consecutive
//! points are at most `step` apart, so the curve follows the surface instead
//! of cutting through it. `step` <= 0 picks half the mean edge length of the
//! mesh (the pipeline passes gamma / 8 when that is smaller).
//! \return the dense surface polyline with cumulative arc length and unit
//! tangents (central differences; one-sided at the ends).
//! \throw ConfigError naming `lateral_line.points` when the polyline is empty
//! or all its points snap to one point.
LateralLine trace_lateral_line(const SurfaceQuery& surface, const std::vector<Vec3d>& polyline,
                               double step = 0);

//! Places lateral scale-sites along the line, one every `gamma` of arc length;
//! the samples are centred on the line (the leftover length shared equally
//! between both ends). A site keeps only when the face of its surface point is
//! in the growth region. Frame: o_z the surface normal, o_x the curve
//! derivative projected into the tangent plane and renormalised, o_y = o_z x o_x;
//! `lateral = true`, `line = line_index`.
//! With a sizing field (`factor`, per vertex of surface.mesh(), paper section 6)
//! the sites are spaced gamma * f along the line: at equal steps of
//! N(s) = integral of ds / (gamma f(s)) (trapezoids over the line's points),
//! centred like the uniform ones; each site's `size` is f there.
//! \pre growth_faces has one entry per face of surface.mesh().
//! \throw ConfigError naming `gamma` when gamma <= 0.
std::vector<Site> place_lateral_sites(const SurfaceQuery& surface, const LateralLine& line,
                                      const std::vector<char>& growth_faces, double gamma,
                                      int line_index, const std::vector<double>* factor = nullptr);

//! The surface vertices held by the second level of the direction field
//! (paper 3.2): for each point of the line, the vertex of the face of its
//! closest surface point that is nearest to it; each vertex once, in line
//! order. When `directions` is not null it receives, per returned vertex, the
//! line's unit tangent at the point that chose it (the direction to hold).
std::vector<int> nearest_vertices(const SurfaceQuery& surface, const LateralLine& line,
                                  std::vector<Vec3d>* directions = nullptr);

}  // namespace scales
