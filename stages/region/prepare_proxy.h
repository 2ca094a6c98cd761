#pragma once
//! Prepares a proxy once per run for the per-region stages (paper 4.1): compact
//! arrays, per-corner UVs, the safety region (faces with no vertex above the
//! safety height) and what the fit measures against it.

#include "engine/core/scale_types.h"
#include "engine/proxies/proxy.h"

namespace scales {

//! Builds the PreparedProxy of `proxy`, written to the output as proxy id `id`.
//! Faces are taken in the proxy's own orientation; when the proxy is oriented
//! downwards as a whole (negative projected area) every triangle is flipped so
//! that the result is CCW seen from +z.
//! \pre proxy.mesh is a triangle mesh with boundary (see check_proxy).
//! \throw InvalidInput naming the proxy when it has no face, no safe face, no
//!        unsafe face, or no boundary loop.
PreparedProxy prepare_proxy(const Proxy& proxy, int id, double safety_height);

}  // namespace scales
