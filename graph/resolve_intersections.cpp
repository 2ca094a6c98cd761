// Intersections between scales: per-scale detection, then rounds of lowering
// and re-synthesis, then the surface fallback (see resolve_intersections.h).

#include "graph/resolve_intersections.h"

#include "engine/core/region_error.h"
#include "engine/system/interrupt.h"
#include "graph/region_chain.h"
#include "stages/region/intersections.h"

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <tuple>

namespace scales {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

//! Summary figures of a record set, for the report.
PairFigures pair_figures(const std::vector<IntersectionRecord>& records) {
  std::int64_t face_pairs = 0, within = 0, surface = 0;
  int scale_pairs = 0, surface_pairs = 0, self_scales = 0;
  std::vector<int> scales;
  for (const auto& r : records) {
    face_pairs += r.face_pairs;
    scales.push_back(r.scale);
    if (r.other == r.scale) {
      within += r.face_pairs;
      ++self_scales;
    } else if (r.other == kKeptSurface) {
      surface += r.face_pairs;
      ++surface_pairs;
    } else {
      ++scale_pairs;
      scales.push_back(r.other);
    }
  }
  std::sort(scales.begin(), scales.end());
  scales.erase(std::unique(scales.begin(), scales.end()), scales.end());
  return PairFigures{face_pairs, static_cast<int>(scales.size()), scale_pairs, self_scales, within, surface_pairs,
                     surface};
}

//! The scales in some record, ascending.
std::vector<int> involved_scales(const std::vector<IntersectionRecord>& records) {
  std::vector<int> out;
  for (const auto& r : records) {
    out.push_back(r.scale);
    if (r.other >= 0) out.push_back(r.other);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::int64_t face_pairs_of(const std::vector<IntersectionRecord>& records) {
  std::int64_t n = 0;
  for (const auto& r : records) n += r.face_pairs;
  return n;
}

//! The scales one pass of the final fallback takes back, with what each
//! still intersects: a scale that intersects itself or the kept surface; of
//! two intersecting scales, only the one in more intersecting face pairs
//! (the larger id on a tie), since that alone may clear the pair (the next
//! pass sees).
std::map<int, std::string> fallback_choice(const std::vector<IntersectionRecord>& records) {
  std::map<int, std::int64_t> weight;  // face pairs per scale, over all its records
  for (const auto& r : records) {
    weight[r.scale] += r.face_pairs;
    if (r.other >= 0 && r.other != r.scale) weight[r.other] += r.face_pairs;
  }
  std::map<int, std::string> chosen;  // scale -> what it still intersects
  auto what = [](int other, std::int64_t pairs) {
    return (other == kKeptSurface ? std::string("the kept surface") : "scale " + std::to_string(other)) + " (" +
           std::to_string(pairs) + " face pairs)";
  };
  for (const auto& r : records) {
    if (r.other == r.scale) {
      chosen.emplace(r.scale, "itself (" + std::to_string(r.face_pairs) + " face pairs)");
    } else if (r.other == kKeptSurface) {
      chosen.emplace(r.scale, what(r.other, r.face_pairs));
    }
  }
  for (const auto& r : records) {
    if (r.other < 0 || r.other == r.scale || chosen.count(r.scale) || chosen.count(r.other)) continue;
    const bool first = weight[r.scale] > weight[r.other] || (weight[r.scale] == weight[r.other] && r.scale > r.other);
    chosen.emplace(first ? r.scale : r.other, what(first ? r.other : r.scale, r.face_pairs));
  }
  return chosen;
}

//! How the resolution synthesises a scale again.
struct Resynthesis {
  double height = 1.0;     //!< DeformParams::height_scale (times the variation's)
  double lift = 1.0;       //!< DeformParams::overhang_lift
  bool pin_skirt = false;  //!< DeformParams::pin_skirt
  double footprint = 1.0;  //!< on FitParams::footprint_factor
};

//! Region r's chain again with the changes of `how`. `params` carries the
//! seeded variation, which run_region_step draws from r alone: the scale
//! keeps its turn, size and tilt, and how.height multiplies its varied
//! height (the patch's height_factor stays the variation's).
ScalePatch synthesize_again(const RunState& state, const SynthesisParams& base, int r, const Resynthesis& how) {
  SynthesisParams params = base;
  params.deform.height_scale = how.height;
  params.deform.overhang_lift = how.lift;
  params.deform.pin_skirt = how.pin_skirt;
  params.fit.footprint_factor *= how.footprint;
  const Region& region = state.regions[r];
  return synthesize_region(state.regions.surface, region, state.proxies[region.proxy], params);
}

//! `again(r)` for every region r of `regions`, in parallel: each new scale
//! in `out`, or, where `again` threw, nothing and the error in `errors`.
template <class Again>
void synthesize_each(const std::vector<int>& regions, Again again, std::vector<std::optional<ScalePatch>>& out,
                     std::vector<std::string>& errors) {
  out.assign(regions.size(), std::nullopt);
  errors.assign(regions.size(), std::string());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, regions.size(), 1),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t i = range.begin(); i != range.end(); ++i) {
                        try {
                          out[i] = again(regions[i]);
                        } catch (const std::exception& e) {
                          errors[i] = e.what();
                        }
                      }
                    });
}

