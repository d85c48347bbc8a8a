// A whole synthetic corpus: plan the sequences, make their scenes, then render,
// sense and write every frame in parallel. Each frame depends only on its
// scene and its (seed, sequence, frame) key, so the files are the same
// whatever the number of threads.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/synth/synth.hpp"
#include "random.hpp"

namespace gtbuild::synth {
namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

void SynthConfig::validate() const {
  auto fail = [](const std::string& what) { throw ConfigError(what); };
  if (sequences < 0) fail("synth: --sequences must be >= 0, got " + std::to_string(sequences));
  if (sequences == 0 && images < 1) fail("synth: --images must be >= 1, got " + std::to_string(images));
  if (objects_min < 1) fail("synth: --objects minimum must be >= 1, got " + std::to_string(objects_min));
  if (objects_max < objects_min)
    fail("synth: --objects maximum " + std::to_string(objects_max) + " is below the minimum " +
         std::to_string(objects_min));
  if (objects_max > 60) fail("synth: --objects maximum must be <= 60, got " + std::to_string(objects_max));
  if (!(raw_share >= 0.0 && raw_share <= 1.0)) fail("synth: --raw-share must lie in [0, 1]");
  if (width < 64 || height < 48 || width > 4096 || height > 4096)
    fail("synth: image size " + std::to_string(width) + "x" + std::to_string(height) + " outside 64x48 .. 4096x4096");
  if (burst < 1 || burst > 64) fail("synth: burst must have 1..64 frames");
  if (min_defined < 1 || min_defined > burst) fail("synth: min_defined must lie in 1..burst");
  if (!(table_share >= 0.0 && floor_share >= 0.0 && table_share + floor_share <= 1.0))
    fail("synth: table_share and floor_share must be >= 0 with a sum <= 1");
  if (!(bump_probability >= 0.0 && bump_probability <= 1.0)) fail("synth: bump_probability must lie in [0, 1]");
  if (png_compression < 0 || png_compression > 9) fail("synth: png_compression must lie in 0..9");
  const SensorModel& s = sensor;
  if (s.profile == NoiseProfile::kKinect) {
    if (s.disparity_subpixel <= 0)
      fail("synth: the kinect noise profile needs disparity steps (disparity_subpixel > 0)");
    if (!(s.static_steps >= 0.0 && s.dynamic_steps >= 0.0 && s.tail_offset >= 0.0 && s.tail_gain >= 0.0))
      fail("synth: kinect noise: static_steps, dynamic_steps, tail_offset and tail_gain must be >= 0");
    if (!(s.tail_probability >= 0.0 && s.tail_probability < 1.0) ||
        !(s.flying_probability >= 0.0 && s.flying_probability <= 1.0))
      fail("synth: kinect noise: tail_probability must lie in [0, 1), flying_probability in [0, 1]");
    if (s.tail_cell < 1 || s.tail_cell > 64) fail("synth: kinect noise: tail_cell must lie in 1..64 px");
  }
}

std::vector<SequencePlan> plan_corpus(const SynthConfig& config) {
  config.validate();
  const std::uint64_t seed = config.seed;
  auto count_of = [&](int i) {
    detail::Rng r(detail::hash_of(seed, static_cast<std::uint64_t>(i), detail::kStreamCount));
    return r.integer(config.objects_min, config.objects_max);
  };
  std::vector<SequencePlan> plans;
  if (config.sequences > 0) {
    for (int i = 0; i < config.sequences; ++i) plans.push_back({i, SceneType::kTable, count_of(i), false, {}});
  } else {
    int total = 0;
    for (int i = 0; total < config.images; ++i) {
      int c = std::min(count_of(i), config.images - total);
      if (c < config.objects_min && !plans.empty() &&
          plans.back().objects - (config.objects_min - c) >= config.objects_min) {
        plans.back().objects -= config.objects_min - c;  // keep every sequence within MIN..MAX
        c = config.objects_min;
      }
      plans.push_back({i, SceneType::kTable, c, false, {}});
      total += c;
    }
  }
  const int n = static_cast<int>(plans.size());
  for (SequencePlan& p : plans) {
    if (p.index < 3) {  // small corpora still have every kind of scene
      p.type = p.index == 0 ? SceneType::kTable : p.index == 1 ? SceneType::kFloor : SceneType::kOutdoor;
    } else {
      const double x = detail::unit(detail::hash_of(seed, static_cast<std::uint64_t>(p.index), detail::kStreamType));
      p.type = x < config.table_share                        ? SceneType::kTable
               : x < config.table_share + config.floor_share ? SceneType::kFloor
                                                             : SceneType::kOutdoor;
    }
    char name[32];
    std::snprintf(name, sizeof name, "seq%03d", p.index);
    p.id = std::string(scene_group(p.type)) + "/" + name;
  }
  // Exactly round(raw_share * n) sequences get raw bursts, chosen by hash rank.
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  auto rank = [&](int i) { return detail::hash_of(seed, static_cast<std::uint64_t>(i), detail::kStreamRaw); };
  std::sort(order.begin(), order.end(), [&](int a, int b) { return rank(a) < rank(b); });
  const int raw = static_cast<int>(std::lround(config.raw_share * n));
  for (int i = 0; i < raw; ++i) plans[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])].raw = true;
  return plans;
}

