// Kinect v1-class structured-light sensor: depth noise in one of two profiles
// (kinect: in disparity, calibrated on real frames, docs/noise.md; gaussian:
// axial noise after Nguyen, Izadi & Lovell 2012), disparity quantization,
// dropouts (range, projector shadow, depth edges, grazing angles, dark or shiny
// materials, random), flying pixels and the rgb camera's noise. Every random
// value is hashed from (seed, sequence, frame, burst index, pixel), so frames
// can be computed in any order or thread.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/synth/synth.hpp"
#include "random.hpp"

namespace gtbuild::synth {

const char* noise_profile_name(NoiseProfile profile) {
  return profile == NoiseProfile::kKinect ? "kinect" : "gaussian";
}

SensorModel sensor_model(NoiseProfile profile) {
  SensorModel m;
  m.profile = profile;
  if (profile == NoiseProfile::kGaussian) m.edge_dropout = 0.35;
  return m;
}

NoiseProfile parse_noise_profile(const std::string& name) {
  if (name == "kinect") return NoiseProfile::kKinect;
  if (name == "gaussian") return NoiseProfile::kGaussian;
  throw ConfigError("synth: --noise must be kinect or gaussian, got '" + name + "'");
}

using detail::hash2;
using detail::hash_of;
using detail::unit;

double axial_sigma(const SensorModel& m, double z, double theta) {
  const double dz = z - m.sigma_z0;
  double s = m.sigma_a + m.sigma_b * dz * dz;
  const double rest = detail::kPi / 2.0 - theta;
  if (m.sigma_angle > 0.0 && theta > 0.0) {
    const double r = std::max(rest, 0.05);  // caps the term near 90° (those pixels drop out anyway)
    s += m.sigma_angle / std::sqrt(std::max(z, 1e-3)) * theta * theta / (r * r);
  }
  return s;
}

double quantize_disparity(const SensorModel& m, double fx, double z) {
  if (m.disparity_subpixel <= 0 || !(z > 0.0)) return z;
  const double bfs = m.baseline * fx * m.disparity_subpixel;  // depth x disparity steps
  const double steps = detail::round_positive(bfs / z);
  if (steps < 1.0) return 0.0;  // beyond the last disparity step: no depth
  return bfs / steps;
}

Sensor::Sensor(const RenderedFrame& frame, const SceneSpec& scene, const SensorModel& model, NoiseKey key)
    : width_(frame.depth.width()),
      height_(frame.depth.height()),
      rendered_(&frame),
      model_(model),
      key_(key),
      fx_(scene.camera.intrinsics.fx) {
  if (!(model.static_share >= 0.0 && model.static_share <= 1.0) ||
      !(model.correlated_share >= 0.0 && model.correlated_share <= 1.0))
    throw std::invalid_argument("Sensor: noise shares must lie in [0, 1]");
  const bool kinect = model.profile == NoiseProfile::kKinect;
  if (kinect && model.disparity_subpixel <= 0)
    throw std::invalid_argument("Sensor: the kinect noise profile needs disparity steps (disparity_subpixel > 0)");
  pixels_.assign(frame.depth.size(), Pixel{});
  if (kinect) {  // the static offset is not part of the frame's noise budget
    a_corr_ = std::sqrt(model.correlated_share);
    a_white_ = std::sqrt(1.0 - model.correlated_share);
    // Two-sided threshold of a unit normal: P(|x| > t) = tail_probability.
    double lo = 0.0, hi = 12.0;
    for (int i = 0; i < 80; ++i) {
      const double mid = 0.5 * (lo + hi);
      (std::erfc(mid / std::sqrt(2.0)) > model.tail_probability ? lo : hi) = mid;
    }
    tail_threshold_ = model.tail_probability > 0.0 ? 0.5 * (lo + hi) : 1e9;
  } else {
    a_corr_ = std::sqrt((1.0 - model.static_share) * model.correlated_share);
    a_white_ = std::sqrt((1.0 - model.static_share) * (1.0 - model.correlated_share));
  }
  // Depth of every disparity step (one division per sample saved).
  if (model.disparity_subpixel > 0) {
    const double bfs = model.baseline * fx_ * model.disparity_subpixel;
    const auto last = static_cast<std::size_t>(bfs / std::max(0.05, model.min_range * 0.5)) + 2;
    step_depth_.resize(last + 1, 0.0);
    for (std::size_t s = 1; s <= last; ++s) step_depth_[s] = bfs / static_cast<double>(s);
  }

  detail::SmoothField field(width_, height_, model.static_cell);
  field.generate(hash_of(key.seed, key.sequence, detail::kStreamStatic));
  const double p_random = std::min(1.0, model.random_dropout + scene.extra_dropout);
  const double a_static = std::sqrt(model.static_share);
  const DepthImage& z = frame.depth;

  tbb::parallel_for(tbb::blocked_range<int>(0, height_, 16), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      for (int u = 0; u < width_; ++u) {
        const float zi = z(u, v);
        if (!(zi > 0.0f) || frame.shadow(u, v) || zi < model.min_range || zi > model.max_range) continue;
        // Depth edge: a neighbour with no surface or a jump in depth.
        bool edge = false;
        float nearer = 0.0f, across = 0.0f;  // the nearest surface in front; the surface farthest in depth
        const float jump = static_cast<float>(model.edge_jump + 0.01 * zi);
        for (int dv = -1; dv <= 1; ++dv) {
          for (int du = -1; du <= 1; ++du) {
            const int uu = u + du, vv = v + dv;
            if ((!du && !dv) || !z.contains(uu, vv)) continue;
            const float zn = z(uu, vv);
            if (!(zn > 0.0f) || std::fabs(zn - zi) > jump) edge = true;
            if (zn > 0.0f && zi - zn > jump && (nearer == 0.0f || zn < nearer)) nearer = zn;
            if (zn > 0.0f && std::fabs(zn - zi) > jump &&
                (across == 0.0f || std::fabs(zn - zi) > std::fabs(across - zi)))
              across = zn;
          }
        }
        const double c = std::clamp(static_cast<double>(frame.incidence(u, v)), 0.0, 1.0);
        const double p_graze = c < model.grazing_cos ? 1.0 - c / model.grazing_cos : 0.0;
        const double p_edge = edge ? model.edge_dropout : 0.0;
        const double keep = (1.0 - p_random) * (1.0 - p_edge) * (1.0 - p_graze) * (1.0 - frame.ir_dropout(u, v));
        const double sigma = axial_sigma(model, zi, std::acos(c));
        Pixel& px = pixels_[static_cast<std::size_t>(v) * width_ + u];
        px.drop = static_cast<float>(1.0 - keep);
        if (kinect) {  // disparity steps: b·f·s / z
          const double bfs = step_depth_[1];
          const double offset = model.static_steps * field.at(u, v);
          const double grazing = sigma / axial_sigma(model, zi, 0.0);  // noise grows at grazing angles
          px.sigma = static_cast<float>(std::max(1e-6, model.dynamic_steps * grazing));
          px.base = static_cast<float>(bfs / zi + offset);
          px.bleed = nearer > 0.0f ? static_cast<float>(bfs / nearer + offset) : 0.0f;
          px.other = across;
        } else {
          const double offset = a_static * sigma * field.at(u, v);
          px.sigma = static_cast<float>(sigma);
          px.base = static_cast<float>(zi + offset);
          px.bleed = nearer > 0.0f ? static_cast<float>(nearer + offset) : 0.0f;
        }
      }
    }
  });
}

