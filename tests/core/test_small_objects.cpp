// Small and thin objects (issue 8) on ray-cast frames whose truth is exact: a
// camera tilted down at a floor or table, a 4 cm ball at 2.5 m, a 1.5 cm board
// lying flat, and noise specks of the same pixel count near by and on a far
// wall. The default configuration must keep the objects and drop the specks;
// the report's values (arp3d-tr4: n_cc = 1000 px, constant τ) drop the ball.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()
#include <cmath>
#include <cstdint>

#include "gtbuild/config/config_io.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/config.hpp"
#include "gtbuild/core/labeler.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::count;

constexpr int W = 640, H = 480;
constexpr double kPi = 3.14159265358979323846;

/// A camera `height` above a plane, tilted down by `tilt_deg`; objects on the plane.
struct Scene {
  CameraIntrinsics cam = CameraIntrinsics::kinect_v1();
  Eigen::Vector3d up;  ///< the plane's normal (towards the camera), camera coordinates
  double height = 1.0;

  Scene(double height_m, double tilt_deg) : height(height_m) {
    const double b = tilt_deg * kPi / 180.0;
    up = Eigen::Vector3d(0.0, -std::cos(b), -std::sin(b));
  }
  Eigen::Vector3d ray(int u, int v) const { return {(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0}; }
  /// The point of the plane seen at pixel (u, v).
  Eigen::Vector3d on_plane(int u, int v) const {
    const Eigen::Vector3d d = ray(u, v);
    return d * (-height / up.dot(d));
  }
  /// z of the plane at (u, v); 0 when the ray misses it.
  double plane(const Eigen::Vector3d& d) const {
    const double den = up.dot(d);
    return den < 0.0 ? -height / den : 0.0;
  }
};

struct Ball {
  Eigen::Vector3d centre;
  double radius;
  double hit(const Eigen::Vector3d& d) const {  // z of the nearest hit, 0 = none
    const double a = d.dot(d), b = -2.0 * d.dot(centre), c = centre.dot(centre) - radius * radius;
    const double disc = b * b - 4 * a * c;
    if (disc < 0) return 0.0;
    const double t = (-b - std::sqrt(disc)) / (2 * a);
    return t > 0 ? t : 0.0;
  }
};

/// A slab lying on the plane: |e1·(x−p)| <= a, |e2·(x−p)| <= b, 0 <= n·(x−p) <= t.
struct Board {
  Eigen::Vector3d p, e1, e2, n;
  double a, b, t;
  double hit(const Eigen::Vector3d& d) const {
    double lo = 0.0, hi = 1e9;
    const Eigen::Vector3d axes[3] = {e1, e2, n};
    const double mins[3] = {-a, -b, 0.0}, maxs[3] = {a, b, t};
    for (int i = 0; i < 3; ++i) {
      const double o = -axes[i].dot(p), s = axes[i].dot(d);  // coordinate of the ray point: o + s·t
      if (std::abs(s) < 1e-12) {
        if (o < mins[i] || o > maxs[i]) return 0.0;
        continue;
      }
      double t0 = (mins[i] - o) / s, t1 = (maxs[i] - o) / s;
      if (t0 > t1) std::swap(t0, t1);
      lo = std::max(lo, t0);
      hi = std::min(hi, t1);
      if (lo > hi) return 0.0;
    }
    return lo > 0 ? lo : 0.0;
  }
};

/// Small deterministic noise: a hash of the pixel and frame, uniform in [-1, 1].
double noise(int u, int v, int frame) {
  std::uint64_t x =
      (static_cast<std::uint64_t>(v) << 32) ^ static_cast<std::uint64_t>(u) ^ (static_cast<std::uint64_t>(frame) << 52);
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ULL;
  x ^= x >> 33;
  return static_cast<double>(x >> 11) / static_cast<double>(1ULL << 53) * 2.0 - 1.0;
}

/// Residual noise of a burst-filtered frame: σ_z(z)/4 (15 frames averaged,
/// correlated noise remains), uniform with that standard deviation.
float noisy(double z, int u, int v, int frame) {
  const double sigma = (0.0012 + 0.0019 * (z - 0.4) * (z - 0.4)) / 4.0;
  return static_cast<float>(z + std::sqrt(3.0) * sigma * noise(u, v, frame));
}

template <class Object>
void render(const Scene& scene, const Object* object, int frame, DepthImage& depth, LabelImage* truth) {
  depth = DepthImage(W, H, 0.0f);
  if (truth) *truth = LabelImage(W, H, 0);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector3d d = scene.ray(u, v);
      double z = scene.plane(d);
      std::uint16_t l = z > 0 ? 1 : 0;
      if (object) {
        const double zo = object->hit(d);
        if (zo > 0 && (z <= 0 || zo < z)) z = zo, l = 2;
      }
      depth(u, v) = z > 0 ? noisy(z, u, v, frame) : 0.0f;
      if (truth) (*truth)(u, v) = l;
    }
}

struct Outcome {
  LabelImage labels;
  double iou = 0.0;  ///< of label 2 against the truth
  std::int64_t truth_pixels = 0;
};

Outcome label_two_frames(const DepthImage& f1, const DepthImage& f2, const LabelImage& truth, const Config& config) {
  MotionConfig motion;
  motion.action = MotionAction::ignore;
  const CameraIntrinsics cam = CameraIntrinsics::kinect_v1();
  const RgbImage rgb(W, H, Rgb{128, 128, 128});
  const auto clusterer = make_clusterer(config.cluster);
  const LabelImage s1 = first_labels(classify_first(f1, config.label));
  DepthImage background;
  update_background_depth(background, s1, f1);
  const ClusterMap clusters = cluster_frame(*clusterer, f2, rgb, cam, config.cluster, config.label.max_dist);
  Outcome o;
  o.labels = label_step(s1, f1, f2, clusters, config.label, motion, 2, cam, background).labels;
  std::int64_t inter = 0, uni = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    inter += truth[i] == 2 && o.labels[i] == 2;
    uni += truth[i] == 2 || o.labels[i] == 2;
    o.truth_pixels += truth[i] == 2;
  }
  o.iou = uni > 0 ? static_cast<double>(inter) / static_cast<double>(uni) : 0.0;
  return o;
}

