// PNG / JPEG decoding and encoding of the images of a sequence (libpng and
// libjpeg-turbo underneath, as OpenCV's imgcodecs called them: the same bytes
// and pixels), and float depth in TIFF (libtiff directly). Every error names
// the file and the reason.
#pragma once

#include <optional>
#include <string>

#include "gtbuild/core/config.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/io/files.hpp"

namespace gtbuild {

/// Largest accepted image side and pixel count: a corrupt or hostile header
/// must not cause a huge allocation.
constexpr int kMaxImageSide = 16384;
constexpr long long kMaxImagePixels = 64LL * 1024 * 1024;

struct ImageHeader {
  std::string format;  ///< "png" | "jpeg" | "tiff"
  int width = 0;
  int height = 0;
  int bit_depth = 0;  ///< bits per channel
  int channels = 0;
};

/// Header of a PNG, JPEG or TIFF in memory, without decoding. Throws InputError(file).
ImageHeader read_image_header(const Bytes& bytes, const std::string& file);

/// A 16-bit single-channel depth PNG -> metres (value × depth_scale; 0 stays
/// undefined). With `limits`, an image beyond Input.MaxPixels or
/// Input.MaxImageMiB is refused from its header, before anything is decoded
/// (without: only the fixed limits above).
DepthImage decode_depth_png(const Bytes& bytes, double depth_scale, const std::string& file,
                            const InputConfig* limits = nullptr);
/// A single-channel depth TIFF (libtiff; strips or tiles, any compression
/// libtiff reads): 32-bit float in metres (0 or NaN = undefined; a negative or
/// infinite value is an error naming the pixel), or 16-bit unsigned × depth_scale.
/// `limits` as for decode_depth_png (checked on the TIFF's header).
DepthImage decode_depth_tiff(const Bytes& bytes, double depth_scale, const std::string& file,
                             const InputConfig* limits = nullptr);
/// A depth image in either form, told apart by its first bytes: TIFF or PNG.
DepthImage decode_depth(const Bytes& bytes, double depth_scale, const std::string& file,
                        const InputConfig* limits = nullptr);
/// 32-bit float TIFF of a depth image in metres (deflate with the floating-point predictor).
Bytes encode_depth_tiff(const DepthImage& depth);

/// An 8-bit colour PNG or JPEG (grey, RGB or RGBA) -> RGB. A JPEG without its
/// end-of-image marker (cut short) is refused. `limits`: as for decode_depth_png.
RgbImage decode_rgb(const Bytes& bytes, const std::string& file, const InputConfig* limits = nullptr);

/// A 16-bit (or 8-bit) single-channel label PNG.
LabelImage decode_label_png(const Bytes& bytes, const std::string& file);

/// The decoder the PNG decoders above try first: a plain PNG (not interlaced;
/// 16-bit grey, 8-bit grey or 8-bit RGB; no palette; every chunk's CRC right;
/// the image data one zlib stream of exactly the filtered rows' size) is
/// inflated by libdeflate (2-3x zlib's speed) and unfiltered by gtbuild; any
/// other goes to libpng, with its checks and messages. Exposed for its tests
/// against libpng: the samples of a plain PNG, row by row (width x channels
/// samples; 16-bit ones in native byte order), or nothing when it is not plain.
std::optional<std::vector<std::uint8_t>> decode_plain_png(const Bytes& png);

/// 16-bit grey PNG of a label image.
Bytes encode_label_png(const LabelImage& labels, int compression);
/// 16-bit grey PNG of raw depth units (depth / depth_scale, rounded).
Bytes encode_depth_png(const DepthImage& depth, double depth_scale, int compression);
/// A cluster map as an 8-bit RGB PNG: (id + 1) = r·65536 + g·256 + b; 0 = no cluster.
Bytes encode_cluster_png(const Image<std::int32_t>& ids, int compression);
/// Inverse of encode_cluster_png: ids (-1 = no cluster).
Image<std::int32_t> decode_cluster_png(const Bytes& bytes, const std::string& file);
/// 8-bit grey PNG.
Bytes encode_grey8_png(const Image<std::uint8_t>& grey, int compression);
/// 8-bit RGB PNG.
Bytes encode_rgb_png(const RgbImage& rgb, int compression);
/// 8-bit RGB PNG of a picture (the overlays). Level 1 (the speed setting):
/// no row filter, the rows deflated whole by libdeflate's fastest level, which
/// for these greyed photographs is 1.9-2.4x faster than zlib's fastest (with
/// its filtered strategy, through libpng) and makes files 9% smaller
/// (docs/performance.md, "PNG through libdeflate"); other levels: encode_rgb_png.
Bytes encode_picture_png(const RgbImage& rgb, int compression);
/// 8-bit RGB JPEG.
Bytes encode_rgb_jpeg(const RgbImage& rgb, int quality);

}  // namespace gtbuild
