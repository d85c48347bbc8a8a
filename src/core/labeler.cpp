#include "gtbuild/core/labeler.hpp"

#include "byte_words.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace gtbuild {

VoteResult vote(const ClusterMap& clusters, const Changes& changes, const LabelConfig& config) {
  require_same_size(clusters.ids, changes.map, "vote");
  if (!(config.perc_threshold >= 0.0 && config.perc_threshold <= 1.0))
    throw std::invalid_argument("GT.PercThreshold must be in [0, 1]");
  const std::size_t n = static_cast<std::size_t>(clusters.count);
  const bool known_sizes = clusters.pixel_counts.size() == n;
  const std::vector<std::int64_t> counted = known_sizes ? std::vector<std::int64_t>{} : clusters.sizes();
  const std::vector<std::int64_t>& size = known_sizes ? clusters.pixel_counts : counted;
  // Most pixels are comparable and unchanged (nor newly defined): each counts as comparable and nothing else, so a
  // cluster's comparable pixels are its size less its other pixels, and only those other pixels
  // (eight quiet ones skipped at a time) are looked at. Per cluster: [not counted as comparable,
  // counted as changed, changed by the object's rule], interleaved: one cache line per update.
  std::vector<std::uint32_t> counts(3 * n, 0);
  const std::int32_t* id = clusters.ids.data();
  const std::uint8_t* cls = changes.map.data();
  const std::size_t npx = changes.map.size();
  const bool newly = config.newly_defined_changed;
  auto pixel = [&](std::size_t i) {
    const std::int32_t c = id[i];
    if (c < 0) return;
    const std::uint8_t f = cls[i];
    std::uint32_t* cc = &counts[3 * static_cast<std::size_t>(c)];
    if (f & kComparable) {
      if (f & kChanged) ++cc[1];
    } else if (newly && (f & kNewlyDefined)) {
      ++cc[1];
    } else {
      ++cc[0];
    }
    cc[2] += (f & kChanged) || (newly && (f & kNewlyDefined));
  };
  std::size_t i = 0;
  for (; i + 8 <= npx; i += 8) {
    const std::uint64_t w = bytes::word(cls + i);
    if (bytes::has(w, kComparable) == bytes::kOnes && (bytes::has(w, kChanged) | bytes::has(w, kNewlyDefined)) == 0)
      continue;
    for (std::size_t j = i; j < i + 8; ++j) pixel(j);
  }
  for (; i < npx; ++i) pixel(i);
  VoteResult r;
  r.clusters = clusters.count;
  // votes[c + 1]: cluster c voted (votes[0]: no cluster), for the branch-free fill below.
  std::vector<std::uint8_t> votes(n + 1, 0);
  const double alpha = config.perc_threshold;
  for (std::size_t c = 0; c < n; ++c) {
    const std::int64_t comparable = size[c] - counts[3 * c], changed = counts[3 * c + 1];
    const std::int64_t was_changed = counts[3 * c + 2];
    if (changed > 0) ++r.candidate_clusters;
    // changed >= α·comparable, with a margin against rounding of α (0.8·5 = 4).
    const double need = alpha * static_cast<double>(comparable) - 1e-9;
    if (comparable > 0 && changed > 0 && static_cast<double>(changed) >= need) {
      votes[c + 1] = 1;
      ++r.voting_clusters;
      r.voted_pixels += size[c];
      r.voted_unchanged += size[c] - was_changed;
    } else {
      r.rejected_changed += was_changed;
    }
  }
  r.object = Mask(changes.map.width(), changes.map.height(), 0);
  if (r.voting_clusters > 0) {
    std::uint8_t* obj = r.object.data();
    static_assert(ClusterMap::kNoCluster == -1, "votes[id + 1] maps no cluster to votes[0]");
    for (std::size_t p = 0; p < npx; ++p) obj[p] = votes[static_cast<std::size_t>(std::max(id[p], -1) + 1)];
  }
  return r;
}

ComponentFilterResult remove_insignificant_components(Mask& object, const DepthImage& previous_depth,
                                                      const DepthImage& depth, const LabelConfig& config) {
  if (!(config.min_significance > 0.0)) return {};
  Components cc = connected_components(object, config.connectivity);
  return remove_insignificant_components(object, cc, previous_depth, depth, config);
}

