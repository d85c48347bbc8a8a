// What durability costs (issue 24, docs/nightly.md "Crash consistency"):
// writing the per-frame files of one sequence into its staging directory and
// committing it, three ways, on the file system of the temporary directory
// (TMPDIR; on the development machine an ext4 on a virtio disk):
//
//   0 rename only: each file written and renamed, no fsync, the directory
//     renamed into place (what gtbuild did before issue 24);
//   1 fsync per file: each file synced before its rename (Sync::full), then
//     commit_dir;
//   2 writeback + sync_tree: each file's write-back started (Sync::writeback),
//     every file and directory synced once at the commit (commit_dir, the
//     files' fsyncs from up to 8 threads at once): what a build does;
//   3 writeback + one syncfs(2) of the whole file system, then the renames: the
//     alternative not taken (it also waits for every other process's dirty
//     data on that file system).
//
// The files are the real ones of a 640x480 Kinect frame (labels, overlay and
// thumbnail, about 0.3 MB); 30 frames per iteration; single thread.
//
//   build/bench/bench_durability --benchmark_min_time=2
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <unistd.h>

#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/pipeline/report.hpp"
#include "pipeline/overlay.hpp"
#include "test_support.hpp"

namespace {
using namespace gtbuild;
namespace fs = std::filesystem;

constexpr int kFrames = 30;

struct Files {
  Bytes labels, overlay, thumb;
  Files() {
    const std::string data = std::string(GTBUILD_SOURCE_DIR) + "/tests/data/kinect-moved/";
    const CameraIntrinsics camera = parse_camera_json(read_text_file(data + "camera.json"), "camera.json");
    const DepthImage depth = decode_depth_png(read_file(data + "depth/0000.png"), camera.depth_scale, "0000.png");
    const int w = depth.width(), h = depth.height();
    RgbImage rgb(w, h);
    LabelImage l(w, h, 0);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        rgb(u, v) = {static_cast<std::uint8_t>(u * 255 / w), static_cast<std::uint8_t>(v * 255 / h), 128};
        if (depth(u, v) > 0.0f && depth(u, v) <= 2.0f) l(u, v) = u > w / 2 && v > h / 2 ? 2 : 1;
      }
    const RgbImage o = make_overlay(l, rgb, depth);
    labels = encode_label_png(l, 1);
    overlay = encode_picture_png(o, 1);
    thumb = make_thumbnail(o);
  }
};

const Files& files() {
  static const Files f;  // benchmark fixture: built once
  return f;
}

/// Before issue 24: open, write, close, rename; no fsync.
void plain_write(const fs::path& path, const Bytes& b) {
  const fs::path tmp = path.parent_path() / (".tmp." + path.filename().string());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0 || ::write(fd, b.data(), b.size()) != static_cast<ssize_t>(b.size()) || ::close(fd) != 0)
    throw std::runtime_error("write failed");
  fs::rename(tmp, path);
}

void BM_CommitSequence(benchmark::State& st) {
  const Files& f = files();
  const int mode = static_cast<int>(st.range(0));
  test::TempDir t;
  int n = 0;
  for (auto _ : st) {
    const fs::path final_dir = t / ("seq" + std::to_string(n++ % 2));
    const fs::path staging = t / ".seq.staging.1";
    for (const char* d : {"labels", "overlay", "thumbs"}) fs::create_directories(staging / d);
    for (int k = 0; k < kFrames; ++k) {
      const std::string stem = std::to_string(1000 + k);
      const std::pair<fs::path, const Bytes*> out[] = {{staging / "labels" / (stem + ".png"), &f.labels},
                                                       {staging / "overlay" / (stem + ".png"), &f.overlay},
                                                       {staging / "thumbs" / (stem + ".jpg"), &f.thumb}};
      for (const auto& [path, bytes] : out) {
        if (mode == 0)
          plain_write(path, *bytes);
        else
          write_file_atomic(path, *bytes, mode == 1 ? Sync::full : Sync::writeback);  // 2, 3: writeback
      }
    }
    if (mode == 3) {  // experiment: one syncfs instead of an fsync per file
      const int fd = ::open(staging.c_str(), O_RDONLY | O_DIRECTORY);
      ::syncfs(fd);
      ::close(fd);
    }
    if (mode == 0 || mode == 3) {
      const fs::path old = t / ".seq.old.1";
      if (fs::exists(final_dir)) fs::rename(final_dir, old);
      fs::rename(staging, final_dir);
      fs::remove_all(old);
      if (mode == 3) sync_dir(t.path());
    } else {
      commit_dir(staging, final_dir, t / ".seq.old.1");
    }
  }
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations()) * kFrames);  // frames per second
}
BENCHMARK(BM_CommitSequence)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();

/// One corpus file replaced durably (the corpus files, the manifest) against a plain rename.
void BM_CorpusFile(benchmark::State& st) {
  const Files& f = files();
  test::TempDir t;
  for (auto _ : st) {
    if (st.range(0) == 0)
      plain_write(t / "frames.csv", f.overlay);
    else
      write_file_atomic(t / "frames.csv", f.overlay);
  }
}
BENCHMARK(BM_CorpusFile)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
