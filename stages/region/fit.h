#pragma once
//! The fit of a flattened region to the proxy's safety region (paper 4.1,
//! Fig. 8): translate to the safety region's centroid, shrink until the
//! boundary just meets the safety region, then move by rho/2 along the normal
//! of the closest safety edge, and repeat.

#include "engine/core/scale_types.h"

namespace scales {

struct FitParams {
  int iterations = 20;      //!< scale-and-move rounds at most (config proxies.fit_iterations)
  double tolerance = 1e-4;  //!< stop when a move and the scale change are below this (relative)
  double margin = 0.01;     //!< the final scale is enlarged by this fraction: the cut keeps clear of
                            //!< the safety region instead of grazing it
  bool check_footprint = true;  //!< false: no failure when the boundary leaves the proxy's footprint
                                //!< (to measure how far a region reaches before the skirt is padded)
  //! The seeded size variation (proxies.variation.size), in (0, 1]: the
  //! proxy's raised part covers this factor of the fitted extent. The fitted
  //! similarity's scale is divided by it about the proxy's safety centroid,
  //! so the raised part stays where the fit centred it in the region, the
  //! boundary (in proxy coordinates) grows by 1 / factor and still encloses
  //! the safety hull (which holds the centroid and is convex), and every
  //! boundary point's distance from the centroid, the skirt's reach
  //! (stages/region/pad_proxy.h), is exactly 1 / factor times the unvaried one.
  //! The footprint is checked after it. 1: the paper's fit, unchanged.
  double footprint_factor = 1;
};

struct FitResult {
  Similarity2 similarity;   //!< region uv -> proxy xy
  int iterations = 0;       //!< scale-and-move rounds done
  bool converged = false;   //!< the last round moved and rescaled less than the tolerance
  double clearance = 0;     //!< smallest xy distance from the fitted boundary to the safety hull
};

//! Fits region.boundary (uv) to `proxy`: the fitted boundary encloses the
//! convex hull of the unsafe part (so nothing protruding is cut) as tightly as
//! the paper's scale-and-move iteration gets it, and lies inside the proxy's
//! footprint. The scale is about the boundary's area centroid (or the site).
//! \pre region.boundary is CCW in uv; proxy comes from prepare_proxy.
//! \throw RegionError (stage "fit") when the boundary is degenerate (fewer than
//!        3 vertices, zero area, enclosing neither its centroid nor its site),
//!        when the scale is not finite, or when the fitted boundary leaves the
//!        proxy's footprint (the cut would fall off the proxy).
FitResult fit(const PreparedProxy& proxy, const FlatRegion& region, const FitParams& params = {});

}  // namespace scales
