#include "gtbuild/pipeline/evaluate.hpp"
#include "gtbuild/config/json_checks.hpp"

#include <sys/stat.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "evaluate_internal.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/io/ocid.hpp"

namespace gtbuild {
namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

/// True depth of the reference: 16-bit millimetres.
constexpr double kReferenceDepthScale = 0.001;

// ---------------------------------------------------------------- walking

bool hidden(const fs::path& p) {
  const std::string n = p.filename().string();
  return !n.empty() && n[0] == '.';
}

bool is_png(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e == ".png";
}

bool path_exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}
bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

/// Entries of a directory without hidden ones, sorted by name. Throws InputError(dir).
std::vector<fs::directory_entry> list_dir(const fs::path& dir) {
  std::vector<fs::directory_entry> out;
  std::error_code ec;
  fs::directory_iterator it(dir, ec), end;
  if (ec) throw InputError(dir.string(), "cannot list directory: " + ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec) throw InputError(dir.string(), "cannot list directory: " + ec.message());
    if (!hidden(it->path())) out.push_back(*it);
  }
  std::sort(out.begin(), out.end(),
            [](const auto& a, const auto& b) { return a.path().filename().string() < b.path().filename().string(); });
  return out;
}

/// stem -> file of the PNG images directly in `dir` (other files are ignored).
std::map<std::string, fs::path> pngs_by_stem(const std::vector<fs::directory_entry>& entries) {
  std::map<std::string, fs::path> out;
  for (const auto& e : entries) {
    std::error_code ec;
    if (!e.is_regular_file(ec) || !is_png(e.path())) continue;
    const std::string stem = e.path().stem().string();
    if (!out.emplace(stem, e.path()).second)
      throw InputError(e.path().string(), "two images for frame '" + stem + "' (" + out[stem].filename().string() +
                                              " and " + e.path().filename().string() + ")");
  }
  return out;
}

/// Directory walk that visits every directory once (symbolic link loops).
class Visited {
 public:
  bool first_visit(const fs::path& dir) {
    struct stat st {};
    if (::stat(dir.c_str(), &st) != 0) return false;
    return seen_.insert({st.st_dev, st.st_ino}).second;
  }

 private:
  std::set<std::pair<dev_t, ino_t>> seen_;
};

std::string sequence_id(const fs::path& dir, const fs::path& root) {
  const std::string rel = relative_id(dir, root);
  if (rel != ".") return rel;
  const fs::path name = fs::weakly_canonical(root).filename();
  return name.empty() ? std::string("dataset") : name.string();
}

/// One sequence of the reference tree.
struct RefSequence {
  std::string id;
  fs::path dir;
  fs::path images;                   ///< where its label images are: dir, dir/label (OCID) or dir/labels (gtbuild)
  std::string layout = "reference";  ///< "reference" | "ocid" | "gtbuild"
  bool ocid_table = false;           ///< OCID table scene: label values are read back with from_ocid_labels
  std::vector<std::string> stems;    ///< byte-wise sorted
  bool has_depth = false;
  bool depth_optional = false;     ///< OCID depth/: applied when a d_max is known, not required
  std::optional<fs::path> amodal;  ///< dir/amodal: true amodal masks <stem>/<label>.png
  std::optional<fs::path> objects_json;
  std::string error;  ///< a problem found while walking (names the file)
};

/// A reference sequence is a gtbuild output sequence (a directory with
/// labels/), an OCID-layout sequence (a directory with label/) or a directory
/// with PNG images directly in it; the sub-directories of a sequence (depth/,
/// amodal/, rgb/ ...) are not walked further.
void walk_reference(const fs::path& dir, const fs::path& root, Visited& visited, std::vector<RefSequence>& out) {
  if (!visited.first_visit(dir)) return;
  RefSequence s;
  s.id = sequence_id(dir, root);
  s.dir = dir;
  s.images = dir;
  if (is_dir(dir / "labels")) {
    s.layout = "gtbuild";
    s.images = dir / "labels";
  } else if (is_dir(dir / "label")) {
    s.layout = "ocid";
    s.images = dir / "label";
    s.ocid_table = ocid_table_scene(s.id);
  }
  std::vector<fs::directory_entry> entries;
  try {
    entries = list_dir(s.images);
  } catch (const InputError& e) {
    s.error = e.what();
    out.push_back(std::move(s));
    return;
  }
  try {
    for (const auto& [stem, file] : pngs_by_stem(entries)) s.stems.push_back(stem);
  } catch (const InputError& e) {
    s.error = e.what();
  }
  if (!s.stems.empty() || !s.error.empty() || s.layout != "reference") {
    if (s.layout != "gtbuild") s.has_depth = is_dir(dir / "depth");
    s.depth_optional = s.layout == "ocid";
    if (is_dir(dir / "amodal")) s.amodal = dir / "amodal";
    if (path_exists(dir / "objects.json")) s.objects_json = dir / "objects.json";
    if (s.stems.empty() && s.error.empty()) s.error = s.images.string() + ": no label images (<stem>.png)";
    out.push_back(std::move(s));
    return;
  }
  for (const auto& e : entries) {
    std::error_code ec;
    if (e.is_directory(ec)) walk_reference(e.path(), root, visited, out);
  }
}

