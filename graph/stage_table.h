#pragma once
//! The barrier stages of a run (paper section 3, each on the whole surface),
//! in run order, written once: the flow graph's barrier nodes, run_squamation,
//! --stop-after and the report's stage list all read this table.

#include <array>
#include <string_view>

namespace scales {

struct RunState;

struct BarrierStage {
  const char* name;             //!< as --stop-after and the report name it
  void (*run)(RunState&);       //!< fills its part of the state (graph/barrier_stages.cpp)
  double progress_at;           //!< share of the whole run done when it ends
};

inline constexpr int kBarrierStageCount = 6;
//! load, growth, sites, field, cvt, regions.
extern const std::array<BarrierStage, kBarrierStageCount> kBarrierStages;

//! The share of the run done when the region phase ends (it starts at the
//! last barrier's progress_at); the post stages share the rest.
inline constexpr double kRegionPhaseDone = 0.90;
//! The share done when the output has been validated.
inline constexpr double kValidationDone = 0.95;

//! Whether `name` is a barrier stage (what --stop-after accepts).
bool is_barrier_stage(std::string_view name);

}  // namespace scales