ComponentFilterResult remove_insignificant_components(Mask& object, Components& cc, const DepthImage& previous_depth,
                                                      const DepthImage& depth, const LabelConfig& config) {
  if (!(config.min_significance > 0.0)) return {};
  require_same_size(object, depth, "remove_insignificant_components");
  require_same_size(previous_depth, depth, "remove_insignificant_components");
  require_same_size(cc, depth, "remove_insignificant_components");
  const std::size_t n = cc.sizes.size();
  std::vector<std::vector<float>> decrease(n), z(n);
  for (const ComponentRun& run : cc.runs) {
    const auto c = static_cast<std::size_t>(run.id);
    const std::uint8_t* in = object.row(run.row);
    const float* zp = previous_depth.row(run.row);
    const float* zk = depth.row(run.row);
    for (int u = run.begin; u < run.end; ++u) {
      if (!in[u] || !(zp[u] > 0.0f && zk[u] > 0.0f)) continue;
      decrease[c].push_back(zp[u] - zk[u]);
      z[c].push_back(zk[u]);
    }
  }
  auto median = [](std::vector<float>& v) {
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return static_cast<double>(*mid);
  };
  const NoiseModel noise = noise_model(config);
  return remove_components_if(object, cc, [&](std::size_t c) {
    if (decrease[c].empty()) return false;  // all newly defined: no evidence either way
    const double zc = median(z[c]);
    return median(decrease[c]) < config.min_significance * noise.sigma(zc);
  });
}

std::int64_t grow_object(Mask& object, const Changes& changes, const DepthImage& previous_depth,
                         const DepthImage& depth, const LabelConfig& config) {
  if (!(config.grow_threshold > 0.0)) return 0;
  require_same_size(object, changes.map, "grow_object");
  require_same_size(previous_depth, depth, "grow_object");
  require_same_size(object, depth, "grow_object");
  const int w = object.width(), h = object.height();
  const NoiseModel noise = noise_model(config);
  auto eligible = [&](std::size_t i) {
    const std::uint8_t f = changes.map[i];
    if (!(f & kComparable) || !(f & kValid) || (f & kDisturbed)) return false;
    const double zp = previous_depth[i], zk = depth[i];
    return zp - zk > std::max(config.grow_threshold + config.depth_quadratic * zp * zp,
                              config.min_significance * noise.sigma(zp));
  };
  // Breadth-first from every mask pixel: the result is the set of eligible
  // pixels connected to the mask, whatever the visiting order.
  std::vector<std::int32_t> queue;
  for (std::size_t i = 0; i < object.size(); ++i)
    if (object[i]) queue.push_back(static_cast<std::int32_t>(i));
  std::int64_t added = 0;
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const int i = queue[head], u = i % w, v = i / w;
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du) {
        const int x = u + du, y = v + dv;
        if ((du == 0 && dv == 0) || x < 0 || y < 0 || x >= w || y >= h) continue;
        const std::size_t j = static_cast<std::size_t>(y) * w + x;
        // Along the surface only: no depth jump in frame k between the pixel
        // grown from and the new one (a contact rim continues the object; a
        // background pixel that the sensor's edge fattening pulled nearer does not).
        if (object[j] || !eligible(j) || noise.jump(depth[i], depth[j], noise.significant_sigmas())) continue;
        object[j] = 1;
        ++added;
        queue.push_back(static_cast<std::int32_t>(j));
      }
  }
  return added;
}

void update_labels(LabelImage& labels, const Mask& object, const Changes& changes, std::uint16_t k) {
  require_same_size(labels, changes.map, "update_labels");
  require_same_size(object, changes.map, "update_labels");
  std::uint16_t* s = labels.data();
  const std::uint8_t* obj = object.data();
  const std::uint8_t* cls = changes.map.data();
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (obj[i]) s[i] = k;
    if (cls[i] & kDisturbed) s[i] = kLabelNone;
    if (!(cls[i] & kValid)) s[i] = kLabelNone;
  }
}

std::int64_t keep_physical_regions(Mask& mask, const DepthImage& depth, std::int64_t min_pixels, double min_area,
                                   const CameraIntrinsics& camera, int connectivity) {
  require_same_size(mask, depth, "keep_physical_regions");
  Components cc = connected_components(mask, connectivity);
  remove_small_components(mask, cc, min_pixels, min_area, depth, camera.fx, camera.fy);
  std::int64_t kept = 0;
  for (std::int64_t n : cc.sizes) kept += n;
  return kept;
}