/// Sequence ids of a labels tree: directories with a labels/ sub-directory.
void walk_labels(const fs::path& dir, const fs::path& root, Visited& visited, std::vector<std::string>& out) {
  if (!visited.first_visit(dir)) return;
  if (is_dir(dir / "labels")) {
    out.push_back(sequence_id(dir, root));
    return;
  }
  std::vector<fs::directory_entry> entries;
  try {
    entries = list_dir(dir);
  } catch (const InputError&) {
    return;  // only used for a warning about unevaluated labels
  }
  for (const auto& e : entries) {
    std::error_code ec;
    if (e.is_directory(ec)) walk_labels(e.path(), root, visited, out);
  }
}

// ---------------------------------------------------------------- inputs

std::map<std::uint16_t, std::string> parse_objects_json(const fs::path& file) {
  const std::string f = file.string();
  json j;
  try {
    j = parse_json<json>(read_text_file(file));
  } catch (const json::exception& e) {
    throw InputError(f, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("objects") || !j["objects"].is_array())
    throw InputError(f, "expected {\"objects\": [{\"label\": 2, \"kind\": \"...\"}, ...]}");
  std::map<std::uint16_t, std::string> kinds;
  std::size_t i = 0;
  for (const auto& o : j["objects"]) {
    const std::string where = "objects[" + std::to_string(i++) + "]";
    if (!o.is_object() || !o.contains("label") || !o["label"].is_number_integer())
      throw InputError(f, where + ": \"label\" must be an integer");
    const auto label = o["label"].get<std::int64_t>();
    if (label < 2 || label > 65535)
      throw InputError(f, where + ": label " + std::to_string(label) + " is not an object label (2..65535)");
    if (!o.contains("kind") || !o["kind"].is_string() || o["kind"].get<std::string>().empty())
      throw InputError(f, where + ": \"kind\" must be a non-empty string");
    if (!kinds.emplace(static_cast<std::uint16_t>(label), o["kind"].get<std::string>()).second)
      throw InputError(f, where + ": label " + std::to_string(label) + " is listed twice");
  }
  return kinds;
}

/// GT.MaxDist of a build's dataset_stats.json. Throws ConfigError naming the file.
double stats_max_dist(const fs::path& file) {
  const std::string f = file.string();
  json j;
  try {
    j = parse_json<json>(read_text_file(file));
  } catch (const InputError& e) {
    throw ConfigError(std::string(e.what()) + " (give --max-dist)");
  } catch (const json::exception& e) {
    throw ConfigError(f + ": not valid JSON (" + e.what() + "); give --max-dist");
  }
  if (!j.is_object() || !j.contains("config") || !j["config"].is_object() || !j["config"].contains("GT.MaxDist") ||
      !j["config"]["GT.MaxDist"].is_number())
    throw ConfigError(f + ": no number config.\"GT.MaxDist\"; give --max-dist");
  const double d = j["config"]["GT.MaxDist"].get<double>();
  if (!(d > 0.0)) throw ConfigError(f + ": config.\"GT.MaxDist\" = " + std::to_string(d) + " is not > 0");
  return d;
}

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

template <class A, class B>
void check_size(const Image<A>& img, const fs::path& file, const Image<B>& ref, const fs::path& ref_file) {
  if (!img.same_size(ref))
    throw InputError(file.string(), "size " + size_text(img.width(), img.height()) + " differs from the reference " +
                                        ref_file.string() + " (" + size_text(ref.width(), ref.height()) + ")");
}

struct SequencePaths {
  fs::path labels;                   ///< OUTDIR/<seq>/labels (PRED/<seq> for a predictions tree)
  std::optional<fs::path> clusters;  ///< OUTDIR/<seq>/clusters when it exists
  std::optional<fs::path> amodal;    ///< OUTDIR/<seq>/amodal when it and the reference's exist
};

/// What one frame leaves for the erosion of its sequence's objects.
struct FrameErosionInput {
  std::vector<std::int32_t> placed_correct;  ///< object k's correctly labelled pixels in its own frame k
  std::vector<LabelledPixel> last;           ///< the last frame only: its object pixels (d_max applied)
};

FrameEval evaluate_frame(const RefSequence& s, std::size_t i, const SequencePaths& paths,
                         std::optional<double> max_dist, const EvalOptions& options, FrameErosionInput& erosion) {
  const std::string name = s.stems[i] + ".png";
  FrameEval out;
  out.stem = s.stems[i];
  out.index = i + 1;

  const fs::path ref_file = s.images / name;
  LabelImage reference = decode_label_png(read_file(ref_file), ref_file.string());
  from_ocid_labels(reference, s.ocid_table);
  if (s.has_depth && max_dist) {
    const fs::path depth_file = s.dir / "depth" / name;
    if (!path_exists(depth_file))
      throw InputError(depth_file.string(), "missing: the reference has depth/ but no true depth of frame " + out.stem);
    const DepthImage depth = decode_depth_png(read_file(depth_file), kReferenceDepthScale, depth_file.string());
    check_size(depth, depth_file, reference, ref_file);
    mask_beyond(reference, depth, *max_dist);
  }

  const fs::path label_file = paths.labels / name;
  if (!path_exists(label_file))
    throw InputError(label_file.string(), "missing: no label image for the reference frame " + ref_file.string());
  const LabelImage labels = decode_label_png(read_file(label_file), label_file.string());
  check_size(labels, label_file, reference, ref_file);
  out.segmentation = segmentation_metrics(reference, labels, options.segmentation);
  if (options.predictions)
    out.metrics = compare_labels(
        reference,
        eval_detail::matched_prediction(labels, out.segmentation, options.segmentation.prediction_first_object));
  else
    out.metrics = compare_labels(reference, labels);
  if (paths.amodal && s.amodal) out.amodal = eval_detail::evaluate_amodal(out, reference, *s.amodal, *paths.amodal);
  // Erosion follows the labels of gtbuild's encoding (object k placed before frame k): not a predictions tree.
  if (!options.predictions && out.index >= 2 && out.index <= 0xFFFF)
    erosion.placed_correct = correct_pixels(reference, labels, static_cast<std::uint16_t>(out.index));

  if (paths.clusters) {
    const fs::path cluster_file = *paths.clusters / name;
    if (path_exists(cluster_file)) {
      const Image<std::int32_t> ids = decode_cluster_png(read_file(cluster_file), cluster_file.string());
      check_size(ids, cluster_file, reference, ref_file);
      out.clustering = compare_clustering(reference, ids);
    }
  }
  if (!options.predictions && i + 1 == s.stems.size()) erosion.last = object_pixels(reference, labels);
  return out;
}

// ---------------------------------------------------------------- output helpers

json optional_json(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

json instance_totals_json(const QualityTotals& t) {
  return json{{"instances", t.instances},
              {"mean_iou", optional_json(t.mean_iou())},
              {"mean_precision", optional_json(t.mean_precision())},
              {"mean_recall", optional_json(t.mean_recall())},
              {"missed", t.missed},
              {"missed_share", optional_json(t.missed_share())},
              {"object_pixels", t.object_pixels},
              {"object_correct_share", optional_json(t.object_share(t.object_correct))},
              {"object_unlabelled_share", optional_json(t.object_share(t.object_unlabelled))},
              {"object_as_background_share", optional_json(t.object_share(t.object_as_background))},
              {"object_as_other_share", optional_json(t.object_share(t.object_as_other))}};
}

json totals_json(const QualityTotals& t) {
  json j{{"frames", t.frames}};
  const json per_instance = instance_totals_json(t);
  for (const auto& [k, v] : per_instance.items()) j[k] = v;
  j["background_pixels"] = t.background_pixels;
  j["background_as_object_share"] = optional_json(t.background_share(t.background_as_object));
  j["background_unlabelled_share"] = optional_json(t.background_share(t.background_unlabelled));
  j["evaluated_pixels"] = t.evaluated_pixels;
  j["ignored_pixels"] = t.ignored_pixels;
  j["labelled_share"] = optional_json(t.labelled_share());
  j["spurious_objects"] = t.spurious_objects;
  j["spurious_pixels"] = t.spurious_pixels;
  return j;
}

json erosion_json(const ErosionTotals& e) {
  return json{{"objects", e.objects},
              {"tracked_pixels", e.tracked},
              {"lost_pixels", e.lost},
              {"lost_to_none_pixels", e.lost_to_none},
              {"pooled_lost_share", optional_json(e.pooled_share())},
              {"mean_lost_share", optional_json(e.mean_share())},
              {"objects_losing_over_1pct", e.eroded_objects}};
}

json breakdown_json(const QualityBreakdown& b, bool kinds) {
  json j;
  j["summary"] = totals_json(b.all);
  json size = json::object();
  for (std::size_t i = 0; i < kSizeBuckets; ++i) size[size_bucket_name(i)] = instance_totals_json(b.by_size[i]);
  j["by_size"] = size;
  json age = json::object();
  for (std::size_t i = 0; i < kAgeClasses; ++i) age[age_class_name(i)] = instance_totals_json(b.by_age[i]);
  j["by_age"] = age;
  j["erosion"] = erosion_json(b.erosion);
  if (kinds) {
    json kind = json::object();
    for (const auto& [k, t] : b.by_kind) kind[k] = instance_totals_json(t);
    j["by_kind"] = kind;
  }
  return j;
}

json clustering_totals_json(const ClusteringTotals& c) {
  if (c.frames == 0) return nullptr;
  return json{
      {"frames", c.frames},
      {"boundary_tolerance_px", kBoundaryTolerance},
      {"mean_undersegmentation_error", optional_json(c.mean_undersegmentation_error())},
      {"mean_boundary_recall", optional_json(c.mean_boundary_recall())},
      {"mean_clusters", optional_json(c.mean_clusters())},
      {"pooled_undersegmentation_error",
       c.pixels > 0 ? json(static_cast<double>(c.use_numerator) / static_cast<double>(c.pixels)) : json(nullptr)},
      {"pooled_boundary_recall",
       c.boundary_pixels > 0 ? json(static_cast<double>(c.boundary_hits) / static_cast<double>(c.boundary_pixels))
                             : json(nullptr)},
      {"coverage", c.reference_pixels > 0
                       ? json(static_cast<double>(c.pixels) / static_cast<double>(c.reference_pixels))
                       : json(nullptr)}};
}

json instance_json(const InstanceMetrics& i, const std::string& kind, bool kinds) {
  json j{{"label", i.label}};
  if (kinds) j["kind"] = kind;
  j["size"] = size_bucket_name(size_bucket(i.ref_pixels));
  j["ref_pixels"] = i.ref_pixels;
  j["pred_pixels"] = i.pred_pixels;
  j["true_positive"] = i.true_positive;
  j["iou"] = i.iou();
  j["precision"] = i.precision();
  j["recall"] = i.recall();
  j["missed"] = i.missed();
  j["unlabelled"] = i.unlabelled;
  j["as_background"] = i.as_background;
  j["as_other_object"] = i.as_other_object;
  return j;
}

json frame_json(const SequenceEval& s, const FrameEval& f, bool kinds) {
  QualityTotals t;
  t.add(f.metrics);
  json j{{"stem", f.stem}, {"index", f.index}, {"score", f.metrics.score()}};
  j["summary"] = totals_json(t);
  json inst = json::array();
  for (const InstanceMetrics& i : f.metrics.instances)
    inst.push_back(instance_json(i, kind_of(s.kinds, i.label), kinds));
  j["instances"] = inst;
  json spur = json::array();
  for (const SpuriousObject& o : f.metrics.spurious) spur.push_back(json{{"label", o.label}, {"pixels", o.pixels}});
  j["spurious"] = spur;
  j["segmentation"] = eval_detail::segmentation_frame_json(f.segmentation);
  if (s.amodal_evaluated) {
    json am = json::array();
    for (const AmodalInstance& a : f.amodal) am.push_back(eval_detail::amodal_instance_json(a));
    j["amodal"] = am;
  }
  if (f.clustering) {
    const ClusteringMetrics& c = *f.clustering;
    j["clustering"] = json{{"undersegmentation_error", c.undersegmentation_error()},
                           {"boundary_recall", optional_json(c.boundary_recall())},
                           {"clusters", c.clusters},
                           {"pixels", c.pixels},
                           {"reference_pixels", c.reference_pixels},
                           {"boundary_pixels", c.boundary_pixels},
                           {"boundary_hits", c.boundary_hits}};
  }
  return j;
}

/// v with `decimals` decimals.
std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}
/// v with `decimals` decimals, "-" when undefined.
std::string fixed(const std::optional<double>& v, int decimals) { return v ? fixed(*v, decimals) : std::string("-"); }
/// A share as a percentage, "-" when undefined.
std::string percent(const std::optional<double>& v, int decimals) {
  return v ? fixed(*v * 100.0, decimals) + "%" : std::string("-");
}
std::string shortest(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

void table_row(std::ostringstream& o, const std::string& name, const QualityTotals& t, bool frame_level) {
  char buf[512];
  const std::string missed = std::to_string(t.missed) + " (" + percent(t.missed_share(), 1) + ")";
  std::snprintf(buf, sizeof buf, "%-28s %6lld %8s %13s %6s %6s  %6s %6s %6s  %8s %8s\n", name.c_str(),
                static_cast<long long>(t.instances), fixed(t.mean_iou(), 3).c_str(), missed.c_str(),
                fixed(t.mean_precision(), 3).c_str(), fixed(t.mean_recall(), 3).c_str(),
                percent(t.object_share(t.object_unlabelled), 1).c_str(),
                percent(t.object_share(t.object_as_background), 1).c_str(),
                percent(t.object_share(t.object_as_other), 1).c_str(),
                frame_level ? percent(t.background_share(t.background_as_object), 3).c_str() : "",
                frame_level ? std::to_string(t.spurious_objects).c_str() : "");
  std::string line(buf);
  line.erase(line.find_last_not_of(" \n") + 1);  // no trailing blanks in rows without frame-level columns
  o << line << "\n";
}

void table_header(std::ostringstream& o, const char* first) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "%-28s %6s %8s %13s %6s %6s  %6s %6s %6s  %8s %8s\n", first, "inst", "meanIoU",
                "missed", "prec", "recall", "unlab", "->bg", "->obj", "bg->obj", "spurious");
  o << buf;
}

}  // namespace

