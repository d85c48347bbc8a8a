#include "gtbuild/core/amodal.hpp"

#include <algorithm>
#include <stdexcept>

namespace gtbuild {
namespace {

struct Box {
  int u0, v0, u1 = -1, v1 = -1;  ///< inclusive; u1 < 0: empty
  void add(int u, int v) {
    if (u1 < 0) {
      u0 = u1 = u, v0 = v1 = v;
      return;
    }
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  void add(const Box& o) {
    if (o.u1 < 0) return;
    add(o.u0, o.v0);
    add(o.u1, o.v1);
  }
};

/// The tight box of the set bits of `r`, as a new RegionMask.
RegionMask tightened(const RegionMask& r) {
  Box b{0, 0};
  for (int v = 0; v < r.height; ++v)
    for (int u = 0; u < r.width; ++u)
      if (r.bits[static_cast<std::size_t>(v) * r.width + u]) b.add(u, v);
  RegionMask out;
  if (b.u1 < 0) return out;
  out.u0 = r.u0 + b.u0;
  out.v0 = r.v0 + b.v0;
  out.width = b.u1 - b.u0 + 1;
  out.height = b.v1 - b.v0 + 1;
  out.bits.assign(static_cast<std::size_t>(out.width) * out.height, 0);
  for (int v = 0; v < out.height; ++v)
    for (int u = 0; u < out.width; ++u)
      out.bits[static_cast<std::size_t>(v) * out.width + u] =
          r.bits[static_cast<std::size_t>(v + b.v0) * r.width + (u + b.u0)];
  out.pixels = r.pixels;
  return out;
}

}  // namespace

Mask RegionMask::to_mask(int image_width, int image_height) const {
  Mask m(image_width, image_height, 0);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u)
      if (bits[static_cast<std::size_t>(v) * width + u]) {
        const int x = u0 + u, y = v0 + v;
        if (m.contains(x, y)) m(x, y) = 1;
      }
  return m;
}

RegionMask label_region(const LabelImage& labels, std::uint16_t label) {
  RegionMask r;
  r.width = labels.width();
  r.height = labels.height();
  r.bits.assign(labels.size(), 0);
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (labels[i] == label) {
      r.bits[i] = 1;
      ++r.pixels;
    }
  return tightened(r);
}

RegionMask mask_region(const Mask& mask) {
  RegionMask r;
  r.width = mask.width();
  r.height = mask.height();
  r.bits.assign(mask.size(), 0);
  for (std::size_t i = 0; i < mask.size(); ++i)
    if (mask[i]) {
      r.bits[i] = 1;
      ++r.pixels;
    }
  return tightened(r);
}

void AmodalTracker::frame_labelled(const LabelImage& labels, std::uint16_t k,
                                   const std::vector<std::uint16_t>& bumped) {
  if (extents_.size() <= k) extents_.resize(static_cast<std::size_t>(k) + 1);
  if (k >= 2) extents_[k] = std::make_shared<const RegionMask>(label_region(labels, k));
  for (std::uint16_t b : bumped)
    if (b >= 2 && b < extents_.size()) extents_[b] = std::make_shared<const RegionMask>(label_region(labels, b));
}

std::vector<AmodalObject> amodal_objects(const LabelImage& labels, const AmodalTracker::Extents& extents) {
  const int w = labels.width(), h = labels.height();
  std::uint16_t max_label = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) max_label = std::max(max_label, labels[i]);
  if (max_label < 2) return {};
  std::vector<Box> visible(static_cast<std::size_t>(max_label) + 1, Box{0, 0});
  std::vector<std::int64_t> count(visible.size(), 0);
  for (int v = 0; v < h; ++v) {
    const std::uint16_t* row = labels.row(v);
    for (int u = 0; u < w; ++u)
      if (row[u] >= 2) {
        visible[row[u]].add(u, v);
        ++count[row[u]];
      }
  }
  std::vector<AmodalObject> out;
  for (std::size_t l = 2; l <= max_label; ++l) {
    if (count[l] == 0) continue;
    const auto k = static_cast<std::uint16_t>(l);
    const RegionMask* extent = l < extents.size() && extents[l] ? extents[l].get() : nullptr;
    if (extent && extent->empty()) extent = nullptr;
    Box box = visible[l];
    if (extent) box.add(Box{extent->u0, extent->v0, extent->u0 + extent->width - 1, extent->v0 + extent->height - 1});
    box.u0 = std::max(box.u0, 0), box.v0 = std::max(box.v0, 0);
    box.u1 = std::min(box.u1, w - 1), box.v1 = std::min(box.v1, h - 1);
    RegionMask a;
    a.u0 = box.u0;
    a.v0 = box.v0;
    a.width = box.u1 - box.u0 + 1;
    a.height = box.v1 - box.v0 + 1;
    a.bits.assign(static_cast<std::size_t>(a.width) * a.height, 0);
    AmodalObject o;
    o.label = k;
    for (int v = 0; v < a.height; ++v) {
      const std::uint16_t* row = labels.row(a.v0 + v) + a.u0;
      std::uint8_t* bits = a.bits.data() + static_cast<std::size_t>(v) * a.width;
      for (int u = 0; u < a.width; ++u) {
        if (row[u] == k) {
          bits[u] = 1;
          ++o.visible;
        } else if (row[u] > k && extent && extent->at(a.u0 + u, a.v0 + v)) {
          bits[u] = 1;
          ++o.occluded;
        }
      }
    }
    a.pixels = o.visible + o.occluded;
    o.amodal = tightened(a);
    out.push_back(std::move(o));
  }
  return out;
}

MaskOverlap compare_masks(const Mask& reference, const Mask& predicted, const LabelImage& domain) {
  require_same_size(reference, predicted, "compare_masks");
  require_same_size(reference, domain, "compare_masks");
  MaskOverlap m;
  for (std::size_t i = 0; i < reference.size(); ++i) {
    if (domain[i] == kLabelNone) continue;
    const bool r = reference[i] != 0, p = predicted[i] != 0;
    m.reference += r;
    m.predicted += p;
    m.intersection += r && p;
  }
  return m;
}

}  // namespace gtbuild
