# PCL's own PCLConfig.cmake on Debian 12 looks for VTK even for modules that do
# not use it, and VTK's config then fails on a missing MPI target. We use a few
# non-visual modules only: import them directly (also keeps configure fast).
find_path(PCL_INCLUDE_DIR pcl/pcl_config.h PATH_SUFFIXES pcl-1.13 pcl-1.12 REQUIRED)
file(STRINGS "${PCL_INCLUDE_DIR}/pcl/pcl_config.h" _pcl_ver REGEX "#define PCL_VERSION_PRETTY ")
string(REGEX MATCH "\"([0-9.]+)\"" _m "${_pcl_ver}")
set(PCL_VERSION "${CMAKE_MATCH_1}")
find_package(Boost REQUIRED)  # PCL's public headers include a few Boost headers
set(_pcl_prev "")
# io: only the tests link it (PCL's PCD reader and writer are the reference
# of gtbuild's own); gtbuild does not (it brings VTK).
foreach(_mod common octree kdtree search features segmentation io)
  find_library(PCL_${_mod}_LIBRARY pcl_${_mod} REQUIRED)
  add_library(pcl_${_mod} SHARED IMPORTED)
  set_target_properties(pcl_${_mod} PROPERTIES
    IMPORTED_LOCATION "${PCL_${_mod}_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${PCL_INCLUDE_DIR}"
    INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${PCL_INCLUDE_DIR}")
  target_link_libraries(pcl_${_mod} INTERFACE Eigen3::Eigen Boost::headers)
endforeach()
target_link_libraries(pcl_segmentation INTERFACE pcl_features pcl_search pcl_kdtree pcl_octree pcl_common)
target_link_libraries(pcl_io INTERFACE pcl_common)
message(STATUS "PCL ${PCL_VERSION} in ${PCL_INCLUDE_DIR}")
