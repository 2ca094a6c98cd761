#pragma once
//! The run report (`--report run.json`): every stage's figures struct turned
//! into its JSON section, in one place. The stages return figures; the graph
//! wiring (barrier_stages.cpp, pipeline.cpp) passes them here.

#include "engine/config/config.h"
#include "engine/core/squamation.h"
#include "engine/core/surface_field.h"
#include "engine/mesh/quality.h"
#include "engine/mesh/topology.h"
#include "engine/mesh/validation.h"
#include "graph/assembler.h"
#include "graph/failure_summary.h"
#include "graph/flow_graph.h"
#include "graph/json.h"
#include "graph/resolve_intersections.h"
#include "stages/barrier/cvt.h"
#include "stages/barrier/direction_field.h"
#include "stages/barrier/refine.h"
#include "stages/barrier/regions.h"
#include "stages/barrier/spawn.h"
#include "stages/region/pad_proxy.h"
#include "stages/region/prepare_proxy.h"

#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace scales {

//! Input bytes by path (a checkpoint's: graph/checkpoint.h), for the hash
//! of a config whose input files need not be on this machine.
using HeldInputs = std::map<std::string, std::string_view>;

//! The report's `config`: the file, config_hash and the effective config.
Json config_section(const Config& config, const HeldInputs* held = nullptr);

//! The program (name, version), the config (config_section, or
//! `*config_section` when given: a sharded job's), the seed and the thread count.
Json report_header(const Config& config, int threads, const Json* config_section = nullptr);

//! The effective config: every key with the value the run uses, after --set
//! and the defaults, in the config's own layout (configs/README.md); input
//! paths resolved; `lateral_line` is given as the one-entry `lateral_lines`.
Json config_json(const Config& config);

//! Identifies what a run makes: FNV-1a 64 (16 hex digits) of the effective
//! config (config_json) less `threads`, and of every input file's bytes
//! (run_inputs: mesh, growth-region, sizing, lateral-line and proxy files).
//! The config file's own bytes are not in it: its comments do not count.
//! An input that is not a readable regular file is left out (the run's
//! reader refuses it).
std::string config_hash(const Config& config, const HeldInputs* held = nullptr);

// load, growth, sites, field, cvt, regions (paper 3, 3.1-3.3, 6)
Json topology_json(const Topology& topology);
Json proxies_json(const std::vector<PreparedProxy>& proxies);
Json growth_json(int input_growth_faces, const TriMesh& surface, const RefineResult& refined);
Json sites_json(const SpawnResult& spawned, std::size_t total_sites);
Json sizing_json(const char* kind, const SizingField& sizing, std::size_t sites, double hexagonal_sites);
Json field_json(const SiteGraph& graph, const FieldResult& site_level, const SurfaceField& surface_level,
                std::size_t held_vertices);
Json cvt_json(const CvtResult& cvt);
Json regions_json(const Regions& regions, const RegionsResult& result, int split_edges, int centre_vertices);

//! What the padding of one proxy's skirt measured and did (graph/barrier_stages.cpp).
struct ProxyPadding {
  int id = 0;
  std::string name;
  double clearance = 0;       //!< the skirt's clearance before (footprint_clearance)
  int regions_measured = 0;   //!< regions flattened and fitted to find the reach
  double needed_radius = 0;   //!< the radius padded to (1.02 x the reach, capped)
  PadResult pad;
};
Json padding_json(const std::vector<ProxyPadding>& padding);

//! The bare regions: {"bare", "fraction", "by_stage": {...}, "causes": [...], "lateral": {...}}.
Json bare_json(const FailureSummary& summary);

//! The "scales" section: counts, the bare regions (summary and list, each
//! with its cause and likely fix), the region phase's figures.
Json scales_json(const AssemblyFigures& out, const ResolveOutcome& resolved, const RegionPhaseFigures& figures,
                 const FailureSummary& bare, const std::vector<RegionFailure>& failures);

//! The seeded variation of a run (proxies.variation and the seed its draws
//! come from): {"height", "size", "rotation_deg", "tilt_deg", "seed"}
//! (the seed in decimal, as a string: exact for any 64-bit value).
Json variation_json(const VariationSpec& variation, std::uint64_t seed);

//! The "intersections" section: the detection, every round, the fallback.
Json intersections_json(const ResolveOutcome& outcome);

//! The validation figures of the output mesh.
Json validation_json(const MeshValidation& validation);

//! The triangles' smallest angles (engine/mesh/quality.h).
Json angles_json(const AngleFigures& angles);

}  // namespace scales
