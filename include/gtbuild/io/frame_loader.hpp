// Load one acquisition of a discovered sequence: decode, convert, filter.
#pragma once

#include <optional>
#include <string>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/config.hpp"
#include "gtbuild/core/filter.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/core/registration.hpp"
#include "gtbuild/io/dataset.hpp"

namespace gtbuild {

struct Frame {
  std::string stem;
  DepthImage depth;          ///< filtered depth D_k [m]
  RgbImage rgb;              ///< on the depth's pixels; empty when the sequence has no colour
  std::string depth_source;  ///< filtered | raw | depth | pcd | bag | bag-burst
  FilterCounters filter;     ///< when computed from raw/ (or a bag's burst)
  std::optional<CameraIntrinsics> fitted_camera;  ///< PCD form: intrinsics fitted to the cloud's points
  /// The colour was registered to the depth (registration.hpp) or decoded from
  /// a bag: no input file holds `rgb` as it is (the build writes it, rgb/<stem>.png).
  bool rgb_registered = false;
  RegistrationCounts registration;  ///< when registered through a colour camera
};

/// Decode frame `index` of `sequence`, each image (and PCD cloud) within the
/// limits of `input`, checked on its header before it is decoded. Throws
/// InputError naming the file.
Frame load_frame(const SequenceSource& sequence, std::size_t index, const FilterConfig& filter,
                 const InputConfig& input = InputConfig{});

}  // namespace gtbuild
