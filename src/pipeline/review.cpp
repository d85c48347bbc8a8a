// The review queue (review.json, the report's "Frames to check") and the
// per-object account: which frames a person should look at, why, and what
// became of every placed object. Read from the frames' records only (a
// skipped or merged sequence has them from its stats.json), so the queue is
// the same whichever run built the sequence. docs/review.md writes it down.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "gtbuild/core/changes.hpp"
#include "review.hpp"
#include "stats_json.hpp"

namespace gtbuild {
namespace {

using json = nlohmann::ordered_json;

// The score's weights, chosen on seed 1 of gtbuild synth only (1200 sequences
// with kinect noise, 360 with gaussian noise: CHOOSE=1 bash
// scripts/review-quality.sh, a coordinate search by the bad frames among the
// first 5, 10, 15 and 20% of the queue) and reported on seeds 2 to 13
// (docs/quality.md, docs/review.md).
const std::vector<std::pair<std::string, double>> kWeights = {
    {"no_object", 1.0},
    {"missing_earlier", 4.0},
    {"earlier_doubtful", 8.0},
    {"split", 8.0},
    {"border", 0.1},
    {"disturbance", 2.0},
    {"bump", 0.1},
    {"camera_motion", 1.0},
    {"dropped_max_dist", 0.5},
    {"dropped_size", 0.25},
    {"dropped_significance", 0.1},
    {"vote", 0.1},
    {"lost_pixels", 0.25},
    {"stale_edit", 1.0},
    {"unassigned", 4.0},
    {"near_max_dist", 2.0},
    {"earlier_shrunk", 2.0},
};

/// A reason of lower severity is not listed (a few noisy pixels dropped, a split off speck).
constexpr double kMinSeverity = 0.1;

/// How much an object that nothing was found for, or that the size filter
/// dropped, counts as missing in the later frames (missing_earlier): what
/// changed was a few pixels at most, and the reference shows such an object in
/// few frames (on seed 1's 1,560 sequences: 8 of 174 such objects); chosen on
/// seed 1 with the weights (docs/review.md).
constexpr double kSmallMissingShare = 0.25;

/// An earlier object counts as shrunk in frame k when its labelled pixels are
/// fewer than this share of the most it had in a frame before k.
constexpr double kShrunkShare = 0.4;

/// An object's doubt (the outline reasons of the frame that placed it, carried
/// into the later frames by earlier_doubtful) is its outline score divided by
/// this, at most 1: the largest weight, so that one reason at full severity
/// with the largest weight is a full doubt.
constexpr double kDoubtScale = 4.0;

double weight_of(const std::string& code) {
  for (const auto& [c, w] : kWeights)
    if (c == code) return w;
  return 0.0;
}

std::string num(double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}
std::string pct(double share) { return num(100.0 * share, 1) + "%"; }
std::string px(std::int64_t n) { return std::to_string(n) + " px"; }

std::int64_t placed_pixels(const FrameRecord& f) {
  return f.index >= 2 && f.index < f.label_pixels.size() ? f.label_pixels[f.index] : 0;
}

/// The regions together: the box around them, their pixels and surface, their pixel-weighted mean depth.
PixelRegion union_of(const std::vector<PixelRegion>& regions, std::int64_t total_pixels) {
  PixelRegion u;
  if (regions.empty()) return u;
  int x1 = -1, y1 = -1;
  double depth = 0.0;
  std::int64_t n = 0;
  u.x = regions.front().x, u.y = regions.front().y;
  for (const PixelRegion& r : regions) {
    u.x = std::min(u.x, r.x), u.y = std::min(u.y, r.y);
    x1 = std::max(x1, r.x + r.width - 1), y1 = std::max(y1, r.y + r.height - 1);
    u.area_m2 += r.area_m2;
    depth += r.depth_m * static_cast<double>(r.pixels);
    if (r.nearest_m > 0.0 && (u.nearest_m == 0.0 || r.nearest_m < u.nearest_m)) u.nearest_m = r.nearest_m;
    n += r.pixels;
  }
  u.width = x1 - u.x + 1, u.height = y1 - u.y + 1;
  u.pixels = std::max(total_pixels, n);
  u.depth_m = n > 0 ? depth / static_cast<double>(n) : 0.0;
  return u;
}

std::string where(const PixelRegion& r) {
  return px(r.pixels) + ", " + num(r.area_m2 * 1e4, 1) + " cm\u00b2 at " + num(r.depth_m, 2) + " m";
}

ObjectAccount account_of(const SequenceResult& s, const FrameRecord& f) {
  ObjectAccount a;
  a.label = f.index;
  a.frame = f.stem;
  a.edits = f.edits_applied;
  const FrameCounters& c = f.counters;
  const std::int64_t final_px = placed_pixels(f);
  const auto merged = s.edits.merged_into.find(f.index);
  if (merged != s.edits.merged_into.end()) {
    a.status = "merged";
    a.merged_into = merged->second;
    a.reason = "merged into object " + std::to_string(merged->second) + " by an edit";
    return a;
  }
  if (final_px > 0) {
    a.region = f.review.object;
    if (f.edit_pixels_changed > 0) {
      a.status = "corrected";
      a.reason = c.object_pixels > 0
                     ? "corrected by " + std::to_string(f.edits_applied) + " edit" + (f.edits_applied == 1 ? "" : "s") +
                           " (" + std::to_string(f.edit_pixels_changed) + " px changed)"
                     : "added by an edit (the automatic labels had no pixel of it)";
    } else {
      a.status = "found";
    }
    return a;
  }
  if (c.object_pixels > 0 && f.edit_pixels_changed > 0) {
    a.status = "removed_by_edit";
    a.reason = "found (" + px(c.object_pixels) + "), removed by an edit";
    return a;
  }
  // Not found: the largest share of dropped pixels names the cause.
  struct Cause {
    const char* name;
    std::int64_t pixels;
    const std::vector<PixelRegion>* regions;
    std::string text;
  };
  const Cause causes[] = {
      {"max_dist", c.beyond_max_dist_pixels, &c.beyond_max_dist,
       "beyond d_max (GT.MaxDist): pixels that got nearer lie farther than d_max"},
      {"size", c.cc.removed_pixels, &c.size_dropped,
       "by the size filter (GT.minConnectedComponentSize / GT.MinComponentArea): " +
           std::to_string(c.cc.removed_components) + " component" + (c.cc.removed_components == 1 ? "" : "s") +
           " too small"},
      {"significance", c.insignificant.removed_pixels, &c.insignificant_dropped,
       "by the significance filter (GT.MinSignificance): its depth change is within the noise"},
  };
  const Cause* best = nullptr;
  for (const Cause& k : causes)
    if (k.pixels > 0 && (!best || k.pixels > best->pixels)) best = &k;
  if (best) {
    a.status = "dropped";
    a.cause = best->name;
    a.region = union_of(*best->regions, best->pixels);
    a.reason = "dropped " + best->text + " (" + where(a.region) + ")";
    return a;
  }
  std::int64_t moved = 0;
  for (const BumpedObject& b : c.bumps)
    if (b.accepted) moved += b.moved_pixels;
  if (moved > 0 || c.motion.moved) {
    a.status = "dropped";
    a.cause = "motion";
    a.reason = moved > 0 ? "dropped by the motion policy: the changed pixels are earlier objects found at a new "
                           "place (Bump.Recover, " +
                               px(moved) + ")"
                         : "dropped by the motion policy: " + c.motion.reason;
    return a;
  }
  a.status = "not_found";
  a.reason =
      "not found: " + std::to_string(c.changes.changed) + " changed pixels, " + std::to_string(c.candidate_clusters) +
      " clusters with changes, " + std::to_string(c.voting_clusters) + " voted (GT.PercThreshold)" +
      (c.unassigned_pixels > 0 ? ", " + px(c.unassigned_pixels) + " changed in regions of object size left out" : "");
  return a;
}

// ---------------------------------------------------------------- reasons

struct Builder {
  ReviewEntry& entry;
  ReviewReason ignored;  ///< a reason below kMinSeverity: filled, not listed
  ReviewReason& add(const std::string& code, double severity, std::string text, std::string outline,
                    std::vector<PixelRegion> regions) {
    if (std::clamp(severity, 0.0, 1.0) < kMinSeverity) return ignored = ReviewReason{};
    ReviewReason r;
    r.code = code;
    r.severity = std::clamp(severity, 0.0, 1.0);
    r.weight = weight_of(code);
    r.text = std::move(text);
    r.outline = std::move(outline);
    r.regions = std::move(regions);
    entry.reasons.push_back(std::move(r));
    return entry.reasons.back();
  }
};

void figure(ReviewReason& r, const std::string& name, double v) { r.figures.push_back({name, v, false}); }
void count(ReviewReason& r, const std::string& name, std::int64_t v) {
  r.figures.push_back({name, static_cast<double>(v), true});
}

/// The reasons that are doubts about the outline of the object placed in the
/// frame (which later frames keep).
bool object_doubt(const std::string& code) {
  return code == "split" || code == "border" || code == "vote" || code == "unassigned" || code == "dropped_size" ||
         code == "dropped_significance" || code == "lost_pixels" || code == "near_max_dist" ||
         code == "dropped_max_dist";
}

/// The objects (labels >= 2) with pixels in the frame's labels.
std::int64_t visible_objects(const FrameRecord& f) {
  std::int64_t n = 0;
  for (std::size_t l = 2; l < f.label_pixels.size(); ++l) n += f.label_pixels[l] > 0;
  return n;
}

/// The depth band below d_max within which the sensor cannot tell a surface
/// from one beyond d_max: one disparity step (the depth is quantized) plus the
/// smallest significant difference, max(τ, k·σ), both at d_max, with the noise
/// of a burst mean when the frame's depth is one (filtered/, raw/), as the
/// labelling judged it (SequenceLabeler).
double max_dist_band(const FrameRecord& f, const Config& config) {
  LabelConfig label = config.label;
  if (f.depth_source == "filtered" || f.depth_source == "raw") label.noise = burst_noise(label.noise);
  const NoiseModel noise = noise_model(label);
  const double d = label.max_dist;
  return noise.step(d) + noise.significant(d);
}

/// How likely what got nearer just beyond d_max lies within d_max in truth
/// (the noise put it beyond): 1 when its nearest pixel is at d_max, 0 from two
/// noise sigmas σ(d_max) beyond it on (σ of a burst mean when the frame's depth
/// is one). A surface that crosses d_max leaves pixels just beyond it; one that
/// lies wholly beyond d_max (its nearest pixel farther than the noise reaches)
/// is what the configuration leaves out, in the reference too.
double straddle_of(const FrameRecord& f, const Config& config) {
  const FrameCounters& c = f.counters;
  const double dmax = config.label.max_dist;
  if (c.beyond_max_dist.empty() || !(dmax > 0.0)) return 0.0;
  const double nearest = union_of(c.beyond_max_dist, c.beyond_max_dist_pixels).nearest_m;
  if (!(nearest > 0.0)) return 0.0;
  LabelConfig label = config.label;
  if (f.depth_source == "filtered" || f.depth_source == "raw") label.noise = burst_noise(label.noise);
  const double sigma = noise_model(label).sigma(dmax);
  return std::clamp(1.0 - (nearest - dmax) / (2.0 * sigma), 0.0, 1.0);
}

/// How much an object that was not found counts as missing in the frames after
/// its own, 0..1: its straddle when it was dropped by d_max (one wholly beyond
/// d_max is not in the reference either), kSmallMissingShare when nothing was
/// found or the size filter dropped it, 0 when found.
double missing_share(const ObjectAccount& a, const FrameRecord& f, const Config& config) {
  if (a.status == "not_found") return kSmallMissingShare;
  if (a.status != "dropped") return 0.0;
  return a.cause == "max_dist" ? straddle_of(f, config) : kSmallMissingShare;
}

/// The reasons of one frame, each from its figures; the members are what
/// every reason reads.
struct FrameReasons {
  const SequenceResult& s;
  const FrameRecord& f;
  const std::vector<ObjectAccount>& accounts;
  std::size_t at;  ///< accounts[at] is frame f's object (f.index >= 2)
  const Config& config;
  Builder b;
  const ObjectAccount& account;
  const FrameCounters& c = f.counters;
  const FrameReview& v = f.review;
  const std::int64_t object = v.object.pixels;
  const std::int64_t min_size = config.label.min_component_size;
  const double straddle = straddle_of(f, config);

