#include "gtbuild/io/frame_loader.hpp"

#include "gtbuild/config/errors.hpp"
#include "gtbuild/core/registration.hpp"
#include "gtbuild/io/bag.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/io/pcd_io.hpp"

namespace gtbuild {

namespace {

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

/// A depth image of a calibration for another image size is refused: its intrinsics would be wrong.
void check_calibrated_size(const DepthImage& depth, const SequenceSource& s, const std::string& file) {
  const CameraIntrinsics& c = s.camera;
  if (c.width > 0 && !depth.same_size(c.width, c.height))
    throw InputError(file, "size " + size_text(depth.width(), depth.height()) + " differs from the " +
                               size_text(c.width, c.height) + " the camera (" + s.camera_source +
                               ") is calibrated for");
}

/// The colour of a frame on the depth image's pixels: registered through the
/// colour camera when the sequence has one, else it must have the depth's size.
void attach_colour(Frame& f, RgbImage colour, const SequenceSource& s, const std::string& file) {
  if (s.colour_camera) {
    const CameraIntrinsics& ci = s.colour_camera->intrinsics;
    if (!colour.same_size(ci.width, ci.height))
      throw InputError(file, "size " + size_text(colour.width(), colour.height()) + " differs from the " +
                                 size_text(ci.width, ci.height) + " the colour camera (" + s.camera_source +
                                 ") is calibrated for");
    f.rgb = register_colour(f.depth, s.camera, colour, *s.colour_camera, &f.registration);
    f.rgb_registered = true;
    return;
  }
  if (!colour.same_size(f.depth))
    throw InputError(file, "size " + size_text(colour.width(), colour.height()) + " differs from the depth's " +
                               size_text(f.depth.width(), f.depth.height()) +
                               " (to register colour of another size, give the colour camera and the "
                               "depth-to-colour extrinsics: camera.json \"colour\" and \"depth_to_colour\")");
  f.rgb = std::move(colour);
}

}  // namespace

Frame load_frame(const SequenceSource& sequence, std::size_t index, const FilterConfig& filter,
                 const InputConfig& input) {
  if (index >= sequence.frames.size()) throw std::out_of_range("load_frame: frame index out of range");
  const FrameFiles& files = sequence.frames[index];
  Frame f;
  f.stem = files.stem;
  const double scale = sequence.camera.depth_scale;

  if (sequence.form == SequenceForm::kPcd) {
    PcdFrame pcd = read_organized_pcd(files.depth, input.max_pixels);
    f.depth = std::move(pcd.depth);
    f.rgb = std::move(pcd.rgb);
    f.fitted_camera = pcd.fitted;
    f.depth_source = "pcd";
    return f;
  }

  if (sequence.form == SequenceForm::kBag) {
    BagFrame b = read_bag_frame(sequence, index, input);
    const std::string where = files.depth.string() + " (acquisition " + files.stem + ")";
    if (b.depth.size() == 1) {
      f.depth = std::move(b.depth.front());
      f.depth_source = "bag";
    } else {
      f.depth = filter_burst(b.depth, filter, &f.filter);
      f.depth_source = "bag-burst";
    }
    check_calibrated_size(f.depth, sequence, where);
    if (!b.colour.empty()) attach_colour(f, std::move(b.colour), sequence, where);
    if (!f.rgb.empty()) f.rgb_registered = true;  // no input file holds it: the output's rgb/ does
    return f;
  }

  std::string depth_file;
  if (files.filtered) {
    f.depth = decode_depth(read_file(*files.filtered), scale, files.filtered->string(), &input);
    f.depth_source = "filtered";
    depth_file = files.filtered->string();
  } else if (!files.raw.empty()) {
    std::vector<DepthImage> burst;
    burst.reserve(files.raw.size());
    for (const auto& p : files.raw) {
      burst.push_back(decode_depth(read_file(p), scale, p.string(), &input));
      if (!burst.back().same_size(burst.front()))
        throw InputError(p.string(),
                         "raw frame size differs from " + files.raw.front().filename().string() + " of the same burst");
    }
    f.depth = filter_burst(burst, filter, &f.filter);
    f.depth_source = "raw";
    depth_file = files.raw.front().string();
  } else {
    f.depth = decode_depth(read_file(files.depth), scale, files.depth.string(), &input);
    f.depth_source = "depth";
    depth_file = files.depth.string();
  }
  check_calibrated_size(f.depth, sequence, depth_file);
  if (files.rgb)
    attach_colour(f, decode_rgb(read_file(*files.rgb), files.rgb->string(), &input), sequence, files.rgb->string());
  return f;
}

}  // namespace gtbuild
