#pragma once
//! The per-scale random numbers of a run: a pure function of the run's seed,
//! the region id and what the number is for, so that every value is the same
//! whatever the thread count, the shard count or the order regions finish in.

#include <cstdint>

namespace scales {

//! What a per-scale random number is for: each draws its own stream.
enum class ScaleDraw : std::uint32_t {
  shading = 0,    //!< the `scale_rand` attribute
  height = 1,     //!< proxies.variation.height
  size = 2,       //!< proxies.variation.size
  rotation = 3,   //!< proxies.variation.rotation_deg
  tilt = 4,       //!< proxies.variation.tilt_deg
  proxy = 5,      //!< the proxy of a weighted mix
};

//! splitmix64's finaliser (Steele, Lea, Flood 2014): a bijection of 64-bit
//! words whose outputs pass BigCrush for consecutive inputs.
constexpr std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

//! A uniform value in [0, 1) for (seed, region, draw): 53 random bits.
constexpr double scale_uniform(std::uint64_t seed, int region, ScaleDraw draw) {
  const std::uint64_t key = mix64(mix64(seed) ^ (static_cast<std::uint64_t>(static_cast<std::uint32_t>(region)) << 8 |
                                                 static_cast<std::uint64_t>(draw)));
  return static_cast<double>(key >> 11) * 0x1.0p-53;
}

//! A uniform value in [-1, 1) for (seed, region, draw).
constexpr double scale_symmetric(std::uint64_t seed, int region, ScaleDraw draw) {
  return 2 * scale_uniform(seed, region, draw) - 1;
}

}  // namespace scales
