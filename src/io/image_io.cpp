#include "gtbuild/image_io.hpp"

#include <png.h>
#include <tiffio.h>
#include <zlib.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "gtbuild/errors.hpp"

namespace gtbuild {
namespace {

std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) | (std::uint32_t(p[2]) << 8) | p[3];
}
std::uint16_t be16(const std::uint8_t* p) { return static_cast<std::uint16_t>((p[0] << 8) | p[1]); }

ImageHeader png_header(const Bytes& b, const std::string& file) {
  // 8-byte signature, then the IHDR chunk: length, "IHDR", width, height, depth, colour type.
  if (b.size() < 33) throw InputError(file, "truncated PNG (" + std::to_string(b.size()) + " bytes)");
  if (std::memcmp(b.data() + 12, "IHDR", 4) != 0) throw InputError(file, "corrupt PNG: no IHDR chunk");
  ImageHeader h;
  h.format = "png";
  const std::uint32_t w = be32(b.data() + 16), ht = be32(b.data() + 20);
  if (w > 0x7fffffffu || ht > 0x7fffffffu) throw InputError(file, "corrupt PNG: image size out of range");
  h.width = static_cast<int>(w);
  h.height = static_cast<int>(ht);
  h.bit_depth = b[24];
  switch (b[25]) {
    case 0:
      h.channels = 1;
      break;
    case 2:
      h.channels = 3;
      break;
    case 3:
      h.channels = 3;
      h.bit_depth = 8;
      break;  // palette -> RGB
    case 4:
      h.channels = 2;
      break;
    case 6:
      h.channels = 4;
      break;
    default:
      throw InputError(file, "corrupt PNG: colour type " + std::to_string(b[25]));
  }
  return h;
}

ImageHeader jpeg_header(const Bytes& b, const std::string& file) {
  std::size_t i = 2;
  while (i + 4 <= b.size()) {
    if (b[i] != 0xFF) throw InputError(file, "corrupt JPEG: bad marker");
    const std::uint8_t m = b[i + 1];
    if (m == 0xFF) {
      ++i;
      continue;
    }  // fill byte
    if (m == 0xD8 || (m >= 0xD0 && m <= 0xD7) || m == 0x01) {
      i += 2;
      continue;
    }
    if (m == 0xD9 || m == 0xDA) break;  // end of image / start of scan before any frame header
    const std::size_t len = be16(b.data() + i + 2);
    if (len < 2) throw InputError(file, "corrupt JPEG: bad segment length");
    const bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof) {
      if (i + 10 > b.size()) break;
      ImageHeader h;
      h.format = "jpeg";
      h.bit_depth = b[i + 4];
      h.height = be16(b.data() + i + 5);
      h.width = be16(b.data() + i + 7);
      h.channels = b[i + 9];
      return h;
    }
    i += 2 + len;
  }
  throw InputError(file, "truncated or corrupt JPEG: no frame header");
}

void check_dimensions(const ImageHeader& h, const std::string& file) {
  if (h.width <= 0 || h.height <= 0)
    throw InputError(file, "image has no pixels (" + std::to_string(h.width) + "x" + std::to_string(h.height) + ")");
  if (h.width > kMaxImageSide || h.height > kMaxImageSide ||
      static_cast<long long>(h.width) * h.height > kMaxImagePixels)
    throw InputError(file, "image of " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                               " pixels exceeds the limit of " + std::to_string(kMaxImageSide) + " per side");
}

cv::Mat decode(const Bytes& bytes, const std::string& file, const ImageHeader& h) {
  check_dimensions(h, file);
  cv::Mat out;
  try {
    const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8U, const_cast<std::uint8_t*>(bytes.data()));
    out = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw InputError(file, "cannot decode " + h.format + ": " + e.msg);
  }
  if (out.empty()) throw InputError(file, "corrupt or truncated " + h.format + ": decoding failed");
  if (out.cols != h.width || out.rows != h.height) throw InputError(file, "decoded size differs from the header");
  return out;
}

}  // namespace

