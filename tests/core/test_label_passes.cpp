// The per-pixel passes of a label step that run by runs, by words or by blocks
// (vote, emit_labels, label_histogram, check_motion, doubtful_pixels,
// real_disturbance, update_memory, adopt_new_owners: issue 23) against plain
// references written
// pixel by pixel as the rules state them (SPEC §3 step 3, the label memory's
// emission), on random inputs that hit the edge cases: clusters of one pixel
// and long runs, pixels outside every cluster, every combination of change
// flags with GT.NewlyDefinedChanged on and off, depths at 0, NaN, negative and
// at d_max, owner surfaces unknown (0, NaN), on the depth, at the significant
// difference to a few float steps either way and far off it, an empty frame,
// labels above the histogram's range.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <tuple>

#include "core/byte_words.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/labeler.hpp"
#include "gtbuild/core/noise.hpp"

namespace gtbuild {
namespace {

VoteResult reference_vote(const ClusterMap& clusters, const Changes& changes, const LabelConfig& config) {
  const std::size_t n = static_cast<std::size_t>(clusters.count);
  std::vector<std::int64_t> comparable(n, 0), changed(n, 0);
  const bool newly = config.newly_defined_changed;
  for (std::size_t i = 0; i < changes.map.size(); ++i) {
    const std::int32_t c = clusters.ids[i];
    if (c < 0) continue;
    const std::uint8_t f = changes.map[i];
    if (f & kComparable) {
      ++comparable[static_cast<std::size_t>(c)];
      if (f & kChanged) ++changed[static_cast<std::size_t>(c)];
    } else if (newly && (f & kNewlyDefined)) {
      ++comparable[static_cast<std::size_t>(c)];
      ++changed[static_cast<std::size_t>(c)];
    }
  }
  VoteResult r;
  r.clusters = clusters.count;
  std::vector<bool> votes(n, false);
  for (std::size_t c = 0; c < n; ++c) {
    if (changed[c] > 0) ++r.candidate_clusters;
    if (comparable[c] > 0 && changed[c] > 0 &&
        static_cast<double>(changed[c]) >= config.perc_threshold * static_cast<double>(comparable[c]) - 1e-9) {
      votes[c] = true;
      ++r.voting_clusters;
    }
  }
  r.object = Mask(changes.map.width(), changes.map.height(), 0);
  for (std::size_t i = 0; i < changes.map.size(); ++i) {
    const std::int32_t c = clusters.ids[i];
    if (c < 0) continue;
    const std::uint8_t f = changes.map[i];
    const bool was_changed = (f & kChanged) || (newly && (f & kNewlyDefined));
    if (votes[static_cast<std::size_t>(c)]) {
      r.object[i] = 1;
      ++r.voted_pixels;
      if (!was_changed) ++r.voted_unchanged;
    } else if (was_changed) {
      ++r.rejected_changed;
    }
  }
  return r;
}

/// Clusters as runs of random length (1 to 60 px) with random ids, some pixels outside every cluster (-1).
ClusterMap random_clusters(std::mt19937& rng, int w, int h, std::int32_t count) {
  ClusterMap m;
  m.count = count;
  m.ids = Image<std::int32_t>(w, h, -1);
  std::uniform_int_distribution<int> run(1, 60), id(-1, count - 1);
  for (std::size_t i = 0; i < m.ids.size();) {
    const std::int32_t c = id(rng);
    for (int k = run(rng); k > 0 && i < m.ids.size(); --k) m.ids[i++] = c;
  }
  return m;
}

/// Change flags of every combination, in runs (a cluster mostly changed or mostly not, as in a frame).
Changes random_changes(std::mt19937& rng, int w, int h) {
  Changes c{ChangeMap(w, h, 0), {}};
  const std::uint8_t flags[] = {0,
                                kComparable | kValid | kValidPrev,
                                kComparable | kValid | kValidPrev | kChanged,
                                kComparable | kValid | kValidPrev | kDisturbed,
                                kValid | kNewlyDefined,
                                kNewlyDefined,
                                kComparable | kChanged | kNewlyDefined,
                                kComparable | kValid | kNewlyDefined,  // not a frame's, but the rule's
                                kChanged};
  std::uniform_int_distribution<int> pick(0, 8), run(1, 40);
  for (std::size_t i = 0; i < c.map.size();) {
    const std::uint8_t f = flags[pick(rng)];
    for (int k = run(rng); k > 0 && i < c.map.size(); --k) c.map[i++] = f;
  }
  return c;
}

/// Every counter of a vote, in one comparable value.
auto counters(const VoteResult& v) {
  return std::make_tuple(v.clusters, v.candidate_clusters, v.voting_clusters, v.voted_pixels, v.voted_unchanged,
                         v.rejected_changed);
}

TEST(LabelPasses, VoteEqualsThePlainReference) {
  std::mt19937 rng(11);
  std::int64_t voted = 0, rejected = 0, unchanged = 0;
  for (const bool newly : {false, true})
    for (const double alpha : {0.0, 0.5, 0.8, 1.0})
      for (const std::int32_t count : {1, 7, 300}) {
        const ClusterMap clusters = random_clusters(rng, 83, 47, count);  // odd sizes: runs cross rows
        const Changes changes = random_changes(rng, 83, 47);
        LabelConfig config;
        config.newly_defined_changed = newly;
        config.perc_threshold = alpha;
        const VoteResult ref = reference_vote(clusters, changes, config);
        // The sizes counted by vote() itself, and given with the map (as cluster_domain and canonicalize do).
        ClusterMap sized = clusters;
        sized.pixel_counts = clusters.sizes();
        for (const ClusterMap* map : {&clusters, static_cast<const ClusterMap*>(&sized)}) {
          const VoteResult fast = vote(*map, changes, config);
          const std::string where = "newly " + std::to_string(newly) + " alpha " + std::to_string(alpha) +
                                    " clusters " + std::to_string(count) + " sizes given " +
                                    std::to_string(map == &sized);
          ASSERT_TRUE(fast.object == ref.object) << where;
          EXPECT_EQ(counters(fast), counters(ref)) << where;
        }
        voted += ref.voted_pixels, rejected += ref.rejected_changed, unchanged += ref.voted_unchanged;
      }
  // Every outcome occurred.
  EXPECT_GT(voted, 0);
  EXPECT_GT(rejected, 0);
  EXPECT_GT(unchanged, 0);
}

/// emit_labels' per-pixel rule before keep_physical_regions: the owner where valid; off its surface where the
/// surface is known and the difference is significant.
struct ReferenceEmission {
  LabelImage labels;
  Mask off;
};

ReferenceEmission reference_emission(const LabelImage& memory, const DepthImage& depth, const DepthImage& surface,
                                     const LabelConfig& config) {
  const NoiseModel noise = noise_model(config);
  ReferenceEmission e{LabelImage(depth.width(), depth.height(), kLabelNone), Mask(depth.width(), depth.height(), 0)};
  for (std::size_t i = 0; i < depth.size(); ++i) {
    const float z = depth[i];
    if (!(z > 0.0f && z <= static_cast<float>(config.max_dist)) || memory[i] == kLabelNone) continue;
    e.labels[i] = memory[i];
    if (surface.empty()) continue;
    const float r = surface[i];
    if (r > 0.0f && std::abs(static_cast<double>(z) - r) > noise.significant(z, r)) e.off[i] = 1;
  }
  return e;
}

TEST(LabelPasses, EmittedLabelsEqualThePlainReference) {
  std::mt19937 rng(13);
  const int w = 71, h = 53;
  LabelConfig config;
  config.max_dist = 2.0;
  config.min_component_size = 1;  // every off-surface pixel is a region of physical size: the rule alone decides
  config.min_disturbed_area = 0.0;
  const CameraIntrinsics camera;
  const NoiseModel noise = noise_model(config);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::uniform_real_distribution<float> z(0.3f, 2.6f), step(-0.05f, 0.05f), unit(0.0f, 1.0f);
  std::uniform_int_distribution<int> label(0, 6), ulps(-2, 2);
  std::int64_t emitted = 0, off = 0, near_off = 0, at_threshold_on = 0, at_threshold_off = 0;
  for (int round = 0; round < 6; ++round) {
    DepthImage depth(w, h), surface(w, h);
    LabelImage memory(w, h);
    for (std::size_t i = 0; i < depth.size(); ++i) {
      const float u = unit(rng);
      // Undefined (0, NaN, negative), exactly d_max, or a depth in and beyond [0.3, 2] m.
      depth[i] = u < 0.06f   ? 0.0f
                 : u < 0.08f ? nan
                 : u < 0.10f ? -0.5f
                 : u < 0.15f ? static_cast<float>(config.max_dist)
                             : z(rng);
      const float s = unit(rng);
      float r;
      if (s < 0.08f) {
        r = 0.0f;  // unknown surface
      } else if (s < 0.10f) {
        r = nan;
      } else if (s < 0.45f) {
        r = depth[i] + 0.001f * step(rng);  // on the surface (noise)
      } else if (s < 0.80f) {
        // At the significant difference, farther or nearer, to a few float steps either way.
        const float t = static_cast<float>(noise.significant(depth[i]));
        r = depth[i] + (s < 0.62f ? t : -t);
        for (int k = ulps(rng); k != 0; k += k > 0 ? -1 : 1)
          r = std::nextafter(r, k > 0 ? std::numeric_limits<float>::infinity() : 0.0f);
      } else {
        r = depth[i] + step(rng);  // off by up to 5 cm
      }
      surface[i] = r;
      memory[i] = static_cast<std::uint16_t>(label(rng));
    }
    for (const bool known : {false, true}) {
      const DepthImage none;
      const Emission fast = emit_labels(memory, depth, known ? surface : none, config, camera);
      const ReferenceEmission ref = reference_emission(memory, depth, known ? surface : none, config);
      ASSERT_TRUE(fast.off_surface == ref.off) << "round " << round << " known " << known;
      LabelImage expect = ref.labels;
      std::int64_t ref_off = 0;
      for (std::size_t i = 0; i < expect.size(); ++i)
        if (ref.off[i]) expect[i] = kLabelNone, ++ref_off;
      ASSERT_TRUE(fast.labels == expect) << "round " << round << " known " << known;
      EXPECT_EQ(fast.off_surface_pixels, ref_off) << "round " << round << " known " << known;
      for (std::size_t i = 0; i < expect.size(); ++i) {
        emitted += expect[i] != kLabelNone;
        off += ref.off[i];
        // Off the surface by less than 2 cm: near the smallest significant difference (~1 cm at the defaults).
        near_off += ref.off[i] && std::abs(depth[i] - surface[i]) < 0.02f;
        // Within 1 um of the significant difference: decided by the last bits, both ways.
        if (known && ref.labels[i] != kLabelNone && surface[i] > 0.0f &&
            std::abs(std::abs(static_cast<double>(depth[i]) - surface[i]) - noise.significant(depth[i], surface[i])) <
                1e-6)
          (ref.off[i] ? at_threshold_off : at_threshold_on) += 1;
      }
    }
  }
  EXPECT_GT(emitted, 0);
  EXPECT_GT(off, 0);
  EXPECT_GT(near_off, 0);
  EXPECT_GT(at_threshold_on, 0);
  EXPECT_GT(at_threshold_off, 0);
  // An empty frame: nothing to emit, no error.
  const Emission empty = emit_labels(LabelImage(), DepthImage(), DepthImage(), config, camera);
  EXPECT_TRUE(empty.labels.empty());
  EXPECT_EQ(empty.off_surface_pixels, 0);
}

TEST(LabelPasses, HistogramEqualsThePlainCount) {
  std::mt19937 rng(17);
  LabelImage labels(59, 37);
  std::uniform_int_distribution<int> label(0, 12), run(1, 30);
  for (std::size_t i = 0; i < labels.size();) {
    const auto l = static_cast<std::uint16_t>(label(rng));
    for (int k = run(rng); k > 0 && i < labels.size(); --k) labels[i++] = l;
  }
  for (const std::uint16_t max_label : {0, 1, 5, 12, 40}) {
    std::vector<std::int64_t> ref(static_cast<std::size_t>(max_label) + 1, 0);
    for (std::size_t i = 0; i < labels.size(); ++i)
      if (labels[i] <= max_label) ++ref[labels[i]];
    EXPECT_EQ(label_histogram(labels, max_label), ref) << "max_label " << max_label;
  }
}

TEST(LabelPasses, CanonicalizeCountsTheSizesItProduces) {
  std::mt19937 rng(19);
  for (const std::int32_t count : {1, 9, 200}) {
    ClusterMap map = random_clusters(rng, 67, 41, count);
    Mask valid(67, 41, 0);
    std::uniform_int_distribution<int> coin(0, 9);
    for (std::size_t i = 0; i < valid.size(); ++i) valid[i] = coin(rng) > 0;
    canonicalize(map, valid);
    EXPECT_EQ(map.pixel_counts, map.sizes()) << "clusters " << count;
    EXPECT_GT(map.count, 0);
  }
}

/// Change flags of every combination of the bits check_motion and doubtful_pixels read, in runs.
Changes every_flag(std::mt19937& rng, int w, int h) {
  Changes c{ChangeMap(w, h, 0), {}};
  std::uniform_int_distribution<int> bits(0, 255), run(1, 40), quiet(0, 2);
  for (std::size_t i = 0; i < c.map.size();) {
    // Two runs in three quiet (comparable and valid, unchanged), as in a frame: whole words get skipped.
    const std::uint8_t f = quiet(rng) < 2 ? static_cast<std::uint8_t>(kDefined | kValid | kComparable | kValidPrev)
                                          : static_cast<std::uint8_t>(bits(rng));
    for (int k = run(rng); k > 0 && i < c.map.size(); --k) c.map[i++] = f;
  }
  return c;
}

/// Depth pairs around the significant difference (to a few float steps), far from it, undefined and NaN.
void depth_pairs(std::mt19937& rng, const NoiseModel& noise, DepthImage& previous, DepthImage& depth) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::uniform_real_distribution<float> z(0.3f, 2.8f), unit(0.0f, 1.0f), small(-0.002f, 0.002f);
  std::uniform_int_distribution<int> ulps(-2, 2);
  for (std::size_t i = 0; i < depth.size(); ++i) {
    const float zp = z(rng), u = unit(rng);
    float zk;
    if (u < 0.05f) {
      zk = 0.0f;
    } else if (u < 0.07f) {
      zk = nan;
    } else if (u < 0.45f) {
      zk = zp + small(rng);  // noise
    } else if (u < 0.85f) {
      const float t = static_cast<float>(noise.significant(zp));
      zk = zp + (u < 0.65f ? t : -t);
      for (int k = ulps(rng); k != 0; k += k > 0 ? -1 : 1)
        zk = std::nextafter(zk, k > 0 ? std::numeric_limits<float>::infinity() : 0.0f);
    } else {
      zk = zp + 0.2f * (unit(rng) - 0.5f);
    }
    previous[i] = unit(rng) < 0.03f ? 0.0f : zp;
    depth[i] = zk;
  }
}

TEST(LabelPasses, MotionCheckAndDoubtfulPixelsEqualThePlainReference) {
  std::mt19937 rng(23);
  const int w = 77, h = 45;
  LabelConfig config;
  const NoiseModel noise = noise_model(config);
  MotionConfig motion;
  motion.max_disturbed_share = 0.01;
  motion.max_unexplained_share = 0.01;
  std::uniform_int_distribution<int> label(0, 4), coin(0, 3);
  std::int64_t counted = 0, disturbed_seen = 0, unexplained_seen = 0, moved_frames = 0;
  std::int64_t beyond_seen = 0, unassigned_seen = 0, disturbed_pixels_seen = 0;
  for (int round = 0; round < 8; ++round) {
    const Changes changes = every_flag(rng, w, h);
    DepthImage previous(w, h), depth(w, h);
    depth_pairs(rng, noise, previous, depth);
    LabelImage labels(w, h), moved;
    Mask object(w, h, 0);
    for (std::size_t i = 0; i < labels.size(); ++i) {
      labels[i] = static_cast<std::uint16_t>(label(rng));
      object[i] = coin(rng) == 0;
    }
    if (round % 2) {
      moved = LabelImage(w, h, 0);
      for (std::size_t i = 0; i < moved.size(); ++i) moved[i] = coin(rng) == 0 ? 3 : 0;
    }
    // check_motion's rule, pixel by pixel.
    std::int64_t comparable = 0, disturbed = 0, unexplained = 0;
    DoubtfulPixels ref{Mask(w, h, 0), Mask(w, h, 0), Mask(w, h, 0)};
    for (std::size_t i = 0; i < changes.map.size(); ++i) {
      const std::uint8_t f = changes.map[i];
      const double zp = previous[i], zk = depth[i];
      const bool is_moved = !moved.empty() && moved[i];
      if ((f & kComparable) && (f & (kValid | kValidPrev))) {
        ++comparable;
        if ((f & kDisturbed) && labels[i] == kLabelBackground && zk - zp > noise.significant(zp, zk)) ++disturbed;
        if ((f & kChanged) && !object[i] && !is_moved && zp - zk > noise.significant(zp, zk)) ++unexplained;
      }
      // doubtful_pixels' rule: beyond d_max, changed outside the object, disturbed background.
      if (!(f & kComparable)) continue;
      const double significant = noise.significant(zp, zk);
      if (zp - zk > significant) {
        if (!(f & kValid))
          ref.beyond[i] = 1;
        else if ((f & kChanged) && !object[i] && !is_moved)
          ref.unassigned[i] = 1;
      } else if ((f & kDisturbed) && (f & (kValid | kValidPrev)) && labels[i] == kLabelBackground &&
                 zk - zp > significant) {
        ref.disturbed[i] = 1;
      }
    }
    const MotionCheck m = check_motion(changes, object, labels, previous, depth, noise, motion, moved);
    const std::string where = "round " + std::to_string(round);
    ASSERT_GT(comparable, 0) << where;
    EXPECT_EQ(m.disturbed_share, static_cast<double>(disturbed) / static_cast<double>(comparable)) << where;
    EXPECT_EQ(m.unexplained_share, static_cast<double>(unexplained) / static_cast<double>(comparable)) << where;
    const bool moved_ref =
        m.disturbed_share > motion.max_disturbed_share || m.unexplained_share > motion.max_unexplained_share;
    EXPECT_EQ(m.moved, moved_ref) << where;
    const DoubtfulPixels d = doubtful_pixels(changes, object, labels, previous, depth, config, moved);
    auto same = [&](const Mask& got, const Mask& want, const char* name) {
      std::int64_t set = 0;
      for (std::size_t i = 0; i < want.size(); ++i) set += want[i];
      if (set == 0)
        EXPECT_TRUE(got.empty()) << where << " " << name << ": no pixel, no mask";
      else
        EXPECT_TRUE(got == want) << where << " " << name;
      return set;
    };
    beyond_seen += same(d.beyond, ref.beyond, "beyond");
    unassigned_seen += same(d.unassigned, ref.unassigned, "unassigned");
    disturbed_pixels_seen += same(d.disturbed, ref.disturbed, "disturbed");
    counted += comparable, disturbed_seen += disturbed, unexplained_seen += unexplained, moved_frames += m.moved;
  }
  EXPECT_GT(counted, 0);
  EXPECT_GT(disturbed_seen, 0);
  EXPECT_GT(unexplained_seen, 0);
  EXPECT_GT(moved_frames, 0);
  EXPECT_GT(beyond_seen, 0);
  EXPECT_GT(unassigned_seen, 0);
  EXPECT_GT(disturbed_pixels_seen, 0);
}

TEST(LabelPasses, RealDisturbanceEqualsThePlainReference) {
  std::mt19937 rng(29);
  const int w = 69, h = 43;
  LabelConfig config;
  config.min_component_size = 1;  // every released pixel is a region of physical size: the rule alone decides
  config.min_disturbed_area = 0.0;
  const NoiseModel noise = noise_model(config);
  const CameraIntrinsics camera;
  std::uniform_int_distribution<int> label(0, 3);
  std::int64_t released = 0;
  for (int round = 0; round < 8; ++round) {
    DepthImage surface(w, h), depth(w, h);
    depth_pairs(rng, noise, surface, depth);
    if (round >= 6) {
      // Sparse: noise everywhere but a few pixels far off it, at the first and last pixel of 64-pixel blocks too.
      for (std::size_t i = 0; i < depth.size(); ++i) depth[i] = surface[i] > 0.0f ? surface[i] + 0.0001f : 0.0f;
      for (std::size_t i = round == 6 ? 63 : 64; i < depth.size(); i += 64 * 5) depth[i] = surface[i] + 0.1f;
    }
    LabelImage labels(w, h);
    for (std::size_t i = 0; i < labels.size(); ++i) labels[i] = static_cast<std::uint16_t>(label(rng));
    Mask ref(w, h, 0);
    for (std::size_t i = 0; i < ref.size(); ++i) {
      const float zs = surface[i], zk = depth[i];
      ref[i] =
          labels[i] != kLabelNone && zs > 0.0f && zk > 0.0f && static_cast<double>(zk) - zs > noise.significant(zs, zk);
      released += ref[i];
    }
    EXPECT_TRUE(real_disturbance(labels, surface, depth, config, camera) == ref) << "round " << round;
  }
  EXPECT_GT(released, 0);
}

TEST(LabelPasses, MemoryUpdateAndNewOwnersEqualThePlainReference) {
  std::mt19937 rng(31);
  const int w = 61, h = 39;
  std::uniform_int_distribution<int> label(0, 6), coin(0, 3);
  std::uniform_real_distribution<float> z(0.3f, 3.0f);
  for (int round = 0; round < 4; ++round) {
    LabelImage memory(w, h), previous(w, h);
    Mask object(w, h, 0), released(w, h, 0);
    DepthImage surface(w, h), depth(w, h);
    for (std::size_t i = 0; i < memory.size(); ++i) {
      memory[i] = static_cast<std::uint16_t>(label(rng));
      previous[i] = coin(rng) ? memory[i] : static_cast<std::uint16_t>(label(rng));
      object[i] = coin(rng) == 0;
      released[i] = coin(rng) == 0;
      surface[i] = z(rng);
      depth[i] = z(rng);
    }
    const std::uint16_t k = 7;
    for (const bool with_released : {false, true}) {
      LabelImage fast = memory, ref = memory;
      update_memory(fast, object, with_released ? released : Mask(), k);
      for (std::size_t i = 0; i < ref.size(); ++i)
        if (object[i])
          ref[i] = k;
        else if (with_released && released[i])
          ref[i] = kLabelNone;
      EXPECT_TRUE(fast == ref) << "round " << round << " released " << with_released;
    }
    DepthImage fast = surface, ref = surface;
    adopt_new_owners(fast, memory, &previous, depth);
    for (std::size_t i = 0; i < ref.size(); ++i)
      if (memory[i] != previous[i]) ref[i] = depth[i];
    EXPECT_TRUE(fast == ref) << "round " << round;
  }
}

TEST(LabelPasses, ByteWordsFindTheFirstAndLastSetByte) {
  for (const std::size_t n : {0u, 1u, 7u, 8u, 9u, 16u, 23u, 64u, 65u}) {
    std::vector<std::uint8_t> bytes_(n, 0);
    EXPECT_EQ(bytes::first_nonzero(bytes_.data(), n), n) << "all zero, n " << n;
    EXPECT_EQ(bytes::last_nonzero(bytes_.data(), n), n) << "all zero, n " << n;
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a; b < n; ++b) {
        std::fill(bytes_.begin(), bytes_.end(), 0);
        bytes_[a] = 3, bytes_[b] = 1;
        ASSERT_EQ(bytes::first_nonzero(bytes_.data(), n), a) << "n " << n << " set " << a << ", " << b;
        ASSERT_EQ(bytes::last_nonzero(bytes_.data(), n), b) << "n " << n << " set " << a << ", " << b;
      }
  }
  // The flag words: one bit per byte, counted.
  const std::uint64_t w = 0x0000'8000'0800'0808ULL;  // bytes (low first) 08 08 00 08 00 80 00 00
  EXPECT_EQ(bytes::has(w, kComparable), 0x0000'0000'0100'0101ULL);
  EXPECT_EQ(bytes::count(bytes::has(w, kComparable)), 3);
  EXPECT_EQ(bytes::count(bytes::has(w, kValidPrev)), 1);
}

}  // namespace
}  // namespace gtbuild
