#include "gtbuild/core/segmentation_metrics.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gtbuild {
namespace {

constexpr std::size_t kLabelValues = 65536;

/// The object labels present in an image, their pixel counts and bounding boxes.
struct Objects {
  std::vector<std::int32_t> index = std::vector<std::int32_t>(kLabelValues, -1);  ///< label -> position
  std::vector<std::uint16_t> labels;                                              ///< increasing
  std::vector<std::int64_t> pixels;
  std::vector<cv::Rect> box;  ///< tight bounding box
};

Objects find_objects(const LabelImage& img, std::uint16_t first) {
  Objects o;
  std::vector<std::uint8_t> present(kLabelValues, 0);
  const std::uint16_t* p = img.data();
  for (std::size_t i = 0; i < img.size(); ++i)
    if (p[i] >= first) present[p[i]] = 1;
  for (std::size_t l = first; l < kLabelValues; ++l)
    if (present[l]) {
      o.index[l] = static_cast<std::int32_t>(o.labels.size());
      o.labels.push_back(static_cast<std::uint16_t>(l));
    }
  const std::size_t n = o.labels.size();
  o.pixels.assign(n, 0);
  std::vector<int> u0(n, img.width()), u1(n, -1), v0(n, img.height()), v1(n, -1);
  for (int v = 0; v < img.height(); ++v) {
    const std::uint16_t* row = img.row(v);
    for (int u = 0; u < img.width(); ++u) {
      if (row[u] < first) continue;
      const auto k = static_cast<std::size_t>(o.index[row[u]]);
      ++o.pixels[k];
      u0[k] = std::min(u0[k], u), u1[k] = std::max(u1[k], u);
      v0[k] = std::min(v0[k], v), v1[k] = std::max(v1[k], v);
    }
  }
  for (std::size_t k = 0; k < n; ++k) o.box.emplace_back(u0[k], v0[k], u1[k] - u0[k] + 1, v1[k] - v0[k] + 1);
  return o;
}

/// `box` grown by one pixel on every side, within the image.
cv::Rect grown(const cv::Rect& box, int width, int height) {
  const int x0 = std::max(0, box.x - 1), y0 = std::max(0, box.y - 1);
  const int x1 = std::min(width, box.x + box.width + 1), y1 = std::min(height, box.y + box.height + 1);
  return {x0, y0, x1 - x0, y1 - y0};
}

/// DAVIS seg2bmap (UCN lib/utils/evaluation.py): b = seg^east | seg^south |
/// seg^southeast, neighbours beyond the image being 0; the last row only
/// compares east, the last column only south; the last pixel is 0.
void davis_boundary(const cv::Mat& seg, cv::Mat& b, bool last_row_is_image_edge, bool last_col_is_image_edge) {
  const int h = seg.rows, w = seg.cols;
  b = cv::Mat::zeros(h, w, CV_8UC1);
  for (int v = 0; v < h; ++v) {
    const std::uint8_t* s = seg.ptr<std::uint8_t>(v);
    const std::uint8_t* sb = v + 1 < h ? seg.ptr<std::uint8_t>(v + 1) : nullptr;
    std::uint8_t* out = b.ptr<std::uint8_t>(v);
    const bool last_row = v + 1 == h && last_row_is_image_edge;
    for (int u = 0; u < w; ++u) {
      const bool last_col = u + 1 == w && last_col_is_image_edge;
      const std::uint8_t x = s[u];
      const std::uint8_t e = u + 1 < w ? s[u + 1] : 0;
      const std::uint8_t so = sb ? sb[u] : 0;
      const std::uint8_t se = (sb && u + 1 < w) ? sb[u + 1] : 0;
      if (last_row && last_col)
        out[u] = 0;
      else if (last_row)
        out[u] = x != e;
      else if (last_col)
        out[u] = x != so;
      else
        out[u] = (x != e) || (x != so) || (x != se);
    }
  }
}

/// UOIS-Net seg2bmap (src/util/utilities.py): the external contours drawn 1 px wide.
void contour_boundary(const cv::Mat& seg, cv::Mat& b) {
  std::vector<std::vector<cv::Point>> contours;
  cv::Mat copy = seg.clone();
  cv::findContours(copy, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  b = cv::Mat::zeros(seg.rows, seg.cols, CV_8UC1);
  cv::drawContours(b, contours, -1, cv::Scalar(1), 1);
}

/// The boundary of the pixels equal to `label` of `img` within `roi` (a box
/// around the object with a 1-pixel margin where the image allows: the map
/// there equals the whole image's).
cv::Mat object_boundary(const LabelImage& img, std::uint16_t label, const cv::Rect& roi, BoundaryMap kind) {
  cv::Mat seg(roi.height, roi.width, CV_8UC1);
  for (int v = 0; v < roi.height; ++v) {
    const std::uint16_t* row = img.row(roi.y + v) + roi.x;
    std::uint8_t* s = seg.ptr<std::uint8_t>(v);
    for (int u = 0; u < roi.width; ++u) s[u] = row[u] == label ? 1 : 0;
  }
  cv::Mat b;
  if (kind == BoundaryMap::kDavis)
    davis_boundary(seg, b, roi.y + roi.height == img.height(), roi.x + roi.width == img.width());
  else
    contour_boundary(seg, b);
  return b;
}

/// skimage.morphology.disk(r): x² + y² <= r².
cv::Mat disk(int r) {
  cv::Mat k(2 * r + 1, 2 * r + 1, CV_8UC1);
  for (int y = -r; y <= r; ++y)
    for (int x = -r; x <= r; ++x) k.at<std::uint8_t>(y + r, x + r) = x * x + y * y <= r * r ? 1 : 0;
  return k;
}

/// `part` (a map of `part_roi`) placed into an all-zero map of `roi` (which contains part_roi).
cv::Mat placed(const cv::Mat& part, const cv::Rect& part_roi, const cv::Rect& roi) {
  cv::Mat out = cv::Mat::zeros(roi.height, roi.width, CV_8UC1);
  part.copyTo(out(cv::Rect(part_roi.x - roi.x, part_roi.y - roi.y, part_roi.width, part_roi.height)));
  return out;
}

double f_measure(double p, double r) {
  const double f = (2 * p * r) / (p + r);
  return std::isnan(f) ? 0.0 : f;
}

double ratio(std::int64_t a, std::int64_t b) { return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : 0.0; }

}  // namespace

const char* to_string(BoundaryMap map) { return map == BoundaryMap::kDavis ? "davis" : "contour"; }

int boundary_radius(int width, int height, double fraction) {
  if (!(fraction >= 0.0)) throw std::invalid_argument("boundary_radius: negative fraction");
  const double diagonal = std::sqrt(static_cast<double>(height) * height + static_cast<double>(width) * width);
  return static_cast<int>(std::ceil(fraction * diagonal));
}

Mask boundary_map(const Mask& mask, BoundaryMap kind) {
  cv::Mat seg(mask.height(), mask.width(), CV_8UC1);
  for (int v = 0; v < mask.height(); ++v)
    for (int u = 0; u < mask.width(); ++u) seg.at<std::uint8_t>(v, u) = mask(u, v) ? 1 : 0;
  cv::Mat b;
  if (kind == BoundaryMap::kDavis)
    davis_boundary(seg, b, true, true);
  else
    contour_boundary(seg, b);
  Mask out(mask.width(), mask.height(), 0);
  for (int v = 0; v < mask.height(); ++v)
    for (int u = 0; u < mask.width(); ++u) out(u, v) = b.at<std::uint8_t>(v, u);
  return out;
}

std::vector<std::pair<std::size_t, std::size_t>> munkres_assignment(const std::vector<double>& cost, std::size_t rows,
                                                                    std::size_t cols) {
  if (cost.size() != rows * cols) throw std::invalid_argument("munkres_assignment: matrix size mismatch");
  if (rows == 0 || cols == 0) return {};
  const std::size_t n = std::max(rows, cols);
  // Padded with 0 to n x n (pad_matrix).
  std::vector<double> c(n * n, 0.0);
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t j = 0; j < cols; ++j) c[i * n + j] = cost[i * cols + j];
  std::vector<int> marked(n * n, 0);  // 1 starred, 2 primed
  std::vector<bool> row_covered(n, false), col_covered(n, false);
  auto C = [&](std::size_t i, std::size_t j) -> double& { return c[i * n + j]; };
  auto M = [&](std::size_t i, std::size_t j) -> int& { return marked[i * n + j]; };
  auto clear_covers = [&] {
    std::fill(row_covered.begin(), row_covered.end(), false);
    std::fill(col_covered.begin(), col_covered.end(), false);
  };
  auto find_star_in_row = [&](std::size_t i) -> long {
    for (std::size_t j = 0; j < n; ++j)
      if (M(i, j) == 1) return static_cast<long>(j);
    return -1;
  };
  auto find_star_in_col = [&](std::size_t j) -> long {
    for (std::size_t i = 0; i < n; ++i)
      if (M(i, j) == 1) return static_cast<long>(i);
    return -1;
  };
  auto find_prime_in_row = [&](std::size_t i) -> long {
    for (std::size_t j = 0; j < n; ++j)
      if (M(i, j) == 2) return static_cast<long>(j);
    return -1;
  };

