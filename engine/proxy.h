#pragma once
//! Proxy scale models (paper section 4, Fig. 7): an open triangle mesh that
//! protrudes from the xy-plane, its outer boundary at z = 0, with a flat skirt
//! around the raised part and the greater anisotropy along y.

#include "engine/mesh.h"

#include <filesystem>
#include <string>
#include <vector>

namespace scales {

struct Proxy {
  std::string name;     //!< built-in name or file stem
  TriMesh mesh;         //!< halfedge texcoords2D are present when has_uv
  bool has_uv = false;
  int genus = 0;        //!< of the proxy surface (ring: 1)
};

//! Names of the built-in proxies: plate, spike, four_prong, ring, spine_long, spine_serrated.
const std::vector<std::string>& builtin_proxy_names();

//! Builds a built-in proxy. \throw ConfigError on an unknown name.
Proxy make_builtin_proxy(const std::string& name);

//! Reads a user's proxy file and checks it (see check_proxy).
//! \throw MissingFile, InvalidInput naming the file and what is wrong.
Proxy load_proxy(const std::filesystem::path& file, double safety_height);

//! Checks that a proxy is usable: a triangle 2-manifold with boundary, every
//! boundary vertex at z = 0 (within 1e-9 of the proxy's size), nothing below
//! z = 0, something above it, and at least one safe face (no vertex above
//! `safety_height`). \throw InvalidInput naming `where` and what is wrong.
void check_proxy(const Proxy& proxy, double safety_height, const std::string& where);

}  // namespace scales