  void no_object() {
    if (account.status == "dropped" || account.status == "not_found") {
      // The frame's mean object IoU counts the missing object beside the earlier
      // objects visible: 1 / (1 + visible) of it is lost when the reference has it.
      const std::int64_t visible = visible_objects(f) - (object > 0 ? 1 : 0);
      const double missing = account.cause == "max_dist" ? 0.1 + 0.9 * straddle : 1.0;
      // Always listed (at least kMinSeverity): "no new object" is what a person checks first.
      auto& r = b.add("no_object", std::max(kMinSeverity, missing / static_cast<double>(1 + visible)),
                      "no new object found: " + account.reason, "the dropped or left-out pixels",
                      account.status == "dropped" ? std::vector<PixelRegion>{account.region}
                      : !c.unassigned.empty()     ? c.unassigned
                                                  : std::vector<PixelRegion>{});
      count(r, "visible_objects", visible);
      count(r, "changed_pixels", c.changes.changed);
      count(r, "candidate_clusters", c.candidate_clusters);
      count(r, "voting_clusters", c.voting_clusters);
    }
  }

  void missing_earlier() {
    if (f.index >= 3) {
      // The objects placed before frame k that were not found, each by how much
      // it counts as missing (missing_share): their pixels are unlabelled here too.
      double missed = 0.0;
      std::int64_t objects = 0;
      std::string labels;
      std::vector<PixelRegion> where;
      for (std::size_t i = 0; i < at; ++i) {
        const FrameRecord& g = s.frames[i + 1];  // accounts[i] is of frames[i + 1] (frames[0] is k = 1)
        const double share = missing_share(accounts[i], g, config);
        if (share < kMinSeverity) continue;
        missed += share;
        ++objects;
        labels += (labels.empty() ? "" : ", ") + std::to_string(accounts[i].label) +
                  (share < 1.0 ? " (" + num(share, 2) + ")" : "");
        if (accounts[i].region.pixels > 0) where.push_back(accounts[i].region);
      }
      if (objects > 0) {
        // The frame's mean object IoU is over the objects in it: a missing object
        // weighs 1 / (objects visible + missing), not 1 / (objects placed so far).
        const std::int64_t earlier = f.index - 2;
        const std::int64_t visible = visible_objects(f);
        auto& r =
            b.add("missing_earlier", missed / (missed + static_cast<double>(visible)),
                  std::to_string(objects) + " of the " + std::to_string(earlier) +
                      " objects placed before this frame were not found (" + labels +
                      "): they are unlabelled here too, beside the " + std::to_string(visible) + " objects visible",
                  "where they were dropped", where);
        count(r, "missing", objects);
        figure(r, "missing_share_sum", missed);
        count(r, "placed_before", earlier);
        count(r, "visible_objects", visible);
      }
    }
  }

