# Debian splits OpenCV into per-module -dev packages; OpenCVConfig.cmake ships
# only with the meta package libopencv-dev, which drags in every module (dnn,
# viz, contrib...). We need three modules: find them directly.
find_path(OpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
set(OpenCV_VERSION "unknown")
file(STRINGS "${OpenCV_INCLUDE_DIR}/opencv2/core/version.hpp" _cv_ver REGEX "#define CV_VERSION_(MAJOR|MINOR|REVISION) ")
foreach(_part MAJOR MINOR REVISION)
  string(REGEX MATCH "CV_VERSION_${_part} +([0-9]+)" _m "${_cv_ver}")
  set(_cv_${_part} "${CMAKE_MATCH_1}")
endforeach()
set(OpenCV_VERSION "${_cv_MAJOR}.${_cv_MINOR}.${_cv_REVISION}")
foreach(_mod core imgproc imgcodecs)
  find_library(OpenCV_${_mod}_LIBRARY opencv_${_mod} REQUIRED)
  add_library(opencv_${_mod} SHARED IMPORTED)
  set_target_properties(opencv_${_mod} PROPERTIES
    IMPORTED_LOCATION "${OpenCV_${_mod}_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${OpenCV_INCLUDE_DIR}")
endforeach()
set_property(TARGET opencv_imgproc PROPERTY INTERFACE_LINK_LIBRARIES opencv_core)
set_property(TARGET opencv_imgcodecs PROPERTY INTERFACE_LINK_LIBRARIES opencv_core)
message(STATUS "OpenCV ${OpenCV_VERSION} (core, imgproc, imgcodecs) in ${OpenCV_INCLUDE_DIR}")
