// gtbuild's PNG and JPEG codecs (src/io/image_io.cpp: libpng and libjpeg
// directly) against OpenCV's imgcodecs, which they replace and which is the
// reference here: the encoders must make OpenCV's very bytes (the label PNGs
// and thumbnails of a build stay byte-identical), the decoders OpenCV's
// pixels, on every PNG layout (grey, grey+alpha, RGB, RGBA, palette of 1-8
// bits, tRNS, Adam7 interlacing, 8 and 16 bits) and JPEG kind (grey, 4:2:0,
// 4:2:2, 4:4:4, progressive, restart markers, CMYK, YCCK, Motion-JPEG without
// Huffman tables). Cut and corrupt files fail with an InputError.
#include <gtest/gtest.h>
#include <png.h>
#include <zlib.h>

#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <tuple>

#include <jpeglib.h>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/image_io.hpp"

namespace gtbuild {
namespace {

// ------------------------------------------------------------ references (OpenCV)

Bytes cv_encode(const cv::Mat& m, const char* ext, const std::vector<int>& params = {}) {
  std::vector<uchar> buf;
  if (!cv::imencode(ext, m, buf, params)) throw std::runtime_error("cv::imencode failed");
  return Bytes(buf.begin(), buf.end());
}

/// gtbuild's level -> OpenCV's parameters as image_io.cpp passed them before.
std::vector<int> cv_png_params(int level) {
  if (level == 1) return {};
  return {cv::IMWRITE_PNG_COMPRESSION, level};
}

cv::Mat cv_decode(const Bytes& b) {
  const cv::Mat buf(1, static_cast<int>(b.size()), CV_8U, const_cast<std::uint8_t*>(b.data()));
  return cv::imdecode(buf, cv::IMREAD_UNCHANGED);
}

/// OpenCV's decode as decode_rgb read it: grey replicated, BGR(A) to RGB.
RgbImage cv_rgb(const Bytes& b) {
  const cv::Mat m = cv_decode(b);
  if (m.empty() || m.depth() != CV_8U) throw std::runtime_error("OpenCV could not decode the reference");
  RgbImage out(m.cols, m.rows);
  const int ch = m.channels();
  for (int v = 0; v < m.rows; ++v)
    for (int u = 0; u < m.cols; ++u) {
      const std::uint8_t* p = m.ptr<std::uint8_t>(v) + static_cast<std::ptrdiff_t>(u) * ch;
      out(u, v) = ch <= 2 ? Rgb{p[0], p[0], p[0]} : Rgb{p[2], p[1], p[0]};
    }
  return out;
}

LabelImage cv_labels(const Bytes& b) {
  const cv::Mat m = cv_decode(b);
  if (m.empty() || m.channels() != 1) throw std::runtime_error("OpenCV could not decode the reference");
  LabelImage out(m.cols, m.rows);
  for (int v = 0; v < m.rows; ++v)
    for (int u = 0; u < m.cols; ++u)
      out(u, v) = m.depth() == CV_16U ? m.at<std::uint16_t>(v, u) : m.at<std::uint8_t>(v, u);
  return out;
}

// ------------------------------------------------------------ test images

/// Runs and noise: what labels, depth and photographs look like to a compressor.
template <class T>
Image<T> patchy(int w, int h, std::uint32_t seed, int max) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> value(0, max), keep(0, 5);
  Image<T> img(w, h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      img(u, v) = u > 0 && keep(rng) != 0  ? img(u - 1, v)
                  : v > 0 && keep(rng) < 3 ? img(u, v - 1)
                                           : static_cast<T>(value(rng));
  return img;
}

RgbImage patchy_rgb(int w, int h, std::uint32_t seed) {
  const auto r = patchy<std::uint8_t>(w, h, seed, 255), g = patchy<std::uint8_t>(w, h, seed + 1, 255),
             b = patchy<std::uint8_t>(w, h, seed + 2, 255);
  RgbImage out(w, h);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = {r[i], g[i], b[i]};
  return out;
}

cv::Mat to_bgr(const RgbImage& rgb) {
  cv::Mat m(rgb.height(), rgb.width(), CV_8UC3);
  for (int v = 0; v < rgb.height(); ++v)
    for (int u = 0; u < rgb.width(); ++u) m.at<cv::Vec3b>(v, u) = {rgb(u, v).b, rgb(u, v).g, rgb(u, v).r};
  return m;
}

/// A PNG of any layout, written with libpng: `rows` in PNG's own byte layout
/// (big-endian 16-bit samples, packed sub-byte samples).
struct PngSpec {
  int width = 0, height = 0, colour = PNG_COLOR_TYPE_GRAY, depth = 8;
  bool interlaced = false;
  std::vector<png_color> palette;
  std::vector<png_byte> trns_alpha;  ///< palette tRNS
  bool trns_colour = false;          ///< a grey/RGB tRNS (value 1 / (1, 2, 3))
  int filters = 0;                   ///< PNG_FILTER_* libpng may choose from; 0: its default
  std::size_t idat_bytes = 0;        ///< the size of libpng's IDAT chunks; 0: its default (8 kB)
  bool text = false;                 ///< a tEXt chunk before the image data
  std::vector<std::vector<png_byte>> rows;
};

void append(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<Bytes*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}
void no_flush(png_structp) {}

void no_warning(png_structp, png_const_charp) {}

bool write_png_spec(const PngSpec& s, const png_bytep* rows, Bytes* out) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, no_warning);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, out, append, no_flush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(s.width), static_cast<png_uint_32>(s.height), s.depth, s.colour,
               s.interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  if (!s.palette.empty()) png_set_PLTE(png, info, s.palette.data(), static_cast<int>(s.palette.size()));
  png_color_16 trans{};
  trans.gray = 1;
  trans.red = 1;
  trans.green = 2;
  trans.blue = 3;
  if (!s.trns_alpha.empty())
    png_set_tRNS(png, info, s.trns_alpha.data(), static_cast<int>(s.trns_alpha.size()), nullptr);
  else if (s.trns_colour)
    png_set_tRNS(png, info, nullptr, 0, &trans);
  if (s.filters != 0) png_set_filter(png, PNG_FILTER_TYPE_BASE, s.filters);
  if (s.idat_bytes != 0) png_set_compression_buffer_size(png, s.idat_bytes);
  png_text text{};
  text.compression = PNG_TEXT_COMPRESSION_NONE;
  text.key = const_cast<png_charp>("Software");
  text.text = const_cast<png_charp>("test");
  if (s.text) png_set_text(png, info, &text, 1);
  png_write_info(png, info);
  png_write_image(png, const_cast<png_bytepp>(rows));
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return true;
}

