#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/config/json_checks.hpp"
#include "review.hpp"
#include "stats_json.hpp"

namespace gtbuild {

nlohmann::ordered_json region_json(const PixelRegion& r) {
  return nlohmann::ordered_json{{"bbox", {r.x, r.y, r.width, r.height}},
                                {"pixels", r.pixels},
                                {"area_m2", r.area_m2},
                                {"depth_m", r.depth_m},
                                {"nearest_m", r.nearest_m}};
}

namespace {

using json = nlohmann::ordered_json;

std::int64_t objects_visible(const FrameRecord& f) {
  std::int64_t n = 0;
  for (std::size_t l = 2; l < f.label_pixels.size(); ++l)
    if (f.label_pixels[l] > 0) ++n;
  return n;
}

std::int64_t labelled_pixels(const FrameRecord& f) {
  std::int64_t n = 0;
  for (std::size_t l = 1; l < f.label_pixels.size(); ++l) n += f.label_pixels[l];
  return n;
}

std::int64_t placed_pixels(const FrameRecord& f) {
  return f.index < f.label_pixels.size() && f.index >= 2 ? f.label_pixels[f.index] : 0;
}

PixelRegion parse_region(const json& j) {
  PixelRegion r;
  const json& b = j.at("bbox");
  if (!b.is_array() || b.size() != 4) throw std::invalid_argument("a region's bbox is not [x, y, width, height]");
  r.x = b[0].get<int>(), r.y = b[1].get<int>(), r.width = b[2].get<int>(), r.height = b[3].get<int>();
  r.pixels = j.at("pixels").get<std::int64_t>();
  r.area_m2 = j.at("area_m2").get<double>();
  r.depth_m = j.at("depth_m").get<double>();
  r.nearest_m = j.at("nearest_m").get<double>();
  return r;
}

json regions_json(const std::vector<PixelRegion>& v) {
  json a = json::array();
  for (const PixelRegion& r : v) a.push_back(region_json(r));
  return a;
}

std::vector<PixelRegion> parse_regions(const json& j) {
  std::vector<PixelRegion> v;
  for (const json& r : j) v.push_back(parse_region(r));
  return v;
}

json labelled_regions_json(const std::vector<LabelledRegion>& v, bool before) {
  json a = json::array();
  for (const LabelledRegion& l : v) {
    json x{{"label", l.label}};
    if (before) x["pixels_before"] = l.before;
    x["region"] = region_json(l.region);
    a.push_back(x);
  }
  return a;
}

std::vector<LabelledRegion> parse_labelled_regions(const json& j) {
  std::vector<LabelledRegion> v;
  for (const json& x : j)
    v.push_back(
        {x.at("label").get<std::uint16_t>(), x.value("pixels_before", std::int64_t{0}), parse_region(x.at("region"))});
  return v;
}

/// The review queue's figures of frame k >= 2 (FrameReview and the core's regions).
/// The review queue's figures of frame k >= 2 (FrameReview and the core's
/// regions): only what is there (a long sequence's stats.json stays ~1 KB per frame).
json review_json_of(const FrameRecord& f) {
  const FrameReview& r = f.review;
  const FrameCounters& c = f.counters;
  json j;
  j["automatic_object_pixels"] = c.object_pixels;
  if (c.motion.moved) j["motion_flag"] = c.motion.reason;
  if (r.object.pixels > 0) j["object"] = region_json(r.object);
  if (r.object_components != 1) j["object_components"] = r.object_components;
  if (r.object_components > 1) j["object_parts"] = regions_json(r.object_parts);
  if (r.object_border_pixels > 0) j["object_border_pixels"] = r.object_border_pixels;
  if (!r.lost.empty()) j["lost"] = labelled_regions_json(r.lost, true);
  if (!r.bumped.empty()) j["bumped"] = labelled_regions_json(r.bumped, false);
  if (!c.size_dropped.empty()) j["size_dropped"] = regions_json(c.size_dropped);
  if (!c.insignificant_dropped.empty()) j["insignificant_dropped"] = regions_json(c.insignificant_dropped);
  if (c.beyond_max_dist_pixels > 0) {
    j["beyond_max_dist_pixels"] = c.beyond_max_dist_pixels;
    j["beyond_max_dist"] = regions_json(c.beyond_max_dist);
  }
  if (c.unassigned_pixels > 0) {
    j["unassigned_pixels"] = c.unassigned_pixels;
    j["unassigned"] = regions_json(c.unassigned);
  }
  if (c.disturbed_background_pixels > 0) {
    j["disturbed_background_pixels"] = c.disturbed_background_pixels;
    j["disturbed_background"] = regions_json(c.disturbed_background);
  }
  return j;
}

void parse_review(const json& j, FrameRecord& f) {
  FrameReview& r = f.review;
  FrameCounters& c = f.counters;
  const json none = json::array();
  auto list = [&](const char* key) -> const json& { return j.contains(key) ? j.at(key) : none; };
  c.object_pixels = j.at("automatic_object_pixels").get<std::int64_t>();
  if (j.contains("motion_flag")) {
    c.motion.moved = true;
    c.motion.reason = j.at("motion_flag").get<std::string>();
  }
  if (j.contains("object")) r.object = parse_region(j.at("object"));
  r.object_components = j.value("object_components", std::int32_t{1});
  r.object_parts = parse_regions(list("object_parts"));
  if (r.object_components == 1 && r.object.pixels > 0) r.object_parts = {r.object};  // the one part is the object
  r.object_border_pixels = j.value("object_border_pixels", std::int64_t{0});
  r.lost = parse_labelled_regions(list("lost"));
  r.bumped = parse_labelled_regions(list("bumped"));
  c.size_dropped = parse_regions(list("size_dropped"));
  c.insignificant_dropped = parse_regions(list("insignificant_dropped"));
  c.beyond_max_dist_pixels = j.value("beyond_max_dist_pixels", std::int64_t{0});
  c.beyond_max_dist = parse_regions(list("beyond_max_dist"));
  c.unassigned_pixels = j.value("unassigned_pixels", std::int64_t{0});
  c.unassigned = parse_regions(list("unassigned"));
  c.disturbed_background_pixels = j.value("disturbed_background_pixels", std::int64_t{0});
  c.disturbed_background = parse_regions(list("disturbed_background"));
}

json frame_json(const FrameRecord& f) {
  const FrameCounters& c = f.counters;
  json j;
  j["stem"] = f.stem;
  j["index"] = f.index;
  j["depth_source"] = f.depth_source;
  j["defined"] = c.changes.defined;
  j["valid"] = c.changes.valid;
  j["comparable"] = c.changes.comparable;
  j["changed"] = c.changes.changed;
  j["disturbed"] = c.changes.disturbed;
  j["newly_defined"] = c.changes.newly_defined;
  j["clusters"] = c.clusters;
  j["candidate_clusters"] = c.candidate_clusters;
  j["voting_clusters"] = c.voting_clusters;
  j["voted_pixels"] = c.voted_pixels;
  j["voted_unchanged_pixels"] = c.voted_unchanged;
  j["rejected_changed_pixels"] = c.rejected_changed;
  j["cc_kept_components"] = c.cc.kept_components;
  j["cc_removed_components"] = c.cc.removed_components;
  j["cc_removed_pixels"] = c.cc.removed_pixels;
  j["insignificant_removed_pixels"] = c.insignificant.removed_pixels;
  j["grown_pixels"] = c.grown_pixels;
  j["refine_trimmed_pixels"] = c.refine.trimmed;
  j["refine_extended_pixels"] = c.refine.extended;
  if (!c.refine.skipped.empty()) j["refine_skipped"] = c.refine.skipped;
  j["released_pixels"] = c.released_pixels;
  j["off_surface_pixels"] = c.off_surface_pixels;
  j["object_pixels"] = placed_pixels(f);
  j["disturbed_share"] = c.motion.disturbed_share;
  j["unexplained_share"] = c.motion.unexplained_share;
  if (!c.bumps.empty()) {
    json bumps = json::array();
    for (const BumpedObject& b : c.bumps)
      bumps.push_back({{"label", b.label},
                       {"object_pixels", b.object_pixels},
                       {"disturbed_pixels", b.disturbed_pixels},
                       {"source_points", b.source_points},
                       {"inliers", b.inliers},
                       {"identity_inliers", b.identity_inliers},
                       {"fit", b.fit},
                       {"shift_m", b.shift_m},
                       {"rotation_deg", b.rotation_deg},
                       {"accepted", b.accepted},
                       {"moved_pixels", b.moved_pixels},
                       {"restored_background", b.restored_background}});
    j["bumps"] = bumps;
  }
  if (f.depth_source == "raw") j["filter_outliers"] = f.filter_outliers;
  j["edits_applied"] = f.edits_applied;
  j["edits_stale"] = f.edits_stale;
  j["edit_pixels_changed"] = f.edit_pixels_changed;
  j["labelled_pixels"] = labelled_pixels(f);
  j["objects_visible"] = objects_visible(f);
  json per = json::object();
  // The labels present: a frame of a 10,000-frame sequence lists its visible
  // objects, not every object so far (the file would grow with frames^2).
  for (std::size_t l = 0; l < f.label_pixels.size(); ++l)
    if (f.label_pixels[l] > 0) per[std::to_string(l)] = f.label_pixels[l];
  j["pixels_per_label"] = per;
  if (f.index >= 2) j["review"] = review_json_of(f);
  return j;
}

json camera_json(const CameraIntrinsics& c, const std::string& source) {
  json j{{"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx}, {"cy", c.cy}, {"depth_scale", c.depth_scale}, {"source", source}};
  // Lens distortion (issue 21; only when there is one: the files of a pinhole camera are unchanged).
  if (!c.distortion.none())
    j["distortion"] = json{{"k1", c.distortion.k1},
                           {"k2", c.distortion.k2},
                           {"p1", c.distortion.p1},
                           {"p2", c.distortion.p2},
                           {"k3", c.distortion.k3}};
  return j;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}

/// The "edits" block of stats.json: totals and one entry per edit.
json edits_json(const SequenceEdits& e) {
  std::int64_t applied = 0, stale = 0, pixels = 0;
  json per = json::array();
  for (const EditOutcome& o : e.outcomes) {
    (o.stale ? stale : applied) += 1;
    pixels += o.pixels_changed;
    json x{{"index", o.index}, {"op", o.op}};
    x["frame"] = o.frame.empty() ? json() : json(o.frame);
    x["pixels_changed"] = o.pixels_changed;
    x["stale"] = o.stale;
    if (o.stale) x["stale_reason"] = o.stale_reason;
    per.push_back(x);
  }
  json j;
  j["file"] = e.file.empty() ? json() : json(e.file);
  j["edits"] = e.outcomes.size();
  j["applied"] = applied;
  j["stale"] = stale;
  j["pixels_changed"] = pixels;
  j["per_edit"] = per;
  return j;
}

/// The counts of an object by key, in key order.
json sorted_counts(const json& counts) {
  std::map<std::string, std::int64_t> sorted;
  for (const auto& [k, v] : counts.items()) sorted[k] = v.get<std::int64_t>();
  json out = json::object();
  for (const auto& [k, v] : sorted) out[k] = v;
  return out;
}

double quantile(std::vector<std::int64_t> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return static_cast<double>(v[lo]) + (pos - static_cast<double>(lo)) * static_cast<double>(v[hi] - v[lo]);
}

}  // namespace

std::string sequence_stats_json(const SequenceResult& r, const Config& config) {
  (void)config;
  json j;
  j["sequence"] = r.id;
  j["frames"] = r.frames.size();
  j["width"] = r.width;
  j["height"] = r.height;
  j["camera"] = camera_json(r.camera, r.camera_source);
  json objects = json::array();
  const FrameRecord* last = r.frames.empty() ? nullptr : &r.frames.back();
  const std::vector<ObjectAccount> accounts = object_account(r);
  std::size_t account = 0;
  std::int64_t changed = 0, disturbed = 0, cc_removed = 0, newly = 0;
  for (const FrameRecord& f : r.frames) {
    changed += f.counters.changes.changed;
    disturbed += f.counters.changes.disturbed;
    newly += f.counters.changes.newly_defined;
    cc_removed += f.counters.cc.removed_pixels;
    if (f.index < 2) continue;
    json o;
    o["label"] = f.index;
    o["placed_in"] = f.stem;
    o["pixels_placed"] = placed_pixels(f);
    const ObjectAccount& a = accounts[account++];
    o["status"] = a.status;
    o["cause"] = a.cause.empty() ? json() : json(a.cause);
    o["reason"] = a.reason.empty() ? json() : json(a.reason);
    o["region"] = a.region.pixels > 0 ? region_json(a.region) : json();
    o["pixels_last_frame"] = last && f.index < last->label_pixels.size() ? last->label_pixels[f.index] : 0;
    const auto cls = r.edits.classes.find(f.index);
    o["class"] = cls == r.edits.classes.end() ? json() : json(cls->second);
    const auto merged = r.edits.merged_into.find(f.index);
    o["merged_into"] = merged == r.edits.merged_into.end() ? json() : json(merged->second);
    o["descriptor"] = f.shape ? json{{"mean_deg", f.shape->mean_deg},
                                     {"std_deg", f.shape->std_deg},
                                     {"surface", f.shape->surface},
                                     {"points", f.shape->points}}
                              : json();
    objects.push_back(o);
  }
  j["objects"] = objects;
  j["totals"] =
      json{{"changed", changed}, {"disturbed", disturbed}, {"newly_defined", newly}, {"cc_removed_pixels", cc_removed}};
  j["edits"] = edits_json(r.edits);
  j["warnings"] = r.warnings;
  json frames = json::array();
  for (const FrameRecord& f : r.frames) frames.push_back(frame_json(f));
  j["frame_stats"] = frames;
  return j.dump(1, ' ', false, json::error_handler_t::replace) + "\n";  // messages may quote invalid UTF-8
}

namespace {

/// A bumped object of a frame's "bumps".
BumpedObject parse_bump(const json& b) {
  BumpedObject o;
  o.label = b.at("label").get<std::uint16_t>();
  o.object_pixels = b.at("object_pixels").get<std::int64_t>();
  o.disturbed_pixels = b.at("disturbed_pixels").get<std::int64_t>();
  o.source_points = b.at("source_points").get<std::int64_t>();
  o.inliers = b.at("inliers").get<std::int64_t>();
  o.identity_inliers = b.at("identity_inliers").get<std::int64_t>();
  o.fit = b.at("fit").get<double>();
  o.shift_m = b.at("shift_m").get<double>();
  o.rotation_deg = b.at("rotation_deg").get<double>();
  o.accepted = b.at("accepted").get<bool>();
  o.moved_pixels = b.at("moved_pixels").get<std::int64_t>();
  o.restored_background = b.at("restored_background").get<std::int64_t>();
  return o;
}

/// The counters of one frame_stats entry.
void parse_counters(const json& f, FrameCounters& c) {
  c.changes.defined = f.at("defined").get<std::int64_t>();
  c.changes.valid = f.at("valid").get<std::int64_t>();
  c.changes.comparable = f.at("comparable").get<std::int64_t>();
  c.changes.changed = f.at("changed").get<std::int64_t>();
  c.changes.disturbed = f.at("disturbed").get<std::int64_t>();
  c.changes.newly_defined = f.at("newly_defined").get<std::int64_t>();
  c.clusters = f.at("clusters").get<std::int32_t>();
  c.candidate_clusters = f.at("candidate_clusters").get<std::int32_t>();
  c.voting_clusters = f.at("voting_clusters").get<std::int32_t>();
  c.voted_pixels = f.at("voted_pixels").get<std::int64_t>();
  c.voted_unchanged = f.at("voted_unchanged_pixels").get<std::int64_t>();
  c.rejected_changed = f.at("rejected_changed_pixels").get<std::int64_t>();
  c.cc.kept_components = f.at("cc_kept_components").get<std::int32_t>();
  c.cc.removed_components = f.at("cc_removed_components").get<std::int32_t>();
  c.cc.removed_pixels = f.at("cc_removed_pixels").get<std::int64_t>();
  c.grown_pixels = f.value("grown_pixels", std::int64_t{0});
  c.refine.trimmed = f.value("refine_trimmed_pixels", std::int64_t{0});
  c.refine.extended = f.value("refine_extended_pixels", std::int64_t{0});
  c.refine.skipped = f.value("refine_skipped", std::string());
  c.released_pixels = f.value("released_pixels", std::int64_t{0});
  c.off_surface_pixels = f.value("off_surface_pixels", std::int64_t{0});
  c.insignificant.removed_pixels = f.value("insignificant_removed_pixels", std::int64_t{0});
  c.motion.disturbed_share = f.at("disturbed_share").get<double>();
  c.motion.unexplained_share = f.at("unexplained_share").get<double>();
  if (f.contains("bumps"))
    for (const json& b : f.at("bumps")) c.bumps.push_back(parse_bump(b));
}

/// One frame_stats entry of sequence `r` (its size known).
FrameRecord parse_frame(const json& f, const SequenceResult& r, const std::string& file) {
  FrameRecord rec;
  rec.stem = f.at("stem").get<std::string>();
  rec.index = f.at("index").get<std::uint16_t>();
  rec.depth_source = f.at("depth_source").get<std::string>();
  parse_counters(f, rec.counters);
  if (f.contains("review")) parse_review(f.at("review"), rec);
  if (f.contains("filter_outliers")) rec.filter_outliers = f.at("filter_outliers").get<std::int64_t>();
  rec.edits_applied = f.at("edits_applied").get<std::int32_t>();
  rec.edits_stale = f.at("edits_stale").get<std::int32_t>();
  rec.edit_pixels_changed = f.at("edit_pixels_changed").get<std::int64_t>();
  rec.label_pixels.assign(2, 0);  // as the build keeps it: up to the largest label present
  for (const auto& [label, n] : f.at("pixels_per_label").items()) {
    const std::size_t l = std::stoul(label);
    if (l > rec.index) throw InputError(file, "label " + label + " above the frame index");
    if (l >= rec.label_pixels.size()) rec.label_pixels.resize(l + 1, 0);
    rec.label_pixels[l] = n.get<std::int64_t>();
  }
  while (rec.label_pixels.size() > 2 && rec.label_pixels.back() == 0) rec.label_pixels.pop_back();
  rec.total_pixels = static_cast<std::int64_t>(r.width) * r.height;
  return rec;
}

/// The sequence's id, size and camera.
void parse_header(const json& j, SequenceResult& r) {
  r.id = j.at("sequence").get<std::string>();
  r.width = j.at("width").get<int>();
  r.height = j.at("height").get<int>();
  const json& cam = j.at("camera");
  r.camera.fx = cam.at("fx").get<double>();
  r.camera.fy = cam.at("fy").get<double>();
  r.camera.cx = cam.at("cx").get<double>();
  r.camera.cy = cam.at("cy").get<double>();
  r.camera.depth_scale = cam.at("depth_scale").get<double>();
  r.camera_source = cam.at("source").get<std::string>();
}

/// The objects' classes and merges, and the outcome of each edit.
void parse_edits(const json& j, SequenceResult& r) {
  for (const json& o : j.at("objects")) {
    const auto label = o.at("label").get<std::uint16_t>();
    if (!o.at("class").is_null()) r.edits.classes[label] = o.at("class").get<std::string>();
    if (!o.at("merged_into").is_null()) r.edits.merged_into[label] = o.at("merged_into").get<std::uint16_t>();
  }
  const json& e = j.at("edits");
  r.edits.file = e.at("file").is_null() ? std::string() : e.at("file").get<std::string>();
  for (const json& x : e.at("per_edit")) {
    EditOutcome o;
    o.index = x.at("index").get<std::size_t>();
    o.op = x.at("op").get<std::string>();
    o.frame = x.at("frame").is_null() ? std::string() : x.at("frame").get<std::string>();
    o.pixels_changed = x.at("pixels_changed").get<std::int64_t>();
    o.stale = x.at("stale").get<bool>();
    if (o.stale) o.stale_reason = x.at("stale_reason").get<std::string>();
    r.edits.outcomes.push_back(std::move(o));
  }
}

/// Object k's descriptor belongs to frame k.
void parse_descriptors(const json& j, SequenceResult& r) {
  for (const json& o : j.at("objects")) {
    if (!o.contains("descriptor") || o.at("descriptor").is_null()) continue;
    const auto label = o.at("label").get<std::uint16_t>();
    const json& d = o.at("descriptor");
    for (FrameRecord& f : r.frames)
      if (f.index == label)
        f.shape = ObjectShape{d.at("mean_deg").get<double>(), d.at("std_deg").get<double>(),
                              d.at("surface").get<std::string>(), d.at("points").get<std::int64_t>()};
  }
}

}  // namespace

SequenceResult parse_sequence_stats(const std::string& text, const std::string& file) {
  SequenceResult r;
  try {
    const json j = parse_checked_json<json>(text);
    r.ok = true;
    parse_header(j, r);
    parse_edits(j, r);
    r.warnings = j.at("warnings").get<std::vector<std::string>>();
    for (const json& f : j.at("frame_stats")) r.frames.push_back(parse_frame(f, r, file));
    parse_descriptors(j, r);
  } catch (const json::exception& e) {
    throw InputError(file, std::string("unreadable statistics: ") + e.what());
  } catch (const std::logic_error& e) {
    throw InputError(file, std::string("unreadable statistics: ") + e.what());
  }
  return r;
}

namespace {

/// dataset_stats.json "run": the facts of this run.
json run_json(const BuildResult& r, const BuildOptions& options) {
  json run;
  run["dataset"] = options.dataset.string();
  run["out"] = (options.out_name.empty() ? options.out : options.out_name).string();
  run["started"] = r.started_utc;
  run["finished"] = r.finished_utc;
  run["wall_seconds"] = r.wall_seconds;
  run["threads"] = r.threads;
  if (options.reference) run["reference"] = options.reference->string();
  if (options.shard) run["shard"] = std::to_string(options.shard->index) + "/" + std::to_string(options.shard->count);
  run["sequences"] =
      json{{"built", r.built}, {"skipped", r.skipped}, {"removed", r.removed}, {"failed", r.failures.size()}};
  run["notes"] = r.run_notes;
  run["time_per_stage_seconds"] = json{{"discover", r.times.discover},
                                       {"load", r.times.load},
                                       {"cluster", r.times.cluster},
                                       {"label", r.times.label},
                                       {"write", r.times.write}};
  return run;
}

/// The corpus figures, summed over the complete sequences.
struct CorpusTotals {
  std::int64_t built = 0, frames = 0, images = 0, objects_placed = 0, objects_found = 0;
  std::int64_t total_px = 0, labelled_px = 0, object_px = 0, disturbed = 0, cc_removed = 0, changed = 0;
  std::int64_t edit_files = 0, edits = 0, edits_applied = 0, edits_stale = 0, edit_pixels = 0;
  json stale_edits = json::array();
  json account = json::object();  ///< objects by status (and cause)
  std::map<std::int64_t, std::int64_t> per_image;
  std::vector<std::int64_t> sizes;

  /// Add complete sequence `s`; returns its row of "per_sequence".
  json add(const SequenceResult& s) {
    json ps{{"sequence", s.id}, {"status", "complete"}, {"frames", s.frames.size()}};
    ++built;
    ps["edits"] = s.edits.outcomes.size();
    ps["stale_edits"] = add_edits(s);
    json seq_account = json::object();
    for (const ObjectAccount& a : object_account(s)) {
      const std::string key = a.cause.empty() ? a.status : a.status + "_" + a.cause;
      seq_account[key] = seq_account.value(key, std::int64_t{0}) + 1;
      account[key] = account.value(key, std::int64_t{0}) + 1;
    }
    ps["objects"] = add_frames(s);
    ps["objects_account"] = sorted_counts(seq_account);
    return ps;
  }

 private:
  /// Returns the sequence's stale edits.
  std::int64_t add_edits(const SequenceResult& s) {
    std::int64_t seq_stale = 0;
    if (!s.edits.file.empty()) ++edit_files;
    for (const EditOutcome& o : s.edits.outcomes) {
      ++edits;
      edit_pixels += o.pixels_changed;
      if (!o.stale) {
        ++edits_applied;
        continue;
      }
      ++edits_stale;
      ++seq_stale;
      json x{{"sequence", s.id}, {"file", s.edits.file}, {"index", o.index}, {"op", o.op}};
      x["frame"] = o.frame.empty() ? json() : json(o.frame);
      x["reason"] = o.stale_reason;
      stale_edits.push_back(x);
    }
    return seq_stale;
  }
  /// Returns the sequence's objects found.
  std::int64_t add_frames(const SequenceResult& s) {
    std::int64_t seq_objects = 0;
    for (const FrameRecord& f : s.frames) {
      ++frames;
      disturbed += f.counters.changes.disturbed;
      cc_removed += f.counters.cc.removed_pixels;
      changed += f.counters.changes.changed;
      if (f.index < 2) continue;
      ++images;
      ++objects_placed;
      const std::int64_t placed = placed_pixels(f);
      if (placed > 0) {
        ++objects_found;
        ++seq_objects;
        sizes.push_back(placed);
      }
      ++per_image[objects_visible(f)];
      total_px += f.total_pixels;
      const std::int64_t lab = labelled_pixels(f);
      labelled_px += lab;
      object_px += lab - (f.label_pixels.size() > 1 ? f.label_pixels[1] : 0);
    }
    return seq_objects;
  }
};

/// "object_size_px": the objects' pixels in their own frame.
json object_sizes_json(const std::vector<std::int64_t>& sizes) {
  std::int64_t b[5] = {0, 0, 0, 0, 0};
  for (std::int64_t s : sizes) b[s < 500 ? 0 : s < 1000 ? 1 : s < 5000 ? 2 : s < 20000 ? 3 : 4]++;
  return json{{"min", sizes.empty() ? 0 : *std::min_element(sizes.begin(), sizes.end())},
              {"p10", quantile(sizes, 0.1)},
              {"median", quantile(sizes, 0.5)},
              {"p90", quantile(sizes, 0.9)},
              {"max", sizes.empty() ? 0 : *std::max_element(sizes.begin(), sizes.end())},
              {"histogram",
               json{{"<500", b[0]}, {"500-1000", b[1]}, {"1000-5000", b[2]}, {"5000-20000", b[3]}, {">=20000", b[4]}}}};
}

/// The corpus figures of `t` into `j`.
void totals_into(json& j, const CorpusTotals& t, const BuildResult& r, const BuildOptions& options) {
  j["sequences"] = json{{"found", r.sequences_found}, {"complete", t.built}, {"failed", r.failures.size()}};
  j["frames"] = t.frames;
  j["images_with_objects"] = t.images;
  j["objects_placed"] = t.objects_placed;
  j["objects_found"] = t.objects_found;
  j["objects_account"] = sorted_counts(t.account);
  j["frames_to_check"] = review_queue(r, options.config).entries.size();
  json hist = json::object();
  for (const auto& [n, c] : t.per_image) hist[std::to_string(n)] = c;
  j["objects_per_image"] = hist;
  j["object_size_px"] = object_sizes_json(t.sizes);
  const double tp = t.total_px > 0 ? static_cast<double>(t.total_px) : 1.0;
  j["labelled_share"] = static_cast<double>(t.labelled_px) / tp;
  j["object_share"] = static_cast<double>(t.object_px) / tp;
  j["changed_pixels"] = t.changed;
  j["disturbed_pixels"] = t.disturbed;
  j["cc_removed_pixels"] = t.cc_removed;
  j["edits"] = json{{"files", t.edit_files},           {"edits", t.edits},
                    {"applied", t.edits_applied},      {"stale", t.edits_stale},
                    {"pixels_changed", t.edit_pixels}, {"stale_edits", t.stale_edits}};
}

}  // namespace

std::string dataset_stats_json(const BuildResult& r, const BuildOptions& options) {
  json j;
  const Provenance p = provenance();
  j["gtbuild"] =
      json{{"version", p.version}, {"git_commit", p.git_commit}, {"pcl", p.pcl}, {"opencv", p.opencv}, {"tbb", p.tbb}};
  j["run"] = run_json(r, options);
  j["config"] = json::parse(config_to_json(options.config));

  // One row per sequence found: complete ones with their figures, failed ones
  // (while discovering or building) with their reason; sorted by id.
  CorpusTotals totals;
  std::map<std::string, json> per_sequence_rows;
  for (const auto& f : r.failures)
    per_sequence_rows[f.id] = json{{"sequence", f.id}, {"status", "failed"}, {"reason", f.message}};
  for (const SequenceResult& s : r.sequences)
    if (s.ok) per_sequence_rows[s.id] = totals.add(s);
  json per_sequence = json::array();
  for (auto& [id, row] : per_sequence_rows) per_sequence.push_back(std::move(row));
  totals_into(j, totals, r, options);
  json failures = json::array();
  for (const auto& f : r.failures) failures.push_back(json{{"sequence", f.id}, {"reason", f.message}});
  j["failures"] = failures;
  j["warnings"] = r.warnings;
  j["per_sequence"] = std::move(per_sequence);
  if (r.quality) {
    // The figures of gtbuild eval (its paths are in "run": this section stays byte-identical).
    json q = json::parse(eval_json(*r.quality, 10));
    q.erase("reference");
    q.erase("labels");
    j["quality"] = q;
  } else if (options.reference) {
    j["quality"] = json{{"error", r.quality_error}};
  }
  return j.dump(1, ' ', false, json::error_handler_t::replace) + "\n";  // messages may quote invalid UTF-8
}

std::string frames_csv(const BuildResult& r) {
  std::ostringstream s;
  s << "sequence,stem,index,depth_source,valid,changed,disturbed,newly_defined,clusters,voting_clusters,"
       "cc_removed_pixels,object_pixels,objects_visible,labelled_share\n";
  for (const SequenceResult& q : r.sequences) {
    if (!q.ok) continue;
    for (const FrameRecord& f : q.frames) {
      const FrameCounters& c = f.counters;
      char share[32];
      std::snprintf(
          share, sizeof share, "%.6f",
          f.total_pixels > 0 ? static_cast<double>(labelled_pixels(f)) / static_cast<double>(f.total_pixels) : 0.0);
      s << csv_field(q.id) << ',' << csv_field(f.stem) << ',' << f.index << ',' << f.depth_source << ','
        << c.changes.valid << ',' << c.changes.changed << ',' << c.changes.disturbed << ',' << c.changes.newly_defined
        << ',' << c.clusters << ',' << c.voting_clusters << ',' << c.cc.removed_pixels << ',' << placed_pixels(f) << ','
        << objects_visible(f) << ',' << share << '\n';
    }
  }
  return s.str();
}

}  // namespace gtbuild
