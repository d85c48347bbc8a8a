// `vccs`: Voxel Cloud Connectivity Segmentation (Papon et al. 2013) through
// pcl::SupervoxelClustering, which lives in the VCCS module (gtbuild-vccs.so,
// vccs_module.cpp): loaded here, with dlopen, when a vccs clusterer is made.
//
// Where the module is: gtbuild/core/module.hpp.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <vector>

#include "gtbuild/core/module.hpp"
#include "methods.hpp"
#include "vccs_module.hpp"

namespace gtbuild {
namespace {

/// The module's function; throws std::runtime_error naming where it looked.
GtbuildVccsSupervoxels load_vccs_module() {
  void* f = find_module_symbol(kVccsModuleFile, kVccsModuleSymbol);
  if (!f)
    throw std::runtime_error(std::string("Cluster.Method vccs: the VCCS module ") + kVccsModuleFile +
                             " is not installed (looked for " + module_search_text(kVccsModuleFile) + ")");
  return reinterpret_cast<GtbuildVccsSupervoxels>(f);
}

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
    supervoxels_ = load_vccs_module();
  }

  std::string name() const override { return "vccs"; }

  ClusterMap cluster(const FrameView& frame) const override {
    const int w = frame.valid.width();
    const int h = frame.valid.height();
    ClusterMap map;
    map.ids = Image<std::int32_t>(w, h, ClusterMap::kNoCluster);

    // A dense cloud of the valid pixels only (no NaNs reach PCL), with the
    // pixel index of each point to map the labels back.
    std::vector<GtbuildVccsPoint> cloud;
    std::vector<std::int32_t> pixel_of_point;
    cloud.reserve(frame.valid.size());
    pixel_of_point.reserve(frame.valid.size());
    const bool has_rgb = !frame.rgb.empty();
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        if (!frame.valid(u, v)) continue;
        const Eigen::Vector3f p = frame.camera.unproject(u, v, frame.depth(u, v));
        const Rgb c = has_rgb ? frame.rgb(u, v) : Rgb{128, 128, 128};
        cloud.push_back({p.x(), p.y(), p.z(), c.r, c.g, c.b, 255});
        pixel_of_point.push_back(v * w + u);
      }
    }
    if (cloud.empty()) return map;

    const GtbuildVccsParams params{
        static_cast<float>(config_.voxel_resolution),  static_cast<float>(config_.seed_resolution),
        static_cast<float>(config_.color_importance),  static_cast<float>(config_.spatial_importance),
        static_cast<float>(config_.normal_importance), config_.single_camera_transform ? 1 : 0};
    std::vector<std::uint32_t> labels(cloud.size());
    char error[256] = {};
    if (supervoxels_(&params, cloud.data(), cloud.size(), labels.data(), error, sizeof error) != 0)
      throw std::runtime_error(error[0] ? error : "vccs: supervoxel clustering failed");

    // Supervoxel labels start at 1; points of voxels no supervoxel reached
    // (label 0) become clusters of their own: they vote like plain Algorithm 1.
    std::uint32_t max_label = 0;
    for (const std::uint32_t label : labels) max_label = std::max(max_label, label);
    std::int32_t next = static_cast<std::int32_t>(max_label) + 1;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      const std::uint32_t label = labels[i];
      map.ids[static_cast<std::size_t>(pixel_of_point[i])] = label > 0 ? static_cast<std::int32_t>(label) : next++;
    }
    map.count = next;
    canonicalize(map, frame.valid);
    return map;
  }

 private:
  VccsConfig config_;
  GtbuildVccsSupervoxels supervoxels_ = nullptr;  ///< the module's, loaded once the configuration is valid
};

}  // namespace

std::unique_ptr<Clusterer> make_vccs_clusterer(const VccsConfig& config) {
  return std::make_unique<VccsClusterer>(config);
}

}  // namespace gtbuild
