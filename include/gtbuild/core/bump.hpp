// Bumped objects: an earlier object that the new one shifted (SPEC §3 step 2
// names this case: "something was bumped"). The report's rule gives the
// vacated pixels 0 and the pixels the object moved into to the new object. With
// Bump.Recover on, gtbuild finds the rigid motion of each earlier object that
// left disturbed pixels, and if the moved object explains the new depth:
//   - the pixels of its new place keep its label (they leave the new object);
//   - the vacated pixels that show the background again (their depth matches
//     the background's last observed depth) get the background label.
// Off in the arp3d-tr4 configuration (the report's rules, exactly).
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <vector>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/config.hpp"
#include "gtbuild/core/image.hpp"

namespace gtbuild {

/// One earlier object examined for a bump in frame k.
struct BumpedObject {
  std::uint16_t label = 0;               ///< the earlier object's label j
  std::int64_t object_pixels = 0;        ///< pixels labelled j in S_{k-1}
  std::int64_t disturbed_pixels = 0;     ///< of those, disturbed in frame k
  std::int64_t source_points = 0;        ///< points of j used for the fit (defined in k-1)
  std::int64_t inliers = 0;              ///< of those, on the frame-k surface after the motion
  std::int64_t identity_inliers = 0;     ///< on the frame-k surface without motion
  double fit = 0.0;                      ///< inliers / source_points
  double shift_m = 0.0;                  ///< length of the translation of j's centroid [m]
  double rotation_deg = 0.0;             ///< rotation about the support's normal [deg]
  bool accepted = false;                 ///< the motion explains the new depth (Bump.MinFit)
  std::int64_t moved_pixels = 0;         ///< frame-k pixels given back to j
  std::int64_t restored_background = 0;  ///< vacated pixels given the background label
};

struct BumpResult {
  std::vector<BumpedObject> objects;  ///< every examined object, by label
  LabelImage moved;  ///< frame-k pixels that belong to a moved object j (value j), 0 elsewhere; empty if none
  std::int64_t moved_pixels = 0;  ///< non-zero pixels of `moved`
};

/// The motions the bump search found in one frame k, for other labellings of
/// the same frame (a sweep's points, which share frame k's depth D_k): the
/// search depends only on the object's points in frame k-1, its support's
/// normal, D_k, the camera, τ(z) and the searched ranges, so a labelling whose
/// object j has the very same points (e.g. the same τ with another d_max)
/// finds the same motion, bit for bit, and takes it from here instead of
/// searching again. Keys are compared in full (no hash is trusted).
/// Thread-safe. One memo per frame k and D_k: D_k is not part of the key.
class BumpMemo {
 public:
  /// Everything the search reads but D_k: the search's parameters, the normal, the points.
  struct Key {
    std::vector<double> params;  ///< τ_GT, τ's quadratic term, Bump.MaxShift, Bump.MaxRotation, fx, fy, cx, cy
    std::vector<float> points;   ///< the support normal (3), then the object's points (x, y, z each)
    bool operator==(const Key& o) const { return params == o.params && points == o.points; }
  };
  /// The motion found: translation a, b, h [m] and rotation θ [rad] (bump.cpp's Motion).
  struct Found {
    double a = 0, b = 0, h = 0, theta = 0;
  };
  std::optional<Found> find(const Key& key, std::uint64_t hash) const;
  void put(Key key, std::uint64_t hash, const Found& found);
  /// Searches saved / done (for the benchmarks and tests).
  std::int64_t hits() const;
  std::int64_t misses() const;

 private:
  mutable std::mutex mutex_;
  std::multimap<std::uint64_t, std::pair<Key, Found>> entries_;
  mutable std::int64_t hits_ = 0, misses_ = 0;
};

/// The inputs of one frame k (all images of one size).
struct BumpInputs {
  const LabelImage& previous_labels;  ///< S_{k-1}
  const DepthImage& previous_depth;   ///< D_{k-1}
  const DepthImage& depth;            ///< D_k
  const Changes& changes;             ///< frame k against k-1
  const CameraIntrinsics& camera;
  /// The disturbed pixels that count (GT.LabelMemory: the real disturbance,
  /// labeler.hpp real_disturbance); null = every kDisturbed pixel of `changes`.
  const Mask* disturbed = nullptr;
  /// Motions already found in this frame k by another labelling (null: none kept).
  BumpMemo* memo = nullptr;
};

/// Find the earlier objects that moved between k-1 and k and where they are now.
BumpResult find_bumped_objects(const BumpInputs& in, const LabelConfig& label_config, const BumpConfig& config);

/// After the label update of step 5: moved objects keep their label at their
/// new place; their vacated pixels that match `background_depth` (the
/// background's last observed depth, 0 = unknown) within τ(z) (noise.hpp) become background.
void apply_bumps(LabelImage& labels, BumpResult& bumps, const LabelImage& previous_labels, const DepthImage& depth,
                 const DepthImage& background_depth, const LabelConfig& label_config);

/// The background's last observed depth: where S_k = 1 and D_k is defined, D_k.
/// `memory` starts empty (then it takes the size of `depth`).
void update_background_depth(DepthImage& memory, const LabelImage& labels, const DepthImage& depth);

}  // namespace gtbuild
