// What the optional per-frame outputs (issue 7) cost on one real 640x480
// Kinect frame, against the outputs every build writes (labels, overlay).
// Single core. Files go to a temporary directory (page cache; no fsync).
//
//   build/bench/bench_outputs --benchmark_min_time=1
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "gtbuild/core/amodal.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/io/ocid.hpp"
#include "gtbuild/io/pcd_io.hpp"
#include "gtbuild/io/ply_io.hpp"
#include "gtbuild/pipeline/coco.hpp"
#include "gtbuild/pipeline/process.hpp"
#include "gtbuild/pipeline/report.hpp"
#include "pipeline/overlay.hpp"
#include "test_support.hpp"

namespace {
using namespace gtbuild;

/// The first frame of tests/data/kinect-moved, a colour gradient, and labels:
/// background on the defined pixels up to 2 m, four boxes as objects 2..5.
struct Frame {
  DepthImage depth;
  RgbImage rgb;
  LabelImage labels;
  CameraIntrinsics camera;
  test::TempDir dir;
  Frame() {
    const std::string data = std::string(GTBUILD_SOURCE_DIR) + "/tests/data/kinect-moved/";
    camera = parse_camera_json(read_text_file(data + "camera.json"), "camera.json");
    depth = decode_depth_png(read_file(data + "depth/0000.png"), camera.depth_scale, "0000.png");
    const int w = depth.width(), h = depth.height();
    rgb = RgbImage(w, h);
    labels = LabelImage(w, h, 0);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        rgb(u, v) = {static_cast<std::uint8_t>(u * 255 / w), static_cast<std::uint8_t>(v * 255 / h), 128};
        const float z = depth(u, v);
        if (z > 0.0f && z <= 2.0f) labels(u, v) = 1;
      }
    const int boxes[4][4] = {{100, 200, 80, 60}, {260, 240, 120, 90}, {420, 180, 60, 140}, {300, 380, 150, 50}};
    for (int b = 0; b < 4; ++b)
      for (int v = boxes[b][1]; v < boxes[b][1] + boxes[b][3]; ++v)
        for (int u = boxes[b][0]; u < boxes[b][0] + boxes[b][2]; ++u)
          if (labels(u, v) != 0) labels(u, v) = static_cast<std::uint16_t>(b + 2);
  }
};

Frame& frame() {
  static Frame f;  // benchmark fixture: built once
  return f;
}

void BM_LabelsPng(benchmark::State& st) {
  Frame& f = frame();
  for (auto _ : st) write_file_atomic(f.dir / "labels.png", encode_label_png(f.labels, 1), Sync::writeback);
}
BENCHMARK(BM_LabelsPng)->Unit(benchmark::kMillisecond);

void BM_OverlayPng(benchmark::State& st) {
  Frame& f = frame();
  for (auto _ : st)
    write_file_atomic(f.dir / "overlay.png", encode_picture_png(make_overlay(f.labels, f.rgb, f.depth), 1),
                      Sync::writeback);
}
BENCHMARK(BM_OverlayPng)->Unit(benchmark::kMillisecond);

// Output.PngCompression: 1 (default) = zlib level 1 with the SUB row filter,
// 2..9 = that level with libpng's adaptive filters (src/io/image_io.cpp).
void BM_LabelsPngLevel(benchmark::State& st) {
  Frame& f = frame();
  std::size_t bytes = 0;
  for (auto _ : st) bytes = encode_label_png(f.labels, static_cast<int>(st.range(0))).size();
  st.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_LabelsPngLevel)->Arg(1)->Arg(2)->Arg(6)->Unit(benchmark::kMillisecond);

void BM_OverlayPngLevel(benchmark::State& st) {
  Frame& f = frame();
  const RgbImage overlay = make_overlay(f.labels, f.rgb, f.depth);
  std::size_t bytes = 0;
  for (auto _ : st) bytes = encode_picture_png(overlay, static_cast<int>(st.range(0))).size();
  st.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_OverlayPngLevel)->Arg(1)->Arg(2)->Arg(6)->Unit(benchmark::kMillisecond);

void BM_Thumbnail(benchmark::State& st) {
  Frame& f = frame();
  const RgbImage overlay = make_overlay(f.labels, f.rgb, f.depth);
  for (auto _ : st) benchmark::DoNotOptimize(make_thumbnail(overlay));
}
BENCHMARK(BM_Thumbnail)->Unit(benchmark::kMillisecond);

