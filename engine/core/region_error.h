#pragma once
//! The error every per-region stage throws when its region cannot be
//! synthesised (degenerate boundary, impossible fit, solver failure). The
//! engine catches it per region and keeps the plain surface patch instead.

#include "engine/core/errors.h"
#include "engine/core/scale_types.h"

#include <string>

namespace scales {

class RegionError : public InternalError {
public:
  RegionError(int region_id, std::string stage, std::string reason)
      : InternalError("region " + std::to_string(region_id) + ": " + stage + ": " + reason),
        region_id_(region_id), stage_(std::move(stage)), reason_(std::move(reason)) {}

  int region_id() const noexcept { return region_id_; }
  const std::string& stage() const noexcept { return stage_; }
  const std::string& reason() const noexcept { return reason_; }
  RegionFailure to_failure() const { return RegionFailure{region_id_, stage_, reason_}; }

private:
  int region_id_;
  std::string stage_;
  std::string reason_;
};

}  // namespace scales
