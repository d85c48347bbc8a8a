#include "gtbuild/frame_loader.hpp"

#include "gtbuild/errors.hpp"
#include "gtbuild/files.hpp"
#include "gtbuild/image_io.hpp"
#include "gtbuild/pcd_io.hpp"

namespace gtbuild {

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

  if (files.filtered) {
    f.depth = decode_depth_png(read_file(*files.filtered), scale, files.filtered->string(), &input);
    f.depth_source = "filtered";
  } else if (!files.raw.empty()) {
    std::vector<DepthImage> burst;
    burst.reserve(files.raw.size());
    for (const auto& p : files.raw) {
      burst.push_back(decode_depth_png(read_file(p), scale, p.string(), &input));
      if (!burst.back().same_size(burst.front()))
        throw InputError(p.string(), "raw frame size differs from " + files.raw.front().filename().string() +
                                         " of the same burst");
    }
    f.depth = filter_burst(burst, filter, &f.filter);
    f.depth_source = "raw";
  } else {
    f.depth = decode_depth_png(read_file(files.depth), scale, files.depth.string(), &input);
    f.depth_source = "depth";
  }
  if (files.rgb) {
    f.rgb = decode_rgb(read_file(*files.rgb), files.rgb->string(), &input);
    if (!f.rgb.same_size(f.depth))
      throw InputError(files.rgb->string(), "size " + std::to_string(f.rgb.width()) + "x" +
                                                std::to_string(f.rgb.height()) + " differs from the depth's " +
                                                std::to_string(f.depth.width()) + "x" +
                                                std::to_string(f.depth.height()));
  }
  return f;
}

}  // namespace gtbuild