  void split() {
    if (v.object_components >= 2 && object > 0) {
      const std::int64_t largest = v.object_parts.empty() ? object : v.object_parts.front().pixels;
      const double outside = 1.0 - static_cast<double>(largest) / static_cast<double>(object);
      auto& r = b.add("split", 2.0 * outside,
                      "the new object is split into " + std::to_string(v.object_components) + " components; " +
                          pct(outside) + " of its " + px(object) + " lie outside the largest",
                      "its components", v.object_parts);
      count(r, "components", v.object_components);
      count(r, "object_pixels", object);
      figure(r, "outside_largest_share", outside);
    }
  }

  void border() {
    if (v.object_border_pixels > 0 && object > 0) {
      const double sev = static_cast<double>(v.object_border_pixels) / std::sqrt(static_cast<double>(object));
      auto& r = b.add("border", sev,
                      "the new object touches the image border with " + px(v.object_border_pixels) +
                          " (it may continue outside the image)",
                      "the new object", {v.object});
      count(r, "border_pixels", v.object_border_pixels);
      count(r, "object_pixels", object);
    }
  }

  void disturbance() {
    const double dlimit = config.motion.max_disturbed_share;
    if (c.disturbed_background_pixels > 0) {
      const double sev = dlimit > 0.0 ? c.motion.disturbed_share / dlimit : 1.0;
      auto& r = b.add("disturbance", sev,
                      px(c.disturbed_background_pixels) + " of background moved away from the camera (" +
                          pct(c.motion.disturbed_share) + " of the comparable pixels, limit " + pct(dlimit) +
                          ", Motion.MaxDisturbedShare)",
                      "the disturbed background", c.disturbed_background);
      count(r, "disturbed_background_pixels", c.disturbed_background_pixels);
      figure(r, "disturbed_share", c.motion.disturbed_share);
    }
  }