namespace {

std::string stem_of(int k) {
  char s[16];
  std::snprintf(s, sizeof s, "%04d", k - 1);
  return s;
}

double round_to(double x, double step) { return std::round(x / step) * step; }

json vec(const Eigen::Vector3d& v, double step = 0.001) {
  return json::array({round_to(v.x(), step), round_to(v.y(), step), round_to(v.z(), step)});
}

/// What one frame contributes to the statistics.
struct FrameStats {
  std::vector<std::int64_t> reference;  ///< reference pixels per label 0..k
  std::vector<std::int64_t> unmasked;   ///< noise-free visible pixels per label 0..k
  double own_depth = 0.0;               ///< [m] median noise-free depth of the new object's reference pixels
  std::int64_t filtered_undefined = 0;
};

std::vector<std::int64_t> histogram(const LabelImage& l, int max_label) {
  std::vector<std::int64_t> h(static_cast<std::size_t>(max_label) + 1, 0);
  for (std::size_t i = 0; i < l.size(); ++i)
    if (l[i] <= max_label) ++h[l[i]];
  return h;
}

/// Create `dir`, or empty it when it holds an earlier synth output; refuse anything else.
void prepare_directory(const fs::path& dir, const char* option) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec))
      throw ConfigError(std::string("synth: ") + option + " " + dir.string() + " is not a directory");
    if (!fs::is_empty(dir, ec)) {
      if (!fs::exists(dir / ".gtbuild-synth", ec))
        throw ConfigError(std::string("synth: ") + option + " " + dir.string() +
                          " is not empty and holds no earlier synth output (.gtbuild-synth); choose an empty "
                          "or new directory");
      for (const auto& e : fs::directory_iterator(dir)) fs::remove_all(e.path());
    }
  }
  fs::create_directories(dir, ec);
  if (ec) throw ConfigError(std::string("synth: cannot create ") + dir.string() + ": " + ec.message());
  write_file_atomic(dir / ".gtbuild-synth", std::string("written by gtbuild synth; replaced by the next run\n"));
}

bool inside(const fs::path& a, const fs::path& b) {  // a is b or below b
  const fs::path ca = fs::weakly_canonical(a), cb = fs::weakly_canonical(b);
  auto ia = ca.begin();
  for (auto ib = cb.begin(); ib != cb.end(); ++ib, ++ia) {
    if (ib->empty()) continue;  // trailing separator
    if (ia == ca.end() || *ia != *ib) return false;
  }
  return true;
}

}  // namespace

