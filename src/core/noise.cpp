#include "gtbuild/core/noise.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace gtbuild {

void validate(const NoiseConfig& c) {
  if (!(c.disparity_step >= 0.0 && c.disparity_step <= 1.0))
    throw std::invalid_argument("Noise.DisparityStep must be in [0, 1] 1/m");
  if (!(c.sigma_floor >= 0.0 && c.sigma_floor <= 1.0))
    throw std::invalid_argument("Noise.SigmaFloor must be in [0, 1] m");
  if (!(c.sigma_steps >= 0.0 && c.sigma_steps <= 100.0))
    throw std::invalid_argument("Noise.SigmaSteps must be in [0, 100] steps");
  if (!(c.sigma_floor > 0.0 || (c.sigma_steps > 0.0 && c.disparity_step > 0.0)))
    throw std::invalid_argument("Noise.SigmaFloor or Noise.SigmaSteps·Noise.DisparityStep must be > 0 (σ(z) > 0)");
  if (!(c.significant_sigmas >= 0.0 && c.significant_sigmas <= 100.0))
    throw std::invalid_argument("Noise.SignificantSigmas must be in [0, 100]");
  if (!(c.burst_scale > 0.0 && c.burst_scale <= 1.0)) throw std::invalid_argument("Noise.BurstScale must be in (0, 1]");
}

NoiseStatistics::NoiseStatistics(std::vector<double> band_edges, double disparity_step)
    : edges_(std::move(band_edges)), c_q_(disparity_step) {
  if (edges_.size() < 2) throw std::invalid_argument("NoiseStatistics: at least two band edges");
  for (std::size_t i = 1; i < edges_.size(); ++i)
    if (!(edges_[i] > edges_[i - 1])) throw std::invalid_argument("NoiseStatistics: band edges must ascend");
  acc_.resize(edges_.size() - 1);
}

void NoiseStatistics::add(const DepthImage& first, const DepthImage& second, const Mask& where) {
  require_same_size(first, second, "NoiseStatistics::add");
  require_same_size(first, where, "NoiseStatistics::add");
  for (std::size_t i = 0; i < first.size(); ++i) {
    const float z = first[i], z1 = second[i];
    if (!where[i] || !(z > 0.0f) || !(z1 > 0.0f)) continue;
    if (z < edges_.front() || z >= edges_.back()) continue;
    const std::size_t b = static_cast<std::size_t>(
                              std::upper_bound(edges_.begin(), edges_.end(), static_cast<double>(z)) - edges_.begin()) -
                          1;
    Acc& a = acc_[b];
    const double d = static_cast<double>(z1) - static_cast<double>(z);
    const double ad = std::abs(d);
    // Steps counted at the band's middle depth (the README of kinect-static-pairs
    // does so); the fit uses the mean step of the pixels.
    const double mid = 0.5 * (edges_[b] + edges_[b + 1]), q_mid = c_q_ * mid * mid;
    a.abs_d.push_back(static_cast<float>(ad));
    a.sum += d;
    a.sum2 += d * d;
    a.step_sum += c_q_ * static_cast<double>(z) * static_cast<double>(z);
    if (z1 == z) ++a.exact;
    if (ad > 1.5 * q_mid) ++a.beyond15;
    if (ad > 3.0 * q_mid) ++a.beyond3;
  }
}

namespace {
/// Nearest-rank percentile p (0..1) of `v` (reordered).
double percentile(std::vector<float>& v, double p) {
  if (v.empty()) return 0.0;
  std::size_t rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())));
  rank = std::clamp<std::size_t>(rank, 1, v.size());
  auto it = v.begin() + static_cast<std::ptrdiff_t>(rank - 1);
  std::nth_element(v.begin(), it, v.end());
  return *it;
}
}  // namespace

std::vector<NoiseBand> NoiseStatistics::bands() const {
  std::vector<NoiseBand> out;
  for (std::size_t b = 0; b < acc_.size(); ++b) {
    const Acc& a = acc_[b];
    NoiseBand n;
    n.z_min = edges_[b];
    n.z_max = edges_[b + 1];
    n.pixels = static_cast<std::int64_t>(a.abs_d.size());
    if (n.pixels > 0) {
      const double cnt = static_cast<double>(n.pixels);
      n.mean = a.sum / cnt;
      n.sigma = std::sqrt(std::max(0.0, a.sum2 / cnt - n.mean * n.mean));
      std::vector<float> v = a.abs_d;
      n.p99 = percentile(v, 0.99);
      n.p999 = percentile(v, 0.999);
      n.exact_share = static_cast<double>(a.exact) / cnt;
      n.beyond_1_5_steps = static_cast<double>(a.beyond15) / cnt;
      n.beyond_3_steps = static_cast<double>(a.beyond3) / cnt;
      n.mean_step = a.step_sum / cnt;
    }
    out.push_back(n);
  }
  return out;
}

std::pair<double, double> NoiseStatistics::fit_sigma() const {
  // Weighted least squares of sigma = a + s * q over the bands.
  double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const NoiseBand& n : bands()) {
    if (n.pixels == 0) continue;
    const double w = static_cast<double>(n.pixels), x = n.mean_step, y = n.sigma;
    sw += w, sx += w * x, sy += w * y, sxx += w * x * x, sxy += w * x * y;
  }
  const double det = sw * sxx - sx * sx;
  if (!(sw > 0.0) || std::abs(det) < 1e-30) return {0.0, 0.0};
  const double s = (sw * sxy - sx * sy) / det;
  return {(sy - s * sx) / sw, s};
}

std::pair<std::int64_t, std::int64_t> edge_dropouts(const DepthImage& depth, int radius, double jump) {
  if (radius < 1) throw std::invalid_argument("edge_dropouts: radius must be >= 1");
  const int w = depth.width(), h = depth.height();
  std::int64_t near = 0, undefined = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      float lo = 0.0f, hi = 0.0f;
      for (int y = std::max(0, v - radius); y <= std::min(h - 1, v + radius); ++y)
        for (int x = std::max(0, u - radius); x <= std::min(w - 1, u + radius); ++x) {
          const float z = depth(x, y);
          if (!(z > 0.0f)) continue;
          if (lo == 0.0f || z < lo) lo = z;
          if (z > hi) hi = z;
        }
      if (lo > 0.0f && static_cast<double>(hi - lo) > jump) {
        ++near;
        if (!(depth(u, v) > 0.0f)) ++undefined;
      }
    }
  return {near, undefined};
}

}  // namespace gtbuild
