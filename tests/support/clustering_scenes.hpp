// The hand-built scenes of the clustering tests (issue 4) and the checks on a
// clustering against the scene's ground truth.
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/labeler.hpp"
#include "synthetic_scene.hpp"

namespace gtbuild::test {

/// Burst-filtered Kinect data: 0.3 σ_z noise, mm quantization, colour noise.
inline RenderOptions filtered_noise(std::uint32_t seed) { return {0.3, true, 4, seed}; }

/// Two boxes of different heights on the table, the lower one touching the taller one's side.
inline Scene two_boxes_scene(int w = 640, int h = 480) {
  Scene s = Scene::scaled(w, h);
  s.boxes.push_back({{-0.05, 0.05, 0.80}, {0.12, 0.10, 0.12}, 0.0, {200, 60, 40}, 1});
  s.boxes.push_back({{0.06, 0.03, 0.80}, {0.10, 0.06, 0.10}, 0.0, {200, 60, 40}, 2});
  return s;
}

/// A sphere (an orange) resting on the table.
inline Scene sphere_scene(int w = 640, int h = 480) {
  Scene s = Scene::scaled(w, h);
  s.spheres.push_back({{0.0, 0.045, 0.80}, 0.045, {230, 140, 30}, 1});
  return s;
}

/// A box standing against the wall, both of the same colour.
inline Scene box_wall_scene(int w = 640, int h = 480) {
  Scene s = Scene::scaled(w, h);
  s.wall = true;
  s.wall_z = 1.05;
  s.table_colour = {170, 170, 170};
  s.wall_colour = {170, 170, 170};
  s.boxes.push_back({{0.0, 0.08, 0.99}, {0.16, 0.16, 0.12}, 0.0, {170, 170, 170}, 1});
  return s;
}

/// A flat sheet 1.5 cm thick lying on the table.
inline Scene sheet_scene(int w = 640, int h = 480) {
  Scene s = Scene::scaled(w, h);
  s.boxes.push_back({{0.0, 0.0075, 0.80}, {0.21, 0.015, 0.15}, 15.0, {150, 120, 90}, 1});
  return s;
}

/// The same scene without its objects (frame 1 of a sequence).
inline Scene empty_of(Scene s) {
  s.boxes.clear();
  s.spheres.clear();
  s.bowls.clear();
  return s;
}

struct StraddleReport {
  std::int64_t excused = 0;    ///< minority pixels within `band` px of the cluster's majority object
  std::int64_t violating = 0;  ///< minority pixels farther away: a cluster spilling into another object
  std::string first;           ///< description of the first violation
};

/// For each cluster, the pixels whose ground-truth object is not the cluster's
/// majority object. They are excused within `band` px of a pixel of the
/// majority object (the contact zone of two surfaces, where the normal windows
/// see both and the depth is within noise of both).
inline StraddleReport straddling(const ClusterMap& map, const LabelImage& truth, int band) {
  std::vector<std::map<std::uint16_t, std::int64_t>> per(static_cast<std::size_t>(map.count));
  for (std::size_t i = 0; i < map.ids.size(); ++i)
    if (map.ids[i] >= 0) ++per[static_cast<std::size_t>(map.ids[i])][truth[i]];
  std::vector<std::uint16_t> major(per.size(), 0);
  for (std::size_t c = 0; c < per.size(); ++c) {
    std::int64_t best = -1;
    for (const auto& [id, n] : per[c])
      if (n > best) best = n, major[c] = id;
  }
  StraddleReport r;
  const int w = truth.width(), h = truth.height();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::int32_t c = map.ids(u, v);
      if (c < 0 || truth(u, v) == major[static_cast<std::size_t>(c)]) continue;
      bool near = false;
      for (int dv = -band; dv <= band && !near; ++dv)
        for (int du = -band; du <= band && !near; ++du) {
          const int a = u + du, b = v + dv;
          if (a >= 0 && b >= 0 && a < w && b < h && truth(a, b) == major[static_cast<std::size_t>(c)]) near = true;
        }
      if (near) {
        ++r.excused;
      } else {
        if (r.violating == 0)
          r.first = "cluster " + std::to_string(c) + " (mostly object " +
                    std::to_string(major[static_cast<std::size_t>(c)]) + ") holds pixel (" + std::to_string(u) + ", " +
                    std::to_string(v) + ") of object " + std::to_string(truth(u, v));
        ++r.violating;
      }
    }
  }
  return r;
}

