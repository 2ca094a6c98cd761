#pragma once
//! The data of one run, filled stage by stage. The barrier stages write it in
//! order; the region stages only read it (const), each its own region.

#include "engine/config/config.h"
#include "engine/core/scale_types.h"
#include "engine/core/sizing_field.h"
#include "engine/core/squamation.h"
#include "engine/core/surface_field.h"
#include "engine/io/mesh_io.h"
#include "engine/io/output_files.h"
#include "engine/system/interrupt.h"
#include "engine/mesh/surface_query.h"
#include "engine/mesh/topology.h"
#include "graph/json.h"
#include "graph/pipeline.h"
#include "graph/progress.h"
#include "graph/stage_table.h"
#include "stages/barrier/resource_estimate.h"

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace scales {

struct RunState {
  RunState(const Config& c, const RunOptions& o, const PipelineHooks& h)
      : config(c), options(o), hooks(h), progress(o.progress) {}

  const Config& config;
  const RunOptions& options;
  const PipelineHooks& hooks;
  Progress progress;                   //!< stderr progress of the whole run
  Json report = Json::object();        //!< per-stage figures, in stage order
  Json timings = Json::object();       //!< per-stage wall seconds
  bool stopped = false;                //!< --stop-after reached: later stages do nothing
  bool barriers_only = false;          //!< prepare: the graph ends after the barrier stages
  //! grow: the regions of the shard the region phase synthesises (ascending);
  //! empty: every region.
  std::vector<int> shard;
  const char* current_stage = "setup"; //!< for the report of a failed run (a static name)
  //! Names the stage now running, for the report of a failed run and for
  //! the one the interrupt watchdog writes.
  void enter_stage(const char* name) {
    current_stage = name;
    set_interrupt_stage(name);
  }
  OutputFiles outputs;                 //!< every file the run writes (plan_outputs), staged until the end

  // load
  MeshData input;
  Topology input_topology;
  std::vector<PreparedProxy> proxies;  //!< indexed by ProxyRole
  // growth
  ResourceEstimate estimate;           //!< made before the refinement (graph/resource_check.h)
  TriMesh surface;                     //!< the refined surface the squamation runs on
  std::vector<char> growth_faces;      //!< per face of `surface`
  std::unique_ptr<SurfaceQuery> query; //!< over `surface`
  std::vector<double> refined_scale;   //!< sizing (section 6): the factor the refinement used, per
                                       //!< vertex of `surface`; empty without a sizing field
  // sites
  std::vector<LateralLine> lines;
  std::vector<Site> sites;
  SizingField sizing;                  //!< per vertex of `surface`; inactive with kind none
  // field
  SurfaceField field;
  // cvt
  VoronoiColoring coloring;            //!< the colouring of the final sites
  // regions
  Regions regions;
};

//! Runs a barrier stage body when the run has not stopped yet; times it,
//! checks for a signal, and honours --stop-after.
void run_barrier_stage(RunState& state, const char* name, const std::function<void()>& body);

// The barrier stages (graph/barrier_stages.cpp, listed in kBarrierStages), each
// filling its part of the state.
void load_stage(RunState& state);
void growth_stage(RunState& state);
void sites_stage(RunState& state);
void field_stage(RunState& state);
void cvt_stage(RunState& state);
void regions_stage(RunState& state);

//! Frees what only the barrier stages read (the input mesh, the refined
//! surface and its query, the lines, sites, sizing, field and colouring),
//! keeping the regions, the proxies and the input's topology, all that the
//! region phase and the post stages use. The graph calls it when the region
//! phase starts, so the scales fill memory the barriers used instead of
//! fresh pages.
void release_barrier_data(RunState& state);

//! The barrier stages in order (kBarrierStages), outside the graph: the squamation of the
//! config, for tests and benchmarks that inspect or time what they hand on.
void run_squamation(RunState& state);

//! The model-space polylines of lateral line `i` of the config (a stroke is
//! projected through `query`); `dropped` receives the stroke points that missed.
std::vector<std::vector<Vec3d>> lateral_polylines(const Config& config, std::size_t i, const SurfaceQuery& query,
                                                  int* dropped);

//! The surface vertices held by the second level of the field (paper 3.2):
//! those nearest to every lateral line, with the line's direction at each.
struct HeldVertices {
  std::vector<int> vertices;
  std::vector<Vec3d> directions;
};
HeldVertices lateral_held_vertices(const RunState& state);

}  // namespace scales
