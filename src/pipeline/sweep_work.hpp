// gtbuild sweep, the shared work per sequence (sweep_work.cpp): each frame
// loaded and clustered once per group of points that agree on it, Algorithm 1
// and the writing once per point.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "failures.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/config.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "gtbuild/pipeline/sweep.hpp"

namespace gtbuild {

/// Which shared product each point uses: loaded frames (by Filter.*), domain
/// clusterings (by the clustering items and the depth they cover), clusterings
/// restricted to a d_max, valid masks per d_max.
struct WorkGroups {
  struct Clustering {
    std::size_t load = 0;
    double domain_depth = 0.0;
    std::unique_ptr<Clusterer> clusterer;
  };
  struct Restricted {
    std::size_t clustering = 0;
    double max_dist = 0.0;
  };
  struct Valid {
    std::size_t load = 0;
    double max_dist = 0.0;
  };
  struct OfPoint {
    std::size_t load = 0, restricted = 0, valid = 0;
  };
  std::vector<std::pair<FilterConfig, InputConfig>> loads;
  std::vector<Clustering> clusterings;
  std::vector<Restricted> restricted;
  std::vector<Valid> valids;
  std::vector<OfPoint> of_point;
};

/// The groups of `points`.
WorkGroups make_groups(const std::vector<SweepPoint>& points);

/// One sequence at every point (SequenceSweep).
std::vector<SequenceResult> sweep_sequence(const SequenceSource& sequence, const WorkGroups& groups,
                                           const std::vector<SweepPoint>& points,
                                           const std::vector<std::filesystem::path>& point_dirs, bool write_labels,
                                           StageTimes& shared, OutputFailure& output_failure,
                                           const std::function<void()>& on_frame);

}  // namespace gtbuild