StaticPair static_pair(const SynthConfig& config, const SequencePlan& plan, bool filtered, int margin) {
  const SceneSpec scene = make_scene(config, plan);
  const int k = scene.frames();
  const RenderedFrame r = render_frame(scene, k);
  StaticPair p;
  for (int which = 0; which < 2; ++which) {
    const Sensor sensor(
        r, scene, config.sensor,
        NoiseKey{config.seed, static_cast<std::uint32_t>(plan.index), static_cast<std::uint32_t>(k + 1000 * which)});
    DepthImage d = filtered ? sensor.burst(config.burst, config.min_defined).filtered : sensor.frame(0);
    (which == 0 ? p.first : p.second) = std::move(d);
  }
  const int w = r.labels.width(), h = r.labels.height();
  p.background = Mask(w, h, 0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float z = r.depth(u, v);
      bool clear = r.labels(u, v) == kLabelBackground && p.first(u, v) > 0.0f && p.second(u, v) > 0.0f;
      const float jump = static_cast<float>(config.sensor.edge_jump + 0.01 * z);
      for (int dv = -margin; clear && dv <= margin; ++dv)
        for (int du = -margin; clear && du <= margin; ++du) {
          if (!r.labels.contains(u + du, v + dv)) continue;
          if (r.labels(u + du, v + dv) != kLabelBackground || std::abs(r.depth(u + du, v + dv) - z) > jump)
            clear = false;
        }
      p.background(u, v) = clear;
    }
  return p;
}

namespace {

FrameStats generate_frame(const SynthConfig& config, const SequencePlan& plan, const SceneSpec& scene,
                          const RenderedFrame& r, int k, const fs::path& seq_dir, const fs::path& ref_dir) {
  const Sensor sensor(r, scene, config.sensor,
                      NoiseKey{config.seed, static_cast<std::uint32_t>(plan.index), static_cast<std::uint32_t>(k)});
  const std::string stem = stem_of(k);
  const double scale = scene.camera.intrinsics.depth_scale;
  const int level = config.png_compression;
  DepthImage filtered;
  if (plan.raw) {  // every frame of the burst is written; the mean only masks the reference
    BurstAverager burst(r.depth.width(), r.depth.height());
    DepthImage f;
    for (int b = 0; b < config.burst; ++b) {
      sensor.frame(b, f);
      burst.add(f);
      const Bytes png = encode_depth_png(f, scale, level);
      if (b == 0) write_file_atomic(seq_dir / "depth" / (stem + ".png"), png, Sync::writeback);
      char name[16];
      std::snprintf(name, sizeof name, "%02d.png", b);
      write_file_atomic(seq_dir / "raw" / stem / name, png, Sync::writeback);
    }
    filtered = burst.mean(config.min_defined);
  } else {
    Sensor::Burst b = sensor.burst(config.burst, config.min_defined);
    write_file_atomic(seq_dir / "depth" / (stem + ".png"), encode_depth_png(b.single, scale, level), Sync::writeback);
    write_file_atomic(seq_dir / "filtered" / (stem + ".png"), encode_depth_png(b.filtered, scale, level),
                      Sync::writeback);
    filtered = std::move(b.filtered);
  }
  write_file_atomic(seq_dir / "rgb" / (stem + ".png"), encode_rgb_png(sensor.rgb(), level), Sync::writeback);

  const LabelImage ref = reference_labels(r, filtered);
  write_file_atomic(ref_dir / (stem + ".png"), encode_label_png(ref, level), Sync::writeback);
  write_file_atomic(ref_dir / "depth" / (stem + ".png"), encode_depth_png(r.depth, scale, level), Sync::writeback);
  // The true amodal masks: every object of the frame with the later ones removed.
  for (int label = 2; label <= k; ++label) {
    Mask m = amodal_mask(scene, k, static_cast<std::uint16_t>(label));
    bool any = false;
    for (std::size_t i = 0; i < m.size(); ++i)
      if (m[i]) m[i] = 255, any = true;
    if (any)
      write_file_atomic(ref_dir / "amodal" / stem / (std::to_string(label) + ".png"), encode_grey8_png(m, level),
                        Sync::writeback);
  }

  FrameStats s;
  s.reference = histogram(ref, k);
  s.unmasked = histogram(r.labels, k);
  s.filtered_undefined = s.reference[0];
  if (k >= 2) {
    std::vector<float> z;
    for (std::size_t i = 0; i < ref.size(); ++i)
      if (ref[i] == k) z.push_back(r.depth[i]);
    if (!z.empty()) {
      auto mid = z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2);
      std::nth_element(z.begin(), mid, z.end());
      s.own_depth = *mid;
    }
  }
  return s;
}

