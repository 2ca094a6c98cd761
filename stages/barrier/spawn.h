#pragma once
//! Hexagonal spawning of scale-sites (paper 3.1): a breadth-first expansion
//! from the lateral-line sites in six directions at distance gamma, projected
//! onto the surface along the parent's normal, with each child's frame the
//! parent's rotated onto the new normal. Parts the expansion does not reach
//! are re-seeded, so that every part of the growth region gets sites.

#include "engine/core/squamation.h"
#include "engine/mesh/surface_query.h"

#include <vector>

namespace scales {

struct SpawnParams {
  double gamma = 0.1;           //!< site spacing (config `gamma`)
  //! A candidate is discarded when an existing site is closer than
  //! gamma * (1 - epsilon). On a flat patch any epsilon in (0, 1) gives the
  //! exact lattice (duplicates reaching a lattice point from another parent are
  //! ~0 apart). On curved surfaces the lattice grown from a line compresses
  //! (rows on a sphere shrink as cos(latitude)); with epsilon ~ 0 the first
  //! compressed row already loses every other site and the pattern thins to
  //! ~64% of the hexagonal density on a unit sphere at gamma 0.2. 0.15 keeps
  //! ~94% there (mean nearest neighbour 0.93 gamma), ~85% on a torus.
  double epsilon = 0.15;
  //! Upper bound on the number of sites (the estimate area / (sqrt(3)/2 gamma^2)
  //! is checked against it before spawning: a gamma far too small is a config error).
  int max_sites = 2'000'000;
  //! The sizing field (paper section 6), per vertex of the surface, or null
  //! (uniform). With it every spacing above is local: a parent at factor f
  //! spawns at gamma f, a candidate at q is discarded closer than
  //! gamma f(q) (1 - epsilon), re-seeding tests gamma f, and each site's
  //! `size` is f at its point, so that the sites per area follow
  //! 1 / (gamma f)^2 (the estimate checked against max_sites integrates it).
  const std::vector<double>* factor = nullptr;
};

struct SpawnResult {
  std::vector<Site> sites;      //!< seeds first (in their order), then spawned ones in BFS order
  int lateral_seeds = 0;        //!< seeds passed in
  int spawned = 0;              //!< sites created by the expansion (re-seeded ones excluded)
  int reseeds = 0;              //!< sites seeded where no site was within gamma after an expansion
  int components = 0;           //!< connected components of the growth region (by edges)
  int reseeded_components = 0;  //!< of those, components that had no seed and were reached by re-seeding
  int rejected_outside = 0;     //!< candidates whose surface point lies outside the growth region
  int rejected_close = 0;       //!< candidates closer than gamma * (1 - epsilon) to a site
  double region_area = 0;       //!< area of the growth region
};

//! Spawns sites over the growth region, breadth-first (FIFO, deterministic)
//! from `seeds` (normally the lateral sites; may be empty).
//!
//! For each site, six candidates p + gamma (cos(k 60deg) o_x + sin(k 60deg) o_y)
//! are projected along the parent's o_z both ways; the nearest hit within
//! gamma of the candidate whose normal agrees with o_z (n . o_z > 0) is taken,
//! so that on parts thinner than gamma the opposite side is not chosen; when
//! there is none, the closest surface point. The child frame is the parent's
//! rotated about o_z x n by the angle between o_z and n (Rodrigues; for
//! n = -o_z, half a turn about o_x), then orthonormalised with o_z = n.
//! A candidate is discarded outside the growth region or closer than
//! gamma (1 - epsilon) to an existing site (uniform hash grid, cell gamma).
//! Existing sites whose normal is opposite (o_z . n < -0.5) do not block:
//! they lie on the other side of a thin part.
//!
//! Re-seeding: after each expansion, the growth faces are scanned in index
//! order; the first whose centroid has no site within gamma (with a normal
//! not opposite) gets a new site there (o_z the normal, o_x a fixed axis
//! projected into the tangent plane; the field reorients it later), and the
//! expansion runs again from it. This covers other components of the growth
//! region, parts cut off from the lateral line, and holes the expansion left.
//! \pre growth_faces has one entry per face of surface.mesh(); seeds lie on the surface.
//! \throw ConfigError naming `gamma` when gamma <= 0 or so small that more
//! than params.max_sites sites would be needed.
SpawnResult spawn_sites(const SurfaceQuery& surface, const std::vector<char>& growth_faces,
                        std::vector<Site> seeds, const SpawnParams& params);

}  // namespace scales
