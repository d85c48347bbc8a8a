// Step 1 and 2 of Algorithm 1: classify each pixel of frame k against frame k-1.
#pragma once

#include <cstdint>

#include "gtbuild/core/config.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/core/noise.hpp"

namespace gtbuild {

/// Bits of a ChangeMap pixel.
enum PixelClass : std::uint8_t {
  kDefinedPrev = 1 << 0,    ///< D_{k-1} > 0
  kDefined = 1 << 1,        ///< D_k > 0
  kValid = 1 << 2,          ///< defined and D_k <= d_max
  kComparable = 1 << 3,     ///< defined in both frames
  kChanged = 1 << 4,        ///< comparable, valid, D_{k-1} - D_k > τ(max(D_{k-1}, D_k))
  kDisturbed = 1 << 5,      ///< comparable, D_k - D_{k-1} > τ(max(D_{k-1}, D_k))
  kNewlyDefined = 1 << 6,   ///< undefined in k-1, valid in k
  kValidPrev = 1 << 7,      ///< defined and D_{k-1} <= d_max
};

using ChangeMap = Image<std::uint8_t>;

struct ChangeCounts {
  std::int64_t defined = 0;        ///< pixels with D_k > 0
  std::int64_t valid = 0;          ///< defined and within d_max
  std::int64_t comparable = 0;     ///< defined in k and k-1
  std::int64_t changed = 0;        ///< nearer by more than τ (and valid)
  std::int64_t disturbed = 0;      ///< farther by more than τ
  std::int64_t newly_defined = 0;  ///< undefined in k-1, valid in k
};

struct Changes {
  ChangeMap map;
  ChangeCounts counts;
};

/// The noise model of a configuration: Noise.* with τ(z) = τ_GT + c·z²
/// (GT.DifferenceThreshold, GT.DepthQuadraticThreshold). The one place every
/// stage takes σ(z) and τ(z) from.
inline NoiseModel noise_model(const LabelConfig& config) {
  return NoiseModel(config.noise, config.difference_threshold, config.depth_quadratic);
}

/// Frame 1: only kDefined / kValid are set.
Changes classify_first(const DepthImage& depth, const LabelConfig& config);

/// Frames k >= 2. Throws std::invalid_argument when the sizes differ.
Changes detect_changes(const DepthImage& previous, const DepthImage& current, const LabelConfig& config);

/// Valid pixels of a frame (defined and within d_max): the pixels to cluster.
Mask valid_mask(const DepthImage& depth, double max_dist);

}  // namespace gtbuild