std::string camera_json(const CameraIntrinsics& c) {
  json j{{"fx", round_to(c.fx, 1e-4)},
         {"fy", round_to(c.fy, 1e-4)},
         {"cx", round_to(c.cx, 1e-4)},
         {"cy", round_to(c.cy, 1e-4)},
         {"depth_scale", c.depth_scale}};
  return j.dump(1) + "\n";
}

const char* support_name(SceneType t) {
  return t == SceneType::kTable ? "table" : t == SceneType::kFloor ? "floor" : "ground";
}

json objects_json(const SynthConfig& config, const SequencePlan& plan, const SceneSpec& scene,
                  const std::vector<FrameStats>& frames, std::vector<ObjectStats>* stats) {
  json j;
  j["sequence"] = plan.id;
  j["scene"] = scene_group(scene.type);
  j["frames"] = scene.frames();
  j["width"] = scene.camera.width;
  j["height"] = scene.camera.height;
  j["depth_source"] = plan.raw ? "raw" : "filtered";
  const Eigen::Vector3d forward = scene.camera.pose.rotation.col(2);
  j["camera"] =
      json{{"position_m", vec(scene.camera.pose.translation)},
           {"height_above_support_m", round_to(scene.camera.pose.translation.z() - scene.support_height, 1e-3)},
           {"tilt_deg", round_to(std::asin(-forward.z()) * 180.0 / detail::kPi, 0.01)},
           {"baseline_m", config.sensor.baseline}};
  j["support"] = json{{"kind", support_name(scene.type)}, {"height_m", round_to(scene.support_height, 1e-3)}};
  const FrameStats& last = frames.back();
  json objects = json::array();
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& o = scene.objects[i];
    const int label = static_cast<int>(i) + 2;
    const FrameStats& own = frames[i + 1];
    ObjectStats st;
    st.label = label;
    st.pixels = own.reference[static_cast<std::size_t>(label)];
    st.pixels_unmasked = own.unmasked[static_cast<std::size_t>(label)];
    st.pixels_last = last.reference[static_cast<std::size_t>(label)];
    st.depth = own.own_depth;
    stats->push_back(st);
    json b = nullptr;
    for (const Bump& bump : scene.bumps)
      if (bump.object == static_cast<int>(i)) b = stem_of(bump.frame);
    const double yaw = std::atan2(o.pose.rotation(1, 0), o.pose.rotation(0, 0));
    objects.push_back(json{
        {"label", label},
        {"placed_in", stem_of(label)},
        {"kind", o.kind},
        {"shape", o.shape},
        {"orientation", o.orientation},
        {"size_m", round_to(o.dimensions.maxCoeff(), 1e-3)},
        {"dimensions_m", vec(o.dimensions)},
        {"distance_m", round_to((o.pose.translation - scene.camera.pose.translation).norm(), 1e-3)},
        {"depth_m", round_to(st.depth, 1e-3)},
        {"pixels", st.pixels},
        {"pixels_unmasked", st.pixels_unmasked},
        {"pixels_last_frame", st.pixels_last},
        {"on", o.support == 0 ? json(support_name(scene.type)) : json(o.support + 1)},
        {"position_m", vec(o.pose.translation)},
        {"yaw_deg", round_to(yaw * 180.0 / detail::kPi, 0.1)},
        {"same_colour_as_background", o.same_colour_as_background},
        {"dark_patch", o.dark_patch},
        {"bumped_in", b},
    });
  }
  j["objects"] = objects;
  json bumps = json::array();
  for (const Bump& b : scene.bumps)
    bumps.push_back(json{{"frame", stem_of(b.frame)},
                         {"label", b.object + 2},
                         {"shift_m", vec(b.shift)},
                         {"yaw_deg", round_to(b.yaw * 180.0 / detail::kPi, 0.1)}});
  j["bumps"] = bumps;
  json undefined = json::array();
  for (const FrameStats& f : frames) undefined.push_back(f.filtered_undefined);
  j["filtered_undefined_pixels"] = undefined;
  return j;
}

}  // namespace

