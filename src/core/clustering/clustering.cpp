#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/clustering.hpp"
#include "methods.hpp"

namespace gtbuild {

std::vector<std::int64_t> ClusterMap::sizes() const {
  std::vector<std::int64_t> n(static_cast<std::size_t>(count), 0);
  const std::int32_t* id = ids.data();
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (id[i] >= 0) ++n[static_cast<std::size_t>(id[i])];
  return n;
}

std::vector<std::string> clustering_methods() { return choice_names<ClusterMethod>(); }

std::unique_ptr<Clusterer> make_clusterer(const ClusterConfig& config, const NoiseConfig& noise) {
  validate(noise);
  switch (config.method) {
    case ClusterMethod::pixel:
      return make_pixel_clusterer();
    case ClusterMethod::vccs:
      return make_vccs_clusterer(config.vccs);
    case ClusterMethod::planar:
      return make_planar_clusterer(config.planar, noise);
    case ClusterMethod::multimodal:
      return make_multimodal_clusterer(config.multimodal, noise);
  }
  throw std::invalid_argument("Cluster.Method: unknown method '" + std::to_string(static_cast<int>(config.method)) +
                              "'");
}

void check_cluster_map(const ClusterMap& map, const Mask& valid, const std::string& method) {
  if (!map.ids.same_size(valid)) throw std::logic_error("clustering '" + method + "' returned a map of the wrong size");
  std::vector<char> used(static_cast<std::size_t>(map.count), 0);
  for (std::size_t i = 0; i < valid.size(); ++i) {
    const std::int32_t id = map.ids[i];
    if (valid[i]) {
      if (id < 0 || id >= map.count)
        throw std::logic_error("clustering '" + method + "' left valid pixel " + std::to_string(i) +
                               " without a cluster");
      used[static_cast<std::size_t>(id)] = 1;
    } else if (id != ClusterMap::kNoCluster) {
      throw std::logic_error("clustering '" + method + "' clustered invalid pixel " + std::to_string(i));
    }
  }
  for (std::size_t c = 0; c < used.size(); ++c)
    if (!used[c]) throw std::logic_error("clustering '" + method + "' has empty cluster " + std::to_string(c));
}

double cluster_domain_depth(const ClusterConfig& cluster_config, double max_dist) {
  return std::max(cluster_config.max_depth, max_dist);
}

ClusterMap cluster_domain(const Clusterer& clusterer, const DepthImage& depth, const RgbImage& rgb,
                          const CameraIntrinsics& camera, double domain_depth) {
  const Mask domain = valid_mask(depth, domain_depth);
  ClusterMap map = clusterer.cluster(FrameView{depth, rgb, camera, domain});
  check_cluster_map(map, domain, clusterer.name());
  map.pixel_counts = map.sizes();
  return map;
}

ClusterMap restrict_clusters(ClusterMap map, const DepthImage& depth, double domain_depth, double max_dist) {
  if (domain_depth > max_dist) canonicalize(map, valid_mask(depth, max_dist));
  return map;
}

ClusterMap cluster_frame(const Clusterer& clusterer, const DepthImage& depth, const RgbImage& rgb,
                         const CameraIntrinsics& camera, const ClusterConfig& cluster_config, double max_dist) {
  const double domain_depth = cluster_domain_depth(cluster_config, max_dist);
  return restrict_clusters(cluster_domain(clusterer, depth, rgb, camera, domain_depth), depth, domain_depth, max_dist);
}

void canonicalize(ClusterMap& map, const Mask& valid) {
  std::vector<std::int32_t> remap(static_cast<std::size_t>(map.count), -1);
  std::vector<std::int64_t> counts;
  counts.reserve(static_cast<std::size_t>(map.count));
  std::int32_t next = 0;
  for (std::size_t i = 0; i < map.ids.size(); ++i) {
    std::int32_t& id = map.ids[i];
    if (!valid[i] || id < 0 || id >= map.count) {
      id = ClusterMap::kNoCluster;
      continue;
    }
    std::int32_t& r = remap[static_cast<std::size_t>(id)];
    if (r < 0) r = next++, counts.push_back(0);
    id = r;
    ++counts[static_cast<std::size_t>(r)];
  }
  map.count = next;
  map.pixel_counts = std::move(counts);
}

}  // namespace gtbuild
