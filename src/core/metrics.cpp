#include "gtbuild/core/metrics.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <stdexcept>

namespace gtbuild {
namespace {

constexpr std::size_t kLabelValues = 65536;

double ratio(std::int64_t num, std::int64_t den) {
  return den > 0 ? static_cast<double>(num) / static_cast<double>(den) : 0.0;
}
std::optional<double> optional_ratio(std::int64_t num, std::int64_t den) {
  if (den <= 0) return std::nullopt;
  return static_cast<double>(num) / static_cast<double>(den);
}
std::optional<double> optional_mean(double sum, std::int64_t n) {
  if (n <= 0) return std::nullopt;
  return sum / static_cast<double>(n);
}

/// The label values present in a set, in increasing order, and each value's
/// position among them.
struct LabelSet {
  std::vector<std::uint8_t> present = std::vector<std::uint8_t>(kLabelValues, 0);
  std::vector<std::uint16_t> values;
  std::vector<std::uint32_t> index;  ///< value -> position (valid for present values)

  void finish() {
    index.assign(kLabelValues, 0);
    for (std::size_t v = 0; v < kLabelValues; ++v)
      if (present[v]) {
        index[v] = static_cast<std::uint32_t>(values.size());
        values.push_back(static_cast<std::uint16_t>(v));
      }
  }
};

/// Pixel counts of (reference label, predicted label) over the non-ignored pixels.
struct Contingency {
  LabelSet ref, pred;
  std::vector<std::int64_t> counts;  ///< [ref position][pred position]
  std::vector<std::int64_t> ref_total, pred_total;
  std::int64_t ignored = 0;