  void bump() {
    {
      std::int64_t accepted = 0, rejected = 0;
      std::string labels;
      for (const BumpedObject& o : c.bumps) {
        (o.accepted ? accepted : rejected) += 1;
        if (o.accepted)
          labels += (labels.empty() ? "" : ", ") + std::to_string(o.label) + " (moved " + num(o.shift_m * 100.0, 1) +
                    " cm, " + num(o.rotation_deg, 1) + "\u00b0)";
      }
      if (accepted + rejected > 0) {
        std::vector<PixelRegion> where;
        for (const LabelledRegion& l : v.bumped) where.push_back(l.region);
        auto& r = b.add("bump", accepted > 0 ? 1.0 : 0.5,
                        accepted > 0 ? "earlier object" + std::string(accepted == 1 ? " " : "s ") + labels +
                                           " found at a new place (Bump.Recover)"
                                     : std::to_string(rejected) + " disturbed earlier object" +
                                           (rejected == 1 ? "" : "s") + " examined for a bump, not recovered",
                        "the objects found at a new place", where);
        count(r, "accepted", accepted);
        count(r, "rejected", rejected);
      }
    }
  }

  void camera_motion() {
    if (c.motion.moved) {
      std::vector<PixelRegion> where = c.disturbed_background;
      where.insert(where.end(), c.unassigned.begin(), c.unassigned.end());
      auto& r = b.add("camera_motion", 1.0, c.motion.reason + " (Motion.Action warn: labelled anyway)",
                      "the disturbed and the left-out changed pixels", where);
      figure(r, "disturbed_share", c.motion.disturbed_share);
      figure(r, "unexplained_share", c.motion.unexplained_share);
    }
  }

