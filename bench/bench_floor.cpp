// The I/O floor of a build (issue 23, item 3): what no build of DATASET can do
// without, on one core. Every frame's inputs are read and decoded as
// load_frame does it (the depth PNG, or the filtered/ PNG, or every PNG of a
// raw/ burst, and the colour), then one label PNG and one overlay PNG are
// encoded at Output.PngCompression 1, as a build writes them. Nothing else:
// no burst filter, clustering, labelling, file writes, statistics or report.
//
//   bench_floor DATASET BUILD_OUT
//
// BUILD_OUT is a finished build of DATASET: its label images are what the
// floor encodes (decoded before the clock starts; a frame the build did not
// label - a failed sequence - encodes a background image of its size), and
// the overlay is made from them with the build's own make_overlay, also
// before the clock starts. Only the decoding and encoding are timed: CPU time
// of the thread (CLOCK_THREAD_CPUTIME_ID) and wall time. Prints one line:
//   frames F images_decoded N cpu_s C wall_s W missing_labels M
// bench/floor_vs_build.sh runs it side by side with `gtbuild --threads 1 build`.
#include <time.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>

#include "gtbuild/core/config.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/pipeline/process.hpp"
#include "pipeline/overlay.hpp"
#include "pipeline/sequence_writer.hpp"

namespace {
using namespace gtbuild;
namespace fs = std::filesystem;

double thread_cpu() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// Accumulates the CPU and wall time of the timed sections.
struct Timer {
  double cpu = 0.0, wall = 0.0;
  template <class F>
  auto operator()(F&& f) {
    const double c0 = thread_cpu();
    const auto w0 = std::chrono::steady_clock::now();
    auto r = f();
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    cpu += thread_cpu() - c0;
    return r;
  }
};

}  // namespace

int main(int argc, char** argv) {
  // The allocator tuned as gtbuild's main tunes it (freed image buffers
  // reused from the heap, not handed back to the kernel and faulted in
  // again): without it the floor paid a page fault per page of every image
  // it decoded or encoded, which the build does not.
  tune_allocator_for_images();
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s DATASET BUILD_OUT\n", argv[0]);
    return 2;
  }
  try {
    const fs::path dataset = argv[1], out = argv[2];
    const Discovery found = discover_dataset(dataset);
    const InputConfig input;  // the defaults, as a build at the default configuration
    const int compression = OutputConfig{}.png_compression;
    Timer timer;
    long frames = 0, images = 0, missing = 0;
    std::size_t sink = 0;  // the encoded sizes: nothing is optimised away
    for (const SequenceSource& s : found.sequences) {
      if (s.form == SequenceForm::kPcd) continue;  // the synthetic corpora have none
      const double scale = s.camera.depth_scale;
      for (const FrameFiles& f : s.frames) {
        ++frames;
        // Decode, as load_frame does.
        DepthImage depth;
        if (f.filtered) {
          depth = timer([&] { return decode_depth_png(read_file(*f.filtered), scale, f.filtered->string(), &input); });
          ++images;
        } else if (!f.raw.empty()) {
          for (const fs::path& p : f.raw) {
            DepthImage d = timer([&] { return decode_depth_png(read_file(p), scale, p.string(), &input); });
            if (depth.empty()) depth = std::move(d);
            ++images;
          }
        } else {
          depth = timer([&] { return decode_depth_png(read_file(f.depth), scale, f.depth.string(), &input); });
          ++images;
        }
        RgbImage rgb;
        if (f.rgb) {
          rgb = timer([&] { return decode_rgb(read_file(*f.rgb), f.rgb->string(), &input); });
          ++images;
        }
        // The build's labels of this frame (not timed).
        const fs::path label_file = out / s.id / "labels" / (f.stem + ".png");
        LabelImage labels;
        std::error_code ec;
        if (fs::exists(label_file, ec)) {
          labels = decode_label_png(read_file(label_file), label_file.string());
        } else {
          labels = LabelImage(depth.width(), depth.height(), kLabelBackground);
          ++missing;
        }
        const RgbImage overlay = make_overlay(labels, rgb, depth);  // not timed
        // Encode, as SequenceWriter::encode does.
        sink += timer([&] { return encode_label_png(labels, compression); }).size();
        sink += timer([&] { return encode_picture_png(overlay, compression); }).size();
      }
    }
    std::printf("frames %ld images_decoded %ld cpu_s %.3f wall_s %.3f missing_labels %ld encoded_bytes %zu\n", frames,
                images, timer.cpu, timer.wall, missing, sink);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_floor: %s\n", e.what());
    return 1;
  }
}
