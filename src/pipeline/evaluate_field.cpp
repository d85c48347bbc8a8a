// gtbuild eval, the metrics of the field (issue 20): unseen-object
// segmentation figures, predictions trees, amodal masks.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "evaluate_internal.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/core/amodal.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

std::size_t occlusion_bucket(double s) { return s <= 0.0 ? 0 : s < 0.25 ? 1 : s < 0.5 ? 2 : 3; }

const char* occlusion_bucket_name(std::size_t bucket) {
  static constexpr const char* kNames[kOcclusionBuckets] = {"none", "<25%", "25-50%", ">=50%"};
  if (bucket >= kOcclusionBuckets) throw std::out_of_range("occlusion_bucket_name");
  return kNames[bucket];
}

std::size_t age_bucket(std::size_t age) { return age == 0 ? 0 : age <= 2 ? 1 : 2; }

const char* age_bucket_name(std::size_t bucket) {
  static constexpr const char* kNames[kAgeBuckets] = {"0", "1-2", ">=3"};
  if (bucket >= kAgeBuckets) throw std::out_of_range("age_bucket_name");
  return kNames[bucket];
}

void AmodalTotals::add(const AmodalInstance& i) {
  ++instances;
  iou_sum += i.iou;
  visible_iou_sum += i.visible_iou;
  occlusion_error_sum += std::abs(i.predicted_occlusion - i.reference_occlusion);
  if (i.reference_occlusion > 0.0) {
    ++occluded_instances;
    occluded_iou_sum += i.iou;
  }
}

void AmodalTotals::add(const AmodalTotals& o) {
  instances += o.instances;
  iou_sum += o.iou_sum;
  visible_iou_sum += o.visible_iou_sum;
  occlusion_error_sum += o.occlusion_error_sum;
  occluded_instances += o.occluded_instances;
  occluded_iou_sum += o.occluded_iou_sum;
}

void AmodalBreakdown::add(const AmodalInstance& i) {
  all.add(i);
  by_occlusion[occlusion_bucket(i.reference_occlusion)].add(i);
  by_age[age_bucket(i.age)].add(i);
}

void AmodalBreakdown::add(const AmodalBreakdown& o) {
  all.add(o.all);
  for (std::size_t b = 0; b < kOcclusionBuckets; ++b) by_occlusion[b].add(o.by_occlusion[b]);
  for (std::size_t b = 0; b < kAgeBuckets; ++b) by_age[b].add(o.by_age[b]);
}