//! An axis-aligned box (closed) for the "which scales are near" test.
struct Aabb {
  Vec3d lo{std::numeric_limits<double>::infinity()}, hi{-std::numeric_limits<double>::infinity()};
  void add(const Vec3d& p) {
    lo.minimize(p);
    hi.maximize(p);
  }
  bool overlaps(const Aabb& o) const {
    for (int k = 0; k < 3; ++k)
      if (hi[k] < o.lo[k] || o.hi[k] < lo[k]) return false;
    return true;
  }
};

//! The run's state during the resolution: the scales (through the assembler),
//! the current intersecting pairs, and the figures of the report.
class Resolver {
public:
  Resolver(const RunState& state, MeshAssembler& assembler)
      : state_(state), regions_(state.regions), assembler_(assembler),
        n_(static_cast<int>(state.regions.size())), patches_(n_), height_(n_, 1.0), lift_(n_, 1.0), footprint_(n_, 1.0),
        params_(synthesis_params(state.config)) {
    for (int r = 0; r < n_; ++r) patches_[r] = assembler_.patch(r);
    // ScalePatch::height is proxy z over the scale's highest, the proxy's.
    for (const PreparedProxy& proxy : state.proxies) {
      double top = 0;
      for (const Vec3d& q : proxy.points) top = std::max(top, q[2]);
      overhang_height_.push_back(top > 0 ? proxy.reach_above / top : std::numeric_limits<double>::infinity());
    }
  }

  //! Detection over every scale.
  void detect_all() {
    const auto start = Clock::now();
    const IntersectionResult result = detect_intersections(regions_, patches_, {}, &boxes_);
    detect_seconds_ += seconds_since(start);
    first_detect_seconds_ = detect_seconds_;
    face_tests_ += result.face_tests;
    scales_embedded_ = result.scales_embedded;
    scales_embedded_by_sheets_ = result.scales_embedded_by_sheets;
    pairs_embedded_ = result.pairs_embedded;
    pairs_embedded_by_parts_ = result.pairs_embedded_by_parts;
    records_ = result.records;
  }

  const std::vector<IntersectionRecord>& records() const { return records_; }

