// Procedural surface colours: value noise on a hashed lattice, in the
// primitive's local frame (so a pattern moves with its object).
#include <cmath>

#include "geometry.hpp"
#include "random.hpp"

namespace gtbuild::synth::detail {
namespace {

// One mix of the lattice coordinates: plenty for a texture.
double lattice(std::uint64_t seed, std::int64_t x, std::int64_t y, std::int64_t z) {
  const std::uint64_t k = seed ^ (static_cast<std::uint64_t>(x) * 0x9e3779b97f4a7c15ULL) ^
                          (static_cast<std::uint64_t>(y) * 0xc2b2ae3d27d4eb4fULL) ^
                          (static_cast<std::uint64_t>(z) * 0x165667b19e3779f9ULL);
  return unit(mix64(k));
}

double smooth(double t) { return t * t * (3.0 - 2.0 * t); }

/// floor() without a library call (baseline x86-64 has no SSE4.1 rounding instruction).
double fast_floor(double x) {
  const double t = static_cast<double>(static_cast<std::int64_t>(x));
  return t > x ? t - 1.0 : t;
}

/// Value noise in [0, 1], trilinear with smoothstep weights.
double noise3(std::uint64_t seed, const Eigen::Vector3d& p) {
  const double fx = fast_floor(p.x()), fy = fast_floor(p.y()), fz = fast_floor(p.z());
  const auto x = static_cast<std::int64_t>(fx), y = static_cast<std::int64_t>(fy), z = static_cast<std::int64_t>(fz);
  const double tx = smooth(p.x() - fx), ty = smooth(p.y() - fy), tz = smooth(p.z() - fz);
  double c[2][2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) c[i][j][k] = lattice(seed, x + i, y + j, z + k);
  auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  const double x00 = lerp(c[0][0][0], c[1][0][0], tx), x10 = lerp(c[0][1][0], c[1][1][0], tx);
  const double x01 = lerp(c[0][0][1], c[1][0][1], tx), x11 = lerp(c[0][1][1], c[1][1][1], tx);
  return lerp(lerp(x00, x10, ty), lerp(x01, x11, ty), tz);
}

/// Two octaves of value noise, in [0, 1].
double fbm(std::uint64_t seed, const Eigen::Vector3d& p) {
  return (2.0 * noise3(seed, p) + noise3(seed ^ 0x5bd1e995ULL, 2.03 * p)) / 3.0;
}

}  // namespace

Eigen::Vector3d surface_colour(const Material& m, const Eigen::Vector3d& local) {
  const Eigen::Vector3d a(m.colour.r, m.colour.g, m.colour.b);
  const Eigen::Vector3d b(m.colour2.r, m.colour2.g, m.colour2.b);
  const std::uint64_t seed = hash_of(m.texture_seed, static_cast<std::uint64_t>(m.pattern));
  const double s = m.scale > 1e-6 ? m.scale : 1e-6;
  const Eigen::Vector3d p = local / s;
  double t = 0.0;
  switch (m.pattern) {
    case Pattern::kPlain:
      t = 0.25 * noise3(seed, p);
      break;
    case Pattern::kMottled:
      t = fbm(seed, p);
      break;
    case Pattern::kWood: {
      // Grain along local x: stripes across y, bent by low-frequency noise.
      const double bend = 3.0 * noise3(seed, Eigen::Vector3d(p.x() * 0.15, p.y() * 0.6, p.z() * 0.6));
      const double g = 0.5 + 0.5 * std::sin(2.0 * kPi * (p.y() + bend));
      t = 0.7 * g * g + 0.3 * noise3(seed ^ 0x9e37ULL, Eigen::Vector3d(p.x() * 4.0, p.y() * 12.0, p.z() * 12.0));
      break;
    }
    case Pattern::kStripes:
      t = (p.x() - fast_floor(p.x())) < 0.5 ? 0.0 : 1.0;
      break;
    case Pattern::kChecker: {
      const auto i = static_cast<std::int64_t>(fast_floor(p.x())) + static_cast<std::int64_t>(fast_floor(p.y())) +
                     static_cast<std::int64_t>(fast_floor(p.z()));
      t = (i & 1) ? 1.0 : 0.0;
      t = 0.9 * t + 0.1 * noise3(seed, 8.0 * p);
      break;
    }
    case Pattern::kGrass: {
      const double fine = noise3(seed, 9.0 * p);
      t = 0.55 * fbm(seed, p) + 0.45 * fine * fine;
      break;
    }
    case Pattern::kCarpet:
      t = 0.6 * noise3(seed, 14.0 * p) + 0.4 * fbm(seed, p);
      break;
  }
  return a + (b - a) * t;
}

}  // namespace gtbuild::synth::detail
