// Pieces of the pipeline shared by its translation units (not installed).
#pragma once

#include <string>

#include "gtbuild/build.hpp"
#include "gtbuild/files.hpp"
#include "gtbuild/image.hpp"

namespace gtbuild {

/// Fig. 1(b) of the report: the scene greyed, valid pixels brighter, objects in
/// a distinct, stable colour per label.
RgbImage make_overlay(const LabelImage& labels, const RgbImage& rgb, const DepthImage& depth);

/// Stable colour of object label k >= 2.
Rgb label_colour(std::uint16_t label);

std::string sequence_stats_json(const SequenceResult& result, const Config& config);
std::string dataset_stats_json(const BuildResult& result, const BuildOptions& options);
std::string frames_csv(const BuildResult& result);

/// Progress line on stderr: frames done / total and rate, at most twice a second.
class Progress {
 public:
  Progress(std::int64_t total_frames, bool enabled);
  ~Progress();
  void frame_done();
  void finish();

 private:
  struct State;
  State* state_;
};

}  // namespace gtbuild