Bytes make_png(const PngSpec& s) {
  std::vector<png_bytep> rows;
  for (const auto& r : s.rows) rows.push_back(const_cast<png_bytep>(r.data()));
  Bytes out;
  if (!write_png_spec(s, rows.data(), &out)) throw std::runtime_error("test PNG writer failed");
  return out;
}

/// Random samples of the layout (bits per pixel: channels x depth).
PngSpec random_png(int w, int h, int colour, int depth, bool interlaced, std::uint32_t seed) {
  PngSpec s;
  s.width = w;
  s.height = h;
  s.colour = colour;
  s.depth = depth;
  s.interlaced = interlaced;
  const int channels = colour == PNG_COLOR_TYPE_GRAY || colour == PNG_COLOR_TYPE_PALETTE ? 1
                       : colour == PNG_COLOR_TYPE_GRAY_ALPHA                             ? 2
                       : colour == PNG_COLOR_TYPE_RGB                                    ? 3
                                                                                         : 4;
  const std::size_t row_bytes = (static_cast<std::size_t>(w) * channels * depth + 7) / 8;
  std::mt19937 rng(seed);
  const int entries = colour == PNG_COLOR_TYPE_PALETTE ? 1 << depth : 0;
  for (int i = 0; i < entries; ++i)
    s.palette.push_back({static_cast<png_byte>(rng()), static_cast<png_byte>(rng()), static_cast<png_byte>(rng())});
  for (int v = 0; v < h; ++v) {
    std::vector<png_byte> row(row_bytes);
    for (auto& b : row) b = static_cast<png_byte>(rng() % 7 == 0 ? 1 : rng());  // some 1s: tRNS values
    s.rows.push_back(row);
  }
  return s;
}

const char* colour_name(int c) {
  switch (c) {
    case PNG_COLOR_TYPE_GRAY:
      return "grey";
    case PNG_COLOR_TYPE_GRAY_ALPHA:
      return "grey+alpha";
    case PNG_COLOR_TYPE_RGB:
      return "rgb";
    case PNG_COLOR_TYPE_RGB_ALPHA:
      return "rgba";
    default:
      return "palette";
  }
}

/// A JPEG of `components` (1: grey, 3: RGB, 4: CMYK) written with libjpeg.
struct JpegSpec {
  int width = 0, height = 0, components = 3, quality = 90;
  int h_samp = 2, v_samp = 2;  ///< luma sampling factors (2 2: 4:2:0, 2 1: 4:2:2, 1 1: 4:4:4)
  bool progressive = false;
  int restart_rows = 0;
  bool ycck = false;  ///< CMYK stored as YCCK
};

