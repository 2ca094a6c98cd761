#pragma once
//! The proxy of each region (paper 4: the lateral line's sites take the
//! lateral proxy, the others the other one), extended to mixes: a role may
//! list several proxies, chosen per region from the seed by weight or by a
//! vertex attribute of the input mesh (config `proxies.lateral`/`other`).

#include "engine/config/config.h"
#include "engine/core/squamation.h"
#include "engine/io/mesh_io.h"
#include "engine/proxies/proxy.h"

#include <cstdint>
#include <string>
#include <vector>

namespace scales {

//! The run's proxies in order: the lateral mix's entries, then the other
//! mix's. A region's Region::proxy indexes this list, and is the proxy_id
//! written with its scale.
std::vector<const ProxySpec*> run_proxy_specs(const ProxiesSpec& proxies);

//! The proxy a spec names: the built-in with its parameters, or the file
//! read and checked (load_proxy), with the spec's reach_above applied.
//! \throw ConfigError, MissingFile, InvalidInput as those do.
Proxy make_spec_proxy(const ProxySpec& spec, double safety_height);

//! The index (into run_proxy_specs) of the proxy of `mix` for one region.
//! `first` is the index of the mix's first entry; `attribute` the value of a
//! by_attribute mix's property at the region's site (ignored otherwise).
//! Weighted: the entry whose share of the cumulative weights holds
//! scale_uniform(seed, region, ScaleDraw::proxy); by attribute: the first
//! entry whose `below` exceeds the value (the last entry otherwise).
std::uint8_t choose_proxy(const ProxyMix& mix, int first, int region_id, std::uint64_t seed, double attribute);

//! The config key of entry `i` of a mix under `role_key` ("proxies.other"),
//! for messages: "proxies.other[1].proxy" or "proxies.other.proxies[1].proxy".
std::string proxy_entry_key(const ProxyMix& mix, const std::string& role_key, std::size_t i);

//! "builtin:plate", or "builtin:plate 2 + builtin:spike 1", or
//! "by colour: builtin:plate < 0.5 <= builtin:spike", for the log.
std::string describe_mix(const ProxyMix& mix);

//! The values of a by_attribute mix's property, per vertex of the input
//! mesh. \throw ConfigError naming `role_key`, the mesh and the properties
//! present when the mesh has no such vertex property (a built-in shape has none).
std::vector<double> mix_attribute_values(const MeshData& input, const ProxyMix& mix, const std::string& role_key,
                                         const std::string& mesh_name);

//! Sets Region::proxy of every region: lateral sites from `proxies.lateral`,
//! the others from `proxies.other`. `site_attribute[r]` is region r's value
//! of the by_attribute property (may be empty when no mix chooses by one).
//! Returns the number of regions per proxy index.
std::vector<int> assign_proxies(Regions& regions, const ProxiesSpec& proxies, std::uint64_t seed,
                                const std::vector<double>& site_attribute);

}  // namespace scales
