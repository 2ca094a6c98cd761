#include "stages/barrier/proxy_choice.h"

#include "engine/core/errors.h"
#include "engine/core/scale_random.h"

#include <cstdio>

namespace scales {

std::vector<const ProxySpec*> run_proxy_specs(const ProxiesSpec& proxies) {
  std::vector<const ProxySpec*> specs;
  for (const ProxyMix* mix : {&proxies.lateral, &proxies.other})
    for (const ProxyChoice& choice : mix->choices) specs.push_back(&choice.proxy);
  return specs;
}

std::string proxy_entry_key(const ProxyMix& mix, const std::string& role_key, std::size_t i) {
  const std::string list = mix.kind == ProxyMix::Kind::by_attribute ? role_key + ".proxies" : role_key;
  return mix.kind == ProxyMix::Kind::single ? role_key : list + "[" + std::to_string(i) + "].proxy";
}

std::string describe_mix(const ProxyMix& mix) {
  auto number = [](double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", v);
    return std::string(text);
  };
  std::string out;
  if (mix.kind == ProxyMix::Kind::by_attribute) out = "by " + mix.attribute + ": ";
  for (std::size_t i = 0; i < mix.choices.size(); ++i) {
    const ProxyChoice& choice = mix.choices[i];
    if (mix.kind == ProxyMix::Kind::weighted) {
      out += (i ? " + " : "") + choice.proxy.source + " " + number(choice.weight);
    } else if (mix.kind == ProxyMix::Kind::by_attribute) {
      out += choice.proxy.source + (i + 1 < mix.choices.size() ? " < " + number(choice.below) + " <= " : "");
    } else {
      out += choice.proxy.source;
    }
  }
  return out;
}

std::vector<double> mix_attribute_values(const MeshData& input, const ProxyMix& mix, const std::string& role_key,
                                         const std::string& mesh_name) {
  const auto it = input.vertex_properties.find(mix.attribute);
  if (it == input.vertex_properties.end()) {
    std::string present;
    for (const auto& [name, values] : input.vertex_properties) present += (present.empty() ? "" : ", ") + name;
    throw ConfigError(role_key + ".by_attribute: " + mesh_name + " has no vertex property '" + mix.attribute +
                      "' (present: " + (present.empty() ? "none" : present) + ")");
  }
  if (it->second.size() != input.mesh.n_vertices())
    throw InvalidInput(role_key + ".by_attribute: property '" + mix.attribute + "' of " + mesh_name + " has " +
                       std::to_string(it->second.size()) + " values for " + std::to_string(input.mesh.n_vertices()) +
                       " vertices");
  return it->second;
}

Proxy make_spec_proxy(const ProxySpec& spec, double safety_height) {
  Proxy proxy = spec.is_builtin() ? make_builtin_proxy(spec.builtin, spec.params) : load_proxy(spec.path, safety_height);
  if (spec.reach_above) proxy.reach_above = *spec.reach_above;
  return proxy;
}

std::uint8_t choose_proxy(const ProxyMix& mix, int first, int region_id, std::uint64_t seed, double attribute) {
  const int n = static_cast<int>(mix.choices.size());
  int pick = 0;
  if (mix.kind == ProxyMix::Kind::weighted) {
    double total = 0;
    for (const ProxyChoice& choice : mix.choices) total += choice.weight;
    const double target = scale_uniform(seed, region_id, ScaleDraw::proxy) * total;
    double sum = 0;
    pick = n - 1;  // rounding of the sum: the last entry takes what is left
    for (int i = 0; i < n; ++i) {
      sum += mix.choices[i].weight;
      if (target < sum) {
        pick = i;
        break;
      }
    }
  } else if (mix.kind == ProxyMix::Kind::by_attribute) {
    pick = n - 1;
    for (int i = 0; i + 1 < n; ++i)
      if (attribute < mix.choices[i].below) {
        pick = i;
        break;
      }
  }
  return static_cast<std::uint8_t>(first + pick);
}

std::vector<int> assign_proxies(Regions& regions, const ProxiesSpec& proxies, std::uint64_t seed,
                                const std::vector<double>& site_attribute) {
  const int first_other = static_cast<int>(proxies.lateral.choices.size());
  std::vector<int> count(first_other + proxies.other.choices.size(), 0);
  for (Region& region : regions.list) {
    const bool lateral = region.site.lateral;
    const ProxyMix& mix = lateral ? proxies.lateral : proxies.other;
    if (mix.kind == ProxyMix::Kind::by_attribute && site_attribute.size() != regions.size())
      throw InternalError("assign_proxies: " + std::to_string(site_attribute.size()) + " attribute values for " +
                          std::to_string(regions.size()) + " regions");
    const double value = mix.kind == ProxyMix::Kind::by_attribute ? site_attribute[region.id] : 0.0;
    region.proxy = choose_proxy(mix, lateral ? 0 : first_other, region.id, seed, value);
    ++count[region.proxy];
  }
  return count;
}

}  // namespace scales