struct TestJpegErrors {
  jpeg_error_mgr pub;
  std::jmp_buf jump;
};
void test_jpeg_error(j_common_ptr cinfo) { std::longjmp(reinterpret_cast<TestJpegErrors*>(cinfo->err)->jump, 1); }

bool write_jpeg_spec(const JpegSpec& s, const std::vector<std::uint8_t>& samples, unsigned char** buf,
                     unsigned long* size) {
  jpeg_compress_struct cinfo;
  TestJpegErrors errors;
  cinfo.err = jpeg_std_error(&errors.pub);
  errors.pub.error_exit = test_jpeg_error;
  if (setjmp(errors.jump)) {
    jpeg_destroy_compress(&cinfo);
    return false;
  }
  jpeg_create_compress(&cinfo);
  jpeg_mem_dest(&cinfo, buf, size);
  cinfo.image_width = static_cast<JDIMENSION>(s.width);
  cinfo.image_height = static_cast<JDIMENSION>(s.height);
  cinfo.input_components = s.components;
  cinfo.in_color_space = s.components == 1 ? JCS_GRAYSCALE : s.components == 3 ? JCS_RGB : JCS_CMYK;
  jpeg_set_defaults(&cinfo);
  if (s.components == 4) jpeg_set_colorspace(&cinfo, s.ycck ? JCS_YCCK : JCS_CMYK);
  jpeg_set_quality(&cinfo, s.quality, TRUE);
  if (s.components >= 3) {
    cinfo.comp_info[0].h_samp_factor = s.h_samp;
    cinfo.comp_info[0].v_samp_factor = s.v_samp;
  }
  if (s.progressive) jpeg_simple_progression(&cinfo);
  cinfo.restart_in_rows = s.restart_rows;
  jpeg_start_compress(&cinfo, TRUE);
  const std::size_t stride = static_cast<std::size_t>(s.width) * s.components;
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(samples.data() + cinfo.next_scanline * stride);
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  return true;
}

Bytes make_jpeg(const JpegSpec& s, std::uint32_t seed) {
  // A smooth picture with some edges (JPEG's usual input) plus noise.
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> samples(static_cast<std::size_t>(s.width) * s.height * s.components);
  for (int v = 0; v < s.height; ++v)
    for (int u = 0; u < s.width; ++u)
      for (int c = 0; c < s.components; ++c)
        samples[(static_cast<std::size_t>(v) * s.width + u) * s.components + c] =
            static_cast<std::uint8_t>((u * (c + 1) * 3 + v * 5 + ((u / 9 + v / 7) % 2) * 90 + rng() % 16) & 0xFF);
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  const bool ok = write_jpeg_spec(s, samples, &buf, &size);
  Bytes out(buf, buf + size);
  std::free(buf);
  if (!ok) throw std::runtime_error("test JPEG writer failed");
  return out;
}

/// `jpeg` without its DHT segments (as Motion-JPEG frames come: the decoder
/// must use the standard tables, which libjpeg's encoder wrote here).
Bytes without_huffman_tables(const Bytes& jpeg) {
  Bytes out(jpeg.begin(), jpeg.begin() + 2);
  std::size_t i = 2;
  while (i + 4 <= jpeg.size() && jpeg[i] == 0xFF && jpeg[i + 1] != 0xDA) {
    const std::size_t len = (static_cast<std::size_t>(jpeg[i + 2]) << 8) | jpeg[i + 3];
    if (jpeg[i + 1] != 0xC4)
      out.insert(out.end(), jpeg.begin() + static_cast<std::ptrdiff_t>(i),
                 jpeg.begin() + static_cast<std::ptrdiff_t>(i + 2 + len));
    i += 2 + len;
  }
  out.insert(out.end(), jpeg.begin() + static_cast<std::ptrdiff_t>(i), jpeg.end());
  return out;
}