namespace {
/// The two dropout uniforms of a pixel pair, 24 bits each.
float draw_high(std::uint64_t h) { return static_cast<float>(h >> 40) * 0x1.0p-24f; }
float draw_low(std::uint64_t h) { return static_cast<float>(h & 0xffffffULL) * 0x1.0p-24f; }
}  // namespace

Sensor::FrameKeys Sensor::keys(int b) const {
  FrameKeys k;
  k.pixel = hash_of(key_.seed, key_.sequence, key_.frame, detail::kStreamPixel, b);
  k.bleed = hash_of(key_.seed, key_.sequence, key_.frame, detail::kStreamBleed, b);
  k.corr = std::make_unique<detail::SmoothField>(width_, height_, model_.correlated_cell);
  k.corr->generate(hash_of(key_.seed, key_.sequence, key_.frame, detail::kStreamCorrelated, b));
  if (model_.profile == NoiseProfile::kKinect) {
    k.tail = hash_of(key_.seed, key_.sequence, key_.frame, detail::kStreamFlying, b);
    k.tail_field = std::make_unique<detail::SmoothField>(width_, height_, model_.tail_cell);
    k.tail_field->generate(hash_of(key_.seed, key_.sequence, key_.frame, detail::kStreamTail, b));
  }
  return k;
}