Mask real_disturbance(const LabelImage& previous_labels, const DepthImage& surface, const DepthImage& depth,
                      const LabelConfig& config, const CameraIntrinsics& camera) {
  require_same_size(previous_labels, depth, "real_disturbance");
  require_same_size(surface, depth, "real_disturbance");
  const NoiseModel noise = noise_model(config);
  Mask out(depth.width(), depth.height(), 0);
  bool any = false;
  // significant(z) grows with z: nothing below its value at z = 0 can be significant
  // (a float test that rejects nearly every pixel before the per-depth one).
  // Found by 64-pixel blocks without a branch (few blocks hold a candidate), tested exactly there.
  const float lowest = 0.999f * static_cast<float>(noise.significant(0.0));
  const float* s = surface.data();
  const float* d = depth.data();
  const std::size_t n = out.size();
  constexpr std::size_t kBlock = 64;
  for (std::size_t b = 0; b < n; b += kBlock) {
    const std::size_t end = std::min(n, b + kBlock);
    unsigned candidate = 0;
    for (std::size_t i = b; i < end; ++i) candidate |= d[i] - s[i] > lowest;
    if (!candidate) continue;
    for (std::size_t i = b; i < end; ++i) {
      const float zs = s[i], zk = d[i];
      if (!(zk - zs > lowest) || previous_labels[i] == kLabelNone || !(zs > 0.0f) || !(zk > 0.0f)) continue;
      if (static_cast<double>(zk) - zs > noise.significant(zs, zk)) out[i] = 1, any = true;
    }
  }
  if (any)
    keep_physical_regions(out, depth, config.min_component_size, config.min_disturbed_area * 1e-4, camera,
                          config.connectivity);
  return out;
}

void update_memory(LabelImage& memory, const Mask& object, const Mask& released, std::uint16_t k) {
  require_same_size(memory, object, "update_memory");
  if (!released.empty()) require_same_size(memory, released, "update_memory");
  std::uint16_t* m = memory.data();
  const std::uint8_t* obj = object.data();
  const std::uint8_t* rel = released.empty() ? nullptr : released.data();
  static_assert(kLabelNone == 0, "a released pixel is masked to 0");
  if (!rel) {
    for (std::size_t i = 0; i < memory.size(); ++i) m[i] = obj[i] ? k : m[i];
    return;
  }
  // The object's pixels take k, the other released pixels none: one select per pixel (vectorised).
  for (std::size_t i = 0; i < memory.size(); ++i) {
    const std::uint16_t o = static_cast<std::uint16_t>(-static_cast<std::uint16_t>(obj[i] != 0));
    const std::uint16_t r = static_cast<std::uint16_t>(-static_cast<std::uint16_t>(rel[i] != 0));
    m[i] = static_cast<std::uint16_t>((k & o) | (m[i] & static_cast<std::uint16_t>(~(o | r))));
  }
}

Emission emit_labels(const LabelImage& memory, const DepthImage& depth, const DepthImage& surface,
                     const LabelConfig& config, const CameraIntrinsics& camera) {
  require_same_size(memory, depth, "emit_labels");
  const bool known = !surface.empty();
  if (known) require_same_size(surface, depth, "emit_labels");
  const NoiseModel noise = noise_model(config);
  const float dmax = static_cast<float>(config.max_dist);
  const float lowest = 0.999f * static_cast<float>(noise.significant(0.0));
  Emission e;
  e.labels = LabelImage(depth.width(), depth.height(), kLabelNone);
  e.off_surface = Mask(depth.width(), depth.height(), 0);
  const float* d = depth.data();
  const std::uint16_t* m = memory.data();
  std::uint16_t* out = e.labels.data();
  const std::size_t n = depth.size();
  // A valid pixel emits its owner (one select per pixel, no branch).
  static_assert(kLabelNone == 0, "the select below masks with 0");
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint16_t in = static_cast<std::uint16_t>((d[i] > 0.0f) & (d[i] <= dmax));
    out[i] = static_cast<std::uint16_t>(m[i] & static_cast<std::uint16_t>(-in));
  }
  bool any = false;
  if (known) {
    // Off its owner's surface: only where |z - r| exceeds the smallest significant difference (see
    // real_disturbance), which few pixels do; found by blocks without a branch, tested exactly there.
    const float* r = surface.data();
    constexpr std::size_t kBlock = 64;
    for (std::size_t b = 0; b < n; b += kBlock) {
      const std::size_t end = std::min(n, b + kBlock);
      unsigned candidate = 0;
      for (std::size_t i = b; i < end; ++i) candidate |= (out[i] != kLabelNone) & (std::abs(d[i] - r[i]) > lowest);
      if (!candidate) continue;
      for (std::size_t i = b; i < end; ++i) {
        if (out[i] == kLabelNone || !(std::abs(d[i] - r[i]) > lowest)) continue;
        if (r[i] > 0.0f && std::abs(static_cast<double>(d[i]) - r[i]) > noise.significant(d[i], r[i]))
          e.off_surface[i] = 1, any = true;
      }
    }
  }
  if (!any) return e;
  e.off_surface_pixels = keep_physical_regions(e.off_surface, depth, config.min_component_size,
                                               config.min_disturbed_area * 1e-4, camera, config.connectivity);
  if (e.off_surface_pixels > 0)
    for (std::size_t i = 0; i < depth.size(); ++i)
      if (e.off_surface[i]) e.labels[i] = kLabelNone;
  return e;
}