std::string decode_error(const std::function<void()>& decode) {
  try {
    decode();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// ------------------------------------------------------------ encoders

TEST(ImageCodecs, PngEncodersMakeOpenCVsBytesAtEveryLevel) {
  // Level 1 writes images of more than 16,384 filtered bytes without libpng
  // (8-bit grey 127x128 is exactly 16,384: libpng's; 127x129 is the first
  // above); 640x480 needs many IDAT chunks of 8,192 bytes.
  for (const auto& [w, h] : {std::pair{64, 48}, std::pair{1, 1}, std::pair{97, 31}, std::pair{640, 48},
                             std::pair{127, 128}, std::pair{127, 129}, std::pair{1, 9000}, std::pair{640, 480}}) {
    const auto labels = patchy<std::uint16_t>(w, h, 1, 2000);
    const auto grey = patchy<std::uint8_t>(w, h, 2, 255);
    const RgbImage rgb = patchy_rgb(w, h, 3);
    DepthImage depth(w, h);
    const auto units = patchy<std::uint16_t>(w, h, 4, 4000);
    for (std::size_t i = 0; i < depth.size(); ++i) depth[i] = units[i] * 0.001f;
    depth[0] = 70.0f;                        // beyond 16 bits: clamped to 65535
    if (depth.size() > 1) depth[1] = -1.0f;  // negative: 0 (the 1x1 image has no second pixel)
    Image<std::int32_t> ids(w, h);
    for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<std::int32_t>(units[i]) * 4099 - 1;
    for (const int level : {0, 1, 2, 9}) {  // stored; SUB filter; adaptive filters (2-9, one code path) at both ends
      SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h) + " level " + std::to_string(level));
      const std::vector<int> p = cv_png_params(level);
      EXPECT_TRUE(encode_label_png(labels, level) ==
                  cv_encode(cv::Mat(h, w, CV_16UC1, const_cast<std::uint16_t*>(labels.data())), ".png", p));
      EXPECT_TRUE(encode_grey8_png(grey, level) ==
                  cv_encode(cv::Mat(h, w, CV_8UC1, const_cast<std::uint8_t*>(grey.data())), ".png", p));
      EXPECT_TRUE(encode_rgb_png(rgb, level) == cv_encode(to_bgr(rgb), ".png", p));
      cv::Mat d16(h, w, CV_16UC1);
      for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u) {
          const double q = std::round(static_cast<double>(depth(u, v)) / 0.001);
          d16.at<std::uint16_t>(v, u) = q <= 0 ? 0 : q >= 65535 ? 65535 : static_cast<std::uint16_t>(q);
        }
      EXPECT_TRUE(encode_depth_png(depth, 0.001, level) == cv_encode(d16, ".png", p));
      RgbImage code(w, h);
      for (std::size_t i = 0; i < ids.size(); ++i) {
        const std::uint32_t c = ids[i] < 0 ? 0u : static_cast<std::uint32_t>(ids[i]) + 1u;
        code[i] = {static_cast<std::uint8_t>(c >> 16), static_cast<std::uint8_t>(c >> 8), static_cast<std::uint8_t>(c)};
      }
      EXPECT_TRUE(encode_cluster_png(ids, level) == cv_encode(to_bgr(code), ".png", p));
      EXPECT_TRUE(decode_cluster_png(encode_cluster_png(ids, level), "ids.png") == ids);
    }
  }
}

TEST(ImageCodecs, JpegEncoderMakesOpenCVsBytes) {
  for (const auto& [w, h] : {std::pair{80, 60}, std::pair{1, 1}, std::pair{33, 17}, std::pair{161, 97}})
    for (const int quality : {50, 85, 95}) {
      SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h) + " quality " + std::to_string(quality));
      const RgbImage rgb = patchy_rgb(w, h, 7);
      const Bytes ours = encode_rgb_jpeg(rgb, quality);
      EXPECT_TRUE(ours == cv_encode(to_bgr(rgb), ".jpg", {cv::IMWRITE_JPEG_QUALITY, quality}));
      EXPECT_TRUE(decode_rgb(ours, "t.jpg") == cv_rgb(ours));
    }
}

// ------------------------------------------------------------ PNG decoders