// ---------------------------------------------------------------- aggregation

const std::string& kind_of(const std::map<std::uint16_t, std::string>& kinds, std::uint16_t label) {
  static const std::string kUnknown = "unknown";
  const auto it = kinds.find(label);
  return it == kinds.end() ? kUnknown : it->second;
}

void QualityBreakdown::add(const FrameMetrics& frame, std::size_t k,
                           const std::map<std::uint16_t, std::string>& kinds) {
  all.add(frame);
  for (const InstanceMetrics& i : frame.instances) {
    by_size[size_bucket(i.ref_pixels)].add(i);
    by_age[age_class(i.label, k)].add(i);
    by_kind[kind_of(kinds, i.label)].add(i);
  }
}

void QualityBreakdown::add(const QualityBreakdown& o) {
  all.add(o.all);
  for (std::size_t i = 0; i < kSizeBuckets; ++i) by_size[i].add(o.by_size[i]);
  for (std::size_t i = 0; i < kAgeClasses; ++i) by_age[i].add(o.by_age[i]);
  for (const auto& [k, t] : o.by_kind) by_kind[k].add(t);
  erosion.add(o.erosion);
}

std::size_t EvalResult::evaluated() const {
  return static_cast<std::size_t>(
      std::count_if(sequences.begin(), sequences.end(), [](const SequenceEval& s) { return s.ok; }));
}