  // Step 1: subtract each row's minimum.
  for (std::size_t i = 0; i < n; ++i) {
    double minval = C(i, 0);
    for (std::size_t j = 1; j < n; ++j) minval = std::min(minval, C(i, j));
    for (std::size_t j = 0; j < n; ++j) C(i, j) -= minval;
  }
  // Step 2: star a zero with no starred zero in its row or column (row-major scan).
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j)
      if (C(i, j) == 0 && !col_covered[j] && !row_covered[i]) {
        M(i, j) = 1;
        col_covered[j] = true;
        row_covered[i] = true;
      }
  clear_covers();

  std::size_t z0_r = 0, z0_c = 0;
  int step = 3;
  std::vector<std::pair<std::size_t, std::size_t>> path;
  while (step != 7) {
    if (step == 3) {  // cover the columns of the starred zeros
      std::size_t count = 0;
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j)
          if (M(i, j) == 1) {
            col_covered[j] = true;
            ++count;
          }
      step = count >= n ? 7 : 4;
    } else if (step == 4) {  // prime uncovered zeros
      while (true) {
        // __find_a_zero: the first row with an uncovered zero, its last such column.
        long row = -1, col = -1;
        for (std::size_t i = 0; i < n && row < 0; ++i)
          for (std::size_t j = 0; j < n; ++j)
            if (C(i, j) == 0 && !row_covered[i] && !col_covered[j]) {
              row = static_cast<long>(i);
              col = static_cast<long>(j);
            }
        if (row < 0) {
          step = 6;
          break;
        }
        const auto r = static_cast<std::size_t>(row);
        M(r, static_cast<std::size_t>(col)) = 2;
        const long star_col = find_star_in_row(r);
        if (star_col >= 0) {
          row_covered[r] = true;
          col_covered[static_cast<std::size_t>(star_col)] = false;
        } else {
          z0_r = r;
          z0_c = static_cast<std::size_t>(col);
          step = 5;
          break;
        }
      }
    } else if (step == 5) {  // augmenting path of alternating primes and stars
      path.assign(1, {z0_r, z0_c});
      while (true) {
        const long row = find_star_in_col(path.back().second);
        if (row < 0) break;
        path.emplace_back(static_cast<std::size_t>(row), path.back().second);
        const long col = find_prime_in_row(path.back().first);
        path.emplace_back(path.back().first, static_cast<std::size_t>(col));
      }
      for (const auto& [i, j] : path) M(i, j) = M(i, j) == 1 ? 0 : 1;
      clear_covers();
      for (int& m : marked)
        if (m == 2) m = 0;
      step = 3;
    } else {  // step 6: the smallest uncovered value
      double minval = static_cast<double>(std::numeric_limits<long long>::max());
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j)
          if (!row_covered[i] && !col_covered[j] && minval > C(i, j)) minval = C(i, j);
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j) {
          if (row_covered[i]) C(i, j) += minval;
          if (!col_covered[j]) C(i, j) -= minval;
        }
      step = 4;
    }
  }
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t j = 0; j < cols; ++j)
      if (M(i, j) == 1) out.emplace_back(i, j);
  return out;
}

