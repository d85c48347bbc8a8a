// `multimodal`: region growing over the aligned depth (3D points), normal,
// colour and curvature maps (Stefańczyk & Kasprzak, "Multimodal segmentation of
// dense depth maps and associated color information", section 4.1).
//
// A 4-neighbour q of a segment pixel p joins when it is connected (no depth
// jump) and S = FUN(d_R/T_R, d_D/T_D, d_N/T_N, d_C/T_C) <= 1, FUN = max or sum:
//   d_R  Euclidean distance of normalized rgb (R, G, B)/(R+G+B) (0 without rgb),
//   d_D  3D distance between q and p,
//   d_N  angle between the normals [deg],
//   d_C  difference of the curvature radii [m] (0 when one is unknown).
// Compare = border: d_R, d_N, d_C against p, the pixel grown from (the paper's
// variant that follows slowly changing surfaces). The relation is symmetric,
// so the segments are its connected components: independent of the seed order
// and, restricted to a region of interest, exact for every segment inside it.
// Compare = mean: against the segment's running means (mean colour, mean
// normal, mean radius). d_D is always measured to p: the mean of the positions
// is no property of the surface and would cap every segment at a ball of T_D.
// Pixels without a normal stay clusters of their own.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "growing.hpp"
#include "methods.hpp"

namespace gtbuild {
namespace {

constexpr std::int32_t kUnassigned = -2;  // work pixel not in a segment yet (kNoCluster = -1: not to cluster)
constexpr double kRadToDeg = 57.29577951308232;

// Normalized rgb with a +1 regularization, so that near-black pixels (whose
// chromaticity is noise) come out near grey instead of arbitrary.
Eigen::Vector3f chromaticity(const Rgb& c) {
  const float r = c.r + 1.0f, g = c.g + 1.0f, b = c.b + 1.0f;
  const float s = r + g + b;
  return {r / s, g / s, b / s};
}

class MultimodalClusterer final : public Clusterer {
 public:
  MultimodalClusterer(const MultimodalConfig& config, const NoiseConfig& noise) : config_(config) {
    auto positive = [](double v, double hi, const char* item) {
      if (!std::isfinite(v) || v <= 0.0 || v > hi)
        throw std::invalid_argument(std::string(item) + " must be in (0, " + std::to_string(hi) + "], got " +
                                    std::to_string(v));
    };
    if (config.normal_radius < 1 || config.normal_radius > 15)
      throw std::invalid_argument("Multimodal.NormalRadius must be in [1, 15] px, got " +
                                  std::to_string(config.normal_radius));
    positive(config.depth_jump_sigmas, 100.0, "Multimodal.DepthJumpSigmas");
    positive(config.color_threshold, 2.0, "Multimodal.ColorThreshold");
    positive(config.distance_threshold, 1.0, "Multimodal.DistanceThreshold");
    positive(config.angle_threshold_deg, 180.0, "Multimodal.AngleThreshold");
    positive(config.curvature_threshold, 10.0, "Multimodal.CurvatureThreshold");
    positive(config.max_curvature_radius, 10.0, "Multimodal.MaxCurvatureRadius");
    if (choice_name(config.combine).empty())
      throw std::invalid_argument("Multimodal.Combine must be max or sum, got '" +
                                  std::to_string(static_cast<int>(config.combine)) + "'");
    if (choice_name(config.compare).empty())
      throw std::invalid_argument("Multimodal.Compare must be mean or border, got '" +
                                  std::to_string(static_cast<int>(config.compare)) + "'");
    normals_.radius = config.normal_radius;
    normals_.jump_sigmas = config.depth_jump_sigmas;
    normals_.noise = NoiseModel(noise, 0.0, 0.0);
    normals_.curvature = true;
    normals_.max_curvature_radius = config.max_curvature_radius;
  }

  std::string name() const override { return "multimodal"; }

  ClusterMap cluster(const FrameView& frame) const override {
    const Mask work = growing::work_mask(frame);
    const SurfaceMaps maps = estimate_surface(frame.depth, frame.camera, frame.valid, normals_, &work);
    const bool use_rgb = !frame.rgb.empty();
    if (use_rgb) require_same_size(frame.rgb, frame.depth, "multimodal clustering (rgb and depth)");
    Grower g(frame, work, maps, config_, use_rgb);
    for (const std::int32_t seed : growing::seeds_by_flatness(maps, work))
      if (g.ids[static_cast<std::size_t>(seed)] == kUnassigned) g.grow(seed);
    g.singletons();
    return growing::finish(std::move(g.ids), g.count, frame, work);
  }

 private:
  // The reference a candidate is compared with: a pixel, or a segment's means.
  struct Reference {
    Eigen::Vector3f colour;
    Eigen::Vector3f normal;  // unit
    float radius;            // < 0 = unknown
  };

  struct Grower {
    const FrameView& frame;
    const SurfaceMaps& maps;
    const MultimodalConfig& config;
    const bool use_rgb, border, sum;
    const float inv_tr, inv_td, inv_tn, inv_tc, cos_tn;
    const float max_dd2, max_dr2;  // max mode: d_D <= 1 and d_R <= 1 as bounds of the squared distances
    const int w;
    Image<std::int32_t> ids;
    std::int32_t count = 0;
    std::vector<std::int32_t> queue;