int EvalResult::exit_code() const { return failures.empty() ? 0 : 1; }

namespace {

/// The options' own checks, before any file is read.
void check_eval_options(const EvalOptions& options) {
  if (options.segmentation.prediction_first_object < 1)
    throw ConfigError("--objects-from " + std::to_string(options.segmentation.prediction_first_object) +
                      ": must be >= 1");
  for (const auto& [path, what] : {std::pair{options.reference, "reference"}, std::pair{options.labels, "labels"}}) {
    if (!path_exists(path)) throw InputError(path.string(), std::string(what) + " directory does not exist");
    if (!is_dir(path)) throw InputError(path.string(), std::string(what) + " path is not a directory");
  }
  if (options.max_dist && !(*options.max_dist > 0.0 && std::isfinite(*options.max_dist)))
    throw ConfigError("--max-dist " + std::to_string(*options.max_dist) + ": must be > 0 (metres)");
}

/// The reference's sequences, by id; at least one (InputError).
std::vector<RefSequence> reference_sequences(const fs::path& reference) {
  std::vector<RefSequence> refs;
  Visited visited;
  walk_reference(reference, reference, visited, refs);
  if (refs.empty())
    throw InputError(reference.string(), "no reference sequence found (expected <sequence>/<stem>.png label images)");
  std::sort(refs.begin(), refs.end(), [](const RefSequence& a, const RefSequence& b) { return a.id < b.id; });
  return refs;
}

/// d_max: --max-dist, else the build's GT.MaxDist; required when the reference has depth.
void choose_max_dist(EvalResult& r, const EvalOptions& options, const std::vector<RefSequence>& refs) {
  const bool need_dmax = std::any_of(refs.begin(), refs.end(), [](const RefSequence& s) {
    return s.has_depth && !s.depth_optional && s.error.empty();
  });
  const fs::path stats = options.labels / "dataset_stats.json";
  if (options.max_dist) {
    r.max_dist = options.max_dist;
    r.max_dist_source = "--max-dist";
  } else if (!options.predictions && path_exists(stats)) {
    r.max_dist = stats_max_dist(stats);
    r.max_dist_source = stats.string();
  } else if (need_dmax) {
    throw ConfigError(stats.string() +
                      ": missing, and the reference has true depth to apply d_max to: give --max-dist");
  } else {
    r.max_dist_source = "none";
  }
}

/// One frame to evaluate.
struct EvalTask {
  std::size_t sequence, frame;
};

/// Sequence `ref`'s inputs (its labels, clusters, amodal masks, objects.json)
/// into `s` and `paths`; false (s.error says why) when it cannot be evaluated.
bool prepare_sequence(const RefSequence& ref, const EvalOptions& options, const EvalResult& r, SequenceEval& s,
                      SequencePaths& paths) {
  s.id = ref.id;
  s.depth_masked = ref.has_depth && r.max_dist;
  s.reference_layout = ref.layout;
  s.error = ref.error;
  const fs::path out_dir = options.labels / ref.id;
  paths.labels = options.predictions ? out_dir : out_dir / "labels";
  if (!options.predictions && is_dir(out_dir / "clusters")) paths.clusters = out_dir / "clusters";
  if (!options.predictions && ref.amodal && is_dir(out_dir / "amodal")) paths.amodal = out_dir / "amodal";
  s.amodal_evaluated = paths.amodal.has_value();
  if (s.error.empty() && ref.objects_json) {
    s.has_objects_json = true;
    try {
      s.kinds = parse_objects_json(*ref.objects_json);
    } catch (const InputError& e) {
      s.error = e.what();
    }
  }
  if (s.error.empty() && !is_dir(paths.labels)) {
    s.error = paths.labels.string() + ": missing: no " + (options.predictions ? "predictions" : "labels") +
              " for the reference sequence " + ref.dir.string();
    const std::string name = ref.dir.filename().string();
    if (name == "depth" || name == "filtered" || name == "labels")
      s.error += " (is --reference a recorded dataset or a build output rather than a reference tree?)";
  }
  if (!s.error.empty()) return false;
  // Label images without a reference frame are not evaluated: say so.
  try {
    std::size_t extra = 0;
    const std::set<std::string> stems(ref.stems.begin(), ref.stems.end());
    for (const auto& [stem, file] : pngs_by_stem(list_dir(paths.labels))) extra += stems.count(stem) == 0;
    if (extra > 0)
      s.warnings.push_back(paths.labels.string() + ": " + std::to_string(extra) +
                           " label image(s) have no reference frame and were not evaluated");
  } catch (const InputError& e) {
    s.error = e.what();
    return false;
  }
  return true;
}

/// Every frame of every sequence that can be evaluated, in parallel.
struct FramesEvaluated {
  std::vector<FrameEval> frames;
  std::vector<FrameErosionInput> erosion_inputs;
  std::vector<std::string> errors;  ///< per task: why the frame could not be evaluated ("" when it was)
};

FramesEvaluated evaluate_frames(const std::vector<EvalTask>& tasks, const std::vector<RefSequence>& refs,
                                const std::vector<SequencePaths>& paths, const EvalResult& r,
                                const EvalOptions& options) {
  FramesEvaluated e;
  e.frames.resize(tasks.size());
  e.erosion_inputs.resize(tasks.size());
  e.errors.resize(tasks.size());
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, tasks.size(), 1), [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t t = range.begin(); t != range.end(); ++t) {
          const RefSequence& ref = refs[tasks[t].sequence];
          try {
            e.frames[t] =
                evaluate_frame(ref, tasks[t].frame, paths[tasks[t].sequence], r.max_dist, options, e.erosion_inputs[t]);
          } catch (const InputError& x) {
            e.errors[t] = x.what();
          } catch (const std::exception& x) {
            e.errors[t] = (ref.dir / (ref.stems[tasks[t].frame] + ".png")).string() + ": " + x.what();
          }
        }
      });
  return e;
}