  void dropped_max_dist() {
    if (c.beyond_max_dist_pixels > 0) {
      const double sev = static_cast<double>(c.beyond_max_dist_pixels) /
                         static_cast<double>(c.beyond_max_dist_pixels + object) * (0.1 + 0.9 * straddle);
      auto& r = b.add("dropped_max_dist", sev,
                      px(c.beyond_max_dist_pixels) + " got nearer beyond d_max (GT.MaxDist " +
                          num(config.label.max_dist, 2) + " m): an object or a part of one there is not labelled",
                      "the pixels beyond d_max", c.beyond_max_dist);
      count(r, "pixels", c.beyond_max_dist_pixels);
      figure(r, "max_dist_m", config.label.max_dist);
      figure(r, "nearest_m", union_of(c.beyond_max_dist, c.beyond_max_dist_pixels).nearest_m);
      figure(r, "straddle", straddle);
    }
  }

  void near_max_dist() {
    if (object > 0 && v.object.depth_m > 0.0 && config.label.max_dist > 0.0) {
      // The new object lies at d_max: the noise and the depth's quantization
      // decide which of its pixels fall within d_max, so part of it is likely
      // cut off (labelled 0) or its outline ragged there, in this frame and
      // in every later one (it is carried by earlier_doubtful).
      const double dmax = config.label.max_dist;
      const double band = max_dist_band(f, config);
      const double gap = dmax - v.object.depth_m;
      if (band > 0.0) {
        auto& r = b.add("near_max_dist", 1.0 - gap / band,
                        "the new object lies at d_max (GT.MaxDist " + num(dmax, 2) + " m): its mean depth " +
                            num(v.object.depth_m, 3) + " m is within " + num(gap * 100.0, 1) + " cm of it, in the " +
                            num(band * 100.0, 1) +
                            " cm band (one disparity step + the significant difference) where the noise decides "
                            "what lies beyond",
                        "the new object", {v.object});
        figure(r, "object_depth_m", v.object.depth_m);
        figure(r, "max_dist_m", dmax);
        figure(r, "band_m", band);
      }
    }
  }

  void dropped_size() {
    if (c.cc.removed_pixels > 0) {
      const double sev = static_cast<double>(c.cc.removed_pixels) / static_cast<double>(c.cc.removed_pixels + object);
      auto& r =
          b.add("dropped_size", sev,
                px(c.cc.removed_pixels) + " in " + std::to_string(c.cc.removed_components) +
                    " components dropped by the size filter (GT.minConnectedComponentSize " + std::to_string(min_size) +
                    " px, GT.MinComponentArea " + num(config.label.min_component_area, 1) + " cm\u00b2)",
                "the dropped components", c.size_dropped);
      count(r, "pixels", c.cc.removed_pixels);
      count(r, "components", c.cc.removed_components);
    }
  }

  void dropped_significance() {
    if (c.insignificant.removed_pixels > 0) {
      const double sev = static_cast<double>(c.insignificant.removed_pixels) /
                         static_cast<double>(c.insignificant.removed_pixels + object);
      auto& r = b.add("dropped_significance", sev,
                      px(c.insignificant.removed_pixels) + " in " + std::to_string(c.insignificant.removed_components) +
                          " components dropped as within the noise (GT.MinSignificance)",
                      "the dropped components", c.insignificant_dropped);
      count(r, "pixels", c.insignificant.removed_pixels);
      count(r, "components", c.insignificant.removed_components);
    }
  }

