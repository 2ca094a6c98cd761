#pragma once
//! Test surfaces generated in code, usable in a config as `mesh: builtin:NAME`
//! with parameters under `mesh_params` (paper Fig. 10: bent cylinder; Fig. 12:
//! saddle). Every shape is a well-shaped, consistently oriented triangle
//! 2-manifold with outward normals, and the same bytes for the same parameters:
//! sphere, cylinder, bent_cylinder (closed, genus 0), torus (closed, genus 1),
//! saddle and flat_patch (open disks with one boundary loop, normals up).

#include "engine/core/mesh.h"

#include <map>
#include <string>
#include <vector>

namespace scales {

//! One parameter of a built-in shape, for validation and for `--help`.
struct ShapeParam {
  std::string name;
  double default_value = 0;
  double min_value = 0;        //!< smallest allowed value (see min_exclusive)
  double max_value = 0;        //!< largest allowed value
  bool min_exclusive = false;  //!< the value must be > min_value (else >=)
  bool integer = false;        //!< the value must be a whole number
  std::string doc;             //!< one line: what it is, its unit, what 0 means
};

//! Every declared parameter's value: `given`'s, else its default. Used for
//! the built-in shapes (mesh_params) and the built-in proxies' parameters.
//! \throw ConfigError naming `key_prefix` + the key, and `owner`, on an
//!        unknown parameter (listing the valid ones) or a value out of range.
std::map<std::string, double> resolve_shape_params(const std::vector<ShapeParam>& declared,
                                                   const std::map<std::string, double>& given,
                                                   const std::string& key_prefix, const std::string& owner);

//! Names of the built-in shapes, in documentation order.
const std::vector<std::string>& builtin_shape_names();

//! The parameters of shape `name` with their defaults and ranges.
//! \throw ConfigError naming `mesh` and listing the valid shapes on an unknown name.
const std::vector<ShapeParam>& builtin_shape_params(const std::string& name);

//! Builds shape `name`; parameters not in `params` take their defaults.
//! \throw ConfigError naming `mesh` on an unknown shape, and `mesh_params.<key>`
//!        on an unknown parameter (listing the valid ones) or a value out of
//!        range (saying the range), e.g. radius <= 0 or segments < 3.
TriMesh make_builtin_shape(const std::string& name, const std::map<std::string, double>& params);

}  // namespace scales