SegmentationMetrics segmentation_metrics(const LabelImage& reference, const LabelImage& prediction,
                                         const SegmentationMetricsConfig& config) {
  require_same_size(reference, prediction, "segmentation_metrics");
  if (config.reference_first_object < 1 || config.prediction_first_object < 1)
    throw std::invalid_argument("segmentation_metrics: the first object label must be >= 1");
  if (!(config.detected_f >= 0.0 && config.detected_f <= 1.0))
    throw std::invalid_argument("segmentation_metrics: detected_f must lie in [0, 1]");
  SegmentationMetrics m;
  m.boundary_radius = config.boundary_radius >= 0
                          ? config.boundary_radius
                          : boundary_radius(reference.width(), reference.height(), config.boundary_fraction);
  const Objects g = find_objects(reference, config.reference_first_object);
  const Objects p = find_objects(prediction, config.prediction_first_object);
  const std::size_t ng = g.labels.size(), np = p.labels.size();
  m.reference_objects = static_cast<std::int32_t>(ng);
  m.predicted_objects = static_cast<std::int32_t>(np);
  for (std::int64_t x : g.pixels) m.reference_object_pixels += x;
  for (std::int64_t x : p.pixels) m.predicted_object_pixels += x;

  if (np == 0 || ng == 0) {
    const bool none = np == 0 && ng == 0;
    const double precision = np == 0 ? 1.0 : 0.0, recall = ng == 0 ? 1.0 : 0.0;
    m.overlap_precision = m.boundary_precision = precision;
    m.overlap_recall = m.boundary_recall = recall;
    m.overlap_f = m.boundary_f = none ? 1.0 : 0.0;
    m.detected_share = none ? 1.0 : 0.0;
    return m;
  }

  // |G_i ∩ P_j| in one pass.
  std::vector<std::int64_t> tp(ng * np, 0);
  {
    const std::uint16_t* r = reference.data();
    const std::uint16_t* q = prediction.data();
    for (std::size_t i = 0; i < reference.size(); ++i)
      if (r[i] >= config.reference_first_object && q[i] >= config.prediction_first_object)
        ++tp[static_cast<std::size_t>(g.index[r[i]]) * np + static_cast<std::size_t>(p.index[q[i]])];
  }
  std::vector<double> f(ng * np, 0.0);
  double fmax = 0.0;
  for (std::size_t i = 0; i < ng; ++i)
    for (std::size_t j = 0; j < np; ++j) {
      const double t = static_cast<double>(tp[i * np + j]);
      const double prec = t / static_cast<double>(p.pixels[j]);
      const double rec = t / static_cast<double>(g.pixels[i]);
      if (prec + rec > 0) f[i * np + j] = (2 * prec * rec) / (prec + rec);
      fmax = std::max(fmax, f[i * np + j]);
    }
  std::vector<double> cost(ng * np);
  for (std::size_t k = 0; k < cost.size(); ++k) cost[k] = fmax - f[k];
  const auto assignment = munkres_assignment(cost, ng, np);

  // Boundary maps of every object (within its box plus a margin).
  const int w = reference.width(), h = reference.height();
  std::vector<cv::Rect> g_roi(ng), p_roi(np);
  std::vector<cv::Mat> g_map(ng), p_map(np);
  for (std::size_t i = 0; i < ng; ++i) {
    g_roi[i] = grown(g.box[i], w, h);
    g_map[i] = object_boundary(reference, g.labels[i], g_roi[i], config.boundary_map);
    m.reference_boundary_pixels += cv::countNonZero(g_map[i]);
  }
  for (std::size_t j = 0; j < np; ++j) {
    p_roi[j] = grown(p.box[j], w, h);
    p_map[j] = object_boundary(prediction, p.labels[j], p_roi[j], config.boundary_map);
    m.predicted_boundary_pixels += cv::countNonZero(p_map[j]);
  }
  const cv::Mat kernel = disk(m.boundary_radius);

  for (const auto& [i, j] : assignment) {
    SegmentationMetrics::Match match{g.labels[i], p.labels[j], f[i * np + j], tp[i * np + j]};
    m.matches.push_back(match);
    m.matched_true_positive += match.true_positive;
    if (match.f > config.detected_f) ++m.detected_objects;
    // boundary_overlap(): true positives of the dilated boundaries, in the union of the two boxes.
    const cv::Rect roi = g_roi[i] | p_roi[j];
    const cv::Mat gb = placed(g_map[i], g_roi[i], roi), pb = placed(p_map[j], p_roi[j], roi);
    cv::Mat g_dil, p_dil, hits;
    cv::dilate(gb, g_dil, kernel);
    cv::dilate(pb, p_dil, kernel);
    cv::bitwise_and(pb, g_dil, hits);
    m.boundary_precision_hits += cv::countNonZero(hits);
    cv::bitwise_and(gb, p_dil, hits);
    m.boundary_recall_hits += cv::countNonZero(hits);
  }
  m.overlap_precision = ratio(m.matched_true_positive, m.predicted_object_pixels);
  m.overlap_recall = ratio(m.matched_true_positive, m.reference_object_pixels);
  m.overlap_f = f_measure(m.overlap_precision, m.overlap_recall);
  m.boundary_precision = ratio(m.boundary_precision_hits, m.predicted_boundary_pixels);
  m.boundary_recall = ratio(m.boundary_recall_hits, m.reference_boundary_pixels);
  m.boundary_f = f_measure(m.boundary_precision, m.boundary_recall);
  m.detected_share = static_cast<double>(m.detected_objects) / static_cast<double>(ng);
  std::sort(m.matches.begin(), m.matches.end(), [](const auto& a, const auto& b) { return a.reference < b.reference; });
  return m;
}

