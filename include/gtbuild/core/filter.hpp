// Burst filtering: the per-pixel robust average of the raw frames of one
// acquisition (SPEC §1, raw/<stem>/<n>.png).
#pragma once

#include <vector>

#include "gtbuild/core/config.hpp"
#include "gtbuild/core/image.hpp"

namespace gtbuild {

struct FilterCounters {
  std::int64_t outliers_rejected = 0;  ///< defined samples farther than Filter.OutlierDistance from the pixel's median
  std::int64_t too_few_samples = 0;    ///< pixels left undefined for lack of defined samples
};

/// Average of the defined samples of each pixel after rejecting outliers from
/// the median; undefined (0) where fewer than Filter.MinValidFraction of the
/// burst remain. Throws std::invalid_argument on an empty burst or size mismatch.
DepthImage filter_burst(const std::vector<DepthImage>& burst, const FilterConfig& config,
                        FilterCounters* counters = nullptr);

}  // namespace gtbuild