void adopt_new_owners(DepthImage& surface, const LabelImage& memory, const LabelImage* previous,
                      const DepthImage& depth) {
  require_same_size(memory, depth, "adopt_new_owners");
  if (surface.empty() || !previous) {
    surface = depth;
    return;
  }
  require_same_size(surface, depth, "adopt_new_owners");
  require_same_size(*previous, depth, "adopt_new_owners");
  const std::uint16_t* m = memory.data();
  const std::uint16_t* p = previous->data();
  const float* d = depth.data();
  float* r = surface.data();
  for (std::size_t i = 0, n = depth.size(); i < n; ++i) {  // a select of loaded values: vectorised
    const float now = d[i], kept = r[i];
    r[i] = m[i] != p[i] ? now : kept;
  }
}

void follow_surface(DepthImage& surface, const DepthImage& depth, const Mask& off_surface) {
  require_same_size(surface, depth, "follow_surface");
  require_same_size(off_surface, depth, "follow_surface");
  for (std::size_t i = 0; i < depth.size(); ++i)
    if (depth[i] > 0.0f && !off_surface[i]) surface[i] = depth[i];
}

LabelImage first_labels(const Changes& first) {
  LabelImage s(first.map.width(), first.map.height(), kLabelNone);
  for (std::size_t i = 0; i < s.size(); ++i)
    if (first.map[i] & kValid) s[i] = kLabelBackground;
  return s;
}

void release_moved_pixels(Mask& object, const BumpResult& bumps) {
  if (bumps.moved.empty()) return;
  require_same_size(object, bumps.moved, "release_moved_pixels");
  for (std::size_t i = 0; i < object.size(); ++i)
    if (bumps.moved[i] != 0) object[i] = 0;
}

MotionCheck check_motion(const Changes& changes, const Mask& object, const LabelImage& previous_labels,
                         const DepthImage& previous_depth, const DepthImage& depth, const NoiseModel& noise,
                         const MotionConfig& config, const LabelImage& moved) {
  require_same_size(previous_labels, changes.map, "check_motion");
  require_same_size(previous_depth, changes.map, "check_motion");
  require_same_size(depth, changes.map, "check_motion");
  if (!moved.empty()) require_same_size(moved, changes.map, "check_motion");
  const std::uint16_t* mv = moved.empty() ? nullptr : moved.data();
  MotionCheck m;
  // Over the considered scene only: comparable pixels within d_max in either
  // frame. A noisy far field beyond d_max is not evidence of motion.
  std::int64_t comparable = 0, disturbed = 0, unexplained = 0;
  const std::uint8_t* cls = changes.map.data();
  const std::uint8_t* obj = object.data();
  const std::uint16_t* prev = previous_labels.data();
  auto pixel = [&](std::size_t i) {
    const std::uint8_t f = cls[i];
    if (!(f & kComparable) || !(f & (kValid | kValidPrev))) return;
    ++comparable;
    if (!(f & (kDisturbed | kChanged))) return;
    const double zp = previous_depth[i], zk = depth[i];
    const double significant = noise.significant(zp, zk);
    if ((f & kDisturbed) && prev[i] == kLabelBackground && zk - zp > significant) ++disturbed;
    if ((f & kChanged) && !obj[i] && !(mv && mv[i]) && zp - zk > significant) ++unexplained;
  };
  const std::size_t n = changes.map.size();
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {  // eight pixels without a changed or disturbed one are only counted
    const std::uint64_t w = bytes::word(cls + i);
    const std::uint64_t counted = bytes::has(w, kComparable) & (bytes::has(w, kValid) | bytes::has(w, kValidPrev));
    if (counted & (bytes::has(w, kChanged) | bytes::has(w, kDisturbed))) {
      for (std::size_t j = i; j < i + 8; ++j) pixel(j);
      continue;
    }
    comparable += bytes::count(counted);
  }
  for (; i < n; ++i) pixel(i);
  if (comparable <= 0) return m;
  m.disturbed_share = static_cast<double>(disturbed) / static_cast<double>(comparable);
  m.unexplained_share = static_cast<double>(unexplained) / static_cast<double>(comparable);
  if (config.action == MotionAction::ignore) return m;
  std::ostringstream why;
  why.precision(3);
  if (m.disturbed_share > config.max_disturbed_share) {
    why << std::fixed << 100.0 * m.disturbed_share
        << "% of the comparable pixels, background in the previous frame, moved away from the camera beyond the "
           "noise (limit "
        << 100.0 * config.max_disturbed_share << "%, Motion.MaxDisturbedShare)";
  }
  if (m.unexplained_share > config.max_unexplained_share) {
    if (why.tellp() > 0) why << "; ";
    why << std::fixed << 100.0 * m.unexplained_share
        << "% of the comparable pixels got nearer beyond the noise outside the new object (limit "
        << 100.0 * config.max_unexplained_share << "%, Motion.MaxUnexplainedShare)";
  }
  m.reason = why.str();
  m.moved = !m.reason.empty();
  if (m.moved) m.reason = "camera or scene moved: " + m.reason;
  return m;
}

