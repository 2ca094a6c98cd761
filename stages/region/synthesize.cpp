//! The per-region chain (paper 4, 4.1, 4.2), timed step by step.

#include "stages/region/synthesize.h"

#include <chrono>

namespace scales {
namespace {

//! Adds the time since construction to *slot on destruction (when slot is set).
class StepTimer {
public:
  explicit StepTimer(double* slot) : slot_(slot), start_(std::chrono::steady_clock::now()) {}
  ~StepTimer() {
    if (slot_) *slot_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  StepTimer(const StepTimer&) = delete;
  StepTimer& operator=(const StepTimer&) = delete;

private:
  double* slot_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

ScalePatch synthesize_region(const TriMesh& surface, const Region& region, const PreparedProxy& proxy,
                             const SynthesisParams& params, StageTimes* times) {
  auto slot = [&](double StageTimes::*m) { return times ? &(times->*m) : nullptr; };
  FlatRegion flat;
  {
    StepTimer t(slot(&StageTimes::flatten));
    flat = flatten(surface, region, params.flatten);
  }
  FitResult fitted;
  {
    StepTimer t(slot(&StageTimes::fit));
    fitted = fit(proxy, flat, params.fit);
  }
  ScaleMesh cut_mesh;
  {
    StepTimer t(slot(&StageTimes::cut));
    cut_mesh = cut(proxy, flat, fitted.similarity, params.cut);
  }
  ScaleMesh stitched;
  {
    StepTimer t(slot(&StageTimes::stitch));
    stitched = stitch(cut_mesh, flat, fitted.similarity, params.stitch);
  }
  StepTimer t(slot(&StageTimes::deform));
  return deform(stitched, flat, fitted.similarity, proxy, params.deform);
}

}  // namespace scales