  std::int64_t at(std::size_t r, std::size_t p) const { return counts[r * pred.values.size() + p]; }
  /// Pixels of reference label r given predicted value p (0 when p does not occur).
  std::int64_t count(std::size_t r, std::uint16_t p) const { return pred.present[p] ? at(r, pred.index[p]) : 0; }
};

Contingency contingency(const LabelImage& reference, const LabelImage& labels) {
  Contingency c;
  const std::uint16_t* r = reference.data();
  const std::uint16_t* p = labels.data();
  const std::size_t n = reference.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (r[i] == kLabelNone) {
      ++c.ignored;
      continue;
    }
    c.ref.present[r[i]] = 1;
    c.pred.present[p[i]] = 1;
  }
  c.ref.finish();
  c.pred.finish();
  const std::size_t np = c.pred.values.size();
  c.counts.assign(c.ref.values.size() * np, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (r[i] != kLabelNone) ++c.counts[c.ref.index[r[i]] * np + c.pred.index[p[i]]];
  c.ref_total.assign(c.ref.values.size(), 0);
  c.pred_total.assign(np, 0);
  for (std::size_t a = 0; a < c.ref.values.size(); ++a)
    for (std::size_t b = 0; b < np; ++b) {
      c.ref_total[a] += c.at(a, b);
      c.pred_total[b] += c.at(a, b);
    }
  return c;
}

/// 1 where a 4-neighbour differs (both sides of every differing pair are marked).
/// `differs(a, b)` decides whether neighbours with values a and b make a boundary.
template <class T, class Differs>
cv::Mat boundary_mask(const Image<T>& img, Differs differs) {
  cv::Mat mask(img.height(), img.width(), CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < img.height(); ++v) {
    const T* row = img.row(v);
    const T* below = v + 1 < img.height() ? img.row(v + 1) : nullptr;
    std::uint8_t* m = mask.ptr<std::uint8_t>(v);
    std::uint8_t* mb = below ? mask.ptr<std::uint8_t>(v + 1) : nullptr;
    for (int u = 0; u < img.width(); ++u) {
      if (u + 1 < img.width() && differs(row[u], row[u + 1])) m[u] = m[u + 1] = 1;
      if (below && differs(row[u], below[u])) m[u] = mb[u] = 1;
    }
  }
  return mask;
}

/// Cluster ids -> dense 0..count-1 (-1 stays -1). Ids need not be contiguous.
std::vector<std::int32_t> dense_cluster_ids(const Image<std::int32_t>& clusters, std::int32_t& count) {
  const std::size_t n = clusters.size();
  const std::int32_t* id = clusters.data();
  std::int32_t max_id = -1;
  for (std::size_t i = 0; i < n; ++i) max_id = std::max(max_id, id[i]);
  std::vector<std::int32_t> dense(n, -1);
  count = 0;
  if (max_id < 0) return dense;
  if (static_cast<std::size_t>(max_id) < 2 * n + 1024) {
    // Ids bounded by the image size (every canonical map): a direct table.
    std::vector<std::int32_t> table(static_cast<std::size_t>(max_id) + 1, -1);
    for (std::size_t i = 0; i < n; ++i) {
      if (id[i] < 0) continue;
      std::int32_t& t = table[static_cast<std::size_t>(id[i])];
      if (t < 0) t = count++;
      dense[i] = t;
    }
  } else {
    // Sparse huge ids: rank them.
    std::vector<std::int32_t> ids;
    ids.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
      if (id[i] >= 0) ids.push_back(id[i]);
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    count = static_cast<std::int32_t>(ids.size());
    for (std::size_t i = 0; i < n; ++i)
      if (id[i] >= 0)
        dense[i] = static_cast<std::int32_t>(std::lower_bound(ids.begin(), ids.end(), id[i]) - ids.begin());
  }
  return dense;
}

}  // namespace

// ---------------------------------------------------------------- instances

double InstanceMetrics::iou() const { return ratio(true_positive, ref_pixels + pred_pixels - true_positive); }
double InstanceMetrics::precision() const { return ratio(true_positive, pred_pixels); }
double InstanceMetrics::recall() const { return ratio(true_positive, ref_pixels); }

double FrameMetrics::score() const {
  const std::size_t n = instances.size() + spurious.size();
  if (n == 0) return 1.0;
  double sum = 0.0;
  for (const InstanceMetrics& i : instances) sum += i.iou();
  return sum / static_cast<double>(n);  // a spurious object adds IoU 0
}

FrameMetrics compare_labels(const LabelImage& reference, const LabelImage& labels) {
  require_same_size(reference, labels, "compare_labels");
  const Contingency c = contingency(reference, labels);
  FrameMetrics m;
  m.pixels = static_cast<std::int64_t>(reference.size());
  m.ignored = c.ignored;
  for (std::size_t b = 0; b < c.pred.values.size(); ++b)
    if (c.pred.values[b] != kLabelNone) m.labelled += c.pred_total[b];

  for (std::size_t a = 0; a < c.ref.values.size(); ++a) {
    const std::uint16_t g = c.ref.values[a];
    const std::int64_t unlabelled = c.count(a, kLabelNone);
    const std::int64_t as_background = c.count(a, kLabelBackground);
    if (g == kLabelBackground) {
      m.ref_background = c.ref_total[a];
      m.background_unlabelled = unlabelled;
      m.background_as_object = c.ref_total[a] - unlabelled - as_background;
      continue;
    }
    InstanceMetrics i;
    i.label = g;
    i.ref_pixels = c.ref_total[a];
    i.pred_pixels = c.pred.present[g] ? c.pred_total[c.pred.index[g]] : 0;
    i.true_positive = c.count(a, g);
    i.unlabelled = unlabelled;
    i.as_background = as_background;
    i.as_other_object = i.ref_pixels - i.true_positive - unlabelled - as_background;
    m.instances.push_back(i);
  }
  for (std::size_t b = 0; b < c.pred.values.size(); ++b) {
    const std::uint16_t p = c.pred.values[b];
    if (p >= 2 && !c.ref.present[p]) m.spurious.push_back({p, c.pred_total[b]});
  }
  return m;
}

void mask_beyond(LabelImage& reference, const DepthImage& true_depth, double max_dist) {
  require_same_size(reference, true_depth, "mask_beyond");
  if (!(max_dist > 0.0)) throw std::invalid_argument("mask_beyond: d_max must be > 0");
  const float dmax = static_cast<float>(max_dist);
  const float* d = true_depth.data();
  std::uint16_t* r = reference.data();
  for (std::size_t i = 0; i < reference.size(); ++i)
    if (d[i] > dmax) r[i] = kLabelNone;
}

std::size_t size_bucket(std::int64_t ref_pixels) { return ref_pixels < 300 ? 0 : ref_pixels < 1000 ? 1 : 2; }

const char* size_bucket_name(std::size_t bucket) {
  static constexpr const char* kNames[kSizeBuckets] = {"<300", "300-1000", ">=1000"};
  if (bucket >= kSizeBuckets) throw std::out_of_range("size_bucket_name");
  return kNames[bucket];
}

std::size_t age_class(std::uint16_t label, std::size_t k) { return label == k ? 0 : 1; }

const char* age_class_name(std::size_t age) {
  static constexpr const char* kNames[kAgeClasses] = {"placed", "earlier"};
  if (age >= kAgeClasses) throw std::out_of_range("age_class_name");
  return kNames[age];
}

std::vector<std::int32_t> correct_pixels(const LabelImage& reference, const LabelImage& labels, std::uint16_t label) {
  require_same_size(reference, labels, "correct_pixels");
  std::vector<std::int32_t> out;
  for (std::size_t i = 0; i < reference.size(); ++i)
    if (reference[i] == label && labels[i] == label) out.push_back(static_cast<std::int32_t>(i));
  return out;
}

std::vector<LabelledPixel> object_pixels(const LabelImage& reference, const LabelImage& labels) {
  require_same_size(reference, labels, "object_pixels");
  std::vector<LabelledPixel> out;
  for (std::size_t i = 0; i < reference.size(); ++i)
    if (reference[i] >= 2) out.push_back({static_cast<std::int32_t>(i), reference[i], labels[i]});
  return out;
}

ObjectErosion object_erosion(std::uint16_t label, const std::vector<std::int32_t>& placed_correct,
                             const std::vector<LabelledPixel>& last) {
  ObjectErosion e;
  e.label = label;
  e.placed_correct = static_cast<std::int64_t>(placed_correct.size());
  // Both ascending by pixel index: one merge.
  auto it = last.begin();
  for (const std::int32_t p : placed_correct) {
    while (it != last.end() && it->index < p) ++it;
    if (it == last.end()) break;
    if (it->index != p || it->reference != label) continue;
    ++e.tracked;
    if (it->label != label) {
      ++e.lost;
      if (it->label == kLabelNone) ++e.lost_to_none;
    }
  }
  return e;
}

std::optional<double> ObjectErosion::lost_share() const {
  if (tracked <= 0) return std::nullopt;
  return static_cast<double>(lost) / static_cast<double>(tracked);
}

void ErosionTotals::add(const ObjectErosion& o) {
  const std::optional<double> s = o.lost_share();
  if (!s) return;
  ++objects;
  tracked += o.tracked;
  lost += o.lost;
  lost_to_none += o.lost_to_none;
  share_sum += *s;
  if (*s > 0.01) ++eroded_objects;
}

void ErosionTotals::add(const ErosionTotals& o) {
  objects += o.objects;
  tracked += o.tracked;
  lost += o.lost;
  lost_to_none += o.lost_to_none;
  share_sum += o.share_sum;
  eroded_objects += o.eroded_objects;
}

std::optional<double> ErosionTotals::pooled_share() const {
  if (tracked <= 0) return std::nullopt;
  return static_cast<double>(lost) / static_cast<double>(tracked);
}

std::optional<double> ErosionTotals::mean_share() const {
  if (objects <= 0) return std::nullopt;
  return share_sum / static_cast<double>(objects);
}

// ---------------------------------------------------------------- totals

void QualityTotals::add(const InstanceMetrics& i) {
  ++instances;
  if (i.missed()) ++missed;
  iou_sum += i.iou();
  precision_sum += i.precision();
  recall_sum += i.recall();
  object_pixels += i.ref_pixels;
  object_correct += i.true_positive;
  object_unlabelled += i.unlabelled;
  object_as_background += i.as_background;
  object_as_other += i.as_other_object;
}

void QualityTotals::add(const FrameMetrics& f) {
  ++frames;
  for (const InstanceMetrics& i : f.instances) add(i);
  background_pixels += f.ref_background;
  background_as_object += f.background_as_object;
  background_unlabelled += f.background_unlabelled;
  ignored_pixels += f.ignored;
  evaluated_pixels += f.pixels - f.ignored;
  labelled_pixels += f.labelled;
  spurious_objects += static_cast<std::int64_t>(f.spurious.size());
  for (const SpuriousObject& s : f.spurious) spurious_pixels += s.pixels;
}

void QualityTotals::add(const QualityTotals& o) {
  frames += o.frames;
  instances += o.instances;
  missed += o.missed;
  iou_sum += o.iou_sum;
  precision_sum += o.precision_sum;
  recall_sum += o.recall_sum;
  object_pixels += o.object_pixels;
  object_correct += o.object_correct;
  object_unlabelled += o.object_unlabelled;
  object_as_background += o.object_as_background;
  object_as_other += o.object_as_other;
  background_pixels += o.background_pixels;
  background_as_object += o.background_as_object;
  background_unlabelled += o.background_unlabelled;
  ignored_pixels += o.ignored_pixels;
  evaluated_pixels += o.evaluated_pixels;
  labelled_pixels += o.labelled_pixels;
  spurious_objects += o.spurious_objects;
  spurious_pixels += o.spurious_pixels;
}

std::optional<double> QualityTotals::mean_iou() const { return optional_mean(iou_sum, instances); }
std::optional<double> QualityTotals::mean_precision() const { return optional_mean(precision_sum, instances); }
std::optional<double> QualityTotals::mean_recall() const { return optional_mean(recall_sum, instances); }
std::optional<double> QualityTotals::missed_share() const { return optional_ratio(missed, instances); }
std::optional<double> QualityTotals::object_share(std::int64_t part) const {
  return optional_ratio(part, object_pixels);
}
std::optional<double> QualityTotals::background_share(std::int64_t part) const {
  return optional_ratio(part, background_pixels);
}
std::optional<double> QualityTotals::labelled_share() const {
  return optional_ratio(labelled_pixels, evaluated_pixels);
}

// ---------------------------------------------------------------- clustering

double ClusteringMetrics::undersegmentation_error() const { return ratio(use_sum, pixels); }
std::optional<double> ClusteringMetrics::boundary_recall() const {
  return optional_ratio(boundary_hits, boundary_pixels);
}
double ClusteringMetrics::coverage() const { return ratio(pixels, reference_pixels); }

ClusteringMetrics compare_clustering(const LabelImage& reference, const Image<std::int32_t>& clusters, int tolerance) {
  require_same_size(reference, clusters, "compare_clustering");
  if (tolerance < 0) throw std::invalid_argument("compare_clustering: negative boundary tolerance");
  ClusteringMetrics m;
  const std::size_t n = reference.size();
  const std::uint16_t* r = reference.data();
  std::int32_t count = 0;
  const std::vector<std::int32_t> id = dense_cluster_ids(clusters, count);
  m.clusters = count;

  // Under-segmentation error: bucket the domain pixels by cluster (counting
  // sort), then per cluster count its pixels per reference segment.
  LabelSet segments;
  std::vector<std::int64_t> start(static_cast<std::size_t>(count) + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (r[i] == kLabelNone) continue;
    ++m.reference_pixels;
    if (id[i] < 0) continue;
    ++m.pixels;
    segments.present[r[i]] = 1;
    ++start[static_cast<std::size_t>(id[i]) + 1];
  }
  segments.finish();
  for (std::size_t c = 0; c < static_cast<std::size_t>(count); ++c) start[c + 1] += start[c];
  std::vector<std::uint32_t> bucket(static_cast<std::size_t>(m.pixels));
  {
    std::vector<std::int64_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      if (r[i] != kLabelNone && id[i] >= 0)
        bucket[static_cast<std::size_t>(fill[static_cast<std::size_t>(id[i])]++)] = segments.index[r[i]];
  }
  std::vector<std::int64_t> overlap(segments.values.size(), 0);
  std::vector<std::uint32_t> touched;
  for (std::size_t c = 0; c < static_cast<std::size_t>(count); ++c) {
    const std::int64_t size = start[c + 1] - start[c];
    for (std::int64_t k = start[c]; k < start[c + 1]; ++k) {
      const std::uint32_t g = bucket[static_cast<std::size_t>(k)];
      if (overlap[g]++ == 0) touched.push_back(g);
    }
    for (std::uint32_t g : touched) {
      m.use_sum += std::min(overlap[g], size - overlap[g]);
      overlap[g] = 0;
    }
    touched.clear();
  }

  // Boundary recall: reference boundary pixels with a cluster boundary pixel
  // within `tolerance` (a (2t+1)² square).
  const cv::Mat ref_edges =
      boundary_mask(reference, [](std::uint16_t a, std::uint16_t b) { return a != 0 && b != 0 && a != b; });
  // Any negative id means "no cluster": one id of its own.
  cv::Mat cluster_edges =
      boundary_mask(clusters, [](std::int32_t a, std::int32_t b) { return a != b && (a >= 0 || b >= 0); });
  if (tolerance > 0 && !cluster_edges.empty()) {
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * tolerance + 1, 2 * tolerance + 1));
    cv::Mat grown;
    cv::dilate(cluster_edges, grown, kernel);
    cluster_edges = grown;
  }
  for (int v = 0; v < ref_edges.rows; ++v) {
    const std::uint8_t* e = ref_edges.ptr<std::uint8_t>(v);
    const std::uint8_t* c = cluster_edges.ptr<std::uint8_t>(v);
    for (int u = 0; u < ref_edges.cols; ++u) {
      m.boundary_pixels += e[u];
      m.boundary_hits += e[u] & c[u];
    }
  }
  return m;
}

