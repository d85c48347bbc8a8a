# ROS 1 bag input (src/io/bag.cpp, docs/input.md): Debian's rosbag_storage
# (package librosbag-storage-dev, from ros-ros-comm 1.15, the storage half of
# librosbag-dev without the roscpp client library) and the message headers of
# libsensor-msgs-dev. An optional component (docs/input.md says why it is off
# by default): without it, src/io/bag_stub.cpp makes every bag a failed
# sequence that says so. scripts/build.sh (CI, the container image) turns it on.
#
# Debian's CMake configs of these packages go through ament (ROS 2's CMake
# layer, which runs a Python module at configure time): the headers and the
# libraries are found directly instead, like OpenCV's (OpenCVComponents.cmake).
option(GTBUILD_ROSBAG "Read ROS 1 .bag recordings (needs librosbag-storage-dev, libsensor-msgs-dev)" OFF)
if(GTBUILD_ROSBAG)
  find_path(GTBUILD_ROSBAG_INCLUDE_DIR rosbag/bag.h REQUIRED)
  find_path(GTBUILD_SENSOR_MSGS_INCLUDE_DIR sensor_msgs/Image.h REQUIRED)
  # Headers that rosbag/bag.h includes from ROS 2's packages, each in its own directory.
  set(_rosbag_includes ${GTBUILD_ROSBAG_INCLUDE_DIR} ${GTBUILD_SENSOR_MSGS_INCLUDE_DIR})
  foreach(_pkg pluginlib class_loader rcutils rcpputils ament_index_cpp)
    find_path(GTBUILD_ROSBAG_${_pkg}_DIR ${_pkg} PATH_SUFFIXES ${_pkg} NO_DEFAULT_PATH PATHS /usr/include REQUIRED)
    list(APPEND _rosbag_includes ${GTBUILD_ROSBAG_${_pkg}_DIR})
  endforeach()
  set(_rosbag_libs)
  foreach(_lib rosbag_storage rostime roscpp_serialization console_bridge cpp_common)
    find_library(GTBUILD_ROSBAG_${_lib}_LIBRARY ${_lib} REQUIRED)
    list(APPEND _rosbag_libs ${GTBUILD_ROSBAG_${_lib}_LIBRARY})
  endforeach()
  add_library(gtbuild_rosbag INTERFACE IMPORTED)
  # Imported: its include directories are system ones (no warnings of ours in ROS headers).
  set_target_properties(gtbuild_rosbag PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_rosbag_includes}"
                                                  INTERFACE_LINK_LIBRARIES "${_rosbag_libs}")
  message(STATUS "ROS bag input: on (rosbag_storage in ${GTBUILD_ROSBAG_INCLUDE_DIR})")
else()
  message(STATUS "ROS bag input: off (GTBUILD_ROSBAG=OFF; scripts/build.sh turns it on)")
endif()