  void vote() {
    if (c.voted_pixels > 0 && c.object_pixels > 0) {
      const double taken = static_cast<double>(c.voted_unchanged) / static_cast<double>(c.voted_pixels);
      const double ratio = static_cast<double>(c.object_pixels) / static_cast<double>(c.voted_pixels);
      const double sev = std::max(taken, std::min(1.0, std::abs(std::log(ratio))));
      if (sev >= 0.2) {
        auto& r = b.add("vote", sev,
                        "the new object (" + px(c.object_pixels) + ") differs from the clusters that voted for it (" +
                            px(c.voted_pixels) + ", " + pct(taken) + " of them unchanged): a vote that nearly failed",
                        "the new object", {v.object});
        count(r, "object_pixels", c.object_pixels);
        count(r, "voted_pixels", c.voted_pixels);
        count(r, "voted_unchanged_pixels", c.voted_unchanged);
        count(r, "rejected_changed_pixels", c.rejected_changed);
      }
    }
  }

  void lost_pixels() {
    {
      double worst = 0.0;
      const LabelledRegion* worst_at = nullptr;
      std::vector<PixelRegion> where;
      for (const LabelledRegion& l : v.lost) {
        if (l.region.pixels < min_size || l.before <= 0) continue;
        const double share = static_cast<double>(l.region.pixels) / static_cast<double>(l.before);
        if (share < 0.05) continue;
        where.push_back(l.region);
        if (share > worst) worst = share, worst_at = &l;
      }
      if (worst_at) {
        auto& r =
            b.add("lost_pixels", worst,
                  "object " + std::to_string(worst_at->label) + " lost " + pct(worst) + " of its " +
                      px(worst_at->before) + " (" + px(worst_at->region.pixels) + " not given to the new object)" +
                      (where.size() > 1 ? "; " + std::to_string(where.size() - 1) + " more objects lost pixels" : ""),
                  "the lost pixels", where);
        count(r, "label", worst_at->label);
        count(r, "pixels_before", worst_at->before);
        count(r, "pixels_lost", worst_at->region.pixels);
        figure(r, "lost_share", worst);
      }
    }
  }

  void stale_edit() {
    if (f.edits_stale > 0) {
      std::string list;
      for (const EditOutcome& o : s.edits.outcomes)
        if (o.stale && o.frame == f.stem)
          list +=
              (list.empty() ? "" : "; ") + ("edits[" + std::to_string(o.index) + "] " + o.op + ": " + o.stale_reason);
      auto& r = b.add("stale_edit", 1.0,
                      std::to_string(f.edits_stale) + " stale edit" + (f.edits_stale == 1 ? "" : "s") + " in " +
                          s.edits.file + ": " + list,
                      "", {});
      count(r, "stale_edits", f.edits_stale);
    }
  }

  void unassigned() {
    if (c.unassigned_pixels > 0) {
      const double sev = static_cast<double>(c.unassigned_pixels) / static_cast<double>(c.unassigned_pixels + object);
      auto& r = b.add("unassigned", sev,
                      px(c.unassigned_pixels) +
                          " got nearer beyond the noise in regions of object size outside the new "
                          "object (" +
                          pct(c.motion.unexplained_share) + " of the comparable pixels)",
                      "the changed pixels left unassigned", c.unassigned);
      count(r, "pixels", c.unassigned_pixels);
      figure(r, "unexplained_share", c.motion.unexplained_share);
    }
  }

