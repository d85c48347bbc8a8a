// `vccs`: Voxel Cloud Connectivity Segmentation (Papon et al. 2013) through
// pcl::SupervoxelClustering. The only translation unit of the core that sees PCL.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include <cmath>
#include <map>
#include <stdexcept>

#include "methods.hpp"

namespace gtbuild {
namespace {

class VccsClusterer final : public Clusterer {
 public:
  explicit VccsClusterer(const VccsConfig& config) : config_(config) {
    auto positive = [](double v, const char* item) {
      if (!std::isfinite(v) || v <= 0.0) throw std::invalid_argument(std::string(item) + " must be > 0");
    };
    auto non_negative = [](double v, const char* item) {
      if (!std::isfinite(v) || v < 0.0) throw std::invalid_argument(std::string(item) + " must be >= 0");
    };
    positive(config.voxel_resolution, "VCCS.VoxelResolution");
    positive(config.seed_resolution, "VCCS.SeedResolution");
    if (config.seed_resolution < config.voxel_resolution)
      throw std::invalid_argument("VCCS.SeedResolution must be >= VCCS.VoxelResolution");
    non_negative(config.color_importance, "VCCS.ColorImportance");
    non_negative(config.spatial_importance, "VCCS.SpatialImportance");
    non_negative(config.normal_importance, "VCCS.NormalImportance");
  }

  std::string name() const override { return "vccs"; }

  ClusterMap cluster(const FrameView& frame) const override {
    const int w = frame.valid.width();
    const int h = frame.valid.height();
    ClusterMap map;
    map.ids = Image<std::int32_t>(w, h, ClusterMap::kNoCluster);

    // A dense cloud of the valid pixels only (no NaNs reach PCL), with the
    // pixel index of each point to map the labels back.
    auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZRGBA>>();
    std::vector<std::int32_t> pixel_of_point;
    cloud->reserve(frame.valid.size());
    pixel_of_point.reserve(frame.valid.size());
    const bool has_rgb = !frame.rgb.empty();
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        if (!frame.valid(u, v)) continue;
        const Eigen::Vector3f p = frame.camera.unproject(u, v, frame.depth(u, v));
        pcl::PointXYZRGBA q;
        q.x = p.x();
        q.y = p.y();
        q.z = p.z();
        const Rgb c = has_rgb ? frame.rgb(u, v) : Rgb{128, 128, 128};
        q.r = c.r;
        q.g = c.g;
        q.b = c.b;
        q.a = 255;
        cloud->push_back(q);
        pixel_of_point.push_back(v * w + u);
      }
    }
    if (cloud->empty()) return map;
    cloud->width = static_cast<std::uint32_t>(cloud->size());
    cloud->height = 1;
    cloud->is_dense = true;

    pcl::SupervoxelClustering<pcl::PointXYZRGBA> vccs(static_cast<float>(config_.voxel_resolution),
                                                     static_cast<float>(config_.seed_resolution));
    vccs.setUseSingleCameraTransform(config_.single_camera_transform);
    vccs.setInputCloud(cloud);
    vccs.setColorImportance(static_cast<float>(config_.color_importance));
    vccs.setSpatialImportance(static_cast<float>(config_.spatial_importance));
    vccs.setNormalImportance(static_cast<float>(config_.normal_importance));
    std::map<std::uint32_t, pcl::Supervoxel<pcl::PointXYZRGBA>::Ptr> supervoxels;
    vccs.extract(supervoxels);
    const pcl::PointCloud<pcl::PointXYZL>::Ptr labeled = vccs.getLabeledCloud();
    if (labeled->size() != cloud->size())
      throw std::logic_error("vccs: labelled cloud has " + std::to_string(labeled->size()) + " points, expected " +
                             std::to_string(cloud->size()));

    // Supervoxel labels start at 1; points of voxels no supervoxel reached
    // (label 0) become clusters of their own: they vote like plain Algorithm 1.
    std::uint32_t max_label = 0;
    for (const auto& p : labeled->points) max_label = std::max(max_label, p.label);
    std::int32_t next = static_cast<std::int32_t>(max_label) + 1;
    for (std::size_t i = 0; i < labeled->size(); ++i) {
      const std::uint32_t label = labeled->points[i].label;
      map.ids[static_cast<std::size_t>(pixel_of_point[i])] =
          label > 0 ? static_cast<std::int32_t>(label) : next++;
    }
    map.count = next;
    canonicalize(map, frame.valid);
    return map;
  }

 private:
  VccsConfig config_;
};

}  // namespace

std::unique_ptr<Clusterer> make_vccs_clusterer(const VccsConfig& config) {
  return std::make_unique<VccsClusterer>(config);
}

}  // namespace gtbuild