/// A complete sequence's totals from its frames; the erosion of each object
/// placed before the last frame, from its own frame to the last (`ts`: its tasks, in frame order).
void add_up_sequence(SequenceEval& s, const std::vector<std::size_t>& ts,
                     const std::vector<FrameErosionInput>& erosion_inputs) {
  for (const FrameEval& f : s.frames) {
    s.quality.add(f.metrics, f.index, s.kinds);
    if (f.clustering) s.clustering.add(*f.clustering);
    s.segmentation.add(f.segmentation);
    for (const AmodalInstance& a : f.amodal) s.amodal.add(a);
  }
  if (ts.empty()) return;
  const FrameErosionInput& last = erosion_inputs[ts.back()];
  for (std::size_t j = 0; j + 1 < ts.size(); ++j) {
    const FrameEval& f = s.frames[j];
    if (f.index < 2) continue;
    const ObjectErosion e =
        object_erosion(static_cast<std::uint16_t>(f.index), erosion_inputs[ts[j]].placed_correct, last.last);
    s.erosion.push_back(e);
    s.quality.erosion.add(e);
  }
}

/// Aggregate in a fixed order: sequences by id, frames in order.
void aggregate(EvalResult& r, const std::vector<EvalTask>& tasks, FramesEvaluated& e) {
  std::vector<std::size_t> failed_frames(r.sequences.size(), 0);
  std::vector<std::vector<std::size_t>> tasks_of(r.sequences.size());
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    SequenceEval& s = r.sequences[tasks[t].sequence];
    if (!e.errors[t].empty()) {
      if (s.error.empty()) s.error = e.errors[t];
      ++failed_frames[tasks[t].sequence];
    } else if (s.error.empty()) {
      s.frames.push_back(std::move(e.frames[t]));
      tasks_of[tasks[t].sequence].push_back(t);
    }
  }
  for (std::size_t i = 0; i < r.sequences.size(); ++i) {
    SequenceEval& s = r.sequences[i];
    if (failed_frames[i] > 1)
      s.error += " (and " + std::to_string(failed_frames[i] - 1) + " more frame(s) with errors)";
    if (!s.error.empty()) {
      s.frames.clear();
      r.failures.push_back({s.id, s.error});
      continue;
    }
    s.ok = true;
    r.kinds_known = r.kinds_known || s.has_objects_json;
    add_up_sequence(s, tasks_of[i], e.erosion_inputs);
    r.quality.add(s.quality);
    r.clustering.add(s.clustering);
    r.segmentation.add(s.segmentation);
    r.amodal.add(s.amodal);
    r.amodal_evaluated = r.amodal_evaluated || s.amodal_evaluated;
    for (const auto& w : s.warnings) r.warnings.push_back(w);
  }
}