  //! One lifting round, before any lowering: of every pair of two scales,
  //! the one that lies over the other (covering), when it is imbricate (its
  //! proxy has a reach_above), is synthesised again with the height of its
  //! overhang above reach_above multiplied by `factor` more
  //! (DeformParams::overhang_lift), up to `max_lift`. Lowering such a scale
  //! would press its free rear into the neighbour it lies over; the lift
  //! moves the rear away from it and leaves the anchored part, the skirt
  //! and the welded rim where they were. A scale that a lift makes
  //! intersect itself is not lifted again. Returns lifted = 0 when no
  //! scale's lift grew: each round either raises a lift towards max_lift
  //! or refuses a scale, so the rounds end.
  LiftRound lift_round(int round, double factor, double max_lift) {
    std::vector<int> involved;
    for (const IntersectionRecord& rec : records_) {
      if (rec.other < 0 || rec.other == rec.scale) continue;
      const int r = covering(rec.scale, rec.other);
      if (std::isfinite(proxy_of(r).reach_above) && lift_[r] < max_lift && !lift_refused_.count(r))
        involved.push_back(r);
    }
    std::sort(involved.begin(), involved.end());
    involved.erase(std::unique(involved.begin(), involved.end()), involved.end());
    const double detect_before = detect_seconds_;
    const AdjustOutcome done = adjust(
        involved, [&](int r) { return std::min(max_lift, lift_[r] * factor); },
        [&](int r, double lift) {
          Resynthesis how = current(r);
          how.lift = lift;
          return how;
        },
        lift_, "overhang lift", &lift_refused_);
    LiftRound out{round, 1.0, done.kept, done.failed,
                  round_outcome(done.synthesize_seconds, detect_seconds_ - detect_before)};
    for (int r : involved) out.overhang_lift = std::max(out.overhang_lift, lift_[r]);
    return out;
  }

