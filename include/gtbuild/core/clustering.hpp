// Over-segmentation of a frame into clusters for the cluster vote (SPEC §3 step 3).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/config.hpp"
#include "gtbuild/core/image.hpp"

namespace gtbuild {

/// What a clustering method sees of one frame. Views only: no copies.
struct FrameView {
  const DepthImage& depth;         ///< D_k [m], 0 = undefined
  const RgbImage& rgb;             ///< colour, or an empty image when the sequence has none
  const CameraIntrinsics& camera;  ///< intrinsics of the sequence
  const Mask& valid;               ///< pixels to cluster: defined and within d_max
  /// Optional region of interest (roi.hpp): when set, a method may cluster only
  /// the valid pixels inside it and put all other valid pixels into one extra
  /// cluster; a method may also ignore it. `planar` and `multimodal` use it.
  const Mask* roi = nullptr;
};

/// Cluster id per pixel: 0..count-1 on every valid pixel, kNoCluster elsewhere.
struct ClusterMap {
  static constexpr std::int32_t kNoCluster = -1;
  Image<std::int32_t> ids;
  std::int32_t count = 0;

  std::int32_t at(int u, int v) const { return ids(u, v); }
  /// Pixel count per cluster (index = id) when the map's producer counted them
  /// (cluster_domain, canonicalize), else empty. Whoever changes `ids` after
  /// must clear or recount it; vote() counts the sizes itself when it is empty.
  std::vector<std::int64_t> pixel_counts;

  /// Pixel count per cluster, counted.
  std::vector<std::int64_t> sizes() const;
};

/// One clustering method. Implementations are immutable after construction and
/// cluster() may be called from several threads at once.
class Clusterer {
 public:
  virtual ~Clusterer() = default;
  virtual std::string name() const = 0;
  virtual ClusterMap cluster(const FrameView& frame) const = 0;
};

/// The method named by config.method; throws std::invalid_argument for an unknown one.
/// `noise` (LabelConfig::noise, Noise.*) gives σ(z) of the depth-jump and
/// plane-distance thresholds (planar, multimodal).
std::unique_ptr<Clusterer> make_clusterer(const ClusterConfig& config, const NoiseConfig& noise = NoiseConfig{});

/// Names accepted by make_clusterer, in documentation order.
std::vector<std::string> clustering_methods();

/// Throws std::logic_error unless `map` covers exactly the valid pixels with
/// ids in [0, count) and every id in use. Cheap; the pipeline checks every map.
void check_cluster_map(const ClusterMap& map, const Mask& valid, const std::string& method);

/// The clustering of a frame as the vote uses it: cluster the defined pixels
/// within max(Cluster.MaxDepth, d_max), then keep each cluster's part within
/// d_max (canonical ids). Independent of τ; with Cluster.MaxDepth set, also of
/// d_max up to that depth, which lets a sweep share one clustering.
ClusterMap cluster_frame(const Clusterer& clusterer, const DepthImage& depth, const RgbImage& rgb,
                         const CameraIntrinsics& camera, const ClusterConfig& cluster_config, double max_dist);

/// The two steps of cluster_frame, for a sweep that shares step 1 between
/// points with different d_max. The depth the clustering covers: max(Cluster.MaxDepth, d_max).
double cluster_domain_depth(const ClusterConfig& cluster_config, double max_dist);
/// Step 1: cluster the defined pixels within `domain_depth` (the map is checked).
ClusterMap cluster_domain(const Clusterer& clusterer, const DepthImage& depth, const RgbImage& rgb,
                          const CameraIntrinsics& camera, double domain_depth);
/// Step 2: each cluster's part within `max_dist`, canonical ids; `map` as it is
/// when domain_depth <= max_dist (cluster_frame = step 2 of step 1).
ClusterMap restrict_clusters(ClusterMap map, const DepthImage& depth, double domain_depth, double max_dist);

/// Renumber ids in first-appearance (row-major) order and drop unused ones,
/// so that any method's output is canonical. Pixels outside `valid` get kNoCluster.
void canonicalize(ClusterMap& map, const Mask& valid);

}  // namespace gtbuild
