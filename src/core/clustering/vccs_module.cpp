// The VCCS module (gtbuild-vccs.so): pcl::SupervoxelClustering (Papon et al.
// 2013) behind the C function of vccs_module.hpp. The only translation unit
// that sees PCL's segmentation; loaded by vccs.cpp when a vccs clusterer is
// made, so that other runs do not load PCL at all.
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include <cstdio>
#include <exception>
#include <map>

#include "vccs_module.hpp"

namespace {
void put_error(char* error, std::size_t size, const char* what) {
  if (error && size > 0) std::snprintf(error, size, "%s", what);
}
}  // namespace

extern "C" __attribute__((visibility("default"))) int gtbuild_vccs_supervoxels_v1(const GtbuildVccsParams* params,
                                                                                  const GtbuildVccsPoint* points,
                                                                                  std::size_t n, std::uint32_t* labels,
                                                                                  char* error, std::size_t error_size) {
  try {
    // Our errors name the sequence and frame; PCL's console lines would not.
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZRGBA>>();
    cloud->resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      pcl::PointXYZRGBA& q = (*cloud)[i];
      q.x = points[i].x;
      q.y = points[i].y;
      q.z = points[i].z;
      q.r = points[i].r;
      q.g = points[i].g;
      q.b = points[i].b;
      q.a = points[i].a;
    }
    cloud->width = static_cast<std::uint32_t>(n);
    cloud->height = 1;
    cloud->is_dense = true;

    pcl::SupervoxelClustering<pcl::PointXYZRGBA> vccs(params->voxel_resolution, params->seed_resolution);
    vccs.setUseSingleCameraTransform(params->single_camera_transform != 0);
    vccs.setInputCloud(cloud);
    vccs.setColorImportance(params->color_importance);
    vccs.setSpatialImportance(params->spatial_importance);
    vccs.setNormalImportance(params->normal_importance);
    std::map<std::uint32_t, pcl::Supervoxel<pcl::PointXYZRGBA>::Ptr> supervoxels;
    vccs.extract(supervoxels);
    const pcl::PointCloud<pcl::PointXYZL>::Ptr labeled = vccs.getLabeledCloud();
    if (labeled->size() != n) {
      char what[160];
      std::snprintf(what, sizeof what, "vccs: labelled cloud has %zu points, expected %zu", labeled->size(), n);
      put_error(error, error_size, what);
      return -1;
    }
    for (std::size_t i = 0; i < n; ++i) labels[i] = labeled->points[i].label;
    return 0;
  } catch (const std::exception& e) {
    put_error(error, error_size, e.what());
  } catch (...) {
    put_error(error, error_size, "vccs: unknown exception");
  }
  return -1;
}
