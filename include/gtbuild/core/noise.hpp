// The sensor noise model of the labelling core (SPEC §3): one place for the
// expected depth noise σ(z), the change threshold τ(z) and what counts as a
// significant depth difference. Every stage that compares depths asks it:
// change detection, disturbance, growth, the bump search, the significance
// filter, the camera-motion check, the label memory and the clustering
// thresholds (depth jumps, plane distances).
//
// Calibrated on real Kinect v1 frames (shared/data/kinect-static-pairs, see
// docs/noise.md and tools/noise_stats): the depth is quantized in disparity,
// one step is q(z) = c_q·z², and the difference of two acquisitions of a
// static scene has a standard deviation of about 0.6 steps at every depth,
// σ(z) = σ_0 + s·q(z), with tails far heavier than a Gaussian (p99.9 ≈ 4–7 σ).
//
// Also here: the frame-difference statistics that the calibration and the
// synthetic sensor's test use (NoiseStatistics), computed on plain images.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "gtbuild/core/image.hpp"

namespace gtbuild {

/// Noise.* items: the depth noise of the sensor (σ of the difference of two
/// acquisitions of a static surface at depth z).
struct NoiseConfig {
  double disparity_step = 2.85e-3;  ///< Noise.DisparityStep, c_q [1/m]: one disparity step is q(z) = c_q·z² m at depth
                                    ///< z (Kinect v1: 2.85e-3, 2.85 mm at 1 m)
  double sigma_floor = 0.0001;  ///< Noise.SigmaFloor, σ_0 [m]: σ(z) = σ_0 + s·q(z)
  double sigma_steps = 0.6;     ///< Noise.SigmaSteps, s [disparity steps]: σ(z) = σ_0 + s·q(z)
  double significant_sigmas =
      4.0;  ///< Noise.SignificantSigmas, k [σ(z)]: a depth difference is significant when it exceeds max(τ(z), k·σ(z))
  double burst_scale =
      0.3;  ///< Noise.BurstScale [fraction]: σ of a burst mean (filtered/, raw/) relative to a single frame's σ(z)
};

/// The noise of a burst mean: σ_0 and s scaled by Noise.BurstScale.
inline NoiseConfig burst_noise(NoiseConfig c) {
  c.sigma_floor *= c.burst_scale;
  c.sigma_steps *= c.burst_scale;
  return c;
}

/// Throws std::invalid_argument naming the item when a value is out of range.
void validate(const NoiseConfig& config);

/// σ(z), τ(z) and significance for one configuration. A value type, cheap to
/// copy; every function is inline (they run per pixel).
class NoiseModel {
 public:
  /// The default noise configuration with τ_GT = 10 mm, constant.
  NoiseModel() : NoiseModel(NoiseConfig{}, 0.010, 0.0) {}
  /// `tau` = τ_GT [m] (GT.DifferenceThreshold), `tau_quadratic` = c [1/m]
  /// (GT.DepthQuadraticThreshold): τ(z) = τ_GT + c·z².
  NoiseModel(const NoiseConfig& noise, double tau, double tau_quadratic)
      : q_(noise.disparity_step),
        s0_(noise.sigma_floor),
        s_(noise.sigma_steps * noise.disparity_step),
        k_(noise.significant_sigmas),
        tau_(tau),
        tau_c_(tau_quadratic) {}

  /// One disparity step at depth z [m]: c_q·z².
  double step(double z) const { return q_ * z * z; }
  /// Expected noise σ(z) [m] of a depth difference at depth z.
  double sigma(double z) const { return s0_ + s_ * z * z; }
  /// The change threshold τ(z) = τ_GT + c·z² [m] (SPEC §3 steps 1, 2).
  double tau(double z) const { return tau_ + tau_c_ * z * z; }
  /// τ for two depths a, b: at the farther of the two (the noisier one).
  double tau(double a, double b) const { return tau(std::max(a, b)); }
  /// The smallest significant difference at depth z: max(τ(z), k·σ(z)).
  double significant(double z) const { return std::max(tau(z), k_ * sigma(z)); }
  /// The same for two depths a, b (at the farther one).
  double significant(double a, double b) const { return significant(std::max(a, b)); }
  /// k of Noise.SignificantSigmas.
  double significant_sigmas() const { return k_; }
  /// Two neighbouring pixels at depths a, b are separated by a depth jump
  /// when |a − b| > sigmas·σ(min(a, b))·steps (steps: image distance in px).
  bool jump(float a, float b, double sigmas, int steps = 1) const {
    const double lo = a < b ? a : b;
    const double d = a < b ? b - a : a - b;
    return d > sigmas * sigma(lo) * steps;
  }

 private:
  double q_, s0_, s_, k_;
  double tau_, tau_c_;
};

// ------------------------------------------------------------------ statistics

/// Frame-difference statistics of one depth band [z_min, z_max): d = D_1 − D_0
/// on the given pixels, z = D_0.
struct NoiseBand {
  double z_min = 0.0, z_max = 0.0;  ///< [m]
  std::int64_t pixels = 0;
  double mean = 0.0;              ///< [m] of d
  double sigma = 0.0;             ///< [m] standard deviation of d
  double p99 = 0.0;               ///< [m] 99th percentile of |d| (nearest rank)
  double p999 = 0.0;              ///< [m] 99.9th percentile of |d|
  double exact_share = 0.0;       ///< d exactly 0 (the same value again)
  double beyond_1_5_steps = 0.0;  ///< |d| > 1.5 q(z_mid), z_mid = the band's middle depth
  double beyond_3_steps = 0.0;    ///< |d| > 3 q(z_mid)
  double mean_step = 0.0;         ///< [m] mean q(z) over the band's pixels
};

/// Accumulates frame pairs of static scenes and gives their statistics per
/// depth band; pooled over every pair added.
class NoiseStatistics {
 public:
  /// `band_edges` [m] ascending (at least two); `disparity_step` c_q [1/m].
  NoiseStatistics(std::vector<double> band_edges, double disparity_step);
  /// The pixels where `where` != 0 and both frames are defined.
  void add(const DepthImage& first, const DepthImage& second, const Mask& where);
  std::vector<NoiseBand> bands() const;
  /// The least-squares fit σ ≈ σ_0 + s·q(z) over the bands (weighted by pixels),
  /// with the band's mean step as q: {σ_0 [m], s [steps]}.
  std::pair<double, double> fit_sigma() const;

 private:
  std::vector<double> edges_;
  double c_q_;
  struct Acc {
    std::vector<float> abs_d;
    double sum = 0.0, sum2 = 0.0, step_sum = 0.0;
    std::int64_t exact = 0, beyond15 = 0, beyond3 = 0;
  };
  std::vector<Acc> acc_;
};

/// The share of undefined pixels near depth edges of one frame: a pixel is
/// near an edge when the defined depths within `radius` px of it (it included)
/// span more than `jump` [m]. {near-edge pixels, of those undefined}.
std::pair<std::int64_t, std::int64_t> edge_dropouts(const DepthImage& depth, int radius, double jump);

}  // namespace gtbuild