Config arp3d_tr4() { return test::report_config(); }

/// The ball scene: a floor 1.4 m below a camera tilted by 35°; a 4 cm ball on
/// the floor where the camera sees it at 2.5 m.
struct BallScene {
  Scene scene{1.4, 35.0};
  Ball ball{};
  DepthImage f1, f2;
  LabelImage truth;
  BallScene() {
    // The image row whose floor point is 2.5 m away.
    int row = H / 2;
    for (int v = 0; v < H; ++v)
      if (scene.on_plane(W / 2, v).norm() <= 2.5) {
        row = v;
        break;
      }
    ball = Ball{scene.on_plane(W / 2, row) + 0.02 * scene.up, 0.02};
    render<Ball>(scene, nullptr, 1, f1, nullptr);
    render(scene, &ball, 2, f2, &truth);
  }
};

TEST(SmallObjects, FourCentimetreBallAtTwoAndAHalfMetresIsLabelled) {
  Config config;  // the defaults (= configs/default.json)
  config.label.max_dist = 3.0;
  const BallScene s;
  ASSERT_NEAR(s.ball.centre.norm(), 2.5, 0.05);
  const Outcome o = label_two_frames(s.f1, s.f2, s.truth, config);
  EXPECT_LT(o.truth_pixels, 120);  // far below the report's n_cc of 1000 px
  EXPECT_GT(o.truth_pixels, 30);
  EXPECT_GE(o.iou, 0.6) << "ball of " << o.truth_pixels << " px";
}

TEST(SmallObjects, ReportValuesDropTheBall) {
  Config config = arp3d_tr4();
  config.label.max_dist = 3.0;
  const BallScene s;
  const Outcome o = label_two_frames(s.f1, s.f2, s.truth, config);
  EXPECT_EQ(count(o.labels, 2), 0);  // n_cc = 1000 px removes it
}

TEST(SmallObjects, BoardOneAndAHalfCentimetresThickLyingFlatIsLabelled) {
  // A table 0.7 m below a camera tilted by 35°: a 30 x 8 cm board, 1.5 cm thick.
  const Scene scene(0.7, 35.0);
  const Eigen::Vector3d p = scene.on_plane(W / 2, H / 2);
  Eigen::Vector3d e1 = Eigen::Vector3d::UnitX();
  e1 = (e1 - scene.up * scene.up.dot(e1)).normalized();
  const Board board{p, e1, scene.up.cross(e1), scene.up, 0.15, 0.04, 0.015};
  DepthImage f1, f2;
  LabelImage truth;
  render<Board>(scene, nullptr, 1, f1, nullptr);
  render(scene, &board, 2, f2, &truth);
  const Outcome o = label_two_frames(f1, f2, truth, Config{});
  EXPECT_GT(o.truth_pixels, 2000);
  EXPECT_GE(o.iou, 0.85);
}

/// A surface at depth z facing the camera, and the same with a speck of
/// `pixels` pixels (a disc) nearer by `step`.
void speck_frames(double z, double step, std::int64_t pixels, DepthImage& f1, DepthImage& f2) {
  f1 = DepthImage(W, H, 0.0f);
  f2 = DepthImage(W, H, 0.0f);
  const double r2 = static_cast<double>(pixels) / kPi;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      f1(u, v) = noisy(z, u, v, 1);
      const double du = u - 320.0, dv = v - 240.0;
      f2(u, v) = noisy(du * du + dv * dv <= r2 ? z - step : z, u, v, 2);
    }
}

TEST(SmallObjects, NoiseSpeckOfTheBallsPixelCountOnAFarWallIsNotLabelled) {
  const BallScene ball;
  const std::int64_t n = count(ball.truth, 2);
  // 3.5 m away a speck 25 mm nearer: about 1.3 σ_z of a single raw frame there.
  DepthImage f1, f2;
  speck_frames(3.5, 0.025, n, f1, f2);
  const LabelImage no_truth(W, H, 0);
  Config config;
  config.label.max_dist = 4.0;
  EXPECT_EQ(count(label_two_frames(f1, f2, no_truth, config).labels, 2), 0);
  // A pixel-count filter low enough to keep the ball would keep the speck.
  Config pixels_only = arp3d_tr4();
  pixels_only.label.max_dist = 4.0;
  pixels_only.label.min_component_size = static_cast<int>(n / 2);
  pixels_only.cluster.method = ClusterMethod::pixel;
  EXPECT_GT(count(label_two_frames(f1, f2, no_truth, pixels_only).labels, 2), n / 2);
}

TEST(SmallObjects, NoiseSpeckOfTheBallsPixelCountNearByIsNotLabelled) {
  const BallScene ball;
  const std::int64_t n = count(ball.truth, 2);
  // 0.8 m away a speck 2 cm nearer: it changed, but its surface is a few cm².
  DepthImage f1, f2;
  speck_frames(0.8, 0.02, n, f1, f2);
  const LabelImage no_truth(W, H, 0);
  EXPECT_EQ(count(label_two_frames(f1, f2, no_truth, Config{}).labels, 2), 0);
}

}  // namespace
}  // namespace gtbuild