void SegmentationTotals::add(const SegmentationMetrics& m) {
  ++images;
  overlap_precision += m.overlap_precision;
  overlap_recall += m.overlap_recall;
  overlap_f += m.overlap_f;
  boundary_precision += m.boundary_precision;
  boundary_recall += m.boundary_recall;
  boundary_f += m.boundary_f;
  detected_share += m.detected_share;
  reference_objects += m.reference_objects;
  predicted_objects += m.predicted_objects;
  detected_objects += m.detected_objects;
}

void SegmentationTotals::add(const SegmentationTotals& o) {
  images += o.images;
  overlap_precision += o.overlap_precision;
  overlap_recall += o.overlap_recall;
  overlap_f += o.overlap_f;
  boundary_precision += o.boundary_precision;
  boundary_recall += o.boundary_recall;
  boundary_f += o.boundary_f;
  detected_share += o.detected_share;
  reference_objects += o.reference_objects;
  predicted_objects += o.predicted_objects;
  detected_objects += o.detected_objects;
}

std::optional<double> SegmentationTotals::mean(double sum) const {
  if (images <= 0) return std::nullopt;
  return sum / static_cast<double>(images);
}

double SegmentationTotals::pooled_detected_share() const { return ratio(detected_objects, reference_objects); }

}  // namespace gtbuild
