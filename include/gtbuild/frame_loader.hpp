// Load one acquisition of a discovered sequence: decode, convert, filter.
#pragma once

#include <optional>
#include <string>

#include "gtbuild/camera.hpp"
#include "gtbuild/config.hpp"
#include "gtbuild/dataset.hpp"
#include "gtbuild/filter.hpp"
#include "gtbuild/image.hpp"

namespace gtbuild {

struct Frame {
  std::string stem;
  DepthImage depth;          ///< filtered depth D_k [m]
  RgbImage rgb;              ///< empty when the sequence has no colour
  std::string depth_source;  ///< filtered | raw | depth | pcd
  FilterCounters filter;     ///< when computed from raw/
  std::optional<CameraIntrinsics> fitted_camera;  ///< PCD form: intrinsics fitted to the cloud's points
};

/// Decode frame `index` of `sequence`, each image (and PCD cloud) within the
/// limits of `input`, checked on its header before it is decoded. Throws
/// InputError naming the file.
Frame load_frame(const SequenceSource& sequence, std::size_t index, const FilterConfig& filter,
                 const InputConfig& input = InputConfig{});

}  // namespace gtbuild