  void all() {
    no_object();
    missing_earlier();
    split();
    border();
    disturbance();
    bump();
    camera_motion();
    dropped_max_dist();
    near_max_dist();
    dropped_size();
    dropped_significance();
    vote();
    lost_pixels();
    stale_edit();
    unassigned();
  }
};

void frame_reasons(const SequenceResult& s, const FrameRecord& f, const std::vector<ObjectAccount>& accounts,
                   std::size_t at, const Config& config, ReviewEntry& e) {
  const ObjectAccount none{};
  FrameReasons{s, f, accounts, at, config, Builder{e, {}}, f.index >= 2 ? accounts[at] : none}.all();
}

/// earlier_shrunk: objects placed before frame k that keep fewer than
/// kShrunkShare of the most pixels they had in a frame before k (bumped and
/// left where they were, taken by the new object, or hidden by it). Updates
/// `most` with frame k's counts (counts below n_cc do not count).
void shrunk_reason(const FrameRecord& f, std::vector<std::int64_t>& most, std::int64_t min_size, ReviewEntry& e) {
  std::int64_t shrunk = 0, shrunk_visible = 0, had = 0, has = 0;
  std::string labels;
  for (std::size_t l = 2; l < most.size(); ++l) {
    if (l == f.index || most[l] <= 0) continue;
    const std::int64_t now = l < f.label_pixels.size() ? f.label_pixels[l] : 0;
    if (static_cast<double>(now) >= kShrunkShare * static_cast<double>(most[l])) continue;
    ++shrunk, shrunk_visible += now > 0, had += most[l], has += now;
    labels += (labels.empty() ? "" : ", ") + std::to_string(l) + " (" + px(now) + " of " + px(most[l]) + ")";
  }
  const std::int64_t kept = visible_objects(f) - shrunk_visible;  // the new object too
  if (shrunk > 0) {
    Builder b{e, {}};
    auto& r = b.add("earlier_shrunk", static_cast<double>(shrunk) / static_cast<double>(shrunk + kept),
                    std::to_string(shrunk) + " object" + (shrunk == 1 ? "" : "s") + " placed earlier kept less than " +
                        pct(kShrunkShare) +
                        " of the most pixels they had (moved and left where they were, taken by the new object, or "
                        "hidden by it): " +
                        labels + "; " + std::to_string(kept) + " other objects visible",
                    "", {});
    count(r, "shrunk_objects", shrunk);
    count(r, "other_objects_visible", kept);
    count(r, "pixels_before", had);
    count(r, "pixels_now", has);
  }
  if (most.size() < f.label_pixels.size()) most.resize(f.label_pixels.size(), 0);
  for (std::size_t l = 2; l < f.label_pixels.size(); ++l)
    if (f.label_pixels[l] >= min_size) most[l] = std::max(most[l], f.label_pixels[l]);
}

/// Each frame's reasons of its own (frame_reasons), the sequence's row of
/// placed and found objects, and `doubt` by label: the doubt about object k's
/// own outline (its outline score, scaled to 0..1).
std::vector<ReviewEntry> own_reasons(const SequenceResult& s, const Config& config, ReviewQueue::Sequence& row,
                                     std::vector<double>& doubt) {
  const std::vector<ObjectAccount> accounts = object_account(s);
  std::vector<ReviewEntry> frames(s.frames.size());
  doubt.assign(s.frames.size() + 2, 0.0);
  std::size_t a = 0;
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const FrameRecord& f = s.frames[i];
    ReviewEntry& e = frames[i];
    e.sequence = s.id;
    e.stem = f.stem;
    e.index = f.index;
    e.width = s.width;
    e.height = s.height;
    if (f.index >= 2) {
      const ObjectAccount& acc = accounts[a];
      ++row.placed;
      row.found += acc.status == "found" || acc.status == "corrected";
      frame_reasons(s, f, accounts, a++, config, e);
    } else {
      frame_reasons(s, f, accounts, 0, config, e);
    }
    if (f.index < doubt.size()) {
      double score = 0.0;
      for (const ReviewReason& x : e.reasons)
        if (object_doubt(x.code)) score += x.weight * x.severity;
      doubt[f.index] = std::min(1.0, score / kDoubtScale);
    }
  }
  return frames;
}

/// earlier_doubtful: objects placed earlier stay labelled as they were placed,
/// so a frame where they are visible inherits the doubts about their outlines.
void doubtful_reason(const FrameRecord& f, const std::vector<double>& doubt, ReviewEntry& e) {
  if (f.index < 3) return;
  double sum = 0.0;
  std::int64_t visible = 0;
  std::string labels;
  for (std::size_t l = 2; l < f.label_pixels.size(); ++l) {
    if (f.label_pixels[l] <= 0) continue;
    ++visible;
    if (l == f.index || l >= doubt.size() || doubt[l] < kMinSeverity) continue;
    sum += doubt[l];
    labels += (labels.empty() ? "" : ", ") + std::to_string(l) + " (" + num(doubt[l], 2) + ")";
  }
  if (sum > 0.0 && visible > 0) {
    Builder b{e, {}};
    auto& why = b.add("earlier_doubtful", sum / static_cast<double>(visible),
                      "objects placed earlier with doubts about their outline in their own frame (their "
                      "outline score there / 4) are visible here: " +
                          labels + " of the " + std::to_string(visible) + " objects visible",
                      "", {});
    count(why, "visible_objects", visible);
    figure(why, "doubt_sum", sum);
  }
}

/// The reasons a frame has from the frames before it: earlier objects that
/// shrank (earlier_shrunk), earlier objects in doubt (earlier_doubtful).
void carried_reasons(const SequenceResult& s, const std::vector<double>& doubt, const Config& config,
                     std::vector<ReviewEntry>& frames) {
  std::vector<std::int64_t> most;  // by label: the most pixels it had in a frame before this one
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    shrunk_reason(s.frames[i], most, config.label.min_component_size, frames[i]);
    doubtful_reason(s.frames[i], doubt, frames[i]);
  }
}

}  // namespace

const std::vector<std::pair<std::string, double>>& review_weights() { return kWeights; }