void Sensor::sample_row(int v, const FrameKeys& k, detail::SmoothRow& corr, detail::SmoothRow& tail, float* dst) const {
  corr.set(*k.corr, v);
  const bool kinect = model_.profile == NoiseProfile::kKinect;
  if (kinect) tail.set(*k.tail_field, v);
  const Pixel* src = pixels_.data() + static_cast<std::size_t>(v) * width_;
  const double min_mm = model_.min_range * 1000.0, max_mm = model_.max_range * 1000.0;
  const std::size_t row0 = static_cast<std::size_t>(v) * width_;
  const double bfs = step_depth_.empty() ? 0.0 : step_depth_[1];
  const double last_step = static_cast<double>(step_depth_.size());
  auto one_kinect = [&](int u, float white, float draw) -> float {
    const Pixel& px = src[u];
    if (px.sigma == 0.0f || draw < px.drop) return 0.0f;
    const std::size_t at = row0 + static_cast<std::size_t>(u);
    double n = px.base;  // disparity [steps] with the pixel's fixed offset
    if (px.bleed > 0.0f && unit(hash2(k.bleed, at)) < model_.edge_bleed) n = px.bleed;
    n += px.sigma * (a_corr_ * corr.at(u) + a_white_ * white);
    const double t = tail.at(u);  // jumps of whole steps, in blobs
    if (t > tail_threshold_)
      n += model_.tail_offset + model_.tail_gain * (t - tail_threshold_);
    else if (t < -tail_threshold_)
      n -= model_.tail_offset + model_.tail_gain * (-t - tail_threshold_);
    const double steps = detail::round_positive(std::max(0.0, n));
    if (steps < 1.0) return 0.0f;
    double z = steps < last_step ? step_depth_[static_cast<std::size_t>(steps)] : bfs / steps;
    if (px.other > 0.0f) {  // a flying pixel: mixed between the two sides of the edge
      const std::uint64_t h = hash2(k.tail, at);
      if (static_cast<double>(h >> 40) * 0x1.0p-24 < model_.flying_probability)
        z += static_cast<double>(h & 0xffffffULL) * 0x1.0p-24 * (static_cast<double>(px.other) - z);
    }
    const double mm = detail::round_positive(z * 1000.0);
    if (mm < min_mm || mm > max_mm) return 0.0f;
    return static_cast<float>(mm * 0.001);
  };
  auto one = [&](int u, float white, float draw) -> float {
    if (kinect) return one_kinect(u, white, draw);
    const Pixel& px = src[u];
    if (px.sigma == 0.0f || draw < px.drop) return 0.0f;
    double depth = px.base;
    if (px.bleed > 0.0f && unit(hash2(k.bleed, row0 + static_cast<std::size_t>(u))) < model_.edge_bleed)
      depth = px.bleed;
    double z = depth + px.sigma * (a_corr_ * corr.at(u) + a_white_ * white);
    if (bfs > 0.0) {  // disparity quantization: the depth of the nearest disparity step
      if (!(z > 0.0)) return 0.0f;
      const double steps = detail::round_positive(bfs / z);
      if (steps < 1.0) return 0.0f;
      z = steps < last_step ? step_depth_[static_cast<std::size_t>(steps)] : bfs / steps;
    }
    const double mm = detail::round_positive(z * 1000.0);
    if (mm < min_mm || mm > max_mm) return 0.0f;
    return static_cast<float>(mm * 0.001);
  };
  // Pixels in pairs: one hash chain gives both normals and both dropout draws.
  for (int u = 0; u < width_; u += 2) {
    const bool pair = u + 1 < width_;
    if (src[u].sigma == 0.0f && (!pair || src[u + 1].sigma == 0.0f)) {
      dst[u] = 0.0f;
      if (pair) dst[u + 1] = 0.0f;
      continue;
    }
    const std::uint64_t h = detail::mix64(k.pixel ^ ((row0 + static_cast<std::size_t>(u)) * 0x9e3779b97f4a7c15ULL));
    const std::uint64_t hd = detail::mix64(h + 0x632be59bd9b4e019ULL);
    const auto normals = detail::polar_normals(h);
    dst[u] = one(u, static_cast<float>(normals.first), draw_high(hd));
    if (pair) dst[u + 1] = one(u + 1, static_cast<float>(normals.second), draw_low(hd));
  }
}