    Grower(const FrameView& f, const Mask& work, const SurfaceMaps& m, const MultimodalConfig& c, bool rgb)
        : frame(f),
          maps(m),
          config(c),
          use_rgb(rgb),
          border(c.compare == MultimodalCompare::border),
          sum(c.combine == MultimodalCombine::sum),
          inv_tr(static_cast<float>(1.0 / c.color_threshold)),
          inv_td(static_cast<float>(1.0 / c.distance_threshold)),
          inv_tn(static_cast<float>(1.0 / c.angle_threshold_deg)),
          inv_tc(static_cast<float>(1.0 / c.curvature_threshold)),
          cos_tn(static_cast<float>(std::cos(c.angle_threshold_deg / kRadToDeg))),
          max_dd2(growing::squared_bound(inv_td)),
          max_dr2(growing::squared_bound(inv_tr)),
          w(f.depth.width()),
          ids(f.depth.width(), f.depth.height(), ClusterMap::kNoCluster) {
      for (std::size_t i = 0; i < ids.size(); ++i)
        if (work[i]) ids[i] = kUnassigned;
      queue.reserve(ids.size());
    }

    Reference pixel_reference(std::size_t i) const {
      return {use_rgb ? chromaticity(frame.rgb[i]) : Eigen::Vector3f::Zero(), maps.normals[i],
              maps.curvature_radius[i]};
    }

    // S(q, ref) <= 1, with d_D measured from the pixel p grown from.
    bool similar(std::size_t q, std::size_t p, const Reference& ref) const {
      if (!sum) {
        // max(...) <= 1 term by term: the distances squared against their
        // bounds, the angle by its cosine (no sqrt, no acos).
        const float rq = maps.curvature_radius[q];
        return (maps.points[q] - maps.points[p]).squaredNorm() <= max_dd2 &&
               (!use_rgb || (chromaticity(frame.rgb[q]) - ref.colour).squaredNorm() <= max_dr2) &&
               !(rq >= 0.0f && ref.radius >= 0.0f && std::abs(rq - ref.radius) * inv_tc > 1.0f) &&
               maps.normals[q].dot(ref.normal) >= cos_tn;
      }
      const float dd = (maps.points[q] - maps.points[p]).norm() * inv_td;
      const float dr = use_rgb ? (chromaticity(frame.rgb[q]) - ref.colour).norm() * inv_tr : 0.0f;
      const float rq = maps.curvature_radius[q];
      const float dc = (rq >= 0.0f && ref.radius >= 0.0f) ? std::abs(rq - ref.radius) * inv_tc : 0.0f;
      const float dot = maps.normals[q].dot(ref.normal);
      const float rest = dd + dr + dc;
      if (rest > 1.0f) return false;
      const float dn = std::acos(std::clamp(dot, -1.0f, 1.0f)) * static_cast<float>(kRadToDeg) * inv_tn;
      return rest + dn <= 1.0f;
    }

    void grow(std::int32_t seed) {
      const std::int32_t id = count++;
      // Running sums of the segment (mean mode).
      Eigen::Vector3f colour_sum = Eigen::Vector3f::Zero(), normal_sum = Eigen::Vector3f::Zero();
      double radius_sum = 0.0;
      std::int64_t radius_n = 0, n = 0;
      Reference mean{Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitZ(), -1.0f};
      auto add = [&](std::size_t i) {
        ++n;
        if (use_rgb) colour_sum += chromaticity(frame.rgb[i]);
        normal_sum += maps.normals[i];
        if (maps.curvature_radius[i] >= 0.0f) {
          radius_sum += maps.curvature_radius[i];
          ++radius_n;
        }
        if (!border) {
          mean.colour = colour_sum / static_cast<float>(n);
          mean.normal = normal_sum.normalized();
          mean.radius = radius_n > 0 ? static_cast<float>(radius_sum / static_cast<double>(radius_n)) : -1.0f;
        }
      };
      queue.clear();
      queue.push_back(seed);
      ids[static_cast<std::size_t>(seed)] = id;
      add(static_cast<std::size_t>(seed));
      for (std::size_t head = 0; head < queue.size(); ++head) {
        const std::int32_t p = queue[head];
        const std::size_t pi = static_cast<std::size_t>(p);
        std::int32_t nb[4];
        const int k = growing::linked4(p, w, maps.links, nb);
        for (int j = 0; j < k; ++j) {
          const std::size_t qi = static_cast<std::size_t>(nb[j]);
          if (ids[qi] != kUnassigned || !maps.has_normal(qi)) continue;
          if (!similar(qi, pi, border ? pixel_reference(pi) : mean)) continue;
          ids[qi] = id;
          queue.push_back(nb[j]);
          add(qi);
        }
      }
    }

    // Pixels without a normal (or with no similar neighbour never reached): one cluster each.
    void singletons() {
      for (std::size_t i = 0; i < ids.size(); ++i)
        if (ids[i] == kUnassigned) ids[i] = count++;
    }
  };

  MultimodalConfig config_;
  NormalParams normals_;
};

}  // namespace

std::unique_ptr<Clusterer> make_multimodal_clusterer(const MultimodalConfig& config, const NoiseConfig& noise) {
  return std::make_unique<MultimodalClusterer>(config, noise);
}

}  // namespace gtbuild
