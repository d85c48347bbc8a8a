#include "gtbuild/core/roi.hpp"

#include <opencv2/imgproc.hpp>

#include <stdexcept>
#include <string>

namespace gtbuild {
namespace {

bool counts_as_changed(std::uint8_t f, const LabelConfig& config) {
  return (f & kChanged) || (config.newly_defined_changed && (f & kNewlyDefined));
}

}  // namespace

Mask vote_roi(const Changes& changes, const LabelConfig& config, int margin) {
  if (margin < 0) throw std::invalid_argument("vote_roi: margin must be >= 0 px, got " + std::to_string(margin));
  const int w = changes.map.width(), h = changes.map.height();
  Mask seeds(w, h, 0);
  for (std::size_t i = 0; i < seeds.size(); ++i) seeds[i] = counts_as_changed(changes.map[i], config) ? 1 : 0;
  if (margin == 0 || seeds.empty()) return seeds;
  Mask roi(w, h, 0);
  const cv::Mat src(h, w, CV_8U, seeds.data());
  cv::Mat dst(h, w, CV_8U, roi.data());
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * margin + 1, 2 * margin + 1));
  cv::dilate(src, dst, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  return roi;
}

bool roi_vote_certain(const Mask& object, const Changes& changes, const LabelConfig& config, const Mask& roi) {
  require_same_size(object, changes.map, "roi_vote_certain");
  require_same_size(roi, changes.map, "roi_vote_certain");
  const int w = roi.width(), h = roi.height();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      if (roi(u, v)) {
        if (!object(u, v)) continue;
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du) {
            const int uu = u + du, vv = v + dv;
            if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
            if (!roi(uu, vv) && (changes.map(uu, vv) & kValid)) return false;
          }
      } else if (counts_as_changed(changes.map(u, v), config)) {
        return false;
      }
    }
  }
  return true;
}

}  // namespace gtbuild