namespace eval_detail {
namespace {

json mean_or_null(double sum, std::int64_t n) { return n > 0 ? json(sum / static_cast<double>(n)) : json(nullptr); }

json optional_json(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

Mask read_mask(const fs::path& file) {
  const LabelImage l = decode_label_png(read_file(file), file.string());
  Mask m(l.width(), l.height(), 0);
  for (std::size_t i = 0; i < l.size(); ++i) m[i] = l[i] != 0;
  return m;
}

std::string fixed(const std::optional<double>& v, int decimals) {
  if (!v) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, *v);
  return buf;
}

std::optional<double> mean(double sum, std::int64_t n) {
  if (n <= 0) return std::nullopt;
  return sum / static_cast<double>(n);
}

}  // namespace

LabelImage matched_prediction(const LabelImage& prediction, const SegmentationMetrics& metrics,
                              std::uint16_t first_object) {
  std::vector<std::uint16_t> map(65536, kLabelBackground);
  std::vector<std::uint8_t> seen(65536, 0);
  for (std::size_t i = 0; i < prediction.size(); ++i) seen[prediction[i]] = 1;
  for (const SegmentationMetrics::Match& m : metrics.matches)
    if (m.true_positive > 0) map[m.prediction] = m.reference;
  std::vector<std::uint8_t> matched(65536, 0);
  for (const SegmentationMetrics::Match& m : metrics.matches)
    if (m.true_positive > 0) matched[m.prediction] = 1;
  std::uint16_t spurious = 65535;
  for (std::size_t v = first_object; v < 65536; ++v)
    if (seen[v] && !matched[v]) map[v] = spurious--;
  LabelImage out(prediction.width(), prediction.height(), kLabelBackground);
  for (std::size_t i = 0; i < prediction.size(); ++i) out[i] = map[prediction[i]];
  return out;
}

std::vector<AmodalInstance> evaluate_amodal(const FrameEval& frame, const LabelImage& reference,
                                            const fs::path& reference_amodal, const fs::path& labels_amodal) {
  std::vector<AmodalInstance> out;
  std::error_code ec;
  for (const InstanceMetrics& inst : frame.metrics.instances) {
    const std::string name = std::to_string(inst.label) + ".png";
    const fs::path ref_file = reference_amodal / frame.stem / name;
    if (!fs::exists(ref_file, ec)) continue;
    const Mask truth = read_mask(ref_file);
    if (!truth.same_size(reference))
      throw InputError(ref_file.string(), "size differs from the reference labels of frame " + frame.stem);
    const fs::path pred_file = labels_amodal / frame.stem / name;
    Mask pred(reference.width(), reference.height(), 0);
    if (fs::exists(pred_file, ec)) {
      pred = read_mask(pred_file);
      if (!pred.same_size(reference))
        throw InputError(pred_file.string(), "size differs from the reference labels of frame " + frame.stem);
    }
    const MaskOverlap o = compare_masks(truth, pred, reference);
    AmodalInstance a;
    a.label = inst.label;
    a.age = frame.index >= inst.label ? frame.index - inst.label : 0;
    a.reference_pixels = o.reference;
    a.predicted_pixels = o.predicted;
    a.intersection = o.intersection;
    a.iou = o.iou();
    a.visible_iou = inst.iou();
    // The visible pixels are part of the amodal masks (the reference's by its
    // geometry, the build's by construction).
    a.reference_occlusion = o.reference > 0
                                ? static_cast<double>(std::max<std::int64_t>(0, o.reference - inst.ref_pixels)) /
                                      static_cast<double>(o.reference)
                                : 0.0;
    a.predicted_occlusion = o.predicted > 0
                                ? static_cast<double>(std::max<std::int64_t>(0, o.predicted - inst.pred_pixels)) /
                                      static_cast<double>(o.predicted)
                                : 0.0;
    out.push_back(a);
  }
  return out;
}

json segmentation_totals_json(const SegmentationTotals& t) {
  return json{{"frames", t.images},
              {"overlap_precision", optional_json(t.mean(t.overlap_precision))},
              {"overlap_recall", optional_json(t.mean(t.overlap_recall))},
              {"overlap_f", optional_json(t.mean(t.overlap_f))},
              {"boundary_precision", optional_json(t.mean(t.boundary_precision))},
              {"boundary_recall", optional_json(t.mean(t.boundary_recall))},
              {"boundary_f", optional_json(t.mean(t.boundary_f))},
              {"detected_share", optional_json(t.mean(t.detected_share))},
              {"reference_objects", t.reference_objects},
              {"predicted_objects", t.predicted_objects},
              {"detected_objects", t.detected_objects},
              {"pooled_detected_share", t.reference_objects > 0 ? json(t.pooled_detected_share()) : json(nullptr)}};
}

json segmentation_frame_json(const SegmentationMetrics& m) {
  json matches = json::array();
  for (const auto& x : m.matches)
    matches.push_back(
        json{{"reference", x.reference}, {"prediction", x.prediction}, {"f", x.f}, {"true_positive", x.true_positive}});
  return json{{"overlap_precision", m.overlap_precision},
              {"overlap_recall", m.overlap_recall},
              {"overlap_f", m.overlap_f},
              {"boundary_precision", m.boundary_precision},
              {"boundary_recall", m.boundary_recall},
              {"boundary_f", m.boundary_f},
              {"reference_objects", m.reference_objects},
              {"predicted_objects", m.predicted_objects},
              {"detected_objects", m.detected_objects},
              {"detected_share", m.detected_share},
              {"boundary_radius_px", m.boundary_radius},
              {"matches", matches}};
}

json segmentation_config_json(const SegmentationMetricsConfig& c) {
  return json{{"reference_first_object", c.reference_first_object},
              {"prediction_first_object", c.prediction_first_object},
              {"boundary_map", to_string(c.boundary_map)},
              {"boundary_fraction", c.boundary_fraction},
              {"boundary_radius_px", c.boundary_radius >= 0 ? json(c.boundary_radius) : json(nullptr)},
              {"detected_f_above", c.detected_f},
              {"frames_averaged", "all"}};
}

namespace {
json amodal_totals_json(const AmodalTotals& t) {
  return json{{"instances", t.instances},
              {"mean_amodal_iou", mean_or_null(t.iou_sum, t.instances)},
              {"mean_visible_iou", mean_or_null(t.visible_iou_sum, t.instances)},
              {"mean_occlusion_error", mean_or_null(t.occlusion_error_sum, t.instances)},
              {"occluded_instances", t.occluded_instances},
              {"mean_amodal_iou_occluded", mean_or_null(t.occluded_iou_sum, t.occluded_instances)}};
}
}  // namespace

json amodal_breakdown_json(const AmodalBreakdown& b) {
  json j = amodal_totals_json(b.all);
  json occ = json::object();
  for (std::size_t i = 0; i < kOcclusionBuckets; ++i)
    occ[occlusion_bucket_name(i)] = amodal_totals_json(b.by_occlusion[i]);
  j["by_true_occlusion"] = occ;
  json age = json::object();
  for (std::size_t i = 0; i < kAgeBuckets; ++i) age[age_bucket_name(i)] = amodal_totals_json(b.by_age[i]);
  j["by_age_frames"] = age;
  return j;
}

json amodal_instance_json(const AmodalInstance& i) {
  return json{{"label", i.label},
              {"age", i.age},
              {"reference_pixels", i.reference_pixels},
              {"predicted_pixels", i.predicted_pixels},
              {"intersection", i.intersection},
              {"amodal_iou", i.iou},
              {"visible_iou", i.visible_iou},
              {"reference_occlusion", i.reference_occlusion},
              {"predicted_occlusion", i.predicted_occlusion}};
}

std::string segmentation_table(const EvalResult& r) {
  std::ostringstream o;
  const SegmentationMetricsConfig& c = r.segmentation_config;
  const SegmentationTotals& t = r.segmentation;
  char buf[512];
  o << "\nunseen-object segmentation (UOIS-Net / UCN multilabel_metrics: Hungarian matching, mean over " << t.images
    << " frames; boundary map " << to_string(c.boundary_map) << ", tolerance "
    << (c.boundary_radius >= 0 ? std::to_string(c.boundary_radius) + " px"
                               : "ceil(" + fixed(c.boundary_fraction, 3) + " x diagonal) px")
    << ")\n";
  std::snprintf(buf, sizeof buf, "%-28s %6s %6s %6s  %6s %6s %6s  %8s %s\n", "", "ovP", "ovR", "ovF", "bdP", "bdR",
                "bdF", "F>0.75", "objects detected / reference");
  o << buf;
  auto row = [&](const std::string& name, const SegmentationTotals& s) {
    std::snprintf(buf, sizeof buf, "%-28s %6s %6s %6s  %6s %6s %6s  %8s %lld / %lld\n", name.c_str(),
                  fixed(s.mean(s.overlap_precision), 3).c_str(), fixed(s.mean(s.overlap_recall), 3).c_str(),
                  fixed(s.mean(s.overlap_f), 3).c_str(), fixed(s.mean(s.boundary_precision), 3).c_str(),
                  fixed(s.mean(s.boundary_recall), 3).c_str(), fixed(s.mean(s.boundary_f), 3).c_str(),
                  fixed(s.mean(s.detected_share), 3).c_str(), static_cast<long long>(s.detected_objects),
                  static_cast<long long>(s.reference_objects));
    o << buf;
  };
  row("corpus", t);
  for (const SequenceEval& s : r.sequences)
    if (s.ok) row("  " + s.id, s.segmentation);
  if (r.amodal_evaluated) {
    const AmodalBreakdown& a = r.amodal;
    o << "\namodal masks (IoU against the true amodal masks; occlusion = occluded share of the amodal mask)\n";
    std::snprintf(buf, sizeof buf, "%-28s %6s %9s %9s %9s\n", "", "inst", "amodalIoU", "visibleIoU", "occ.err");
    o << buf;
    auto arow = [&](const std::string& name, const AmodalTotals& x) {
      std::snprintf(buf, sizeof buf, "%-28s %6lld %9s %9s %9s\n", name.c_str(), static_cast<long long>(x.instances),
                    fixed(mean(x.iou_sum, x.instances), 3).c_str(),
                    fixed(mean(x.visible_iou_sum, x.instances), 3).c_str(),
                    fixed(mean(x.occlusion_error_sum, x.instances), 3).c_str());
      o << buf;
    };
    arow("corpus", a.all);
    for (std::size_t b = 0; b < kOcclusionBuckets; ++b)
      arow(std::string("  occluded ") + occlusion_bucket_name(b), a.by_occlusion[b]);
    for (std::size_t b = 0; b < kAgeBuckets; ++b)
      arow(std::string("  age ") + age_bucket_name(b) + " frames", a.by_age[b]);
  }
  return o.str();
}

}  // namespace eval_detail
}  // namespace gtbuild