void ClusteringTotals::add(const ClusteringMetrics& f) {
  ++frames;
  use_sum += f.undersegmentation_error();
  if (const auto br = f.boundary_recall()) {
    ++br_frames;
    br_sum += *br;
  }
  clusters_sum += f.clusters;
  boundary_pixels += f.boundary_pixels;
  boundary_hits += f.boundary_hits;
  use_numerator += f.use_sum;
  pixels += f.pixels;
  reference_pixels += f.reference_pixels;
}

void ClusteringTotals::add(const ClusteringTotals& o) {
  frames += o.frames;
  use_sum += o.use_sum;
  br_frames += o.br_frames;
  br_sum += o.br_sum;
  clusters_sum += o.clusters_sum;
  boundary_pixels += o.boundary_pixels;
  boundary_hits += o.boundary_hits;
  use_numerator += o.use_numerator;
  pixels += o.pixels;
  reference_pixels += o.reference_pixels;
}

std::optional<double> ClusteringTotals::mean_undersegmentation_error() const { return optional_mean(use_sum, frames); }
std::optional<double> ClusteringTotals::mean_boundary_recall() const { return optional_mean(br_sum, br_frames); }
std::optional<double> ClusteringTotals::mean_clusters() const {
  return optional_mean(static_cast<double>(clusters_sum), frames);
}

}  // namespace gtbuild