std::vector<PixelRegion> object_size_regions(const Mask& mask, const DepthImage& depth, const LabelConfig& config,
                                             const CameraIntrinsics& camera, std::int64_t& total) {
  // One labelling and one pass over it: the size filter's test (n_cc pixels and
  // GT.MinComponentArea of surface, pixels without depth counting nothing) on
  // the components' own sums.
  const Components cc = connected_components(mask, config.connectivity);
  std::vector<PixelRegion> all =
      component_regions(cc, std::vector<char>(cc.sizes.size(), 1), depth, camera.fx, camera.fy, cc.sizes.size());
  const double min_area = config.min_component_area * 1e-4;
  total = 0;
  std::vector<PixelRegion> kept;
  for (const PixelRegion& r : all) {
    if (r.pixels < config.min_component_size || (min_area > 0.0 && r.area_m2 < min_area)) continue;
    total += r.pixels;
    if (kept.size() < kMaxRegions) kept.push_back(r);
  }
  return kept;
}

DoubtfulPixels doubtful_pixels(const Changes& changes, const Mask& object, const LabelImage& previous_labels,
                               const DepthImage& previous_depth, const DepthImage& depth, const LabelConfig& config,
                               const LabelImage& moved) {
  require_same_size(changes.map, depth, "doubtful_pixels");
  require_same_size(object, depth, "doubtful_pixels");
  require_same_size(previous_labels, depth, "doubtful_pixels");
  require_same_size(previous_depth, depth, "doubtful_pixels");
  if (!moved.empty()) require_same_size(moved, depth, "doubtful_pixels");
  const NoiseModel noise = noise_model(config);
  const float lowest = 0.999f * static_cast<float>(noise.significant(0.0));
  const int w = depth.width(), h = depth.height();
  DoubtfulPixels out;  // masks allocated when a pixel needs them
  auto set = [w, h](Mask& m, std::size_t i) {
    if (m.empty()) m = Mask(w, h, 0);
    m[i] = 1;
  };
  const std::uint8_t* cls = changes.map.data();
  const float* dp = previous_depth.data();
  const float* dk = depth.data();
  const std::size_t n = changes.map.size();
  // The flag test below without a branch: comparable, and beyond d_max, changed or disturbed.
  auto work = [](unsigned f) { return (f >> 3) & (~(f >> 2) | (f >> 4) | (f >> 5)) & 1u; };
  constexpr std::size_t kBlock = 64;
  for (std::size_t b = 0; b < n; b += kBlock) {
    // A block without a pixel that passes both tests below is skipped (found without a branch).
    const std::size_t end = std::min(n, b + kBlock);
    // The flags first, eight at a time: most blocks lie within d_max with nothing changed or disturbed.
    std::uint64_t flagged = 0;
    std::size_t q = b;
    for (; q + 8 <= end && !flagged; q += 8) {
      const std::uint64_t f = bytes::word(cls + q);
      flagged = bytes::has(f, kComparable) &
                ((bytes::has(f, kValid) ^ bytes::kOnes) | bytes::has(f, kChanged) | bytes::has(f, kDisturbed));
    }
    for (; q < end && !flagged; ++q) flagged = work(cls[q]);
    if (!flagged) continue;
    unsigned candidate = 0;
    for (std::size_t j = b; j < end; ++j)
      candidate |= work(cls[j]) & static_cast<unsigned>(std::abs(dp[j] - dk[j]) > lowest);
    if (!candidate) continue;
    for (std::size_t i = b; i < end; ++i) {
      const std::uint8_t f = cls[i];
      // Only pixels beyond d_max in frame k, changed or disturbed ones can be in a region.
      if (!(f & kComparable) || ((f & kValid) && !(f & (kChanged | kDisturbed)))) continue;
      const float zp = previous_depth[i], zk = depth[i];
      if (!(std::abs(zp - zk) > lowest)) continue;
      const double significant = noise.significant(zp, zk);
      if (static_cast<double>(zp) - zk > significant) {
        if (!(f & kValid))
          set(out.beyond, i);  // nearer, and beyond d_max in frame k: what an object placed beyond d_max leaves
        else if ((f & kChanged) && !object[i] && !(!moved.empty() && moved[i]))
          set(out.unassigned, i);
      } else if ((f & kDisturbed) && (f & (kValid | kValidPrev)) && previous_labels[i] == kLabelBackground &&
                 static_cast<double>(zk) - zp > significant) {
        set(out.disturbed, i);
      }
    }
  }
  return out;
}