CorpusSummary write_corpus(const SynthConfig& config, const fs::path& out, const fs::path& reference) {
  const auto t0 = std::chrono::steady_clock::now();
  config.validate();
  if (out.empty() || reference.empty()) throw ConfigError("synth: --out and --reference are required");
  if (inside(out, reference) || inside(reference, out))
    throw ConfigError("synth: --out " + out.string() + " and --reference " + reference.string() +
                      " must be separate directories, neither inside the other");
  const std::vector<SequencePlan> plans = plan_corpus(config);
  prepare_directory(out, "--out");
  prepare_directory(reference, "--reference");

  const std::size_t n = plans.size();
  std::vector<SceneSpec> scenes(n);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) { scenes[i] = make_scene(config, plans[i]); });

  // Sequences in parallel (longest first, for a short tail); within one, frames in order so
  // that each is rendered from the one before. Rows inside a frame run in parallel too.
  std::vector<std::vector<FrameStats>> stats(n);
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return scenes[a].frames() > scenes[b].frames(); });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t it = r.begin(); it != r.end(); ++it) {
      const std::size_t i = order[it];
      const SequencePlan& plan = plans[i];
      SequenceRenderer renderer(scenes[i]);
      for (int k = 1; k <= scenes[i].frames(); ++k)
        stats[i].push_back(
            generate_frame(config, plan, scenes[i], renderer.render(k), k, out / plan.id, reference / plan.id));
    }
  });

  CorpusSummary sum;
  std::map<std::string, int> kinds, groups;
  int raw = 0;
  json sequences = json::array();
  for (std::size_t i = 0; i < n; ++i) {
    const SequencePlan& plan = plans[i];
    const SceneSpec& scene = scenes[i];
    write_file_atomic(out / plan.id / "camera.json", camera_json(scene.camera.intrinsics));
    std::vector<ObjectStats> objects;
    const json oj = objects_json(config, plan, scene, stats[i], &objects);
    write_file_atomic(reference / plan.id / "objects.json", oj.dump(1) + "\n");
    ++sum.sequences;
    sum.images_with_objects += scene.frames() - 1;
    sum.bumps += static_cast<int>(scene.bumps.size());
    for (const ObjectStats& o : objects) {
      ++sum.objects;
      if (o.pixels < 1000) ++sum.objects_under_1000px;
    }
    for (const SceneObject& o : scene.objects) ++kinds[o.kind];
    ++groups[scene_group(scene.type)];
    raw += plan.raw;
    sum.sequence_ids.push_back(plan.id);
    sequences.push_back(plan.id);
  }
  json c;
  c["generator"] = "gtbuild synth";
  c["seed"] = config.seed;
  c["width"] = config.width;
  c["height"] = config.height;
  c["objects_per_sequence"] = json::array({config.objects_min, config.objects_max});
  c["noise"] = noise_profile_name(config.sensor.profile);
  c["burst"] = config.burst;
  c["min_defined"] = config.min_defined;
  c["sequences"] = sum.sequences;
  c["raw_sequences"] = raw;
  c["images_with_objects"] = sum.images_with_objects;
  c["objects"] = sum.objects;
  c["objects_under_1000px"] = sum.objects_under_1000px;
  c["share_under_1000px"] = sum.objects ? round_to(double(sum.objects_under_1000px) / sum.objects, 1e-4) : 0.0;
  c["bumps"] = sum.bumps;
  c["kinds"] = kinds;
  c["scenes"] = groups;
  c["sequence_ids"] = sequences;
  write_file_atomic(reference / "corpus.json", c.dump(1) + "\n");
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

}  // namespace gtbuild::synth