/// Built sequences that the reference does not have: a warning each.
void note_unreferenced(EvalResult& r, const fs::path& labels) {
  std::vector<std::string> built;
  Visited visited;
  walk_labels(labels, labels, visited, built);
  std::sort(built.begin(), built.end());
  std::set<std::string> known;
  for (const auto& s : r.sequences) known.insert(s.id);
  for (const auto& id : built)
    if (!known.count(id))
      r.warnings.push_back((labels / id / "labels").string() + ": the reference has no sequence " + id +
                           ": not evaluated");
}

}  // namespace

EvalResult run_eval(const EvalOptions& options) {
  EvalResult r;
  r.reference = options.reference.string();
  r.labels = options.labels.string();
  r.predictions = options.predictions;
  r.segmentation_config = options.segmentation;
  check_eval_options(options);
  const std::vector<RefSequence> refs = reference_sequences(options.reference);
  choose_max_dist(r, options, refs);

  // Per sequence: its inputs; then every frame of every sequence in parallel.
  r.sequences.resize(refs.size());
  std::vector<SequencePaths> paths(refs.size());
  std::vector<EvalTask> tasks;
  for (std::size_t i = 0; i < refs.size(); ++i)
    if (prepare_sequence(refs[i], options, r, r.sequences[i], paths[i]))
      for (std::size_t f = 0; f < refs[i].stems.size(); ++f) tasks.push_back({i, f});
  FramesEvaluated frames = evaluate_frames(tasks, refs, paths, r, options);
  aggregate(r, tasks, frames);
  note_unreferenced(r, options.labels);
  return r;
}