// ---------------------------------------------------------------- TIFF
// Float depth (issue 21) through libtiff directly, from and to memory: its own
// functions, independent of the PNG/JPEG codecs above. libtiff's messages go to
// the file being read (TIFFOpenOptions handlers, no global handler).
namespace {

bool is_tiff(const Bytes& b) {
  return b.size() >= 4 && ((b[0] == 'I' && b[1] == 'I' && b[2] == 42 && b[3] == 0) ||
                           (b[0] == 'M' && b[1] == 'M' && b[2] == 0 && b[3] == 42));
}

/// The memory a TIFF is read from or written to, and libtiff's last message.
struct TiffMemory {
  const Bytes* in = nullptr;
  Bytes* out = nullptr;
  toff_t pos = 0;
  std::string error;
};

tmsize_t tiff_read(thandle_t h, void* buf, tmsize_t n) {
  auto* m = static_cast<TiffMemory*>(h);
  if (!m->in || n < 0 || m->pos >= m->in->size()) return 0;
  const tmsize_t k = std::min<tmsize_t>(n, static_cast<tmsize_t>(m->in->size() - m->pos));
  std::memcpy(buf, m->in->data() + m->pos, static_cast<std::size_t>(k));
  m->pos += static_cast<toff_t>(k);
  return k;
}
tmsize_t tiff_write(thandle_t h, void* buf, tmsize_t n) {
  auto* m = static_cast<TiffMemory*>(h);
  if (!m->out || n < 0) return -1;
  const std::size_t end = static_cast<std::size_t>(m->pos) + static_cast<std::size_t>(n);
  if (end > m->out->size()) m->out->resize(end);
  std::memcpy(m->out->data() + m->pos, buf, static_cast<std::size_t>(n));
  m->pos = end;
  return n;
}
toff_t tiff_size(thandle_t h) {
  auto* m = static_cast<TiffMemory*>(h);
  return m->in ? m->in->size() : m->out->size();
}
toff_t tiff_seek(thandle_t h, toff_t off, int whence) {
  auto* m = static_cast<TiffMemory*>(h);
  const toff_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? m->pos : tiff_size(h);
  m->pos = base + off;
  return m->pos;
}
int tiff_close(thandle_t) { return 0; }
int tiff_map(thandle_t, void**, toff_t*) { return 0; }
void tiff_unmap(thandle_t, void*, toff_t) {}
int tiff_error(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
  char buf[512];
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  auto* m = static_cast<TiffMemory*>(user);
  if (m->error.empty()) m->error = (module && *module ? std::string(module) + ": " : std::string()) + buf;
  return 1;  // handled: libtiff's global handler (stderr) is not called
}
int tiff_warning(TIFF*, void*, const char*, const char*, va_list) { return 1; }  // unknown tags and the like

struct TiffCloser {
  void operator()(TIFF* t) const { TIFFClose(t); }
};
using TiffPtr = std::unique_ptr<TIFF, TiffCloser>;

TiffPtr tiff_open(TiffMemory& m, const char* mode, const std::string& file) {
  TIFFOpenOptions* opts = TIFFOpenOptionsAlloc();
  if (!opts) throw std::bad_alloc();
  TIFFOpenOptionsSetErrorHandlerExtR(opts, tiff_error, &m);
  TIFFOpenOptionsSetWarningHandlerExtR(opts, tiff_warning, &m);
  // A hostile header must not make libtiff allocate more than the largest image.
  TIFFOpenOptionsSetMaxSingleMemAlloc(opts, static_cast<tmsize_t>(kMaxImagePixels * 8));
  TIFF* t = TIFFClientOpenExt(file.c_str(), mode, &m, tiff_read, tiff_write, tiff_seek, tiff_close, tiff_size, tiff_map,
                              tiff_unmap, opts);
  TIFFOpenOptionsFree(opts);
  if (!t) throw InputError(file, "corrupt TIFF" + (m.error.empty() ? std::string() : ": " + m.error));
  return TiffPtr(t);
}

struct TiffLayout {
  ImageHeader header;
  int sample_format = SAMPLEFORMAT_UINT;
  bool tiled = false;
};

TiffLayout tiff_layout(TIFF* t, const std::string& file) {
  TiffLayout l;
  std::uint32_t w = 0, h = 0;
  std::uint16_t bits = 1, spp = 1, fmt = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG;
  if (!TIFFGetField(t, TIFFTAG_IMAGEWIDTH, &w) || !TIFFGetField(t, TIFFTAG_IMAGELENGTH, &h))
    throw InputError(file, "corrupt TIFF: no image size");
  TIFFGetFieldDefaulted(t, TIFFTAG_BITSPERSAMPLE, &bits);
  TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLEFORMAT, &fmt);
  TIFFGetFieldDefaulted(t, TIFFTAG_PLANARCONFIG, &planar);
  if (w > 0x7fffffffu || h > 0x7fffffffu) throw InputError(file, "corrupt TIFF: image size out of range");
  l.header.format = "tiff";
  l.header.width = static_cast<int>(w);
  l.header.height = static_cast<int>(h);
  l.header.bit_depth = bits;
  l.header.channels = spp;
  l.sample_format = fmt;
  l.tiled = TIFFIsTiled(t) != 0;
  if (spp > 1 && planar != PLANARCONFIG_CONTIG) throw InputError(file, "TIFF with separate colour planes");
  return l;
}

}  // namespace

