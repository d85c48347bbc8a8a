// The metrics of unseen-object instance segmentation (issue 20): overlap and
// boundary precision / recall / F-measure of Hungarian-matched objects, and
// the share of objects whose overlap F-measure exceeds 0.75. Pure computation
// on two label images: no files, no threads.
//
// Matched to the public evaluation code of the field:
//   - UOIS-Net (Xie et al. 2020), chrisdxie/uois src/evaluation.py,
//     multilabel_metrics() and boundary_overlap(); its boundary map is
//     src/util/utilities.py seg2bmap(): the outer contour of the mask
//     (cv2.findContours RETR_EXTERNAL, drawn 1 px wide).
//   - UCN (Xiang et al. 2020), NVlabs/UnseenObjectClustering
//     lib/utils/evaluation.py, the same multilabel_metrics() with the DAVIS
//     boundary map seg2bmap() (a pixel whose right, lower or lower-right
//     neighbour differs) and munkres.py 1.0.6 (B. Clapper) for the matching.
// Per image: F[i, j] = 2PR/(P+R) of reference object i and predicted object
// j; the assignment minimizes Σ (max F − F) (munkres_assignment, the steps of
// munkres.py, so ties are broken as there); overlap precision = Σ matched
// |G∩P| / all predicted object pixels, recall = Σ matched |G∩P| / all
// reference object pixels; boundary precision = Σ matched |∂P ∩ dilate(∂G)| /
// Σ |∂P| over every predicted object, recall = Σ matched |∂G ∩ dilate(∂P)| /
// Σ |∂G| over every reference object, the dilation a disk of radius
// ceil(0.003 · image diagonal) px (3 px at 640×480); "detected": matched with
// F > 0.75 (strictly, as the code; the papers write ≥). The empty cases give
// the code's constants (see segmentation_metrics()).
#pragma once

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "gtbuild/core/image.hpp"

namespace gtbuild {

/// How an object's boundary pixels are found (the two public codes differ).
enum class BoundaryMap {
  kContour,  ///< UOIS-Net seg2bmap: the mask's outer contour, on the mask (holes have none)
  kDavis,    ///< UCN / DAVIS seg2bmap: pixels whose right, lower or lower-right neighbour differs (half a pixel off)
};

/// "contour" | "davis".
const char* to_string(BoundaryMap map);

/// Settings of segmentation_metrics(); the defaults are the published ones.
struct SegmentationMetricsConfig {
  std::uint16_t reference_first_object = 2;   ///< reference labels >= this are objects (SPEC §3: 0 none, 1 background)
  std::uint16_t prediction_first_object = 2;  ///< predicted labels >= this are objects (a UCN-style map: 1)
  double boundary_fraction = 0.003;           ///< [fraction of the image diagonal] bound_th of boundary_overlap()
  int boundary_radius = -1;                   ///< [px] radius of the dilation disk; < 0: ceil(fraction · diagonal)
  BoundaryMap boundary_map = BoundaryMap::kContour;
  double detected_f = 0.75;  ///< [F-measure] a matched object with a larger overlap F counts as detected
};

/// The metrics of one image. Shares are in [0, 1].
struct SegmentationMetrics {
  double overlap_precision = 0.0, overlap_recall = 0.0, overlap_f = 0.0;
  double boundary_precision = 0.0, boundary_recall = 0.0, boundary_f = 0.0;
  std::int32_t reference_objects = 0;  ///< obj_gt
  std::int32_t predicted_objects = 0;  ///< obj_detected (predicted object labels)
  std::int32_t detected_objects = 0;   ///< obj_detected_075: matched with overlap F > detected_f
  double detected_share = 0.0;         ///< obj_detected_075_percentage = detected / reference (1 with neither)

  struct Match {
    std::uint16_t reference = 0, prediction = 0;  ///< labels
    double f = 0.0;                               ///< overlap F-measure of the pair
    std::int64_t true_positive = 0;               ///< |G ∩ P|
  };
  std::vector<Match> matches;  ///< the assignment, by reference label (pairs with F = 0 included, as in the code)

  // The counts behind the shares (for pooled figures).
  std::int64_t matched_true_positive = 0;      ///< Σ |G∩P| over the matches
  std::int64_t predicted_object_pixels = 0;    ///< prediction pixels with an object label
  std::int64_t reference_object_pixels = 0;    ///< reference pixels with an object label
  std::int64_t boundary_precision_hits = 0;    ///< Σ |∂P ∩ dilate(∂G)| over the matches
  std::int64_t predicted_boundary_pixels = 0;  ///< Σ |∂P| over every predicted object
  std::int64_t boundary_recall_hits = 0;       ///< Σ |∂G ∩ dilate(∂P)| over the matches
  std::int64_t reference_boundary_pixels = 0;  ///< Σ |∂G| over every reference object
  int boundary_radius = 0;                     ///< [px] the dilation radius used
};

/// Compare a predicted instance map with a reference. Throws
/// std::invalid_argument when the sizes differ or a setting is invalid.
///
/// Empty cases, as multilabel_metrics(): no predicted and some reference
/// objects: F 0, precision 1, recall 0 (overlap and boundary), detected share 0;
/// some predicted and no reference objects: F 0, precision 0, recall 1,
/// detected share 0; neither: every figure 1.
SegmentationMetrics segmentation_metrics(const LabelImage& reference, const LabelImage& prediction,
                                         const SegmentationMetricsConfig& config = {});

/// Boundary map of a binary mask (1 = boundary pixel).
Mask boundary_map(const Mask& mask, BoundaryMap kind);

/// ceil(fraction · sqrt(width² + height²)): the radius of boundary_overlap() for bound_th < 1.
int boundary_radius(int width, int height, double fraction);

/// The assignment of minimum total cost of a rows × cols matrix (row-major),
/// computed as munkres.py 1.0.6 does (padded with 0 to a square, steps 1–6 with
/// its scanning order): (row, column) pairs within the matrix, by row. Same
/// optimum as any assignment algorithm; among optimal assignments, the same one
/// as the Python code.
std::vector<std::pair<std::size_t, std::size_t>> munkres_assignment(const std::vector<double>& cost, std::size_t rows,
                                                                    std::size_t cols);

/// Sums of per-image metrics, for means over images (the published protocol:
/// UCN lib/fcn/test_dataset.py test_segnet averages each figure over the images).
struct SegmentationTotals {
  std::int64_t images = 0;
  double overlap_precision = 0.0, overlap_recall = 0.0, overlap_f = 0.0;  ///< Σ per image
  double boundary_precision = 0.0, boundary_recall = 0.0, boundary_f = 0.0;
  double detected_share = 0.0;
  std::int64_t reference_objects = 0, predicted_objects = 0, detected_objects = 0;  ///< Σ counts

  void add(const SegmentationMetrics& image);
  void add(const SegmentationTotals& other);
  /// sum / images; none without images.
  std::optional<double> mean(double sum) const;
  /// detected_objects / reference_objects (pooled over images); 0 without reference objects.
  double pooled_detected_share() const;
};

}  // namespace gtbuild
