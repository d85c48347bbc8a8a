// Clustering speed per 640x480 frame (issue 4, item 6).
//
//   build/bench/bench_clustering --benchmark_min_time=0.5
//
// Frames: a synthetic scene (table, wall, three boxes, two spheres; depth
// noise 0.3 σ_z as burst-filtered data, or 1.0 σ_z as a single raw Kinect
// frame; mm quantization) and, when present, the real Kinect frame
// shared/data/kinect-moved/png/depth/0000.png (set GTBUILD_BENCH_REAL_FRAME to
// another depth PNG, with the rgb PNG next to it in ../rgb/).
// Threads: GTBUILD_BENCH_THREADS (default 1: one core, as the 40 ms target is
// stated). GTBUILD_BENCH_KEEP_MEMORY=1 sets mallopt so that glibc keeps freed
// memory for the next frame instead of returning it to the kernel (what a
// long-running build would do; without it every frame's buffers are fresh
// pages and pay their page faults).
#include <benchmark/benchmark.h>
#include <malloc.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/supervoxel_clustering.h>
#include <tbb/global_control.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "clustering_scenes.hpp"
#include "gtbuild/config/config_io.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/normals.hpp"
#include "gtbuild/core/roi.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"

namespace {

using namespace gtbuild;

struct Frame {
  DepthImage depth, previous;
  RgbImage rgb;
  CameraIntrinsics camera;
  Mask valid;
  Mask roi;  // changed pixels against `previous` (the scene without the last object), dilated by 16 px
  bool has_previous = false;
};

test::Scene bench_scene() {
  test::Scene s = test::two_boxes_scene(640, 480);
  s.wall = true;
  s.wall_z = 1.35;
  s.boxes.push_back({{-0.22, 0.04, 0.95}, {0.08, 0.08, 0.16}, 35.0, {60, 90, 200}, 3});
  s.spheres.push_back({{0.20, 0.04, 0.68}, 0.04, {230, 140, 30}, 4});
  s.spheres.push_back({{0.02, 0.035, 0.62}, 0.035, {90, 170, 60}, 5});
  return s;
}

Frame synthetic(double noise) {
  const test::Scene s = bench_scene();
  Frame f;
  test::RenderOptions o{noise, true, 4, 17};
  const test::Rendered after = test::render(s, o);
  o.seed = 18;
  const test::Rendered before = test::render(test::with_objects_before(s, 5), o);
  f.depth = after.depth;
  f.rgb = after.rgb;
  f.previous = before.depth;
  f.has_previous = true;
  f.camera = s.camera;
  return f;
}

Frame real_frame() {
  Frame f;
  const char* env = std::getenv("GTBUILD_BENCH_REAL_FRAME");
  std::filesystem::path depth;
  if (env) {
    depth = env;
  } else {  // shared/data next to the source tree or to one of its parents
    for (std::filesystem::path dir = GTBUILD_SOURCE_DIR; !dir.empty() && dir != dir.parent_path();
         dir = dir.parent_path()) {
      const std::filesystem::path candidate = dir / "shared/data/kinect-moved/png/depth/0000.png";
      if (std::filesystem::exists(candidate)) {
        depth = candidate;
        break;
      }
    }
  }
  if (depth.empty() || !std::filesystem::exists(depth)) return f;
  f.depth = decode_depth_png(read_file(depth), 0.001, depth.string());
  const std::filesystem::path rgb = depth.parent_path().parent_path() / "rgb" / depth.filename();
  if (std::filesystem::exists(rgb)) f.rgb = decode_rgb(read_file(rgb), rgb.string());
  f.camera.cx = 320;  // the recording's camera.json
  f.camera.cy = 240;
  return f;
}

// Frames are built once (rendering is not what is measured).
const Frame& frame(int which) {
  static const Frame frames[3] = {synthetic(0.3), synthetic(1.0), real_frame()};
  return frames[which];
}

const char* frame_name(int which) { return which == 0 ? "filtered" : which == 1 ? "raw" : "kinect"; }

LabelConfig label_config() {
  LabelConfig c;
  c.max_dist = 2.0;
  return c;
}

void prepare(Frame& f) {
  if (!f.valid.empty() || f.depth.empty()) return;
  f.valid = valid_mask(f.depth, label_config().max_dist);
  if (f.has_previous) f.roi = vote_roi(detect_changes(f.previous, f.depth, label_config()), label_config(), 16);
}

ClusterConfig method_config(const std::string& name) {
  ClusterConfig c;
  if (name == "multimodal_border") {
    c.method = ClusterMethod::multimodal;
    c.multimodal.compare = MultimodalCompare::border;
    c.multimodal.angle_threshold_deg = 5.0;
  } else {
    if (!choice_from_name(name, c.method)) throw std::invalid_argument("no clustering method " + name);
  }
  return c;
}

void run(benchmark::State& state, const std::string& method, bool use_roi) {
  Frame& f = const_cast<Frame&>(frame(static_cast<int>(state.range(0))));
  if (f.depth.empty()) {
    state.SkipWithError("no real frame (shared/data/kinect-moved)");
    return;
  }
  prepare(f);
  if (use_roi && f.roi.empty()) {
    state.SkipWithError("no previous frame for a roi");
    return;
  }
  const std::unique_ptr<Clusterer> c = make_clusterer(method_config(method));
  FrameView view{f.depth, f.rgb, f.camera, f.valid};
  if (use_roi) view.roi = &f.roi;
  std::int32_t clusters = 0;
  for (auto _ : state) {
    ClusterMap m = c->cluster(view);
    clusters = m.count;
    benchmark::DoNotOptimize(m.ids.data());
  }
  state.SetLabel(frame_name(static_cast<int>(state.range(0))));
  state.counters["clusters"] = clusters;
  if (use_roi) {
    std::int64_t n = 0;
    for (std::size_t i = 0; i < f.roi.size(); ++i) n += f.roi[i] && f.valid[i];
    state.counters["roi_share"] = static_cast<double>(n) / static_cast<double>(f.roi.size());
  }
}

void BM_Normals(benchmark::State& state) {
  Frame& f = const_cast<Frame&>(frame(static_cast<int>(state.range(0))));
  if (f.depth.empty()) {
    state.SkipWithError("no real frame");
    return;
  }
  prepare(f);
  NormalParams p;
  p.curvature = state.range(1) != 0;
  for (auto _ : state) {
    SurfaceMaps m = estimate_surface(f.depth, f.camera, f.valid, p);
    benchmark::DoNotOptimize(m.normals.data());
  }
  state.SetLabel(std::string(frame_name(static_cast<int>(state.range(0)))) + (p.curvature ? "+curvature" : ""));
}

void BM_Pixel(benchmark::State& s) { run(s, "pixel", false); }
void BM_Planar(benchmark::State& s) { run(s, "planar", false); }
void BM_Multimodal(benchmark::State& s) { run(s, "multimodal", false); }
void BM_MultimodalBorder(benchmark::State& s) { run(s, "multimodal_border", false); }
void BM_Vccs(benchmark::State& s) { run(s, "vccs", false); }
void BM_PlanarRoi(benchmark::State& s) { run(s, "planar", true); }
void BM_MultimodalRoi(benchmark::State& s) { run(s, "multimodal", true); }
void BM_MultimodalBorderRoi(benchmark::State& s) { run(s, "multimodal_border", true); }

/// PCL's own SupervoxelClustering::extract on the frame's valid points, with
/// the parameters of Cluster.Method = vccs: what BM_Vccs costs without our
/// conversion to a cloud and the mapping of the labels back to pixels.
void BM_VccsPclExtractOnly(benchmark::State& state) {
  Frame& f = const_cast<Frame&>(frame(static_cast<int>(state.range(0))));
  if (f.depth.empty()) {
    state.SkipWithError("no real frame (shared/data/kinect-moved)");
    return;
  }
  prepare(f);
  const VccsConfig v = ClusterConfig{}.vccs;
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZRGBA>>();
  for (int y = 0; y < f.depth.height(); ++y)
    for (int x = 0; x < f.depth.width(); ++x) {
      if (!f.valid(x, y)) continue;
      const Eigen::Vector3f p = f.camera.unproject(x, y, f.depth(x, y));
      pcl::PointXYZRGBA q;
      q.x = p.x(), q.y = p.y(), q.z = p.z();
      q.r = q.g = q.b = 128, q.a = 255;
      cloud->push_back(q);
    }
  cloud->width = static_cast<std::uint32_t>(cloud->size());
  cloud->height = 1;
  for (auto _ : state) {
    pcl::SupervoxelClustering<pcl::PointXYZRGBA> vccs(static_cast<float>(v.voxel_resolution),
                                                      static_cast<float>(v.seed_resolution));
    vccs.setUseSingleCameraTransform(v.single_camera_transform);
    vccs.setInputCloud(cloud);
    vccs.setColorImportance(static_cast<float>(v.color_importance));
    vccs.setSpatialImportance(static_cast<float>(v.spatial_importance));
    vccs.setNormalImportance(static_cast<float>(v.normal_importance));
    std::map<std::uint32_t, pcl::Supervoxel<pcl::PointXYZRGBA>::Ptr> supervoxels;
    vccs.extract(supervoxels);
    benchmark::DoNotOptimize(supervoxels.size());
  }
  state.SetLabel(frame_name(static_cast<int>(state.range(0))));
  state.counters["points"] = static_cast<double>(cloud->size());
}

constexpr auto kMs = benchmark::kMillisecond;
BENCHMARK(BM_Normals)->ArgsProduct({{0, 1, 2}, {0, 1}})->Unit(kMs);
BENCHMARK(BM_Pixel)->DenseRange(0, 2)->Unit(kMs);
BENCHMARK(BM_Planar)->DenseRange(0, 2)->Unit(kMs);
BENCHMARK(BM_Multimodal)->DenseRange(0, 2)->Unit(kMs);
BENCHMARK(BM_MultimodalBorder)->DenseRange(0, 2)->Unit(kMs);
BENCHMARK(BM_PlanarRoi)->DenseRange(0, 1)->Unit(kMs);
BENCHMARK(BM_MultimodalRoi)->DenseRange(0, 1)->Unit(kMs);
BENCHMARK(BM_MultimodalBorderRoi)->DenseRange(0, 1)->Unit(kMs);
BENCHMARK(BM_Vccs)->DenseRange(0, 2)->Unit(kMs)->Iterations(2);
BENCHMARK(BM_VccsPclExtractOnly)->DenseRange(0, 2)->Unit(kMs)->Iterations(2);

}  // namespace

int main(int argc, char** argv) {
  const char* threads = std::getenv("GTBUILD_BENCH_THREADS");
  const int n = threads ? std::max(1, std::atoi(threads)) : 1;
  tbb::global_control control(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(n));
  const char* keep = std::getenv("GTBUILD_BENCH_KEEP_MEMORY");
  const bool keep_memory = keep && std::string(keep) == "1";
  // Buffers up to 32 MB (glibc's maximum) from the heap, and no trimming of
  // freed memory below 256 MB: a frame reuses the pages of the previous one.
  if (keep_memory && (mallopt(M_MMAP_THRESHOLD, 32 << 20) != 1 || mallopt(M_TRIM_THRESHOLD, 256 << 20) != 1)) {
    std::fprintf(stderr, "mallopt failed\n");
    return 1;
  }
  benchmark::AddCustomContext("gtbuild_threads", std::to_string(n));
  benchmark::AddCustomContext("gtbuild_keep_memory", keep_memory ? "yes (mallopt)" : "no (glibc defaults)");
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