TEST(ImageCodecs, PngDecodersGiveOpenCVsPixelsInEveryLayout) {
  int checked = 0;
  for (const bool interlaced : {false, true})
    for (const auto& [colour, depth] : {std::pair{PNG_COLOR_TYPE_GRAY, 8}, std::pair{PNG_COLOR_TYPE_GRAY, 16},
                                        std::pair{PNG_COLOR_TYPE_GRAY_ALPHA, 8}, std::pair{PNG_COLOR_TYPE_RGB, 8},
                                        std::pair{PNG_COLOR_TYPE_RGB_ALPHA, 8}, std::pair{PNG_COLOR_TYPE_PALETTE, 1},
                                        std::pair{PNG_COLOR_TYPE_PALETTE, 2}, std::pair{PNG_COLOR_TYPE_PALETTE, 4},
                                        std::pair{PNG_COLOR_TYPE_PALETTE, 8}})
      for (const int trns : {0, 1}) {
        if (trns && (colour & PNG_COLOR_MASK_ALPHA)) continue;  // tRNS only without an alpha channel
        for (const auto& [w, h] : {std::pair{37, 23}, std::pair{1, 1}, std::pair{8, 3}}) {
          PngSpec s = random_png(w, h, colour, depth, interlaced, static_cast<std::uint32_t>(w * 131 + colour + depth));
          if (trns && colour == PNG_COLOR_TYPE_PALETTE) s.trns_alpha = {0, 128};  // the first entries only
          if (trns && colour != PNG_COLOR_TYPE_PALETTE) s.trns_colour = true;
          const Bytes png = make_png(s);
          SCOPED_TRACE(std::string(colour_name(colour)) + " " + std::to_string(depth) + "-bit" +
                       (interlaced ? " interlaced" : "") + (trns ? " tRNS" : "") + " " + std::to_string(w) + "x" +
                       std::to_string(h));
          if (depth == 8 || colour == PNG_COLOR_TYPE_PALETTE) {
            EXPECT_TRUE(decode_rgb(png, "t.png") == cv_rgb(png));
            ++checked;
          }
          if (colour == PNG_COLOR_TYPE_GRAY) {
            const LabelImage labels = decode_label_png(png, "t.png");
            EXPECT_TRUE(labels == cv_labels(png));
            ++checked;
            if (depth == 16) {
              const DepthImage d = decode_depth_png(png, 0.00025, "t.png");
              ASSERT_TRUE(d.same_size(labels));
              for (std::size_t i = 0; i < d.size(); ++i)
                ASSERT_EQ(d[i], static_cast<float>(labels[i] * 0.00025)) << "pixel " << i;
            }
          }
        }
      }
  // 2 interlacings x 3 sizes x (14 colour layouts with their tRNS variants + 4 grey ones as labels)
  EXPECT_EQ(checked, 108);
}

/// libpng's samples of `png` (16-bit in native order), the reference of decode_plain_png.
std::vector<std::uint8_t> libpng_samples(const Bytes& png) {
  png_image im{};
  im.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&im, png.data(), png.size())) throw std::runtime_error(im.message);
  const bool wide = (im.format & PNG_FORMAT_FLAG_LINEAR) != 0;
  const bool colour = (im.format & PNG_FORMAT_FLAG_COLOR) != 0;
  // The simplified API's linear 16-bit format converts gamma: read 16-bit grey
  // with the plain API instead, byte-swapped by hand.
  if (wide) {
    png_image_free(&im);
    png_structp p = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, no_warning);
    png_infop info = png_create_info_struct(p);
    struct Src {
      const Bytes* b;
      std::size_t pos;
    } src{&png, 0};
    png_set_read_fn(p, &src, [](png_structp pp, png_bytep out, png_size_t n) {
      auto* s = static_cast<Src*>(png_get_io_ptr(pp));
      std::memcpy(out, s->b->data() + s->pos, n);
      s->pos += n;
    });
    png_read_info(p, info);
    png_set_swap(p);
    const std::size_t row = png_get_rowbytes(p, info);
    std::vector<std::uint8_t> out(row * png_get_image_height(p, info));
    for (png_uint_32 v = 0; v < png_get_image_height(p, info); ++v) png_read_row(p, out.data() + v * row, nullptr);
    png_destroy_read_struct(&p, &info, nullptr);
    return out;
  }
  im.format = colour ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
  std::vector<std::uint8_t> out(PNG_IMAGE_SIZE(im));
  if (!png_image_finish_read(&im, nullptr, out.data(), 0, nullptr)) throw std::runtime_error(im.message);
  return out;
}

TEST(ImageCodecs, PlainPngsDecodeAsLibpngDecodesThemWithEveryFilterAndChunking) {
  int plain = 0;
  for (const auto& [colour, depth] :
       {std::pair{PNG_COLOR_TYPE_GRAY, 8}, std::pair{PNG_COLOR_TYPE_GRAY, 16}, std::pair{PNG_COLOR_TYPE_RGB, 8}})
    for (const int filters :
         {PNG_FILTER_NONE, PNG_FILTER_SUB, PNG_FILTER_UP, PNG_FILTER_AVG, PNG_FILTER_PAETH, PNG_ALL_FILTERS})
      for (const std::size_t idat : {std::size_t{0}, std::size_t{64}})
        for (const auto& [w, h] : {std::pair{37, 23}, std::pair{1, 1}, std::pair{2, 5}, std::pair{200, 9}}) {
          PngSpec s = random_png(w, h, colour, depth, false, static_cast<std::uint32_t>(w * 7 + h + filters));
          // Runs as well as noise, so that every filter has something to predict.
          for (std::size_t v = 0; v < s.rows.size(); ++v)
            for (std::size_t i = 0; i < s.rows[v].size(); ++i)
              if ((i / 6 + v) % 3 != 0) s.rows[v][i] = static_cast<png_byte>(v * 5 + i / 6);
          s.filters = filters;
          s.idat_bytes = idat;
          s.text = idat != 0;
          const Bytes png = make_png(s);
          SCOPED_TRACE(std::string(colour_name(colour)) + " " + std::to_string(depth) + "-bit filters " +
                       std::to_string(filters) + " IDAT " + std::to_string(idat) + " " + std::to_string(w) + "x" +
                       std::to_string(h));
          const auto ours = decode_plain_png(png);
          ASSERT_TRUE(ours.has_value());
          EXPECT_TRUE(*ours == libpng_samples(png));
          ++plain;
        }
  EXPECT_EQ(plain, 3 * 6 * 2 * 4);
}

