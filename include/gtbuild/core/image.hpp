// Plain images of the labelling core: contiguous, row-major, no file format.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace gtbuild {

/// A width x height grid of T, row-major. Pixel (u, v) is column u, row v.
template <class T>
class Image {
 public:
  using value_type = T;

  Image() = default;
  Image(int width, int height, T fill = T{}) : width_(width), height_(height) {
    if (width < 0 || height < 0) throw std::invalid_argument("Image: negative size");
    pixels_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), fill);
  }

  int width() const { return width_; }
  int height() const { return height_; }
  std::size_t size() const { return pixels_.size(); }
  bool empty() const { return pixels_.empty(); }
  bool same_size(int w, int h) const { return w == width_ && h == height_; }
  template <class U>
  bool same_size(const Image<U>& o) const { return o.width() == width_ && o.height() == height_; }
  bool contains(int u, int v) const { return u >= 0 && v >= 0 && u < width_ && v < height_; }

  T* data() { return pixels_.data(); }
  const T* data() const { return pixels_.data(); }
  T* row(int v) { return pixels_.data() + static_cast<std::size_t>(v) * width_; }
  const T* row(int v) const { return pixels_.data() + static_cast<std::size_t>(v) * width_; }

  T& operator()(int u, int v) { return pixels_[static_cast<std::size_t>(v) * width_ + u]; }
  const T& operator()(int u, int v) const { return pixels_[static_cast<std::size_t>(v) * width_ + u]; }
  T& operator[](std::size_t i) { return pixels_[i]; }
  const T& operator[](std::size_t i) const { return pixels_[i]; }

  void fill(T value) { pixels_.assign(pixels_.size(), value); }
  bool operator==(const Image& o) const {
    return width_ == o.width_ && height_ == o.height_ && pixels_ == o.pixels_;
  }
  bool operator!=(const Image& o) const { return !(*this == o); }

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<T> pixels_;
};

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
};

using DepthImage = Image<float>;          ///< depth in metres; 0 = undefined
using LabelImage = Image<std::uint16_t>;  ///< 0 none, 1 background, k >= 2 object placed before frame k
using RgbImage = Image<Rgb>;              ///< 8-bit colour registered to depth
using Mask = Image<std::uint8_t>;         ///< 0 / 1

/// Label values of the output encoding (SPEC §3).
constexpr std::uint16_t kLabelNone = 0;
constexpr std::uint16_t kLabelBackground = 1;

/// Raise std::invalid_argument naming `what` unless a and b have the same size.
template <class A, class B>
void require_same_size(const Image<A>& a, const Image<B>& b, const char* what) {
  if (!a.same_size(b)) {
    throw std::invalid_argument(std::string(what) + ": image sizes differ (" + std::to_string(a.width()) + "x" +
                                std::to_string(a.height()) + " vs " + std::to_string(b.width()) + "x" +
                                std::to_string(b.height()) + ")");
  }
}

extern template class Image<float>;
extern template class Image<std::uint16_t>;
extern template class Image<std::uint8_t>;
extern template class Image<std::int32_t>;
extern template class Image<Rgb>;

}  // namespace gtbuild
