// The interface between the core's `vccs` clusterer and the VCCS module
// (gtbuild-vccs.so, src/vccs/vccs_module.cpp): pcl::SupervoxelClustering
// behind one C function. PCL's segmentation library and its dependencies
// (features, filters, search, octree, kdtree, ...) take about 10x the start-up
// time of the rest of the program to load and relocate (docs/performance.md,
// "Start-up"); the module keeps them out of every process that does not
// cluster with VCCS: it is loaded (dlopen) when a vccs clusterer is made.
#pragma once

#include <cstddef>
#include <cstdint>

extern "C" {

struct GtbuildVccsParams {
  float voxel_resolution;       ///< [m]
  float seed_resolution;        ///< [m]
  float color_importance;       ///< [-]
  float spatial_importance;     ///< [-]
  float normal_importance;      ///< [-]
  int single_camera_transform;  ///< 0 or 1
};

struct GtbuildVccsPoint {
  float x, y, z;  ///< [m], camera frame
  std::uint8_t r, g, b, a;
};

/// Supervoxels of the `n` points: labels[i] is the supervoxel of point i
/// (from 1; 0: no supervoxel reached its voxel). Returns 0, or -1 with a
/// NUL-terminated message of at most `error_size` bytes in `error`. No C++
/// exception leaves it.
using GtbuildVccsSupervoxels = int (*)(const GtbuildVccsParams* params, const GtbuildVccsPoint* points, std::size_t n,
                                       std::uint32_t* labels, char* error, std::size_t error_size);
}

namespace gtbuild {
/// The module's file name, and the symbol of its GtbuildVccsSupervoxels
/// (versioned: a module of another interface is refused by name).
constexpr const char* kVccsModuleFile = "gtbuild-vccs.so";
constexpr const char* kVccsModuleSymbol = "gtbuild_vccs_supervoxels_v1";
}  // namespace gtbuild