TEST(ImageCodecs, PngsThatAreNotPlainGoToLibpng) {
  // Interlaced, a palette, grey with alpha, RGBA: libpng's.
  for (const auto& [colour, depth, interlaced] :
       {std::tuple{PNG_COLOR_TYPE_GRAY, 8, true}, std::tuple{PNG_COLOR_TYPE_RGB, 8, true},
        std::tuple{PNG_COLOR_TYPE_GRAY, 16, true}, std::tuple{PNG_COLOR_TYPE_PALETTE, 8, false},
        std::tuple{PNG_COLOR_TYPE_GRAY_ALPHA, 8, false}, std::tuple{PNG_COLOR_TYPE_RGB_ALPHA, 8, false},
        std::tuple{PNG_COLOR_TYPE_GRAY, 4, false}}) {
    SCOPED_TRACE(std::string(colour_name(colour)) + " " + std::to_string(depth) + (interlaced ? " interlaced" : ""));
    const Bytes png = make_png(random_png(9, 7, colour, depth, interlaced, 11));
    EXPECT_FALSE(decode_plain_png(png).has_value());
    if (depth == 8) {
      EXPECT_TRUE(decode_rgb(png, "t.png") == cv_rgb(png));
    }
  }
  const Bytes good = encode_label_png(patchy<std::uint16_t>(64, 48, 5, 60000), 1);
  ASSERT_TRUE(decode_plain_png(good).has_value());
  // An ancillary chunk with a wrong CRC: libpng drops the chunk and decodes the
  // image, so the pixels are still OpenCV's.
  PngSpec s = random_png(16, 4, PNG_COLOR_TYPE_GRAY, 16, false, 3);
  s.text = true;
  Bytes text = make_png(s);
  const std::size_t at = 8 + 25;  // the tEXt chunk follows IHDR
  ASSERT_EQ(std::memcmp(text.data() + at + 4, "tEXt", 4), 0);
  ASSERT_TRUE(decode_plain_png(text).has_value());
  text[at + 8] ^= 0x20;  // "Software" -> "software": its CRC no longer matches
  EXPECT_FALSE(decode_plain_png(text).has_value());
  EXPECT_TRUE(decode_label_png(text, "t.png") == cv_labels(text));
  // A row filter PNG does not define (5): libpng's error, named.
  PngSpec none = random_png(8, 3, PNG_COLOR_TYPE_GRAY, 8, false, 4);
  none.filters = PNG_FILTER_NONE;
  Bytes stored = make_png(none);
  // Rewrite the IDAT as a stored zlib stream with a filter byte of 5 on row 2.
  std::vector<std::uint8_t> raw;
  for (int v = 0; v < 3; ++v) {
    raw.push_back(v == 2 ? 5 : 0);
    raw.insert(raw.end(), none.rows[static_cast<std::size_t>(v)].begin(), none.rows[static_cast<std::size_t>(v)].end());
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<std::uint8_t> packed(packed_size);
  ASSERT_EQ(compress2(packed.data(), &packed_size, raw.data(), static_cast<uLong>(raw.size()), 0), Z_OK);
  Bytes bad(stored.begin(), stored.begin() + 8 + 25);
  auto put32 = [&](std::uint32_t x) {
    for (int k = 3; k >= 0; --k) bad.push_back(static_cast<std::uint8_t>(x >> (8 * k)));
  };
  put32(static_cast<std::uint32_t>(packed_size));
  const std::size_t type_at = bad.size();
  bad.insert(bad.end(), {'I', 'D', 'A', 'T'});
  bad.insert(bad.end(), packed.begin(), packed.begin() + static_cast<std::ptrdiff_t>(packed_size));
  put32(static_cast<std::uint32_t>(crc32(0, bad.data() + type_at, static_cast<uInt>(4 + packed_size))));
  bad.insert(bad.end(), stored.end() - 12, stored.end());  // IEND
  EXPECT_FALSE(decode_plain_png(bad).has_value());
  EXPECT_NE(decode_error([&] { decode_label_png(bad, "filter.png"); }).find("filter.png: corrupt or truncated png"),
            std::string::npos);
  // The same file with a defined filter byte is plain: the rewriting above is right.
  raw[2 * 9] = 0;
  packed_size = compressBound(static_cast<uLong>(raw.size()));
  ASSERT_EQ(compress2(packed.data(), &packed_size, raw.data(), static_cast<uLong>(raw.size()), 0), Z_OK);
  Bytes fixed(bad.begin(), bad.begin() + 8 + 25);
  bad.swap(fixed);
  put32(static_cast<std::uint32_t>(packed_size));
  bad.insert(bad.end(), {'I', 'D', 'A', 'T'});
  bad.insert(bad.end(), packed.begin(), packed.begin() + static_cast<std::ptrdiff_t>(packed_size));
  put32(static_cast<std::uint32_t>(crc32(0, bad.data() + type_at, static_cast<uInt>(4 + packed_size))));
  bad.insert(bad.end(), stored.end() - 12, stored.end());
  const auto fine = decode_plain_png(bad);
  ASSERT_TRUE(fine.has_value());
  EXPECT_TRUE(*fine == libpng_samples(bad));
}

/// `png` with the length field of chunk `index` (0: IHDR) set to `length`, its CRC left.
Bytes with_chunk_length(Bytes png, int index, std::uint32_t length) {
  std::size_t pos = 8;
  for (int i = 0; i < index; ++i)
    pos += 12 + ((std::size_t{png[pos]} << 24) | (std::size_t{png[pos + 1]} << 16) | (std::size_t{png[pos + 2]} << 8) |
                 png[pos + 3]);
  for (int k = 0; k < 4; ++k)
    png[pos + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(length >> (24 - 8 * k));
  return png;
}

TEST(ImageCodecs, DamagedChunksGoToLibpngAndFailThere) {
  const Bytes png = encode_label_png(patchy<std::uint16_t>(64, 48, 5, 60000), 1);  // IHDR, IDAT, IEND
  ASSERT_TRUE(decode_plain_png(png).has_value());
  const std::string why = "corrupt or truncated png: decoding failed";
  std::vector<std::pair<std::string, Bytes>> damaged;
  for (const std::uint32_t length : {0x7fffffffu, 0x80000000u, 0xffffffffu})
    damaged.emplace_back("IDAT length " + std::to_string(length), with_chunk_length(png, 1, length));
  const std::uint32_t idat =
      (std::uint32_t{png[33]} << 24) | (std::uint32_t{png[34]} << 16) | (std::uint32_t{png[35]} << 8) | png[36];
  damaged.emplace_back("IDAT one byte too long", with_chunk_length(png, 1, idat + 1));
  damaged.emplace_back("IDAT one byte too short", with_chunk_length(png, 1, idat - 1));
  damaged.emplace_back("IEND with a length", with_chunk_length(png, 2, 1));
  damaged.emplace_back("cut in the IEND CRC", Bytes(png.begin(), png.end() - 2));
  damaged.emplace_back("no IEND", Bytes(png.begin(), png.end() - 12));
  Bytes name = png;
  name[33 + 4 + 2] = '1';  // "ID1T": not a chunk name
  damaged.emplace_back("chunk name with a digit", name);
  Bytes signature = png;
  signature[1] = 'Q';
  for (const auto& [what, file] : damaged) {
    SCOPED_TRACE(what);
    const Bytes& bytes = file;  // a lambda cannot capture a structured binding in C++17
    EXPECT_FALSE(decode_plain_png(bytes).has_value());
    EXPECT_NE(decode_error([&] { decode_label_png(bytes, "d.png"); }).find("d.png: " + why), std::string::npos);
  }
  EXPECT_FALSE(decode_plain_png(signature).has_value());
  // An empty IDAT before the real one, and the image data split into many: plain, libpng's pixels.
  Bytes split(png.begin(), png.begin() + 33);
  const std::uint8_t empty_idat[12] = {0, 0, 0, 0, 'I', 'D', 'A', 'T', 0x35, 0xaf, 0x06, 0x1e};  // CRC-32 of "IDAT"
  split.insert(split.end(), empty_idat, empty_idat + 12);
  split.insert(split.end(), png.begin() + 33, png.end());
  const auto ours = decode_plain_png(split);
  ASSERT_TRUE(ours.has_value());
  EXPECT_TRUE(*ours == libpng_samples(split));
  EXPECT_TRUE(decode_label_png(split, "s.png") == decode_label_png(png, "p.png"));
}

TEST(ImageCodecs, CutOrCorruptPngFails) {
  const Bytes png = encode_label_png(patchy<std::uint16_t>(64, 48, 5, 60000), 1);
  const std::string why = "corrupt or truncated png: decoding failed";
  // Cut in its image data, and without its last chunk (IEND).
  for (const std::size_t keep : {png.size() / 2, png.size() - 12}) {
    const Bytes cut(png.begin(), png.begin() + static_cast<std::ptrdiff_t>(keep));
    EXPECT_NE(decode_error([&] { decode_label_png(cut, "cut.png"); }).find("cut.png: " + why), std::string::npos)
        << keep;
    EXPECT_NE(decode_error([&] { decode_depth_png(cut, 0.001, "cut.png"); }).find(why), std::string::npos) << keep;
  }
  // A flipped byte in the image data: libpng's CRC check.
  Bytes flipped = png;
  flipped[png.size() / 2] ^= 0x10;
  EXPECT_NE(decode_error([&] { decode_label_png(flipped, "crc.png"); }).find(why), std::string::npos);
}

// ------------------------------------------------------------ JPEG decoder

TEST(ImageCodecs, JpegDecoderGivesOpenCVsPixels) {
  std::vector<std::pair<std::string, JpegSpec>> specs;
  for (const auto& [w, h] : {std::pair{80, 60}, std::pair{33, 17}, std::pair{1, 1}}) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    JpegSpec s;
    s.width = w;
    s.height = h;
    specs.push_back({"4:2:0 " + size, s});
    JpegSpec t = s;
    t.h_samp = 2, t.v_samp = 1;
    specs.push_back({"4:2:2 " + size, t});
    t.h_samp = 1, t.v_samp = 1;
    specs.push_back({"4:4:4 " + size, t});
    t = s;
    t.progressive = true;
    specs.push_back({"progressive " + size, t});
    t = s;
    t.restart_rows = 1;
    t.quality = 40;
    specs.push_back({"restart markers " + size, t});
    t = s;
    t.components = 1;
    specs.push_back({"grey " + size, t});
    t.components = 4;
    specs.push_back({"cmyk " + size, t});
    t.ycck = true;
    specs.push_back({"ycck " + size, t});
  }
  for (const auto& [name, spec] : specs) {
    SCOPED_TRACE(name);
    const Bytes jpg = make_jpeg(spec, 11);
    const RgbImage ours = decode_rgb(jpg, "t.jpg");
    EXPECT_TRUE(ours == cv_rgb(jpg));
    if (spec.components == 3 && !spec.progressive) {
      // Motion-JPEG: no DHT segment, the standard tables (which the encoder used).
      const Bytes mjpeg = without_huffman_tables(jpg);
      ASSERT_LT(mjpeg.size(), jpg.size());
      EXPECT_TRUE(decode_rgb(mjpeg, "m.jpg") == ours);
    }
  }
}

TEST(ImageCodecs, CutJpegFailsAndOneWithoutItsEndMarkerIsRefused) {
  JpegSpec s;
  s.width = 96;
  s.height = 64;
  const Bytes jpg = make_jpeg(s, 3);
  ASSERT_EQ(jpg[jpg.size() - 2], 0xFF);
  ASSERT_EQ(jpg[jpg.size() - 1], JPEG_EOI);
  // Without its end-of-image marker, a file may be cut anywhere: refused before
  // libjpeg runs (issue 24: libjpeg would fill the rest grey).
  const Bytes no_eoi(jpg.begin(), jpg.end() - 2);
  const std::string no_eoi_error = decode_error([&] { decode_rgb(no_eoi, "t.jpg"); });
  EXPECT_NE(no_eoi_error.find("t.jpg: truncated JPEG: no end-of-image marker after the image data"), std::string::npos)
      << no_eoi_error;
  const Bytes cut(jpg.begin(), jpg.begin() + static_cast<std::ptrdiff_t>(jpg.size() * 2 / 3));
  EXPECT_NE(decode_error([&] { decode_rgb(cut, "cut.jpg"); }).find("cut.jpg: truncated JPEG: no end-of-image marker"),
            std::string::npos);
  // Cut inside its image data but ending in an end marker: libjpeg meets the
  // marker early and warns, which fails the decode.
  Bytes cut_marked = cut;
  cut_marked.push_back(0xFF);
  cut_marked.push_back(JPEG_EOI);
  const std::string marked_error = decode_error([&] { decode_rgb(cut_marked, "cut.jpg"); });
  EXPECT_NE(marked_error.find("cut.jpg: corrupt or truncated jpeg: decoding failed"), std::string::npos)
      << marked_error;
  // Cut inside its header (a DQT segment): libjpeg's error, not a crash.
  const Bytes head(jpg.begin(), jpg.begin() + 30);
  EXPECT_NE(decode_error([&] { decode_rgb(head, "head.jpg"); }), "");
}

}  // namespace
}  // namespace gtbuild
