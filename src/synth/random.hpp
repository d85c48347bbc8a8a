// Randomness of the generator: a counter-based hash for per-pixel values (the
// same value whatever thread computes it) and a small sequential generator for
// the layout of one scene. Nothing here depends on the standard library's
// implementation-defined distributions.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace gtbuild::synth::detail {

constexpr double kPi = 3.14159265358979323846;

/// SplitMix64 finalizer: a bijective 64-bit mix with good avalanche.
inline std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Hash of a key and one more value.
inline std::uint64_t hash2(std::uint64_t key, std::uint64_t value) {
  return mix64(key ^ mix64(value + 0x9e3779b97f4a7c15ULL));
}

/// Hash of a sequence of values: hash_of(seed, a, b, c...).
inline std::uint64_t hash_of(std::uint64_t v) { return mix64(v ^ 0x6a09e667f3bcc909ULL); }
template <class... Rest>
std::uint64_t hash_of(std::uint64_t first, std::uint64_t second, Rest... rest) {
  return hash_of(hash2(first, second), static_cast<std::uint64_t>(rest)...);
}

/// Streams of one sequence (distinct constants so that they never collide).
enum Stream : std::uint64_t {
  kStreamLayout = 0x11,
  kStreamCount = 0x12,
  kStreamType = 0x13,
  kStreamRaw = 0x14,
  kStreamStatic = 0x21,
  kStreamCorrelated = 0x22,
  kStreamPixel = 0x23,
  kStreamDrop = 0x24,
  kStreamBleed = 0x25,
  kStreamRgb = 0x26,
  kStreamGain = 0x27,
  kStreamTail = 0x28,
  kStreamFlying = 0x29,
};

/// [0, 1) from the top 53 bits.
inline double unit(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

/// Two independent standard normals from one 64-bit hash (Box-Muller on two 32-bit uniforms).
inline std::pair<double, double> box_muller(std::uint64_t h) {
  const double u1 = (static_cast<double>(h >> 32) + 1.0) * 0x1.0p-32;    // (0, 1]
  const double u2 = static_cast<double>(h & 0xffffffffULL) * 0x1.0p-32;  // [0, 1)
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double a = 2.0 * kPi * u2;
  return {r * std::cos(a), r * std::sin(a)};
}

/// Two independent standard normals from a counter (Marsaglia's polar method: no
/// trigonometry; rejected candidates continue the hash chain, so the result is
/// still a pure function of h).
inline std::pair<double, double> polar_normals(std::uint64_t h) {
  for (;;) {
    const double x = static_cast<double>(h >> 32) * 0x1.0p-31 - 1.0;
    const double y = static_cast<double>(h & 0xffffffffULL) * 0x1.0p-31 - 1.0;
    const double s = x * x + y * y;
    if (s > 0.0 && s < 1.0) {
      const double f = std::sqrt(-2.0 * std::log(s) / s);
      return {x * f, y * f};
    }
    h = mix64(h + 0x9e3779b97f4a7c15ULL);
  }
}

/// Round a non-negative value to the nearest integer (ties away from zero), inline.
inline double round_positive(double x) { return static_cast<double>(static_cast<std::int64_t>(x + 0.5)); }

/// Sequential generator for the layout of one scene (a SplitMix64 stream).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return mix64(state_);
  }
  double uniform() { return unit(next()); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Integer in [lo, hi].
  int integer(int lo, int hi) {
    const double span = static_cast<double>(hi) - static_cast<double>(lo) + 1.0;
    const int v = lo + static_cast<int>(std::floor(uniform() * span));
    return v > hi ? hi : v;
  }
  bool chance(double p) { return uniform() < p; }
  double normal() { return box_muller(next()).first; }
  /// Index drawn with the given (non-negative) weights.
  std::size_t pick(const std::vector<double>& weights) {
    double total = 0.0;
    for (double w : weights) total += w;
    double x = uniform() * total;
    for (std::size_t i = 0; i < weights.size(); ++i) {
      if (x < weights[i]) return i;
      x -= weights[i];
    }
    return weights.size() - 1;
  }

 private:
  std::uint64_t state_;
};