void BM_CocoMasks(benchmark::State& st) {
  Frame& f = frame();
  for (auto _ : st) {
    std::size_t n = 0;
    for (const ObjectMask& m : object_masks(f.labels)) n += rle_to_string(m.counts).size();
    benchmark::DoNotOptimize(n);
  }
}
BENCHMARK(BM_CocoMasks)->Unit(benchmark::kMillisecond);

// The amodal annotations of a frame (issue 20): the serial stage records the
// new object's extent (label_region), the writing stage computes every
// object's amodal mask and its RLE. Here every box has its own extent, grown
// by 20 px to the left so that the box left of it covers part of it.
void BM_CocoAmodal(benchmark::State& st) {
  Frame& f = frame();
  AmodalTracker::Extents extents(6);
  for (std::uint16_t l = 2; l <= 5; ++l) {
    RegionMask r = label_region(f.labels, l);
    RegionMask g = r;
    g.u0 = std::max(0, r.u0 - 20);
    g.width = r.width + (r.u0 - g.u0);
    g.bits.assign(static_cast<std::size_t>(g.width) * g.height, 1);
    g.pixels = static_cast<std::int64_t>(g.bits.size());
    extents[l] = std::make_shared<const RegionMask>(std::move(g));
  }
  for (auto _ : st) {
    benchmark::DoNotOptimize(label_region(f.labels, 5));
    std::size_t n = 0;
    for (const AmodalObject& o : amodal_objects(f.labels, extents))
      n += rle_to_string(region_rle(o.label, o.amodal, f.labels.width(), f.labels.height()).counts).size();
    benchmark::DoNotOptimize(n);
  }
}
BENCHMARK(BM_CocoAmodal)->Unit(benchmark::kMillisecond);

// The OCID layout of a frame: rgb, depth (mm) and label PNGs and the XYZRGBA PCD, written.
void BM_OcidLayout(benchmark::State& st) {
  Frame& f = frame();
  for (auto _ : st) {
    write_file_atomic(f.dir / "rgb.png", encode_rgb_png(f.rgb, 1));
    write_file_atomic(f.dir / "depth.png", encode_depth_png(f.depth, 0.001, 1));
    write_file_atomic(f.dir / "label.png", encode_label_png(to_ocid_labels(f.labels, true), 1));
    write_file_atomic(f.dir / "cloud.pcd", encode_xyzrgba_pcd(f.depth, f.rgb, f.camera));
  }
  st.counters["pcd_bytes"] = static_cast<double>(std::filesystem::file_size(f.dir / "cloud.pcd"));
}
BENCHMARK(BM_OcidLayout)->Unit(benchmark::kMillisecond);

void BM_CloudPcd(benchmark::State& st) {
  Frame& f = frame();
  for (auto _ : st) write_labelled_pcd(f.dir / "cloud.pcd", f.depth, f.rgb, f.labels, f.camera);
  st.counters["bytes"] = static_cast<double>(std::filesystem::file_size(f.dir / "cloud.pcd"));
}
BENCHMARK(BM_CloudPcd)->Unit(benchmark::kMillisecond);

void BM_MeshBuild(benchmark::State& st) {
  Frame& f = frame();
  for (auto _ : st) benchmark::DoNotOptimize(mesh_from_depth(f.depth, f.rgb, f.labels, f.camera, 0.03));
}
BENCHMARK(BM_MeshBuild)->Unit(benchmark::kMillisecond);

void BM_MeshEncode(benchmark::State& st) {
  Frame& f = frame();
  const LabelledMesh mesh = mesh_from_depth(f.depth, f.rgb, f.labels, f.camera, 0.03);
  for (auto _ : st) benchmark::DoNotOptimize(encode_ply(mesh));
  st.counters["vertices"] = static_cast<double>(mesh.vertices.size());
  st.counters["faces"] = static_cast<double>(mesh.faces.size());
}
BENCHMARK(BM_MeshEncode)->Unit(benchmark::kMillisecond);

void BM_MeshPly(benchmark::State& st) {
  Frame& f = frame();
  for (auto _ : st) write_labelled_ply(f.dir / "mesh.ply", f.depth, f.rgb, f.labels, f.camera, 0.03);
  st.counters["bytes"] = static_cast<double>(std::filesystem::file_size(f.dir / "mesh.ply"));
}
BENCHMARK(BM_MeshPly)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  tune_allocator_for_images();
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