ImageHeader read_image_header(const Bytes& b, const std::string& file) {
  static constexpr std::uint8_t kPng[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (b.empty()) throw InputError(file, "empty file");
  if (b.size() >= 8 && std::memcmp(b.data(), kPng, 8) == 0) return png_header(b, file);
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return jpeg_header(b, file);
  if (is_tiff(b)) {
    TiffMemory m;
    m.in = &b;
    const TiffPtr t = tiff_open(m, "rm", file);
    return tiff_layout(t.get(), file).header;
  }
  throw InputError(file, "not a PNG, JPEG or TIFF file");
}

DepthImage decode_depth_tiff(const Bytes& bytes, double depth_scale, const std::string& file) {
  if (!is_tiff(bytes)) throw InputError(file, bytes.empty() ? "empty file" : "not a TIFF file");
  TiffMemory m;
  m.in = &bytes;
  const TiffPtr t = tiff_open(m, "rm", file);
  const TiffLayout l = tiff_layout(t.get(), file);
  const ImageHeader& h = l.header;
  if (h.channels != 1)
    throw InputError(file, "depth must have one channel, got " + std::to_string(h.channels) + " channels");
  const bool is_float = l.sample_format == SAMPLEFORMAT_IEEEFP && h.bit_depth == 32;
  const bool is_u16 = l.sample_format == SAMPLEFORMAT_UINT && h.bit_depth == 16;
  if (!is_float && !is_u16)
    throw InputError(file, "depth TIFF must be 32-bit float (metres) or 16-bit unsigned (× depth_scale), got " +
                               std::to_string(h.bit_depth) + "-bit " +
                               (l.sample_format == SAMPLEFORMAT_IEEEFP ? "float"
                                : l.sample_format == SAMPLEFORMAT_INT  ? "signed"
                                                                       : "unsigned"));
  check_dimensions(h, file);
  DepthImage d(h.width, h.height, 0.0f);
  const std::size_t bps = is_float ? 4 : 2;
  auto convert_row = [&](const std::uint8_t* src, int v, int u0, int n) {
    float* dst = d.row(v) + u0;
    for (int i = 0; i < n; ++i) {
      float z;
      if (is_float) {
        std::memcpy(&z, src + 4 * static_cast<std::size_t>(i), 4);  // libtiff gives the host's byte order
      } else {
        std::uint16_t x;
        std::memcpy(&x, src + 2 * static_cast<std::size_t>(i), 2);
        z = static_cast<float>(x * depth_scale);
      }
      if (std::isnan(z) || z == 0.0f) {
        dst[i] = 0.0f;  // undefined
      } else if (!(z > 0.0f) || std::isinf(z)) {
        throw InputError(file, "pixel (" + std::to_string(u0 + i) + ", " + std::to_string(v) + "): depth " +
                                   std::to_string(z) + " m; a depth is positive and finite, 0 or NaN when undefined");
      } else {
        dst[i] = z;
      }
    }
  };
  auto failed = [&](const char* what) {
    throw InputError(
        file, std::string("corrupt or truncated TIFF: ") + what + (m.error.empty() ? std::string() : ": " + m.error));
  };
  if (l.tiled) {
    std::uint32_t tw = 0, th = 0;
    if (!TIFFGetField(t.get(), TIFFTAG_TILEWIDTH, &tw) || !TIFFGetField(t.get(), TIFFTAG_TILELENGTH, &th) || tw == 0 ||
        th == 0)
      failed("no tile size");
    std::vector<std::uint8_t> tile(static_cast<std::size_t>(TIFFTileSize(t.get())));
    if (tile.size() < static_cast<std::size_t>(tw) * th * bps) failed("tile size");
    for (std::uint32_t y = 0; y < static_cast<std::uint32_t>(h.height); y += th)
      for (std::uint32_t x = 0; x < static_cast<std::uint32_t>(h.width); x += tw) {
        if (TIFFReadTile(t.get(), tile.data(), x, y, 0, 0) < 0) failed("tile");
        const int n = static_cast<int>(std::min<std::uint32_t>(tw, static_cast<std::uint32_t>(h.width) - x));
        for (std::uint32_t r = 0; r < th && y + r < static_cast<std::uint32_t>(h.height); ++r)
          convert_row(tile.data() + static_cast<std::size_t>(r) * tw * bps, static_cast<int>(y + r),
                      static_cast<int>(x), n);
      }
  } else {
    std::vector<std::uint8_t> row(static_cast<std::size_t>(TIFFScanlineSize(t.get())));
    if (row.size() < static_cast<std::size_t>(h.width) * bps) failed("scanline size");
    for (int v = 0; v < h.height; ++v) {
      if (TIFFReadScanline(t.get(), row.data(), static_cast<std::uint32_t>(v), 0) < 0) failed("row");
      convert_row(row.data(), v, 0, h.width);
    }
  }
  return d;
}

Bytes encode_depth_tiff(const DepthImage& depth) {
  if (depth.empty()) throw std::runtime_error("TIFF encoding failed: empty image");
  Bytes out;
  TiffMemory m;
  m.out = &out;
  {
    const TiffPtr t = tiff_open(m, "w", "(memory)");
    TIFFSetField(t.get(), TIFFTAG_IMAGEWIDTH, static_cast<std::uint32_t>(depth.width()));
    TIFFSetField(t.get(), TIFFTAG_IMAGELENGTH, static_cast<std::uint32_t>(depth.height()));
    TIFFSetField(t.get(), TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(t.get(), TIFFTAG_BITSPERSAMPLE, 32);
    TIFFSetField(t.get(), TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_IEEEFP);
    TIFFSetField(t.get(), TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(t.get(), TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(t.get(), TIFFTAG_COMPRESSION, COMPRESSION_ADOBE_DEFLATE);
    TIFFSetField(t.get(), TIFFTAG_PREDICTOR, PREDICTOR_FLOATINGPOINT);
    TIFFSetField(t.get(), TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(t.get(), 0));
    std::vector<float> row(static_cast<std::size_t>(depth.width()));
    for (int v = 0; v < depth.height(); ++v) {
      std::memcpy(row.data(), depth.row(v), row.size() * sizeof(float));  // libtiff may modify the buffer
      if (TIFFWriteScanline(t.get(), row.data(), static_cast<std::uint32_t>(v), 0) < 0)
        throw std::runtime_error("TIFF encoding failed: " + m.error);
    }
  }
  return out;
}

DepthImage decode_depth(const Bytes& bytes, double depth_scale, const std::string& file) {
  if (is_tiff(bytes)) return decode_depth_tiff(bytes, depth_scale, file);
  return decode_depth_png(bytes, depth_scale, file);
}

DepthImage decode_depth_png(const Bytes& bytes, double depth_scale, const std::string& file) {
  const ImageHeader h = read_image_header(bytes, file);
  if (h.format != "png") throw InputError(file, "depth must be a PNG, got " + h.format);
  if (h.channels != 1)
    throw InputError(file, "depth must have one channel, got " + std::to_string(h.channels) + " channels");
  if (h.bit_depth != 16) throw InputError(file, "depth must be 16-bit, got " + std::to_string(h.bit_depth) + "-bit");
  const cv::Mat m = decode(bytes, file, h);
  if (m.type() != CV_16UC1) throw InputError(file, "depth did not decode to 16-bit single channel");
  DepthImage d(m.cols, m.rows, 0.0f);
  for (int v = 0; v < m.rows; ++v) {
    const std::uint16_t* src = m.ptr<std::uint16_t>(v);
    float* dst = d.row(v);
    for (int u = 0; u < m.cols; ++u) dst[u] = static_cast<float>(src[u] * depth_scale);
  }
  return d;
}

RgbImage decode_rgb(const Bytes& bytes, const std::string& file) {
  const ImageHeader h = read_image_header(bytes, file);
  if (h.bit_depth != 8)
    throw InputError(file, "colour image must be 8-bit, got " + std::to_string(h.bit_depth) + "-bit");
  const cv::Mat m = decode(bytes, file, h);
  if (m.depth() != CV_8U) throw InputError(file, "colour image must be 8-bit");
  RgbImage out(m.cols, m.rows);
  const int ch = m.channels();
  if (ch != 1 && ch != 3 && ch != 4 && ch != 2)
    throw InputError(file, "colour image with " + std::to_string(ch) + " channels");
  for (int v = 0; v < m.rows; ++v) {
    const std::uint8_t* src = m.ptr<std::uint8_t>(v);
    Rgb* dst = out.row(v);
    for (int u = 0; u < m.cols; ++u) {
      const std::uint8_t* p = src + static_cast<std::ptrdiff_t>(u) * ch;
      if (ch <= 2)
        dst[u] = {p[0], p[0], p[0]};
      else
        dst[u] = {p[2], p[1], p[0]};  // OpenCV decodes to BGR(A)
    }
  }
  return out;
}

LabelImage decode_label_png(const Bytes& bytes, const std::string& file) {
  const ImageHeader h = read_image_header(bytes, file);
  if (h.format != "png") throw InputError(file, "labels must be a PNG");
  if (h.channels != 1) throw InputError(file, "labels must have one channel, got " + std::to_string(h.channels));
  if (h.bit_depth != 16 && h.bit_depth != 8)
    throw InputError(file, "labels must be 8- or 16-bit, got " + std::to_string(h.bit_depth) + "-bit");
  const cv::Mat m = decode(bytes, file, h);
  LabelImage out(m.cols, m.rows, 0);
  for (int v = 0; v < m.rows; ++v) {
    std::uint16_t* dst = out.row(v);
    if (m.type() == CV_16UC1) {
      std::memcpy(dst, m.ptr<std::uint16_t>(v), sizeof(std::uint16_t) * static_cast<std::size_t>(m.cols));
    } else {
      const std::uint8_t* src = m.ptr<std::uint8_t>(v);
      for (int u = 0; u < m.cols; ++u) dst[u] = src[u];
    }
  }
  return out;
}

namespace {
Bytes encode_png(const cv::Mat& m, int compression) {
  std::vector<uchar> buf;
  // Level 1 (the default) is OpenCV's speed setting, which it applies when no
  // level is given: zlib's fastest level with the SUB row filter. An explicit
  // level makes libpng try all five row filters on every row: for label and
  // cluster images 4x the time for larger files, for overlays 1.6x the time
  // for 25% smaller files (docs/performance.md, "PNG encoding").
  std::vector<int> params;
  if (compression != 1) params = {cv::IMWRITE_PNG_COMPRESSION, compression};
  if (!cv::imencode(".png", m, buf, params)) throw std::runtime_error("PNG encoding failed");
  return Bytes(buf.begin(), buf.end());
}
}  // namespace

Bytes encode_label_png(const LabelImage& labels, int compression) {
  const cv::Mat m(labels.height(), labels.width(), CV_16UC1, const_cast<std::uint16_t*>(labels.data()));
  return encode_png(m, compression);
}

Bytes encode_grey8_png(const Image<std::uint8_t>& grey, int compression) {
  const cv::Mat m(grey.height(), grey.width(), CV_8UC1, const_cast<std::uint8_t*>(grey.data()));
  return encode_png(m, compression);
}

Bytes encode_depth_png(const DepthImage& depth, double depth_scale, int compression) {
  cv::Mat m(depth.height(), depth.width(), CV_16UC1);
  for (int v = 0; v < depth.height(); ++v) {
    const float* src = depth.row(v);
    std::uint16_t* dst = m.ptr<std::uint16_t>(v);
    for (int u = 0; u < depth.width(); ++u) {
      const double units = std::round(static_cast<double>(src[u]) / depth_scale);
      dst[u] = units <= 0.0 ? 0 : units >= 65535.0 ? 65535 : static_cast<std::uint16_t>(units);
    }
  }
  return encode_png(m, compression);
}

namespace {
cv::Mat to_bgr(const RgbImage& rgb) {
  cv::Mat m(rgb.height(), rgb.width(), CV_8UC3);
  for (int v = 0; v < rgb.height(); ++v) {
    const Rgb* src = rgb.row(v);
    std::uint8_t* dst = m.ptr<std::uint8_t>(v);
    for (int u = 0; u < rgb.width(); ++u) {
      dst[3 * u + 0] = src[u].b;
      dst[3 * u + 1] = src[u].g;
      dst[3 * u + 2] = src[u].r;
    }
  }
  return m;
}
}  // namespace

Bytes encode_rgb_png(const RgbImage& rgb, int compression) { return encode_png(to_bgr(rgb), compression); }

namespace {
static_assert(sizeof(Rgb) == 3, "RgbImage rows are handed to libpng as packed RGB");

void append_to_bytes(png_structp png, png_bytep data, png_size_t size) {
  auto* out = static_cast<Bytes*>(png_get_io_ptr(png));
  bool failed = false;
  try {
    out->insert(out->end(), data, data + size);
  } catch (...) {
    failed = true;
  }
  if (failed) png_error(png, "out of memory");  // longjmps: no C++ exception through libpng's C frames
}
void no_flush(png_structp) {}

/// libpng's error path is a longjmp back here: no object with a destructor
/// lives in this function (the caller owns `out`). False on error.
bool write_rgb_png_fast(const RgbImage& rgb, Bytes* out) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, out, append_to_bytes, no_flush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(rgb.width()), static_cast<png_uint_32>(rgb.height()), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
  png_set_compression_level(png, Z_BEST_SPEED);
  png_set_compression_strategy(png, Z_FILTERED);
  png_write_info(png, info);
  for (int v = 0; v < rgb.height(); ++v) png_write_row(png, reinterpret_cast<png_const_bytep>(rgb.row(v)));
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return true;
}
}  // namespace

Bytes encode_picture_png(const RgbImage& rgb, int compression) {
  if (compression != 1) return encode_rgb_png(rgb, compression);
  if (rgb.empty()) throw std::runtime_error("PNG encoding failed: empty image");
  Bytes out;
  out.reserve(rgb.size());  // about 3x what an overlay takes
  if (!write_rgb_png_fast(rgb, &out)) throw std::runtime_error("PNG encoding failed (libpng)");
  return out;
}

Bytes encode_cluster_png(const Image<std::int32_t>& ids, int compression) {
  RgbImage rgb(ids.width(), ids.height());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::uint32_t code = ids[i] < 0 ? 0u : static_cast<std::uint32_t>(ids[i]) + 1u;
    if (code > 0xFFFFFFu) throw std::runtime_error("cluster id too large for the 24-bit cluster PNG");
    rgb[i] = {static_cast<std::uint8_t>(code >> 16), static_cast<std::uint8_t>((code >> 8) & 0xFF),
              static_cast<std::uint8_t>(code & 0xFF)};
  }
  return encode_rgb_png(rgb, compression);
}

Image<std::int32_t> decode_cluster_png(const Bytes& bytes, const std::string& file) {
  const ImageHeader h = read_image_header(bytes, file);
  if (h.format != "png" || h.bit_depth != 8 || h.channels != 3)
    throw InputError(file, "cluster map must be an 8-bit RGB PNG");
  const RgbImage rgb = decode_rgb(bytes, file);
  Image<std::int32_t> ids(rgb.width(), rgb.height(), -1);
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    const Rgb c = rgb[i];
    const std::int32_t code = (c.r << 16) | (c.g << 8) | c.b;
    ids[i] = code - 1;
  }
  return ids;
}

Bytes encode_rgb_jpeg(const RgbImage& rgb, int quality) {
  std::vector<uchar> buf;
  const std::vector<int> params = {cv::IMWRITE_JPEG_QUALITY, quality};
  if (!cv::imencode(".jpg", to_bgr(rgb), buf, params)) throw std::runtime_error("JPEG encoding failed");
  return Bytes(buf.begin(), buf.end());
}

}  // namespace gtbuild