/// Smooth standard-normal field over the image: normals on a grid of `cell` px,
/// interpolated bilinearly and rescaled so that every pixel has unit variance.
class SmoothField {
 public:
  SmoothField(int width, int height, int cell) : width_(width), cell_(cell < 1 ? 1 : cell) {
    nx_ = width / cell_ + 2;
    ny_ = height / cell_ + 2;
    nodes_.assign(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_), 0.0f);
    // Bilinear weights of each position inside a cell, divided by their norm.
    weights_.resize(static_cast<std::size_t>(cell_) * cell_);
    for (int j = 0; j < cell_; ++j) {
      for (int i = 0; i < cell_; ++i) {
        const float fu = (static_cast<float>(i) + 0.5f) / static_cast<float>(cell_);
        const float fv = (static_cast<float>(j) + 0.5f) / static_cast<float>(cell_);
        std::array<float, 4> w = {(1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv, fu * fv};
        const float norm = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3]);
        for (float& x : w) x /= norm;
        weights_[static_cast<std::size_t>(j) * cell_ + i] = w;
      }
    }
    columns_.resize(static_cast<std::size_t>(width));
    for (int u = 0; u < width; ++u) {
      const int cu = u / cell_;
      const float fu = (static_cast<float>(u - cu * cell_) + 0.5f) / static_cast<float>(cell_);
      const float norm = std::sqrt((1 - fu) * (1 - fu) + fu * fu);
      columns_[static_cast<std::size_t>(u)] = {cu, (1 - fu) / norm, fu / norm};
    }
  }
  /// Fill the nodes from a key (pairs of nodes share one Box-Muller draw).
  void generate(std::uint64_t key) {
    for (std::size_t i = 0; i < nodes_.size(); i += 2) {
      const auto n = polar_normals(hash2(key, i));
      nodes_[i] = static_cast<float>(n.first);
      if (i + 1 < nodes_.size()) nodes_[i + 1] = static_cast<float>(n.second);
    }
  }
  /// The field at pixel (u, v).
  float at(int u, int v) const {
    const int cu = u / cell_, cv = v / cell_;
    const std::array<float, 4>& w = weights_[static_cast<std::size_t>(v - cv * cell_) * cell_ + (u - cu * cell_)];
    const std::size_t i = static_cast<std::size_t>(cv) * nx_ + cu;
    return w[0] * nodes_[i] + w[1] * nodes_[i + 1] + w[2] * nodes_[i + nx_] + w[3] * nodes_[i + nx_ + 1];
  }

  int width() const { return width_; }

 private:
  int width_, cell_, nx_ = 0, ny_ = 0;
  std::vector<float> nodes_;
  std::vector<std::array<float, 4>> weights_;
  struct Column {
    int node = 0;
    float w0 = 0, w1 = 0;  ///< horizontal weights, normalised
  };
  std::vector<Column> columns_;
  friend class SmoothRow;
};

/// A SmoothField along row v, without divisions per pixel. The normalised bilinear weights
/// factorise into a vertical and a horizontal part, so a row blends the node rows once
/// and each pixel blends two values.
class SmoothRow {
 public:
  SmoothRow() = default;
  void set(const SmoothField& f, int v) {
    const int cv = v / f.cell_;
    const float fv = (static_cast<float>(v - cv * f.cell_) + 0.5f) / static_cast<float>(f.cell_);
    const float a = 1.0f - fv, b = fv, norm = std::sqrt(a * a + b * b);
    const float* n0 = f.nodes_.data() + static_cast<std::size_t>(cv) * f.nx_;
    const float* n1 = n0 + f.nx_;
    blended_.resize(static_cast<std::size_t>(f.nx_));
    for (int i = 0; i < f.nx_; ++i) blended_[static_cast<std::size_t>(i)] = (a * n0[i] + b * n1[i]) / norm;
    f_ = &f;
  }
  float at(int u) const {
    const SmoothField::Column& c = f_->columns_[static_cast<std::size_t>(u)];
    return c.w0 * blended_[static_cast<std::size_t>(c.node)] + c.w1 * blended_[static_cast<std::size_t>(c.node) + 1];
  }

 private:
  const SmoothField* f_ = nullptr;
  std::vector<float> blended_;
};

}  // namespace gtbuild::synth::detail
