#include "graph/region_chain.h"

#include "stages/region/intersections.h"

#include "engine/core/scale_random.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace scales {
namespace {

//! Adds the wall time of its scope to *slot (when slot is set), also when the scope throws.
class StepClock {
public:
  explicit StepClock(double* slot) : slot_(slot), start_(std::chrono::steady_clock::now()) {}
  ~StepClock() {
    if (slot_) *slot_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  StepClock(const StepClock&) = delete;
  StepClock& operator=(const StepClock&) = delete;

private:
  double* slot_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

SynthesisParams synthesis_params(const Config& config) {
  SynthesisParams params;
  params.variation = config.proxies.variation;
  params.seed = config.seed;
  params.fit.iterations = config.proxies.fit_iterations;
  params.stitch.shrink = config.proxies.stitch_shrink;
  // The cut sizes its band after the stitch's strip, (1 - shrink) R wide; the
  // fit leaves that much more room between the raised part and the boundary
  // (ring 2 lies there), up to what the skirt padding allows for (1.15 reach,
  // stages/region/pad_proxy.h): a raised part within the strip folds the
  // moved faces, the strip narrows there and its faces become slivers.
  params.cut.strip_inset = 1 - config.proxies.stitch_shrink;
  params.fit.margin = std::min(0.09, params.fit.margin + 1.3 * params.cut.strip_inset);
  return params;
}

double StepTimes::total() const {
  double sum = 0;
  for (double s : seconds) sum += s;
  return sum;
}

StepTimes& StepTimes::operator+=(const StepTimes& other) {
  for (int s = 0; s < kRegionSteps; ++s) seconds[s] += other.seconds[s];
  return *this;
}

std::vector<float> normalised_heights(const ScaleMesh& stitched, const ScalePatch& patch) {
  double top = 0;
  for (const Vec3d& p : stitched.points) top = std::max(top, p[2]);
  std::vector<float> height(patch.points.size(), 0.0f);
  if (!(top > 0)) return height;
  for (std::size_t i = 0; i < height.size() && i < stitched.points.size(); ++i)
    if (patch.global_id[i] < 0) height[i] = static_cast<float>(std::clamp(stitched.points[i][2] / top, 0.0, 1.0));
  return height;
}

ScaleInstance scale_instance(const FlatRegion& flat, const Similarity2& placement) {
  // The proxy's origin q = 0 is at uv = placement.invert(0) in the tangent
  // plane of the site; a proxy unit is 1 / scale model units.
  const Vec2d origin_uv = placement.invert(Vec2d(0, 0));
  ScaleInstance instance;
  instance.position = flat.origin + origin_uv[0] * flat.frame.ox + origin_uv[1] * flat.frame.oy;
  instance.frame = flat.frame;
  instance.pscale = 1.0 / placement.scale;
  return instance;
}

ScaleVariation scale_variation(const VariationSpec& spec, std::uint64_t seed, int region) {
  constexpr double kRadians = M_PI / 180;
  ScaleVariation v;
  if (spec.rotation_deg > 0)
    v.rotation_rad = spec.rotation_deg * kRadians * scale_symmetric(seed, region, ScaleDraw::rotation);
  if (spec.size > 0) v.size_factor = 1 - spec.size * scale_uniform(seed, region, ScaleDraw::size);
  if (spec.height > 0) v.height_factor = 1 + spec.height * scale_symmetric(seed, region, ScaleDraw::height);
  if (spec.tilt_deg > 0) v.tilt_rad = spec.tilt_deg * kRadians * scale_symmetric(seed, region, ScaleDraw::tilt);
  return v;
}

Frame turned_frame(const Frame& frame, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Frame turned;
  turned.ox = c * frame.ox + s * frame.oy;
  turned.oy = c * frame.oy - s * frame.ox;
  turned.oz = frame.oz;
  return turned;
}

void run_region_step(RegionStep step, const RegionInputs& in, RegionJob& job) {
  // A handful of hashes: cheaper than carrying the draws from step to step.
  const ScaleVariation var = in.params.variation.active()
                                 ? scale_variation(in.params.variation, in.params.seed, in.region.id)
                                 : ScaleVariation{};
  switch (step) {
    case RegionStep::flatten:
      job.flat = var.rotation_rad != 0
                     ? flatten(in.surface, in.region, turned_frame(in.region.site.frame, var.rotation_rad),
                               in.params.flatten)
                     : flatten(in.surface, in.region, in.params.flatten);
      break;
    case RegionStep::fit:
      if (var.size_factor != 1) {
        FitParams params = in.params.fit;
        params.footprint_factor *= var.size_factor;  // the resolution may have shrunk it already
        job.placement = fit(in.proxy, job.flat, params).similarity;
      } else {
        job.placement = fit(in.proxy, job.flat, in.params.fit).similarity;
      }
      break;
    case RegionStep::cut:
      job.cut_proxy = cut(in.proxy, job.flat, job.placement, in.params.cut);
      break;
    case RegionStep::stitch:
      job.stitched = stitch(job.cut_proxy, job.flat, job.placement, in.params.stitch);
      job.cut_proxy = ScaleMesh{};
      break;
    case RegionStep::deform: {
      DeformParams params = in.params.deform;
      params.height_scale *= var.height_factor;
      if (var.tilt_rad != 0) params.tilt_rad = var.tilt_rad;
      job.patch = deform(job.stitched, job.flat, job.placement, in.proxy, params);
      job.patch.region_id = job.region_id;
      job.patch.proxy_id = static_cast<std::uint8_t>(in.proxy.id);
      job.patch.height = normalised_heights(job.stitched, job.patch);
      job.patch.instance = scale_instance(job.flat, job.placement);
      job.patch.height_factor = var.height_factor;
      job.patch.tilt_rad = var.tilt_rad;
      // The intersection detection's certificate, here in the parallel
      // region task rather than in the post stage.
      job.patch.certified_embedded = scale_embedding(job.patch);
      break;
    }
  }
}

ScalePatch synthesize_region(const TriMesh& surface, const Region& region, const PreparedProxy& proxy,
                             const SynthesisParams& params, StepTimes* times) {
  const RegionInputs in{surface, region, proxy, params};
  RegionJob job;
  job.region_id = region.id;
  for (RegionStep step : kRegionStepOrder) {
    const StepClock clock(times ? &(*times)[step] : nullptr);
    run_region_step(step, in, job);
  }
  return std::move(job.patch);
}

}  // namespace scales
