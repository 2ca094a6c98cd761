#pragma once
//! Proxy scale models (paper section 4, Fig. 7): an open triangle mesh that
//! protrudes from the xy-plane, its outer boundary at z = 0, with a flat skirt
//! around the raised part and the greater anisotropy along y.

#include "engine/core/mesh.h"
#include "engine/proxies/builtin_shapes.h"

#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace scales {

struct Proxy {
  std::string name;     //!< built-in name or file stem
  TriMesh mesh;         //!< halfedge texcoords2D are present when has_uv
  bool has_uv = false;
  int genus = 0;        //!< of the proxy surface (ring: 1)
  //! The raised part above this height may reach past the scale's cell, over
  //! its neighbours (an imbricate scale's free rear); below it, it stays
  //! within the cell. +inf (the default): all of it stays within.
  double reach_above = std::numeric_limits<double>::infinity();
};

//! Names of the built-in proxies: plate, spike, four_prong, ring, spine_long,
//! spine_serrated, shingle, keeled_shingle.
const std::vector<std::string>& builtin_proxy_names();

//! The parameters of built-in proxy `name` with their defaults and ranges
//! (empty for those that have none).
const std::vector<ShapeParam>& builtin_proxy_params(const std::string& name);

//! Builds a built-in proxy; parameters not in `params` take their defaults.
//! A process builds each (name, parameters) once and hands out copies: a
//! run asks for its proxies in the resource estimate, the checks and the
//! load, often the same one for both roles (thread-safe).
//! \throw ConfigError on an unknown name, an unknown parameter or a value out of range.
Proxy make_builtin_proxy(const std::string& name, const std::map<std::string, double>& params = {});

//! A raised part of make_lofted_proxy: a surface P(t, angle), t in [0, 1],
//! angle in [0, 2 pi): P(0, .) is the closed rim where it leaves the skirt
//! (z = 0, CCW in xy), P(1, .) its apex; `inside` is a point within the rim.
struct RaisedPart {
  std::function<Vec3d(double t, double angle)> surface;
  Vec2d inside{0, 0};
};

//! A proxy built the way the built-ins are: a flat skirt over the square
//! [-half_width, half_width]^2 with a hole per raised part (CGAL's Delaunay
//! refinement, graded from the raised part outward), each part lofted from its
//! hole's rim to its apex. The surface need not be a height field (overhangs,
//! parts bending back over the skirt). Planar UVs as for the built-ins.
//! 	hrow InternalError when the surface cannot be stitched into a manifold.
Proxy make_lofted_proxy(const std::string& name, const std::vector<RaisedPart>& parts, double half_width);

//! Turns the proxy about its z axis by `degrees` (counter-clockwise seen
//! from +z); its UVs stay with its corners.
void rotate_proxy(Proxy& proxy, double degrees);

//! Reads a user's proxy file and checks it (see check_proxy).
//! \throw MissingFile, InvalidInput naming the file and what is wrong.
Proxy load_proxy(const std::filesystem::path& file, double safety_height);

//! Checks that a proxy is usable: a triangle 2-manifold with boundary, every
//! boundary vertex at z = 0 (within 1e-9 of the proxy's size), nothing below
//! z = 0, something above it, and at least one safe face (no vertex above
//! `safety_height`). \throw InvalidInput naming `where` and what is wrong.
void check_proxy(const Proxy& proxy, double safety_height, const std::string& where);

}  // namespace scales
