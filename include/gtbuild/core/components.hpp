// Connected components of a mask (SPEC §3 step 4, and the C key of the editor).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "gtbuild/core/image.hpp"

namespace gtbuild {

/// The pixels [begin, end) of row `row`, all of component `id`.
struct ComponentRun {
  int row = 0, begin = 0, end = 0;
  std::int32_t id = 0;
};

struct Components {
  int width = 0, height = 0;        ///< of the mask labelled [px]
  std::vector<std::int64_t> sizes;  ///< pixel count per component; 0: removed by a filter (pixels cleared, id kept)
  /// The components' pixels as runs, in raster order (so a component's pixels
  /// in raster order too); ids in row-major first-pixel order. The filters and
  /// regions go over these: most masks are sparse, and a per-pixel id image is
  /// made only on request (ids()).
  std::vector<ComponentRun> runs;

  /// Component id per pixel, -1 outside the mask (from the runs: a whole-image pass).
  Image<std::int32_t> ids() const;
  /// The mask labelled had the size of `image`.
  template <class T>
  bool same_size(const Image<T>& image) const {
    return image.same_size(width, height);
  }
};

/// Throws std::invalid_argument naming `what` unless `image` has the size of
/// the mask `cc` labels (as require_same_size of two images).
template <class T>
void require_same_size(const Components& cc, const Image<T>& image, const char* what) {
  if (!cc.same_size(image))
    throw std::invalid_argument(std::string(what) + ": image sizes differ (" + std::to_string(cc.width) + "x" +
                                std::to_string(cc.height) + " vs " + std::to_string(image.width()) + "x" +
                                std::to_string(image.height()) + ")");
}

/// Components of the non-zero pixels of `mask` (connectivity 4 or 8).
Components connected_components(const Mask& mask, int connectivity);

struct ComponentFilterResult {
  std::int32_t kept_components = 0;
  std::int32_t removed_components = 0;
  std::int64_t removed_pixels = 0;
};

/// Clear from `mask` the components of `cc` (its components) for which
/// `drop(c)` is true, in one pass; counts the kept and removed ones. A removed
/// component gets size 0 in `cc`, so that the next filter can reuse the same
/// labelling (removing whole components splits no other) and skips it.
template <class Drop>
ComponentFilterResult remove_components_if(Mask& mask, Components& cc, Drop&& drop) {
  ComponentFilterResult r;
  std::vector<char> gone(cc.sizes.size(), 0);
  for (std::size_t c = 0; c < cc.sizes.size(); ++c) {
    if (cc.sizes[c] == 0) continue;  // removed by an earlier filter
    if (drop(c)) {
      gone[c] = 1;
      ++r.removed_components;
      r.removed_pixels += cc.sizes[c];
      cc.sizes[c] = 0;
    } else {
      ++r.kept_components;
    }
  }
  if (r.removed_components == 0) return r;
  for (const ComponentRun& run : cc.runs)
    if (gone[static_cast<std::size_t>(run.id)])
      std::fill(mask.row(run.row) + run.begin, mask.row(run.row) + run.end, 0);
  return r;
}

/// Clear the components of `mask` smaller than `min_size` pixels.
ComponentFilterResult remove_small_components(Mask& mask, std::int64_t min_size, int connectivity);

/// A set of pixels, as the review queue shows it (docs/review.md): where it is,
/// how large and how far.
struct PixelRegion {
  int x = 0, y = 0, width = 0, height = 0;  ///< bounding box of its pixels [px]
  std::int64_t pixels = 0;                  ///< its pixels
  double area_m2 = 0.0;                     ///< its surface Σ z²/(fx·fy) over its pixels with depth [m²]
  double depth_m = 0.0;                     ///< mean depth of its pixels with depth [m], 0 when none has one
  double nearest_m = 0.0;                   ///< least depth of its pixels with depth [m], 0 when none has one
};

/// Sums of the pixels of one region, added one by one in raster order.
class RegionSums {
 public:
  /// Pixel (u, v), with depth z [m] (0: none).
  void add(int u, int v, float z) {
    if (pixels_++ == 0) x0_ = x1_ = u, y0_ = y1_ = v;
    if (u < x0_) x0_ = u;
    if (u > x1_) x1_ = u;
    if (v < y0_) y0_ = v;
    if (v > y1_) y1_ = v;
    if (z > 0.0f) {
      if (with_depth_ == 0 || z < nearest_) nearest_ = z;
      ++with_depth_;
      depth_ += z;
      z2_ += static_cast<double>(z) * z;
    }
  }
  std::int64_t pixels() const { return pixels_; }
  /// The region, its surface for focal lengths fx, fy [px].
  PixelRegion region(double fx, double fy) const {
    PixelRegion r;
    if (pixels_ == 0) return r;
    r.x = x0_, r.y = y0_, r.width = x1_ - x0_ + 1, r.height = y1_ - y0_ + 1;
    r.pixels = pixels_;
    r.area_m2 = fx > 0.0 && fy > 0.0 ? z2_ / (fx * fy) : 0.0;
    r.depth_m = with_depth_ > 0 ? depth_ / static_cast<double>(with_depth_) : 0.0;
    r.nearest_m = with_depth_ > 0 ? static_cast<double>(nearest_) : 0.0;
    return r;
  }

 private:
  int x0_ = 0, y0_ = 0, x1_ = -1, y1_ = -1;
  std::int64_t pixels_ = 0, with_depth_ = 0;
  double depth_ = 0.0, z2_ = 0.0;
  float nearest_ = 0.0f;
};

/// How many regions a list of regions keeps (the largest).
constexpr std::size_t kMaxRegions = 8;

/// The regions of the components c of `cc` with `take[c]` (one flag per
/// component), largest first (ties: the lower id first), at most `limit`.
/// `depth` (may be empty: area and depth 0) gives their surface with focal
/// lengths fx, fy [px].
std::vector<PixelRegion> component_regions(const Components& cc, const std::vector<char>& take,
                                           const Image<float>& depth, double fx, double fy,
                                           std::size_t limit = kMaxRegions);

/// The surface a pixel at depth z [m] covers, seen by a camera of focal
/// lengths fx, fy [px]: z²/(fx·fy) [m²] (fronto-parallel; slanted surfaces are larger).
inline double pixel_area(double z, double fx, double fy) { return z * z / (fx * fy); }

/// Clear the components of `mask` smaller than `min_size` pixels or whose
/// surface Σ pixel_area(depth) is smaller than `min_area` [m²] (pixels without
/// depth count nothing). `min_area` <= 0: pixels only.
ComponentFilterResult remove_small_components(Mask& mask, std::int64_t min_size, double min_area,
                                              const Image<float>& depth, double fx, double fy, int connectivity);

/// The same on `cc`, the components of `mask` (connected_components, perhaps
/// already filtered): removed components get size 0 in `cc`.
ComponentFilterResult remove_small_components(Mask& mask, Components& cc, std::int64_t min_size, double min_area,
                                              const Image<float>& depth, double fx, double fy);

}  // namespace gtbuild
