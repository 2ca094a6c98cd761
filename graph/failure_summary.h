#pragma once
//! What the run tells about its bare regions (the ones that kept their
//! surface patch): one count, by stage, the reasons grouped by cause with the
//! likely fix, and the budget check (max_failed_fraction, --strict, the
//! lateral proxy's own share).

#include "engine/core/scale_types.h"

#include <string>
#include <vector>

namespace scales {

//! One cause of bare regions: its stage, what went wrong, what to change.
struct FailureCause {
  std::string stage;
  std::string cause;  //!< e.g. "the proxy's skirt is too small for these cells"
  std::string fix;    //!< e.g. "lower scales.alpha or give the proxy a wider skirt"
};

//! The cause of one failure, from its stage and reason.
FailureCause classify_failure(const RegionFailure& failure);

struct FailureSummary {
  int regions = 0;          //!< regions of the run
  int bare = 0;             //!< regions without their scale, whatever the stage
  int lateral_regions = 0;  //!< regions of the lateral proxy
  int lateral_bare = 0;
  struct Group {
    FailureCause cause;
    int count = 0;
  };
  std::vector<Group> groups;  //!< by stage in pipeline order, then by count (largest first)

  //! "12 of 675 regions bare (1.8 %): resolve 10 (...), fit 2 (...)".
  std::string line() const;
};

//! Groups `failures` (ordered by region id) by cause. `lateral[r]` is 1 for a
//! region of the lateral proxy.
FailureSummary summarize_failures(const std::vector<RegionFailure>& failures, int regions,
                                  const std::vector<char>& lateral);

//! The budget: the run fails (an error naming the figures) when more regions
//! than max_failed_fraction are bare, when the lateral proxy's regions are
//! bare beyond that fraction of the lateral sites (and more than one), or, with `strict`, when
//! any region is bare. Returns the error, empty when the run may go on.
std::string failure_budget_error(const FailureSummary& summary, double max_failed_fraction, bool strict);

}  // namespace scales