Sensor::Burst Sensor::burst(int n, int min_defined) const {
  if (n < 1 || n > 255) throw std::invalid_argument("Sensor::burst: 1..255 frames");
  Burst out{DepthImage(width_, height_, 0.0f), DepthImage(width_, height_, 0.0f)};
  std::vector<FrameKeys> keys_of;
  for (int b = 0; b < n; ++b) keys_of.push_back(keys(b));
  tbb::parallel_for(tbb::blocked_range<int>(0, height_, 8), [&](const tbb::blocked_range<int>& rows) {
    detail::SmoothRow corr, tail;
    std::vector<float> samples(static_cast<std::size_t>(width_));
    std::vector<double> sum(static_cast<std::size_t>(width_));
    std::vector<int> count(static_cast<std::size_t>(width_));
    for (int v = rows.begin(); v != rows.end(); ++v) {
      std::fill(sum.begin(), sum.end(), 0.0);
      std::fill(count.begin(), count.end(), 0);
      for (int b = 0; b < n; ++b) {
        float* dst = b == 0 ? out.single.row(v) : samples.data();
        sample_row(v, keys_of[static_cast<std::size_t>(b)], corr, tail, dst);
        for (int u = 0; u < width_; ++u) {  // in burst order, like BurstAverager
          if (dst[u] > 0.0f) {
            sum[static_cast<std::size_t>(u)] += detail::round_positive(static_cast<double>(dst[u]) * 1000.0);
            ++count[static_cast<std::size_t>(u)];
          }
        }
      }
      float* mean = out.filtered.row(v);
      for (int u = 0; u < width_; ++u) {
        const int c = count[static_cast<std::size_t>(u)];
        if (c > 0 && c >= min_defined)
          mean[u] = static_cast<float>(detail::round_positive(sum[static_cast<std::size_t>(u)] / c) * 0.001);
      }
    }
  });
  return out;
}

DepthImage Sensor::frame(int b) const {
  DepthImage out;
  frame(b, out);
  return out;
}

void Sensor::frame(int b, DepthImage& out) const {
  if (b < 0) throw std::invalid_argument("Sensor::frame: negative burst index");
  if (!out.same_size(width_, height_)) out = DepthImage(width_, height_, 0.0f);
  const FrameKeys k = keys(b);
  tbb::parallel_for(tbb::blocked_range<int>(0, height_, 8), [&](const tbb::blocked_range<int>& rows) {
    detail::SmoothRow corr, tail;
    for (int v = rows.begin(); v != rows.end(); ++v) sample_row(v, k, corr, tail, out.row(v));
  });
}

RgbImage Sensor::rgb() const {
  const RgbImage& src = rendered_->rgb;
  RgbImage out(width_, height_);
  const double gain =
      1.0 + model_.rgb_gain * (2.0 * unit(hash_of(key_.seed, key_.sequence, key_.frame, detail::kStreamGain)) - 1.0);
  const std::uint64_t key = hash_of(key_.seed, key_.sequence, key_.frame, detail::kStreamRgb);
  const double amp = model_.rgb_noise;
  auto channel = [&](std::uint8_t c, std::uint64_t bits) {
    // Triangular noise in [-amp, amp] from two 8-bit uniforms.
    const double t = (static_cast<double>(bits & 0xff) + static_cast<double>((bits >> 8) & 0xff)) / 255.0 - 1.0;
    return static_cast<std::uint8_t>(detail::round_positive(std::clamp(c * gain + amp * t, 0.0, 255.0)));
  };
  for (std::size_t i = 0; i < src.size(); ++i) {
    const std::uint64_t h = hash2(key, i);
    out[i] = Rgb{channel(src[i].r, h), channel(src[i].g, h >> 16), channel(src[i].b, h >> 32)};
  }
  return out;
}

BurstAverager::BurstAverager(int width, int height)
    : width_(width),
      height_(height),
      sum_(static_cast<std::size_t>(width) * height, 0.0),
      count_(static_cast<std::size_t>(width) * height, 0) {}

void BurstAverager::add(const DepthImage& frame) {
  if (!frame.same_size(width_, height_)) throw std::invalid_argument("BurstAverager: frame size differs");
  if (frames_ >= 255) throw std::invalid_argument("BurstAverager: more than 255 frames");
  for (std::size_t i = 0; i < frame.size(); ++i) {
    const float z = frame[i];
    if (z > 0.0f) {
      sum_[i] += detail::round_positive(static_cast<double>(z) * 1000.0);  // whole mm: the sum is exact
      ++count_[i];
    }
  }
  ++frames_;
}

DepthImage BurstAverager::mean(int min_defined) const {
  DepthImage out(width_, height_, 0.0f);
  for (std::size_t i = 0; i < out.size(); ++i)
    if (count_[i] > 0 && count_[i] >= min_defined)
      out[i] = static_cast<float>(detail::round_positive(sum_[i] / count_[i]) * 0.001);
  return out;
}

LabelImage reference_labels(const RenderedFrame& frame, const DepthImage& filtered) {
  require_same_size(frame.labels, filtered, "reference_labels");
  LabelImage out(filtered.width(), filtered.height(), kLabelNone);
  for (std::size_t i = 0; i < out.size(); ++i)
    if (filtered[i] > 0.0f) out[i] = frame.labels[i];
  return out;
}

}  // namespace gtbuild::synth
