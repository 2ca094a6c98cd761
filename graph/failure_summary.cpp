// Bare regions: causes, fixes, the summary line and the budget.

#include "graph/failure_summary.h"

#include "graph/region_chain.h"

#include <algorithm>
#include <cstdio>
#include <map>

namespace scales {
namespace {

bool has(const std::string& text, const char* part) { return text.find(part) != std::string::npos; }

//! Pipeline order of the stages that can leave a region bare: the region
//! steps, then the intersection resolution.
int stage_rank(const std::string& stage) {
  for (int i = 0; i < kRegionSteps; ++i) {
    if (stage == kRegionStepNames[i]) return i;
  }
  return stage == "resolve" ? kRegionSteps : kRegionSteps + 1;
}

}  // namespace

FailureCause classify_failure(const RegionFailure& f) {
  const std::string& r = f.reason;
  if (r == "interrupted") return {f.stage, "the run was interrupted", "run it again"};
  if (f.stage == "flatten") {
    return {f.stage, "the region is not a disk that flattens onto its tangent plane",
            "raise scales.gamma against the mesh's detail, or remesh the input more evenly"};
  }
  if (f.stage == "fit") {
    if (has(r, "footprint factor")) {  // the seeded size variation pushed the fit out
      return {f.stage, "the proxy's skirt is too small for these cells with their size variation, even padded",
              "lower proxies.variation.size or scales.alpha, or model the proxy with a wider flat skirt"};
    }
    if (has(r, "footprint")) {
      return {f.stage, "the proxy's skirt is too small for these cells even padded",
              "lower scales.alpha, or model the proxy with a wider flat skirt"};
    }
    if (has(r, "neither its centroid")) {
      return {f.stage, "the cell is too irregular to place (neither its centroid nor its site is inside it)",
              "raise cvt.iterations, or lower scales.alpha"};
    }
    return {f.stage, "the cell cannot be scaled around the proxy's raised part",
            "lower proxies.safety_height or scales.alpha"};
  }
  if (f.stage == "cut") {
    if (has(r, "raised part")) {
      return {f.stage, "the cut boundary crosses the proxy's raised part",
              "lower proxies.safety_height, or give the raised part a flat skirt all round"};
    }
    if (has(r, "leaves the proxy")) {
      return {f.stage, "the cut boundary leaves the proxy", "model the proxy with a wider flat skirt"};
    }
    return {f.stage, "the cell's boundary is too irregular to cut", "raise cvt.edge_length or scales.gamma"};
  }
  if (f.stage == "stitch") {
    return {f.stage, "the cell is too narrow at a corner for the stitch ring",
            "raise proxies.stitch_shrink towards 1, or raise scales.gamma"};
  }
  if (f.stage == "deform") {
    return {f.stage, "the scale cannot be deformed onto the surface",
            "lower scales.gamma where the surface bends strongly"};
  }
  if (f.stage == "resolve") {
    if (has(r, "Loop subdivision")) {
      return {f.stage, "Loop subdivision pulls the scale into itself, its neighbours or the skin",
              "subdivide less (output.subdivision_levels), or use a thicker proxy"};
    }
    if (has(r, "itself")) {
      return {f.stage, "the deformed scale still intersects itself at every height and footprint tried",
              "lower scales.gamma where the surface bends strongly (the cells are too large for its curvature), "
              "or use a thicker proxy"};
    }
    if (has(r, "overhang was lifted")) {
      return {f.stage, "the lifted overhang still meets the scale under it or the skin",
              "give the imbricate proxy a steeper lift (lift_deg) or a shorter overhang, or raise resolve.max_lift"};
    }
    return {f.stage, "the scale still intersects its neighbours or the skin at every height and footprint tried",
            "lower scales.gamma, or raise resolve.shrink_rounds (smaller scales) or resolve.max_rounds"};
  }
  return {f.stage, "failed", "see the reason"};
}

FailureSummary summarize_failures(const std::vector<RegionFailure>& failures, int regions,
                                  const std::vector<char>& lateral) {
  FailureSummary summary;
  summary.regions = regions;
  summary.bare = static_cast<int>(failures.size());
  summary.lateral_regions = static_cast<int>(std::count(lateral.begin(), lateral.end(), 1));
  std::map<std::pair<std::string, std::string>, std::size_t> index;
  for (const RegionFailure& f : failures) {
    if (f.region_id >= 0 && f.region_id < static_cast<int>(lateral.size()) && lateral[f.region_id])
      ++summary.lateral_bare;
    FailureCause cause = classify_failure(f);
    const auto key = std::make_pair(cause.stage, cause.cause);
    auto it = index.find(key);
    if (it == index.end()) {
      it = index.emplace(key, summary.groups.size()).first;
      summary.groups.push_back({std::move(cause), 0});
    }
    ++summary.groups[it->second].count;
  }
  std::stable_sort(summary.groups.begin(), summary.groups.end(), [](const auto& a, const auto& b) {
    const int ra = stage_rank(a.cause.stage), rb = stage_rank(b.cause.stage);
    return ra != rb ? ra < rb : a.count > b.count;
  });
  return summary;
}

std::string FailureSummary::line() const {
  char head[160];
  std::snprintf(head, sizeof head, "%d of %d regions bare (%.2f %%)", bare, regions,
                regions > 0 ? 100.0 * bare / regions : 0.0);
  std::string out = head;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    out += i == 0 ? ": " : "; ";
    out += groups[i].cause.stage + ": " + std::to_string(groups[i].count) + " region" +
           (groups[i].count == 1 ? "" : "s") + " (" + groups[i].cause.cause + "; " + groups[i].cause.fix + ")";
  }
  return out;
}

std::string failure_budget_error(const FailureSummary& s, double max_failed_fraction, bool strict) {
  if (strict && s.bare > 0) return "--strict: " + s.line() + "; no output written";
  if (s.regions > 0 && s.bare > max_failed_fraction * s.regions) {
    return s.line() + ", more than max_failed_fraction = " + std::to_string(max_failed_fraction) +
           "; no output written";
  }
  // One bare lateral region is always allowed: a line of a few sites would
  // otherwise fail on any single one.
  if (s.lateral_bare > 1 && s.lateral_bare > max_failed_fraction * s.lateral_regions) {
    return "the lateral proxy left " + std::to_string(s.lateral_bare) + " of its " +
           std::to_string(s.lateral_regions) + " lateral-line regions bare, more than max_failed_fraction = " +
           std::to_string(max_failed_fraction) + " (" + s.line() + "); no output written";
  }
  return {};
}

}  // namespace scales