/// Pixel mask of a ground-truth object among the valid pixels.
inline Mask object_mask(const LabelImage& truth, const Mask& valid, std::uint16_t id) {
  Mask m(truth.width(), truth.height(), 0);
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = (valid[i] && truth[i] == id) ? 1 : 0;
  return m;
}

struct Overlap {
  double iou = 0, precision = 0, recall = 0;
};

inline Overlap overlap(const Mask& got, const Mask& want) {
  std::int64_t tp = 0, fp = 0, fn = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    tp += got[i] && want[i];
    fp += got[i] && !want[i];
    fn += !got[i] && want[i];
  }
  Overlap o;
  if (tp + fp + fn > 0) o.iou = static_cast<double>(tp) / static_cast<double>(tp + fp + fn);
  if (tp + fp > 0) o.precision = static_cast<double>(tp) / static_cast<double>(tp + fp);
  if (tp + fn > 0) o.recall = static_cast<double>(tp) / static_cast<double>(tp + fn);
  return o;
}

/// The scene with only the objects whose id is below `first_missing` (frame
/// `first_missing` of a sequence that places object k before frame k + 1).
inline Scene with_objects_before(Scene s, std::uint16_t first_missing) {
  auto keep = [&](auto& v) {
    v.erase(std::remove_if(v.begin(), v.end(), [&](const auto& o) { return o.id >= first_missing; }), v.end());
  };
  keep(s.boxes);
  keep(s.spheres);
  keep(s.bowls);
  return s;
}

/// Labelling configuration of the scene tests (the report's values; n_cc
/// smaller than 1000 so that a half-resolution object survives).
inline LabelConfig scene_label_config() {
  LabelConfig c;
  c.difference_threshold = 0.010;
  c.perc_threshold = 0.80;
  c.max_dist = 2.0;
  c.min_component_size = 300;
  return c;
}

struct SequenceRun {
  std::vector<Rendered> frames;
  std::vector<LabelImage> labels;    ///< S_1 .. S_n
  std::vector<ClusterMap> clusters;  ///< of frames 2 .. n (index k − 2)
};

/// Algorithm 1 over the sequence that places the objects of `scene` one by one
/// in id order (frame 1 empty), clustering each frame with `clusterer`.
inline SequenceRun run_sequence(const Scene& scene, std::uint16_t objects, const Clusterer& clusterer,
                                const RenderOptions& noise, const LabelConfig& config = scene_label_config()) {
  SequenceRun run;
  for (std::uint16_t k = 1; k <= objects + 1; ++k) {
    RenderOptions o = noise;
    o.seed = noise.seed + 7919u * k;  // independent noise per acquisition
    run.frames.push_back(render(with_objects_before(scene, k), o));
  }
  run.labels.push_back(first_labels(classify_first(run.frames[0].depth, config)));
  for (std::size_t k = 1; k < run.frames.size(); ++k) {
    const Rendered& f = run.frames[k];
    const Mask valid = valid_mask(f.depth, config.max_dist);
    const FrameView view{f.depth, f.rgb, scene.camera, valid};
    run.clusters.push_back(clusterer.cluster(view));
    check_cluster_map(run.clusters.back(), valid, clusterer.name());
    LabelStep step = label_step(run.labels.back(), run.frames[k - 1].depth, f.depth, run.clusters.back(), config,
                                MotionConfig{}, static_cast<std::uint16_t>(k + 1));
    run.labels.push_back(std::move(step.labels));
  }
  return run;
}

/// Pixels of label `value`.
inline Mask label_mask(const LabelImage& labels, std::uint16_t value) {
  Mask m(labels.width(), labels.height(), 0);
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = labels[i] == value ? 1 : 0;
  return m;
}

}  // namespace gtbuild::test