  //! The scales a lowering round lowers: every scale in a pair, except the
  //! imbricate ones (their proxy has a reach_above), unless the pair is with
  //! the kept surface. Lowering an imbricate scale that lies over another
  //! would press its free rear into it (it was lifted instead); lowering the
  //! one under it presses its front up under the same overhang all the same
  //! (each round on the shingle fish cleared a scale or two of a hundred), and
  //! lowering one that intersects itself squashes its thin plate onto itself
  //! (its thickness scales with the height): the shrink rounds clear both,
  //! at full height.
  std::vector<int> to_lower() const {
    std::vector<int> out;
    const auto imbricate = [&](int r) { return std::isfinite(proxy_of(r).reach_above); };
    for (const IntersectionRecord& rec : records_) {
      if (rec.other < 0) {
        out.push_back(rec.scale);
        continue;
      }
      for (const int r : {rec.scale, rec.other})
        if (!imbricate(r)) out.push_back(r);
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  //! Of two intersecting scales, the one that lies over the other: the one
  //! whose overhang leans towards the other's site (lean), by the larger
  //! projection of the other's offset; `a` on a tie.
  int covering(int a, int b) const {
    const Vec3d pa = regions_[a].site.position, pb = regions_[b].site.position;
    const double towards_b = OpenMesh::dot(pb - pa, lean(a)), towards_a = OpenMesh::dot(pa - pb, lean(b));
    return towards_b >= towards_a ? a : b;
  }

  //! Unit direction from region r's site to the centroid of its overhang
  //! (the points above its proxy's reach_above: a shingle's free rear, a
  //! roof tile's free edge), or of its points weighted by height when it has
  //! none; 0 when the scale is flat.
  Vec3d lean(int r) const {
    const ScalePatch& p = *patches_[r];
    if (p.height.size() != p.points.size()) return Vec3d(0, 0, 0);
    const double over = overhang_height_[regions_[r].proxy];  // in ScalePatch::height's units
    Vec3d c(0, 0, 0);
    double w = 0;
    for (std::size_t i = 0; i < p.points.size(); ++i)
      if (p.height[i] > over) c += p.points[i], w += 1;
    if (w == 0)
      for (std::size_t i = 0; i < p.points.size(); ++i) {
        c += static_cast<double>(p.height[i]) * p.points[i];
        w += p.height[i];
      }
    if (!(w > 0)) return Vec3d(0, 0, 0);
    const Vec3d d = c / w - regions_[r].site.position;
    const double len = d.norm();
    return len > 0 ? d / len : Vec3d(0, 0, 0);
  }

  //! One lowering round: every scale in a pair synthesised again, lower.
  LoweringRound lower_round(int round, double factor) {
    const std::vector<int> involved = to_lower();
    const double detect_before = detect_seconds_;
    const AdjustOutcome done = adjust(
        involved, [&](int r) { return height_[r] * factor; },
        [&](int r, double height) {
          Resynthesis how = current(r);
          how.height = height;
          return how;
        },
        height_, "height factor");
    return LoweringRound{round, std::pow(factor, round), done.kept, done.failed,
                         round_outcome(done.synthesize_seconds, detect_seconds_ - detect_before)};
  }

  //! What adjust() did.
  struct AdjustOutcome {
    int kept = 0, failed = 0, reverted = 0;  //!< changed and kept; taken back; put back as they were
    double synthesize_seconds = 0;
  };

  //! Every scale r of `involved` synthesised again (in parallel) by
  //! how(r, next(r)) and kept with value[r] = next(r), without waiting for
  //! the pair to clear (the next round goes on from there). A scale that
  //! the change makes intersect itself (a thin plate pressed onto its own
  //! skirt) keeps its previous scale and value: its neighbour's change may
  //! clear their pair instead. One whose synthesis fails keeps its surface
  //! patch.
  template <class Next, class How>
  AdjustOutcome adjust(const std::vector<int>& involved, Next next, How how, std::vector<double>& value,
                       const char* what, std::set<int>* refused = nullptr) {
    throw_if_interrupted("intersections");
    const std::vector<char> self_before = self_intersecting();
    const auto start = Clock::now();
    std::vector<std::optional<ScalePatch>> changed_scales;
    std::vector<std::string> errors;
    synthesize_each(involved, [&](int r) { return synthesize(r, how(r, next(r))); }, changed_scales, errors);
    AdjustOutcome out;
    out.synthesize_seconds = seconds_since(start);
    synthesize_seconds_ += out.synthesize_seconds;

    std::vector<char> changed(n_, 0);
    std::vector<int> gone;
    std::vector<std::tuple<int, ScalePatch, double>> before;  // to put back where the change folds the scale
    for (std::size_t i = 0; i < involved.size(); ++i) {
      const int r = involved[i];
      if (changed_scales[i]) {
        before.emplace_back(r, *patches_[r], value[r]);
        value[r] = next(r);
        assembler_.replace(std::move(*changed_scales[i]));
        changed[r] = 1;
      } else {
        take_back(r, std::string("synthesis at ") + what + " " + std::to_string(next(r)) + " failed: " + errors[i]);
        gone.push_back(r);
        ++out.failed;
      }
    }
    for (int r : involved) patches_[r] = assembler_.patch(r);
    update(changed, gone);
    const std::vector<char> self_after = self_intersecting();
    std::vector<char> reverted(n_, 0);
    bool any = false;
    for (auto& [r, patch, old] : before) {
      if (self_before[r] || !self_after[r]) continue;
      value[r] = old;
      assembler_.replace(std::move(patch));
      patches_[r] = assembler_.patch(r);
      reverted[r] = 1;
      any = true;
      ++out.reverted;
      if (refused) refused->insert(r);
    }
    if (any) update(reverted, {});
    out.kept = static_cast<int>(involved.size()) - out.failed - out.reverted;
    return out;
  }

  //! Whether a scale still in a pair was lowered.
  bool any_lowered_in_pair() const {
    for (const int r : involved_scales(records_))
      if (height_[r] < 1.0) return true;
    return false;
  }

  //! Per scale: it is in a record with itself.
  std::vector<char> self_intersecting() const {
    std::vector<char> self(n_, 0);
    for (const IntersectionRecord& rec : records_)
      if (rec.other == rec.scale) self[rec.scale] = 1;
    return self;
  }

  //! The rounds after the lowering: every scale still in a pair is
  //! synthesised again with its flat skirt held on the surface
  //! (DeformParams::pin_skirt), first at full height, then (for those still
  //! in a pair) at the height the lowering reached; lowering does not clear a
  //! skirt that folds where the surface bends strongly within its region,
  //! this does. A scale whose synthesis fails keeps its last scale for the
  //! fallback passes. With the shell deformation (whose skirt lies on the
  //! surface's base already) the full-height round retries each scale at
  //! its own height once its neighbours have been lowered.
  //! `lowered_only`: only the scales the lowering lowered (under the shell,
  //! the full-height round would synthesise the others as they are).
  SkirtPinRound pin_round(bool full_height, bool lowered_only) {
    const RetryOutcome done = retry(
        [&](int r) { return !lowered_only || height_[r] < 1.0; },
        [&](int r) {
          Resynthesis how = current(r);
          if (full_height) how.height = 1.0;
          how.pin_skirt = true;
          return synthesize(r, how);
        },
        [&](int r) {
          if (full_height) height_[r] = 1.0;
          pinned_.insert(r);
        });
    return SkirtPinRound{full_height, done.kept, done.outcome};
  }

  //! A round before the fallback (resolve.shrink_rounds of them, each
  //! footprint kShrinkFootprint times the last): every scale still in a
  //! pair is synthesised again with its footprint shrunk by `footprint`
  //! (the fit's FitParams::footprint_factor: a smaller scale in the same
  //! cell, its skirt wider) at full height, and kept so where that clears
  //! it. Full height, not the lowered one: the scales left here mostly
  //! intersect themselves where the surface bends strongly under them, and
  //! lowering squashes a thin plate onto itself (its thickness scales with
  //! the height), while a smaller footprint has less of the bend under it.
  //! Issue 13 asks for the smaller scale before the bare region.
  ShrinkRound shrink_round(double footprint) {
    const RetryOutcome done = retry(
        [](int) { return true; },
        [&](int r) {
          Resynthesis how = current(r);
          how.height = 1.0;
          how.footprint = footprint;
          return synthesize(r, how);
        },
        [&](int r) {
          height_[r] = 1.0;
          footprint_[r] = footprint;
        });
    return ShrinkRound{footprint, done.kept, done.outcome};
  }

  //! What retry() kept, and the round's figures.
  struct RetryOutcome {
    int kept = 0;
    RoundOutcome outcome;
  };

  //! Every scale still in a pair that `which` takes synthesised again by
  //! `again` (in parallel; one whose synthesis fails keeps its last scale),
  //! detected, and kept only where it is then in no pair (`on_kept` notes
  //! it); the others are put back as they were.
  template <class Which, class Again, class OnKept>
  RetryOutcome retry(Which which, Again again, OnKept on_kept) {
    throw_if_interrupted("intersections");
    std::vector<int> involved = involved_scales(records_);
    involved.erase(std::remove_if(involved.begin(), involved.end(), [&](int r) { return !which(r); }), involved.end());
    const double detect_before = detect_seconds_;
    const auto start = Clock::now();
    std::vector<std::optional<ScalePatch>> candidate;
    std::vector<std::string> errors;  // such a scale keeps its last one
    synthesize_each(involved, again, candidate, errors);
    const double synthesize_time = seconds_since(start);
    synthesize_seconds_ += synthesize_time;
    std::vector<char> changed(n_, 0);
    std::vector<std::pair<int, ScalePatch>> before;  // to put back where the new scale does not clear the pair
    for (std::size_t i = 0; i < involved.size(); ++i) {
      if (!candidate[i]) continue;
      const int r = involved[i];
      before.emplace_back(r, *patches_[r]);
      assembler_.replace(std::move(*candidate[i]));
      patches_[r] = assembler_.patch(r);
      changed[r] = 1;
    }
    update(changed, {});
    // Kept only where the scale is then in no pair, so that the scales it
    // does not clear stay as they were.
    const std::vector<int> still = involved_scales(records_);
    std::vector<char> reverted(n_, 0);
    int count = 0;
    for (auto& [r, patch] : before) {
      if (std::binary_search(still.begin(), still.end(), r)) {
        assembler_.replace(std::move(patch));
        patches_[r] = assembler_.patch(r);
        reverted[r] = 1;
      } else {
        on_kept(r);
        ++count;
      }
    }
    if (std::find(reverted.begin(), reverted.end(), 1) != reverted.end()) update(reverted, {});
    return RetryOutcome{count, round_outcome(synthesize_time, detect_seconds_ - detect_before)};
  }

  //! One pass of the final fallback (fallback_choice): returns how many
  //! were taken back. The reason says what was tried on the scale: how far
  //! its overhang was lifted, how far it was lowered, and the footprint
  //! rounds (`shrink_rounds` of them).
  int fallback_pass(int shrink_rounds) {
    std::vector<int> gone;
    for (const auto& [r, reason] : fallback_choice(records_)) {
      std::string tried = height_[r] < 1.0 ? fmt::format(" lowered to {:.3g} of its height", height_[r])
                                           : std::string(" at full height");
      if (lift_[r] > 1.0) tried += fmt::format(" after its overhang was lifted {:.3g}x above reach_above", lift_[r]);
      if (shrink_rounds > 0)
        tried += fmt::format(" {} {} smaller-footprint rounds", lift_[r] > 1.0 ? "and" : "after", shrink_rounds);
      take_back(r, "still intersects " + reason + tried);
      gone.push_back(r);
    }
    update(std::vector<char>(n_, 0), gone);
    return static_cast<int>(gone.size());
  }

  //! Fills the outcome's figures from the resolver's final state.
  void finish(ResolveOutcome& out) const {
    out.detected = true;
    out.face_pairs_left = face_pairs_of(records_);
    out.flattened = static_cast<int>(flattened_.size());
    std::map<int, int> by_rounds;  // times lowered -> kept scales
    for (int r = 0; r < n_; ++r) {
      if (!patches_[r] || height_[r] == 1.0) continue;
      ++out.lowered;
      ++by_rounds[static_cast<int>(std::lround(std::log(height_[r]) / std::log(state_.config.resolve.height_factor)))];
      out.min_height_factor = std::min(out.min_height_factor, height_[r]);
    }
    for (const auto& [k, count] : by_rounds)
      out.height_factors.emplace_back(std::pow(state_.config.resolve.height_factor, k), count);
    out.skirt_pinned = static_cast<int>(
        std::count_if(pinned_.begin(), pinned_.end(), [&](int r) { return patches_[r] != nullptr; }));
    for (int r = 0; r < n_; ++r)
      if (patches_[r] && footprint_[r] < 1.0) out.shrunk_regions.push_back(r);
    out.footprint_shrunk = static_cast<int>(out.shrunk_regions.size());
    out.flattened_regions = flattened_;
    out.heights = height_;
    out.lifts = lift_;
    out.footprints = footprint_;
    for (int r = 0; r < n_; ++r) {
      if (!patches_[r] || lift_[r] == 1.0) continue;
      ++out.lifted;
      out.max_overhang_lift = std::max(out.max_overhang_lift, lift_[r]);
    }
    out.face_tests = face_tests_;
    out.scales_certified_embedded = scales_embedded_;
    out.scales_certified_by_sheets = scales_embedded_by_sheets_;
    out.pairs_certified_embedded = pairs_embedded_;
    out.pairs_certified_by_skins = pairs_embedded_by_parts_;
    out.first_detect_seconds = first_detect_seconds_;
    out.detect_seconds = detect_seconds_;
    out.synthesize_seconds = synthesize_seconds_;
  }

private:
  //! The pairs left after a round, with the round's synthesis and detection times.
  RoundOutcome round_outcome(double synthesize_seconds, double detect_seconds) const {
    return RoundOutcome{face_pairs_of(records_), static_cast<int>(involved_scales(records_).size()),
                        synthesize_seconds, detect_seconds};
  }

  const PreparedProxy& proxy_of(int r) const { return state_.proxies[regions_[r].proxy]; }

  //! How scale r is now: its height, overhang lift and footprint, its skirt free.
  Resynthesis current(int r) const { return Resynthesis{height_[r], lift_[r], false, footprint_[r]}; }

  ScalePatch synthesize(int r, const Resynthesis& how) const { return synthesize_again(state_, params_, r, how); }

  void take_back(int r, const std::string& reason) {
    assembler_.fall_back(RegionFailure{r, "resolve", reason});
    patches_[r] = nullptr;
    flattened_.push_back(r);
  }

  //! The record set after the scales in `changed` moved and those in `gone`
  //! took their surface patch back: their records are dropped and found
  //! again by a detection of the changed scales and of the scales near the
  //! surface that came back (the only pairs that can differ).
  void update(std::vector<char> dirty, const std::vector<int>& gone) {
    if (!gone.empty()) {
      std::vector<Aabb> back(gone.size());
      for (std::size_t i = 0; i < gone.size(); ++i)
        for (int f : regions_[gone[i]].faces)
          for (auto v : regions_.surface.fv_range(FaceHandle(f))) back[i].add(regions_.surface.point(v));
      for (int r = 0; r < n_; ++r) {
        if (!patches_[r] || dirty[r]) continue;
        Aabb box;
        for (const Vec3d& p : patches_[r]->points) box.add(p);
        for (const Aabb& b : back)
          if (box.overlaps(b)) {
            dirty[r] = 1;
            break;
          }
      }
    }
    std::vector<char> drop(dirty);
    for (int r : gone) drop[r] = 1;
    records_.erase(std::remove_if(records_.begin(), records_.end(),
                                  [&](const IntersectionRecord& rec) {
                                    return drop[rec.scale] || (rec.other >= 0 && drop[rec.other]);
                                  }),
                   records_.end());
    if (std::find(dirty.begin(), dirty.end(), 1) != dirty.end()) {
      const auto start = Clock::now();
      const IntersectionResult result = detect_intersections(regions_, patches_, dirty, &boxes_);
      detect_seconds_ += seconds_since(start);
      face_tests_ += result.face_tests;
      records_.insert(records_.end(), result.records.begin(), result.records.end());
    }
    std::sort(records_.begin(), records_.end(), [](const IntersectionRecord& a, const IntersectionRecord& b) {
      return a.scale != b.scale ? a.scale < b.scale : a.other < b.other;
    });
  }

  const RunState& state_;
  const Regions& regions_;
  MeshAssembler& assembler_;
  const int n_;
  std::vector<const ScalePatch*> patches_;
  std::vector<double> height_;
  std::vector<double> lift_;  //!< per region: DeformParams::overhang_lift its scale is kept at
  std::vector<double> footprint_;  //!< per region: its footprint factor (1: full)
  std::set<int> lift_refused_;  //!< scales that a lift made intersect themselves
  std::vector<double> overhang_height_;  //!< per proxy: reach_above over its highest z (infinity: none)
  SynthesisParams params_;
  std::vector<IntersectionRecord> records_;
  DetectionCache boxes_;  //!< kept between detections; every changed scale is rechecked (update)
  std::vector<int> flattened_;
  std::set<int> pinned_;  //!< scales synthesised again with the skirt held on the surface
  std::int64_t face_tests_ = 0;
  int scales_embedded_ = 0;  //!< at the first detection: scales that needed no test against themselves
  int scales_embedded_by_sheets_ = 0;  //!< and those tested only between their sheets
  int pairs_embedded_ = 0;             //!< and the pairs of scales spared together
  int pairs_embedded_by_parts_ = 0;    //!< and those tested outside their certified parts only
  double detect_seconds_ = 0, first_detect_seconds_ = 0, synthesize_seconds_ = 0;
};

}  // namespace

ResolveOutcome resolve_intersections(const RunState& state, MeshAssembler& assembler) {
  const auto start = Clock::now();
  ResolveOutcome out;
  const ResolveSpec& spec = state.config.resolve;
  out.resolve = spec.enabled;
  const bool count = state.config.validation.self_intersections == ValidationSpec::SelfIntersections::neighbours;
  if (!spec.enabled && !count) return out;

  Resolver resolver(state, assembler);
  resolver.detect_all();
  out.face_pairs_found = face_pairs_of(resolver.records());
  out.found = pair_figures(resolver.records());
  spdlog::info("intersections: {} face pairs between or within {} scales", out.face_pairs_found,
               static_cast<int>(involved_scales(resolver.records()).size()));

  if (spec.enabled) {
    // Overhangs first: a lift of the free rear, up to resolve.max_lift, in
    // at most max_rounds rounds (a lift_factor near 1 takes many steps).
    for (int round = 1; round <= spec.max_rounds && spec.max_lift > 1.0 && !resolver.records().empty(); ++round) {
      const LiftRound lifted = resolver.lift_round(round, spec.lift_factor, spec.max_lift);
      if (lifted.lifted == 0 && lifted.failed == 0) break;  // no lift grew (see lift_round)
      out.lift_rounds.push_back(lifted);
    }
    // Lowering (of the scales that are not imbricate: to_lower) stops after
    // a round that leaves as many scales in pairs and as many face pairs as
    // it found: it made nothing better, and every further round would only
    // lower more.
    for (int round = 1; round <= spec.max_rounds && !resolver.to_lower().empty(); ++round) {
      const int scales_before = static_cast<int>(involved_scales(resolver.records()).size());
      const std::int64_t pairs_before = face_pairs_of(resolver.records());
      out.rounds.push_back(resolver.lower_round(round, spec.height_factor));
      const RoundOutcome& after = out.rounds.back().outcome;
      if (after.scales_left >= scales_before && after.face_pairs_left >= pairs_before) break;
    }
    // Under the shell the lowered-height round, and the full-height one for
    // a scale at full height, would synthesise each scale as it already is
    // (pin_skirt acts on the Laplacian alone): skipped.
    const bool laplacian = synthesis_params(state.config).deform.method == DeformParams::Method::laplacian;
    for (const bool full : {true, false}) {
      if (!full && !laplacian) continue;
      if (!resolver.records().empty() && (laplacian || resolver.any_lowered_in_pair()))
        out.pin_rounds.push_back(resolver.pin_round(full, !laplacian));
    }
    double footprint = 1.0;
    for (int round = 1; round <= spec.shrink_rounds && !resolver.records().empty(); ++round) {
      footprint *= kShrinkFootprint;
      out.shrink_rounds.push_back(resolver.shrink_round(footprint));
    }
    while (!resolver.records().empty()) {
      resolver.fallback_pass(static_cast<int>(out.shrink_rounds.size()));
      ++out.fallback_passes;
    }
  }
  resolver.finish(out);
  out.seconds = seconds_since(start);
  if (spec.enabled)
    spdlog::info("intersections: {} scales lowered, {} kept their surface patch, {} face pairs left ({:.3f} s)",
                 out.lowered, out.flattened, out.face_pairs_left, out.seconds);
  return out;
}

int resolve_after_subdivision(const RunState& state, MeshAssembler& assembler,
                              const std::vector<IntersectionRecord>& records, bool take_back,
                              ResolveOutcome& outcome) {
  throw_if_interrupted("subdivision");
  const int n = static_cast<int>(state.regions.size());
  if (outcome.heights.size() != static_cast<std::size_t>(n)) outcome.heights.assign(n, 1.0);
  if (outcome.lifts.size() != static_cast<std::size_t>(n)) outcome.lifts.assign(n, 1.0);
  if (outcome.footprints.size() != static_cast<std::size_t>(n)) outcome.footprints.assign(n, 1.0);
  auto back = [&](int r, const std::string& reason) {
    assembler.fall_back(RegionFailure{r, "resolve", reason + " after Loop subdivision"});
    outcome.flattened_regions.push_back(r);
    ++outcome.flattened;
    outcome.heights[r] = 1.0;
    outcome.lifts[r] = 1.0;
  };
  if (take_back) {
    const std::map<int, std::string> chosen = fallback_choice(records);
    for (const auto& [r, reason] : chosen) back(r, "still intersects " + reason);
    return static_cast<int>(chosen.size());
  }
  const std::vector<int> involved = involved_scales(records);
  const SynthesisParams params = synthesis_params(state.config);
  const double factor = state.config.resolve.height_factor;
  std::vector<std::optional<ScalePatch>> lowered;
  std::vector<std::string> errors;
  synthesize_each(involved,
                  [&](int r) {
                    return synthesize_again(state, params, r,
                                            Resynthesis{outcome.heights[r] * factor, outcome.lifts[r], false,
                                                        outcome.footprints[r]});
                  },
                  lowered, errors);
  for (std::size_t i = 0; i < involved.size(); ++i) {
    const int r = involved[i];
    if (lowered[i]) {
      outcome.heights[r] *= factor;
      assembler.replace(std::move(*lowered[i]));
    } else {
      back(r, "synthesis at height factor " + std::to_string(outcome.heights[r] * factor) + " failed: " + errors[i]);
    }
  }
  return static_cast<int>(involved.size());
}

}  // namespace scales