namespace {

/// The review queue's regions of frame k (FrameCounters): doubtful_pixels() in regions of object size.
void doubtful_regions(FrameCounters& c, const Changes& changes, const Mask& object, const LabelImage& previous_labels,
                      const DepthImage& previous_depth, const DepthImage& depth, const LabelConfig& config,
                      const CameraIntrinsics& camera, const LabelImage& moved) {
  const DoubtfulPixels d = doubtful_pixels(changes, object, previous_labels, previous_depth, depth, config, moved);
  if (!d.beyond.empty())
    c.beyond_max_dist = object_size_regions(d.beyond, depth, config, camera, c.beyond_max_dist_pixels);
  if (!d.unassigned.empty())
    c.unassigned = object_size_regions(d.unassigned, depth, config, camera, c.unassigned_pixels);
  // Disturbed pixels are farther in frame k: their surface is frame k-1's.
  if (!d.disturbed.empty())
    c.disturbed_background =
        object_size_regions(d.disturbed, previous_depth, config, camera, c.disturbed_background_pixels);
}

}  // namespace

LabelStep label_step(const LabelImage& previous_labels, const DepthImage& previous_depth, const DepthImage& depth,
                     const ClusterMap& clusters, const LabelConfig& label_config, const MotionConfig& motion_config,
                     std::uint16_t k, const CameraIntrinsics& camera, const DepthImage& background_depth,
                     const DepthImage& surface, const FrameColour& colour, BumpMemo* bump_memo) {
  if (k < 2) throw std::invalid_argument("label_step: frame index must be >= 2");
  require_same_size(previous_labels, depth, "label_step");
  LabelStep step;
  const bool memory = label_config.label_memory;
  step.changes = detect_changes(previous_depth, depth, label_config);  // steps 1, 2
  const Mask released =                                                // step 2, GT.LabelMemory
      memory
          ? real_disturbance(previous_labels, surface.empty() ? previous_depth : surface, depth, label_config, camera)
          : Mask();
  VoteResult votes = vote(clusters, step.changes, label_config);  // step 3
  BumpResult bumps;                                               // bumped objects
  if (label_config.bump.recover) {
    bumps = find_bumped_objects(
        {previous_labels, previous_depth, depth, step.changes, camera, memory ? &released : nullptr, bump_memo},
        label_config, label_config.bump);
    release_moved_pixels(votes.object, bumps);
  }
  Components cc = connected_components(votes.object, label_config.connectivity);  // step 4, one labelling
  const std::vector<std::int64_t> voted_sizes = cc.sizes;
  step.counters.cc = remove_small_components(votes.object, cc, label_config.min_component_size,
                                             label_config.min_component_area * 1e-4, depth, camera.fx, camera.fy);
  const std::vector<std::int64_t> sized = cc.sizes;
  step.counters.insignificant = remove_insignificant_components(votes.object, cc, previous_depth, depth, label_config);
  if (step.counters.cc.removed_components > 0 || step.counters.insignificant.removed_components > 0) {
    // The dropped components, for the review queue: by the size filter (size 0 after it) or by significance.
    std::vector<char> by_size(cc.sizes.size(), 0), by_significance(cc.sizes.size(), 0);
    for (std::size_t c = 0; c < cc.sizes.size(); ++c) {
      by_size[c] = voted_sizes[c] > 0 && sized[c] == 0;
      by_significance[c] = sized[c] > 0 && cc.sizes[c] == 0;
    }
    if (step.counters.cc.removed_components > 0)
      step.counters.size_dropped = component_regions(cc, by_size, depth, camera.fx, camera.fy);
    if (step.counters.insignificant.removed_components > 0)
      step.counters.insignificant_dropped = component_regions(cc, by_significance, depth, camera.fx, camera.fy);
  }
  step.counters.grown_pixels = grow_object(votes.object, step.changes, previous_depth, depth, label_config);
  std::vector<std::size_t> trimmed;  // the object's edge in depth, not its outline in colour
  step.counters.refine = refine_by_colour(votes.object, step.changes, colour, label_config.refine, &trimmed);
  step.labels = previous_labels;  // step 5
  if (memory)
    update_memory(step.labels, votes.object, released, k);
  else
    update_labels(step.labels, votes.object, step.changes, k);
  apply_bumps(step.labels, bumps, previous_labels, depth, background_depth, label_config);
  for (std::size_t i : trimmed) votes.object[i] = 1;  // got nearer because of the new object: explained
  step.counters.motion = check_motion(step.changes, votes.object, previous_labels, previous_depth, depth,
                                      noise_model(label_config), motion_config, bumps.moved);
  if (memory) {
    std::int64_t released_none = 0;  // a local sum, without a branch: the loop vectorises
    const std::uint8_t* rel = released.data();
    const std::uint16_t* s = step.labels.data();
    for (std::size_t i = 0, n = released.size(); i < n; ++i)
      released_none += static_cast<std::int64_t>((rel[i] != 0) & (s[i] == kLabelNone));
    step.counters.released_pixels += released_none;
  }
  doubtful_regions(step.counters, step.changes, votes.object, previous_labels, previous_depth, depth, label_config,
                   camera, bumps.moved);

  FrameCounters& c = step.counters;
  c.changes = step.changes.counts;
  c.clusters = votes.clusters;
  c.candidate_clusters = votes.candidate_clusters;
  c.voting_clusters = votes.voting_clusters;
  c.voted_pixels = votes.voted_pixels;
  c.voted_unchanged = votes.voted_unchanged;
  c.rejected_changed = votes.rejected_changed;
  c.bumps = std::move(bumps.objects);
  std::int64_t object_pixels = 0;  // a local sum: vectorised
  const std::uint16_t* s = step.labels.data();
  for (std::size_t i = 0, n = step.labels.size(); i < n; ++i) object_pixels += static_cast<std::int64_t>(s[i] == k);
  c.object_pixels += object_pixels;
  return step;
}

void LastObservation::update(const LabelImage& s, const DepthImage& d) {
  require_same_size(s, d, "LastObservation::update");
  if (labels.empty()) {
    labels = s;
    depth = d;
    return;
  }
  require_same_size(labels, d, "LastObservation::update");
  for (std::size_t i = 0; i < d.size(); ++i)
    if (d[i] > 0.0f) {
      depth[i] = d[i];
      labels[i] = s[i];
    }
}

std::vector<std::int64_t> label_histogram(const LabelImage& labels, std::uint16_t max_label) {
  std::vector<std::int64_t> h(static_cast<std::size_t>(max_label) + 1, 0);
  // By runs of one label (most pixels continue their neighbour's): one counter update per run.
  const std::uint16_t* l = labels.data();
  const std::size_t n = labels.size();
  for (std::size_t i = 0; i < n;) {
    const std::uint16_t v = l[i];
    std::size_t j = i + 1;
    while (j < n && l[j] == v) ++j;
    if (v <= max_label) h[v] += static_cast<std::int64_t>(j - i);
    i = j;
  }
  return h;
}

}  // namespace gtbuild
