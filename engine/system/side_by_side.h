#pragma once
//! Two independent jobs run side by side, where either may throw.
//!
//! tbb::parallel_invoke cancels its task group when one branch throws, and
//! the cancellation reaches the parallel loops nested in the other branch,
//! which still runs: they return early, their results half made, and that
//! branch goes on with them (a half-built mesh given to CGAL's intersection
//! test, for one). Here neither branch lets an exception reach TBB: both run
//! to their end, then the first one's exception, else the second's, is
//! rethrown.

#include <tbb/parallel_invoke.h>

#include <exception>

namespace scales {

template <typename First, typename Second>
void run_side_by_side(First&& first, Second&& second) {
  std::exception_ptr first_error, second_error;
  tbb::parallel_invoke(
      [&] {
        try {
          first();
        } catch (...) {
          first_error = std::current_exception();
        }
      },
      [&] {
        try {
          second();
        } catch (...) {
          second_error = std::current_exception();
        }
      });
  if (first_error) std::rethrow_exception(first_error);
  if (second_error) std::rethrow_exception(second_error);
}

}  // namespace scales
