#pragma once
//! The table of the config's keys: every key the loader (config.cpp) accepts,
//! its type, range, default and a one-line description. The loader takes its
//! lists of valid keys, the numeric ranges (and their messages) and the keys
//! of each `kind` from here, and `scales schema` turns the same table into a
//! JSON Schema (config_json_schema), so the two cannot drift apart.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace scales {

enum class KeyType {
  number,     //!< a finite number, in the key's range
  integer,    //!< a whole number, in the key's range
  string,     //!< a non-empty string
  boolean,    //!< true or false
  choice,     //!< one of `choices`
  file,       //!< a path that exists, relative to the config file
  output,     //!< a path written by the run, relative to the config file
  vec3,       //!< [x, y, z]
  points3,    //!< a list of at least 2 [x, y, z]
  points2,    //!< a list of at least 2 [u, v]
  rgb,        //!< [r, g, b], integers 0..255
  names,      //!< a string or a non-empty list of strings
  size,       //!< bytes, or a number with a suffix K, M, G, T (limits.max_memory)
  seed,       //!< an integer in 0..2^64-1
  numbers,    //!< a map of names to numbers (mesh_params: the shape's own table checks them)
  map,        //!< a map of the keys below it in the table
  list,       //!< a non-empty list of maps of the keys below `items`
  mesh,       //!< a mesh file or builtin:NAME
  proxy_mix,  //!< a proxy, a weighted list of proxies, or a choice by a vertex attribute
};

//! One value of a `kind` key that selects the keys of its section.
struct KindKeys {
  std::string name;
  std::vector<std::string> keys;      //!< the section's keys this kind uses (besides those every kind uses)
  std::vector<std::string> required;  //!< those of them it needs
  //! The other kinds' keys are ignored, not refused (scales.sizing's none, so
  //! that --set scales.sizing.kind=none switches a graded config off).
  bool ignores_others = false;
};

struct KeyInfo {
  std::string path;  //!< "proxies.variation.height"; a list's entries are described under `items`
  KeyType type;
  std::string description;
  std::optional<double> minimum, maximum;  //!< number, integer
  bool exclusive_minimum = false, exclusive_maximum = false;
  std::string range_note;                  //!< said after the range in the loader's message
  std::vector<std::string> choices;        //!< choice
  std::vector<KindKeys> kinds;             //!< a `kind` key: the first one is the default
  std::string default_json;                //!< the default as JSON text; "" = none, or it depends
  std::string items;                       //!< list: the table path whose keys each entry has
  //! map: sets of keys exactly one of which the map must hold (a oneOf of
  //! `required`), e.g. the root's lateral_line / lateral_lines.
  std::vector<std::vector<std::string>> one_of;
  bool required = false;                   //!< the section needs the key
};

//! Every key, parents before their children, in the order configs/README.md gives them.
const std::vector<KeyInfo>& config_keys();

//! The key at `path`. \throw std::logic_error when the table has none (a
//! loader bug, not a user error).
const KeyInfo& config_key(std::string_view path);

//! The names of the keys directly below `parent` ("" = the root), in table order.
std::vector<std::string> config_child_keys(std::string_view parent);

//! The loader's phrase for a numeric key's range: "must be > 0",
//! "must be in (0, 1)", "must be in 1..10000"; "" when it has none.
std::string range_phrase(const KeyInfo& key);

//! True when `value` lies in the key's range.
bool in_range(const KeyInfo& key, double value);

//! The config's JSON Schema (draft 2020-12), made from the table: types,
//! ranges, enums, defaults, descriptions; unknown keys refused; oneOf for the
//! proxy mixes and the line forms; if/then for the keys a `kind` selects.
std::string config_json_schema();

}  // namespace scales