std::vector<ObjectAccount> object_account(const SequenceResult& s) {
  std::vector<ObjectAccount> out;
  for (const FrameRecord& f : s.frames)
    if (f.index >= 2) out.push_back(account_of(s, f));
  return out;
}

ReviewQueue review_queue(const BuildResult& r, const Config& config) {
  ReviewQueue q;
  std::map<std::string, ReviewQueue::Sequence> seqs;
  for (const SequenceFailure& f : r.failures) seqs[f.id] = ReviewQueue::Sequence{f.id, 0, 0, 0, 0, f.message};
  for (const SequenceResult& s : r.sequences) {
    if (!s.ok) continue;
    ReviewQueue::Sequence& row = seqs[s.id];
    row = ReviewQueue::Sequence{s.id, static_cast<std::int64_t>(s.frames.size()), 0, 0, 0, ""};
    q.frames += row.frames;
    std::vector<double> doubt;
    std::vector<ReviewEntry> frames = own_reasons(s, config, row, doubt);
    carried_reasons(s, doubt, config, frames);
    for (ReviewEntry& e : frames) {
      if (e.reasons.empty()) continue;
      for (const ReviewReason& x : e.reasons) e.score += x.weight * x.severity;
      ++row.to_check;
      q.entries.push_back(std::move(e));
    }
    for (const EditOutcome& o : s.edits.outcomes)
      if (o.stale && o.frame.empty()) q.sequence_edits.push_back({s.id, s.edits.file, o.op, o.stale_reason, o.index});
  }
  for (auto& [id, row] : seqs) q.sequences.push_back(std::move(row));
  std::stable_sort(q.entries.begin(), q.entries.end(), [](const ReviewEntry& x, const ReviewEntry& y) {
    if (x.score != y.score) return x.score > y.score;
    if (x.sequence != y.sequence) return x.sequence < y.sequence;
    return x.index < y.index;
  });
  return q;
}

std::string review_json(const ReviewQueue& q, bool overlays) {
  json j;
  j["frames"] = q.frames;
  j["frames_to_check"] = q.entries.size();
  json weights = json::object();
  for (const auto& [code, w] : kWeights) weights[code] = w;
  j["score"] = json{{"rule", "sum over the frame's reasons of weight x severity (severity in [0, 1]; docs/review.md)"},
                    {"weights", weights}};
  json entries = json::array();
  std::size_t rank = 0;
  for (const ReviewEntry& e : q.entries) {
    json x;
    x["rank"] = ++rank;
    x["sequence"] = e.sequence;
    x["frame"] = e.stem;
    x["index"] = e.index;
    x["score"] = e.score;
    x["overlay"] = overlays ? json(e.sequence + "/overlay/" + e.stem + ".png") : json();
    x["labels"] = e.sequence + "/labels/" + e.stem + ".png";
    json reasons = json::array();
    for (const ReviewReason& r : e.reasons) {
      json y{{"reason", r.code}, {"severity", r.severity}, {"weight", r.weight}, {"text", r.text}};
      json figs = json::object();
      for (const ReviewFigure& f : r.figures)
        if (f.integer)
          figs[f.name] = static_cast<std::int64_t>(f.value);
        else
          figs[f.name] = f.value;
      y["figures"] = figs;
      y["outline"] = r.outline;
      json regions = json::array();
      for (const PixelRegion& g : r.regions) regions.push_back(region_json(g));
      y["regions"] = regions;
      reasons.push_back(y);
    }
    x["reasons"] = reasons;
    entries.push_back(x);
  }
  j["queue"] = entries;
  json seqs = json::array();
  for (const ReviewQueue::Sequence& s : q.sequences) {
    json x{{"sequence", s.id}};
    if (!s.failure.empty()) {
      x["status"] = "failed";
      x["reason"] = s.failure;
    } else {
      x["status"] = "complete";
      x["frames"] = s.frames;
      x["frames_to_check"] = s.to_check;
      x["objects_placed"] = s.placed;
      x["objects_found"] = s.found;
      if (s.to_check == 0) x["note"] = "nothing to check";
    }
    seqs.push_back(x);
  }
  j["sequences"] = seqs;
  json stale = json::array();
  for (const auto& e : q.sequence_edits)
    stale.push_back(
        json{{"sequence", e.sequence}, {"file", e.file}, {"index", e.index}, {"op", e.op}, {"reason", e.reason}});
  j["sequence_edits_stale"] = stale;
  return j.dump(1, ' ', false, json::error_handler_t::replace) + "\n";
}

}  // namespace gtbuild