std::vector<FrameRef> worst_frames(const EvalResult& result, std::size_t n) {
  std::vector<FrameRef> all;
  for (const SequenceEval& s : result.sequences)
    for (const FrameEval& f : s.frames) all.push_back({&s, &f});
  // Sequences are sorted by id and frames by stem: a stable sort on the score keeps that order for ties.
  std::stable_sort(all.begin(), all.end(), [](const FrameRef& a, const FrameRef& b) {
    return a.frame->metrics.score() < b.frame->metrics.score();
  });
  if (all.size() > n) all.resize(n);
  return all;
}

std::string eval_json(const EvalResult& r, std::size_t worst) {
  json j;
  j["reference"] = r.reference;
  j["labels"] = r.labels;
  j["max_dist"] = optional_json(r.max_dist);
  j["max_dist_source"] = r.max_dist_source;
  j["missed_iou_below"] = kMissedIou;
  j["sequences_found"] = r.sequences.size();
  j["sequences_evaluated"] = r.evaluated();
  j["mode"] = r.predictions ? "predictions" : "labels";
  j["corpus"] = breakdown_json(r.quality, r.kinds_known);
  j["clustering"] = clustering_totals_json(r.clustering);
  j["segmentation_config"] = eval_detail::segmentation_config_json(r.segmentation_config);
  j["segmentation"] = eval_detail::segmentation_totals_json(r.segmentation);
  j["amodal"] = r.amodal_evaluated ? eval_detail::amodal_breakdown_json(r.amodal) : json(nullptr);
  json w = json::array();
  for (const FrameRef& f : worst_frames(r, worst)) {
    QualityTotals t;
    t.add(f.frame->metrics);
    w.push_back(json{{"sequence", f.sequence->id},
                     {"stem", f.frame->stem},
                     {"score", f.frame->metrics.score()},
                     {"instances", t.instances},
                     {"mean_iou", optional_json(t.mean_iou())},
                     {"missed", t.missed},
                     {"spurious_objects", t.spurious_objects}});
  }
  j["worst_frames"] = w;
  json failures = json::array();
  for (const auto& f : r.failures) failures.push_back(json{{"sequence", f.id}, {"reason", f.message}});
  j["failures"] = failures;
  j["warnings"] = r.warnings;
  json seqs = json::array();
  for (const SequenceEval& s : r.sequences) {
    json q{{"sequence", s.id}, {"status", s.ok ? "evaluated" : "failed"}};
    if (!s.ok) {
      q["reason"] = s.error;
      seqs.push_back(q);
      continue;
    }
    q["frames"] = s.frames.size();
    q["reference_layout"] = s.reference_layout;
    q["depth_masked"] = s.depth_masked;
    q["objects_json"] = s.has_objects_json;
    const json breakdown = breakdown_json(s.quality, r.kinds_known);
    for (const auto& [k, v] : breakdown.items()) q[k] = v;
    q["clustering"] = clustering_totals_json(s.clustering);
    json objects = json::array();
    for (const ObjectErosion& e : s.erosion)
      objects.push_back(json{{"label", e.label},
                             {"placed_correct_pixels", e.placed_correct},
                             {"tracked_pixels", e.tracked},
                             {"lost_pixels", e.lost},
                             {"lost_to_none_pixels", e.lost_to_none},
                             {"lost_share", optional_json(e.lost_share())}});
    q["object_erosion"] = objects;
    q["segmentation"] = eval_detail::segmentation_totals_json(s.segmentation);
    q["amodal"] = s.amodal_evaluated ? eval_detail::amodal_breakdown_json(s.amodal) : json(nullptr);
    json fr = json::array();
    for (const FrameEval& f : s.frames) fr.push_back(frame_json(s, f, r.kinds_known));
    q["frame_results"] = fr;
    seqs.push_back(q);
  }
  j["sequences"] = seqs;
  return j.dump(1, ' ', false, json::error_handler_t::replace) + "\n";  // messages may quote invalid UTF-8
}

std::string eval_table(const EvalResult& r, std::size_t worst) {
  std::ostringstream o;
  std::size_t frames = 0;
  for (const SequenceEval& s : r.sequences) frames += s.frames.size();
  o << "gtbuild eval" << (r.predictions ? " (predictions, matched to the reference objects)" : "") << ": "
    << r.evaluated() << " of " << r.sequences.size() << " sequences evaluated, " << frames << " frames, "
    << r.quality.all.instances << " object instances; d_max "
    << (r.max_dist ? shortest(*r.max_dist) + " m" : std::string("not applied")) << " (" << r.max_dist_source << ")\n";
  o << "object pixels: unlab = left unlabelled, ->bg = given background, ->obj = given another object; "
       "bg->obj = background pixels given an object; missed = IoU < "
    << shortest(kMissedIou) << "\n\n";
  table_header(o, "");
  table_row(o, "corpus", r.quality.all, true);
  o << "\nby object size (reference pixels)\n";
  for (std::size_t i = 0; i < kSizeBuckets; ++i)
    table_row(o, std::string("  ") + size_bucket_name(i) + " px", r.quality.by_size[i], false);
  o << "\nby object age (placed = the object placed in that frame; earlier = placed in an earlier frame)\n";
  for (std::size_t i = 0; i < kAgeClasses; ++i)
    table_row(o, std::string("  ") + age_class_name(i), r.quality.by_age[i], false);
  const ErosionTotals& er = r.quality.erosion;
  o << "\nerosion (objects placed before the last frame: their pixels labelled right in their own frame and still "
       "theirs in the last frame's reference)\n  "
    << er.objects << " objects, " << er.tracked << " pixels tracked, " << er.lost << " lost in the last frame ("
    << percent(er.pooled_share(), 2) << "; " << er.lost_to_none << " of them unlabelled); mean per object "
    << percent(er.mean_share(), 2) << ", " << er.eroded_objects << " objects lost more than 1%\n";
  if (r.kinds_known) {
    o << "\nby object kind\n";
    for (const auto& [k, t] : r.quality.by_kind) table_row(o, "  " + k, t, false);
  }
  o << "\nper sequence\n";
  for (const SequenceEval& s : r.sequences) {
    if (s.ok)
      table_row(o, "  " + s.id, s.quality.all, true);
    else
      o << "  " << s.id << ": FAILED: " << s.error << "\n";
  }
  o << eval_detail::segmentation_table(r);
  if (r.clustering.frames > 0) {
    const ClusteringTotals& c = r.clustering;
    o << "\nclustering (" << c.frames << " frames with clusters/): under-segmentation error "
      << fixed(c.mean_undersegmentation_error(), 4) << ", boundary recall " << fixed(c.mean_boundary_recall(), 3)
      << " (" << kBoundaryTolerance << " px), " << fixed(c.mean_clusters(), 1) << " clusters per frame\n";
  }
  const std::vector<FrameRef> w = worst_frames(r, worst);
  if (!w.empty()) {
    o << "\nworst frames (score = mean IoU over the objects of the reference and the labels)\n";
    char buf[512];
    std::snprintf(buf, sizeof buf, "  %-7s %6s %6s %8s  %s\n", "score", "inst", "missed", "spurious", "frame");
    o << buf;
    for (const FrameRef& f : w) {
      QualityTotals t;
      t.add(f.frame->metrics);
      std::string objects;
      for (const InstanceMetrics& i : f.frame->metrics.instances)
        objects += " " + std::to_string(i.label) + ":" + fixed(i.iou(), 2);
      for (const SpuriousObject& sp : f.frame->metrics.spurious)
        objects += " " + std::to_string(sp.label) + ":spurious";
      if (objects.empty()) objects = " -";
      std::snprintf(buf, sizeof buf, "  %-7.3f %6lld %6lld %8lld  %s/%s  (label:IoU%s)\n", f.frame->metrics.score(),
                    static_cast<long long>(t.instances), static_cast<long long>(t.missed),
                    static_cast<long long>(t.spurious_objects), f.sequence->id.c_str(), f.frame->stem.c_str(),
                    objects.c_str());
      o << buf;
    }
  }
  return o.str();
}

}  // namespace gtbuild
