// PNG decoding and encoding on gtbuild's own images: gtbuild's codecs
// (src/io/image_io.cpp: plain PNGs inflated by libdeflate, the rest and the
// label encoding by libpng, the overlays deflated by libdeflate), libpng alone
// (gtbuild's codecs before libdeflate: BM_DecodeLibpng, BM_EncodeOverlayLibpng),
// libspng, and OpenCV's imgcodecs, one core. BM_DecodeOpenCV is main's
// (31d06e2) decoder: cv::imdecode and the copy into gtbuild's image. Use --benchmark_repetitions=N: each benchmark then
// also reports the fastest repetition ("_min"), the least disturbed figure on a shared machine. The times are CPU times
// of the one thread. The images: a synthetic sequence (`gtbuild synth`, 640x480, 8 frames with objects) and its build
// (`gtbuild build`): 16-bit depth and 8-bit colour inputs, 16-bit label and colour overlay outputs. Each benchmark goes
// over all the frames of a kind; the time is per image. Every decoder's pixels are checked against libpng's before
// timing, every encoder's output decoded and checked against its input (the program aborts otherwise).
//
//   build/bench/bench_png --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//   build/bench/bench_png --benchmark_filter=Decode
#include <benchmark/benchmark.h>
#include <png.h>
#include <spng.h>
#include <zlib.h>

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "gtbuild/io/image_io.hpp"
#include "gtbuild/pipeline/process.hpp"
#include "test_support.hpp"

namespace {
using namespace gtbuild;

struct Images {
  test::TempDir dir;
  std::vector<Bytes> depth, rgb, labels, overlays;  ///< the files
  std::vector<LabelImage> label_images;
  std::vector<RgbImage> overlay_images;

  Images() {
    const std::string bin = std::string("'") + GTBUILD_BINARY + "'";
    const std::string d = "'" + dir.path().string() + "'";
    const auto run = [](const std::string& cmd) {
      if (std::system(cmd.c_str()) != 0) {
        std::fprintf(stderr, "bench_png: failed: %s\n", cmd.c_str());
        std::exit(2);
      }
    };
    run(bin + " --quiet synth --out " + d + "/data --reference " + d + "/ref --seed 5 --sequences 1 --objects 8 " +
        "--raw-share 0 > /dev/null");
    run(bin + " --quiet build " + d + "/data --out " + d + "/out --set Motion.Action=warn --set Output.Report=false " +
        "--set Output.Coco=false > /dev/null");
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir.path())) {
      if (!e.is_regular_file() || e.path().extension() != ".png") continue;
      const std::string kind = e.path().parent_path().filename().string();
      const bool in_data = e.path().string().find("/data/") != std::string::npos;
      if (in_data && kind == "depth") depth.push_back(read_file(e.path()));
      if (in_data && kind == "rgb") rgb.push_back(read_file(e.path()));
      if (!in_data && kind == "labels") labels.push_back(read_file(e.path()));
      if (!in_data && kind == "overlay") overlays.push_back(read_file(e.path()));
    }
    if (depth.empty() || rgb.empty() || labels.empty() || overlays.empty()) {
      std::fprintf(stderr, "bench_png: no images made in %s\n", dir.path().c_str());
      std::exit(2);
    }
    for (const Bytes& b : labels) label_images.push_back(decode_label_png(b, "labels.png"));
    for (const Bytes& b : overlays) overlay_images.push_back(decode_rgb(b, "overlay.png"));
  }
};

Images& images() {
  static Images i;  // benchmark fixture: made once
  return i;
}

[[noreturn]] void die(const char* what) {
  std::fprintf(stderr, "bench_png: %s\n", what);
  std::abort();
}

// ------------------------------------------------------------ libspng

/// Decodes to `fmt` (SPNG_FMT_PNG: the PNG's own layout, host-endian 16-bit);
/// `flags` 0 (zlib's Adler-32 checked, as gtbuild's libpng decoder does) or
/// SPNG_CTX_IGNORE_ADLER32 (what skipping it would save).
std::vector<unsigned char> spng_decode(const Bytes& png, int fmt, int flags = 0) {
  spng_ctx* ctx = spng_ctx_new(flags);
  std::vector<unsigned char> out;
  std::size_t size = 0;
  if (spng_set_png_buffer(ctx, png.data(), png.size()) != 0 || spng_decoded_image_size(ctx, fmt, &size) != 0)
    die("spng header");
  out.resize(size);
  if (spng_decode_image(ctx, out.data(), out.size(), fmt, 0) != 0) die("spng decode");
  spng_ctx_free(ctx);
  return out;
}

Bytes spng_encode(const void* pixels, std::size_t size, int w, int h, int depth, int colour, int filter, int strategy) {
  spng_ctx* ctx = spng_ctx_new(SPNG_CTX_ENCODER);
  spng_set_option(ctx, SPNG_ENCODE_TO_BUFFER, 1);
  spng_set_option(ctx, SPNG_IMG_COMPRESSION_LEVEL, Z_BEST_SPEED);
  spng_set_option(ctx, SPNG_IMG_COMPRESSION_STRATEGY, strategy);
  spng_set_option(ctx, SPNG_FILTER_CHOICE, filter);
  spng_ihdr ihdr{};
  ihdr.width = static_cast<std::uint32_t>(w);
  ihdr.height = static_cast<std::uint32_t>(h);
  ihdr.bit_depth = static_cast<std::uint8_t>(depth);
  ihdr.color_type = static_cast<std::uint8_t>(colour);
  if (spng_set_ihdr(ctx, &ihdr) != 0) die("spng ihdr");
  if (spng_encode_image(ctx, pixels, size, SPNG_FMT_PNG, SPNG_ENCODE_FINALIZE) != 0) die("spng encode");
  std::size_t len = 0;
  int err = 0;
  auto* buf = static_cast<unsigned char*>(spng_get_png_buffer(ctx, &len, &err));
  if (!buf || err) die("spng buffer");
  Bytes out(buf, buf + len);
  std::free(buf);
  spng_ctx_free(ctx);
  return out;
}

// ------------------------------------------------------------ libpng alone

/// gtbuild's decoder before libdeflate: libpng row by row into `rows`
/// (16-bit swapped to host order), as src/io/image_io.cpp still does for the
/// PNGs that are not plain.
struct LibpngSource {
  const Bytes* b;
  std::size_t pos;
};
void libpng_read(png_structp png, png_bytep out, png_size_t n) {
  auto* s = static_cast<LibpngSource*>(png_get_io_ptr(png));
  if (n > s->b->size() - s->pos) png_error(png, "short");
  std::memcpy(out, s->b->data() + s->pos, n);
  s->pos += n;
}
bool libpng_decode_rows(const Bytes& b, std::uint8_t* const* rows) {
  LibpngSource src{&b, 0};
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, &src, libpng_read);
  png_read_info(png, info);
  if (png_get_bit_depth(png, info) == 16) png_set_swap(png);
  png_read_update_info(png, info);
  for (png_uint_32 v = 0; v < png_get_image_height(png, info); ++v) png_read_row(png, rows[v], nullptr);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

/// gtbuild's overlay encoder before libdeflate: libpng, zlib level 1, no row
/// filter, zlib's filtered strategy.
void libpng_append(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<Bytes*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}
void libpng_no_flush(png_structp) {}
/// libpng alone with gtbuild's settings of before: `rows` of `width` x
/// `height` samples, 8-bit RGB or 16-bit grey (native order, swapped).
bool libpng_encode(const png_bytep* rows, int width, int height, int bit_depth, int colour, int filter, int strategy,
                   Bytes* out) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, out, libpng_append, libpng_no_flush);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, filter);
  png_set_compression_level(png, Z_BEST_SPEED);
  png_set_compression_strategy(png, strategy);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), bit_depth, colour,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (bit_depth == 16) png_set_swap(png);
  png_write_image(png, const_cast<png_bytepp>(rows));
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return true;
}

template <class T>
std::vector<png_bytep> row_pointers(const Image<T>& image) {
  std::vector<png_bytep> rows(static_cast<std::size_t>(image.height()));
  for (int v = 0; v < image.height(); ++v)
    rows[static_cast<std::size_t>(v)] = reinterpret_cast<png_bytep>(const_cast<T*>(image.row(v)));
  return rows;
}

/// The overlays before libdeflate: no filter, zlib level 1, filtered strategy.
bool libpng_encode_picture(const RgbImage& rgb, Bytes* out) {
  return libpng_encode(row_pointers(rgb).data(), rgb.width(), rgb.height(), 8, PNG_COLOR_TYPE_RGB, PNG_FILTER_NONE,
                       Z_FILTERED, out);
}

/// The label PNGs before gtbuild wrote them itself: SUB filter, zlib level 1, RLE.
bool libpng_encode_labels(const LabelImage& labels, Bytes* out) {
  return libpng_encode(row_pointers(labels).data(), labels.width(), labels.height(), 16, PNG_COLOR_TYPE_GRAY,
                       PNG_FILTER_SUB, Z_RLE, out);
}

cv::Mat cv_decode(const Bytes& b) {
  const cv::Mat buf(1, static_cast<int>(b.size()), CV_8U, const_cast<std::uint8_t*>(b.data()));
  return cv::imdecode(buf, cv::IMREAD_UNCHANGED);
}

// ------------------------------------------------------------ checks (once, before timing)

void check_decoders() {
  static bool done = false;
  if (done) return;
  done = true;
  Images& im = images();
  for (const Bytes& b : im.depth) {
    const LabelImage ref = decode_label_png(b, "depth.png");  // the raw 16-bit units
    const auto s = spng_decode(b, SPNG_FMT_PNG);
    if (s.size() != ref.size() * 2 || std::memcmp(s.data(), ref.data(), s.size()) != 0) die("spng depth differs");
  }
  for (const Bytes& b : im.labels) {
    const LabelImage ref = decode_label_png(b, "labels.png");
    const auto s = spng_decode(b, SPNG_FMT_PNG);
    if (s.size() != ref.size() * 2 || std::memcmp(s.data(), ref.data(), s.size()) != 0) die("spng labels differ");
  }
  for (const std::vector<Bytes>* set : {&im.rgb, &im.overlays})
    for (const Bytes& b : *set) {
      const RgbImage ref = decode_rgb(b, "rgb.png");
      const auto s = spng_decode(b, SPNG_FMT_RGB8);
      if (s.size() != ref.size() * 3 || std::memcmp(s.data(), ref.data(), s.size()) != 0) die("spng colour differs");
    }
}

// ------------------------------------------------------------ decoding

enum Kind { kDepth, kRgb, kLabels, kOverlay };
const std::vector<Bytes>& files(Kind k) {
  Images& im = images();
  return k == kDepth ? im.depth : k == kRgb ? im.rgb : k == kLabels ? im.labels : im.overlays;
}

/// gtbuild's decoders (plain PNGs: libdeflate).
void BM_DecodeGtbuild(benchmark::State& st) {
  check_decoders();
  const Kind k = static_cast<Kind>(st.range(0));
  const std::vector<Bytes>& set = files(k);
  for (auto _ : st)
    for (const Bytes& b : set) {
      if (k == kDepth) benchmark::DoNotOptimize(decode_depth_png(b, 0.001, "d.png").data());
      if (k == kLabels) benchmark::DoNotOptimize(decode_label_png(b, "l.png").data());
      if (k == kRgb || k == kOverlay) benchmark::DoNotOptimize(decode_rgb(b, "c.png").data());
    }
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations() * set.size()));
  st.counters["images"] = static_cast<double>(set.size());
}

/// libpng alone, with gtbuild's conversions (depth to metres, RGB as it is).
void BM_DecodeLibpng(benchmark::State& st) {
  check_decoders();
  const Kind k = static_cast<Kind>(st.range(0));
  const std::vector<Bytes>& set = files(k);
  for (const Bytes& b : set) {  // the same pixels as gtbuild's decoder
    const bool colour = k == kRgb || k == kOverlay;
    const RgbImage c = colour ? decode_rgb(b, "c.png") : RgbImage();
    const LabelImage l = colour ? LabelImage() : decode_label_png(b, "l.png");
    std::vector<std::uint8_t> px(colour ? c.size() * 3 : l.size() * 2);
    const int w = colour ? c.width() : l.width(), h = colour ? c.height() : l.height();
    std::vector<std::uint8_t*> rows(static_cast<std::size_t>(h));
    for (int v = 0; v < h; ++v) rows[static_cast<std::size_t>(v)] = px.data() + v * w * (colour ? 3 : 2);
    if (!libpng_decode_rows(b, rows.data()) ||
        std::memcmp(px.data(), colour ? static_cast<const void*>(c.data()) : static_cast<const void*>(l.data()),
                    px.size()) != 0)
      die("libpng's pixels differ from gtbuild's decoder's");
  }
  for (auto _ : st)
    for (const Bytes& b : set) {
      const ImageHeader hd = read_image_header(b, "x.png");
      if (k == kDepth) {
        DepthImage d(hd.width, hd.height, 0.0f);
        std::vector<std::uint8_t*> rows(static_cast<std::size_t>(hd.height));
        for (int v = 0; v < hd.height; ++v)
          rows[static_cast<std::size_t>(v)] = reinterpret_cast<std::uint8_t*>(d.row(v));
        if (!libpng_decode_rows(b, rows.data())) die("libpng depth");
        for (int v = 0; v < hd.height; ++v) {  // the units to metres in place, from the right
          float* row = d.row(v);
          const auto* units = reinterpret_cast<const unsigned char*>(row);
          for (int u = hd.width - 1; u >= 0; --u) {
            std::uint16_t x;
            std::memcpy(&x, units + 2 * static_cast<std::size_t>(u), sizeof x);
            row[u] = static_cast<float>(x * 0.001);
          }
        }
        benchmark::DoNotOptimize(d.data());
      } else if (k == kLabels) {
        LabelImage l(hd.width, hd.height, 0);
        std::vector<std::uint8_t*> rows(static_cast<std::size_t>(hd.height));
        for (int v = 0; v < hd.height; ++v)
          rows[static_cast<std::size_t>(v)] = reinterpret_cast<std::uint8_t*>(l.row(v));
        if (!libpng_decode_rows(b, rows.data())) die("libpng labels");
        benchmark::DoNotOptimize(l.data());
      } else {
        RgbImage c(hd.width, hd.height);
        std::vector<std::uint8_t*> rows(static_cast<std::size_t>(hd.height));
        for (int v = 0; v < hd.height; ++v)
          rows[static_cast<std::size_t>(v)] = reinterpret_cast<std::uint8_t*>(c.row(v));
        if (!libpng_decode_rows(b, rows.data())) die("libpng colour");
        benchmark::DoNotOptimize(c.data());
      }
    }
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations() * set.size()));
  st.counters["images"] = static_cast<double>(set.size());
}

void BM_DecodeSpng(benchmark::State& st) {
  check_decoders();
  const Kind k = static_cast<Kind>(st.range(0));
  const int flags = st.range(1) ? SPNG_CTX_IGNORE_ADLER32 : 0;
  const std::vector<Bytes>& set = files(k);
  for (auto _ : st)
    for (const Bytes& b : set) {
      auto px = spng_decode(b, k == kRgb || k == kOverlay ? SPNG_FMT_RGB8 : SPNG_FMT_PNG, flags);
      if (k == kDepth) {  // to metres, as decode_depth_png does
        DepthImage d(static_cast<int>(px.size() / 2), 1);
        std::uint16_t u;
        for (std::size_t i = 0; i < d.size(); ++i) {
          std::memcpy(&u, px.data() + 2 * i, 2);
          d[i] = static_cast<float>(u * 0.001);
        }
        benchmark::DoNotOptimize(d.data());
      }
      benchmark::DoNotOptimize(px.data());
    }
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations() * set.size()));
  st.counters["images"] = static_cast<double>(set.size());
}

/// What main (31d06e2) did: cv::imdecode, then a copy into gtbuild's image.
void BM_DecodeOpenCV(benchmark::State& st) {
  const Kind k = static_cast<Kind>(st.range(0));
  const std::vector<Bytes>& set = files(k);
  for (auto _ : st)
    for (const Bytes& b : set) {
      const cv::Mat m = cv_decode(b);
      if (k == kDepth) {
        DepthImage d(m.cols, m.rows, 0.0f);
        for (int v = 0; v < m.rows; ++v) {
          const std::uint16_t* src = m.ptr<std::uint16_t>(v);
          float* dst = d.row(v);
          for (int u = 0; u < m.cols; ++u) dst[u] = static_cast<float>(src[u] * 0.001);
        }
        benchmark::DoNotOptimize(d.data());
      } else if (k == kLabels) {
        LabelImage l(m.cols, m.rows, 0);
        for (int v = 0; v < m.rows; ++v)
          std::memcpy(l.row(v), m.ptr<std::uint16_t>(v), sizeof(std::uint16_t) * static_cast<std::size_t>(m.cols));
        benchmark::DoNotOptimize(l.data());
      } else {
        RgbImage c(m.cols, m.rows);
        for (int v = 0; v < m.rows; ++v) {
          const std::uint8_t* src = m.ptr<std::uint8_t>(v);
          Rgb* dst = c.row(v);
          for (int u = 0; u < m.cols; ++u) dst[u] = {src[3 * u + 2], src[3 * u + 1], src[3 * u]};
        }
        benchmark::DoNotOptimize(c.data());
      }
    }
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations() * set.size()));
  st.counters["images"] = static_cast<double>(set.size());
}

double min_of(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

void kinds(benchmark::internal::Benchmark* b) {
  b->ArgNames({"kind"})->Arg(kDepth)->Arg(kRgb)->Arg(kLabels)->Arg(kOverlay)->Unit(benchmark::kMillisecond);
  b->ComputeStatistics("min", min_of);
}
void kinds_adler(benchmark::internal::Benchmark* b) {
  b->ArgNames({"kind", "ignore_adler"})->Unit(benchmark::kMillisecond);
  for (const int k : {kDepth, kRgb, kLabels, kOverlay})
    for (const int a : {0, 1}) b->Args({k, a});
  b->ComputeStatistics("min", min_of);
}
BENCHMARK(BM_DecodeGtbuild)->Apply(kinds);
BENCHMARK(BM_DecodeLibpng)->Apply(kinds);
BENCHMARK(BM_DecodeSpng)->Apply(kinds_adler);
BENCHMARK(BM_DecodeOpenCV)->Apply(kinds);

// ------------------------------------------------------------ encoding (level 1: gtbuild's default)

/// Times `encode` over `images`; counts the mean encoded size and the images.
template <class Img, class Encode>
void time_encoder(benchmark::State& st, const std::vector<Img>& images, Encode encode) {
  std::size_t bytes = 0;
  for (auto _ : st) {
    bytes = 0;
    for (const Img& image : images) bytes += encode(image).size();
  }
  st.counters["bytes"] = static_cast<double>(bytes) / static_cast<double>(images.size());
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations() * images.size()));
}

/// gtbuild's label encoder (its own filter and chunks, zlib's deflate).
void BM_EncodeLabelsGtbuild(benchmark::State& st) {
  time_encoder(st, images().label_images, [](const LabelImage& l) { return encode_label_png(l, 1); });
}
BENCHMARK(BM_EncodeLabelsGtbuild)->Unit(benchmark::kMillisecond)->ComputeStatistics("min", min_of);

/// The same with libpng alone (gtbuild's before): the same bytes, checked once.
void BM_EncodeLabelsLibpng(benchmark::State& st) {
  auto encode = [](const LabelImage& l) {
    Bytes png;
    png.reserve(l.size());  // as gtbuild's encoder did
    if (!libpng_encode_labels(l, &png)) die("libpng label encoding failed");
    return png;
  };
  for (const LabelImage& l : images().label_images)
    if (encode(l) != encode_label_png(l, 1)) die("libpng label encoding differs from gtbuild's");
  time_encoder(st, images().label_images, encode);
}
BENCHMARK(BM_EncodeLabelsLibpng)->Unit(benchmark::kMillisecond)->ComputeStatistics("min", min_of);

/// libspng with gtbuild's label settings (SUB filter, zlib level 1, RLE).
void BM_EncodeLabelsSpng(benchmark::State& st) {
  auto encode = [](const LabelImage& l) {
    return spng_encode(l.data(), l.size() * 2, l.width(), l.height(), 16, SPNG_COLOR_TYPE_GRAYSCALE,
                       SPNG_FILTER_CHOICE_SUB, Z_RLE);
  };
  for (const LabelImage& l : images().label_images)
    if (decode_label_png(encode(l), "spng.png") != l) die("spng label encoding does not decode to its labels");
  time_encoder(st, images().label_images, encode);
}
BENCHMARK(BM_EncodeLabelsSpng)->Unit(benchmark::kMillisecond)->ComputeStatistics("min", min_of);

/// gtbuild's overlay encoder (libdeflate).
void BM_EncodeOverlayGtbuild(benchmark::State& st) {
  time_encoder(st, images().overlay_images, [](const RgbImage& o) { return encode_picture_png(o, 1); });
}
BENCHMARK(BM_EncodeOverlayGtbuild)->Unit(benchmark::kMillisecond)->ComputeStatistics("min", min_of);

/// The same with libpng alone (gtbuild's before libdeflate).
void BM_EncodeOverlayLibpng(benchmark::State& st) {
  auto encode = [](const RgbImage& o) {
    Bytes png;
    png.reserve(o.size() * sizeof(Rgb) / 2);  // as gtbuild's encoder did
    if (!libpng_encode_picture(o, &png)) die("libpng overlay encoding failed");
    return png;
  };
  for (const RgbImage& o : images().overlay_images)
    if (decode_rgb(encode(o), "libpng.png") != o) die("libpng overlay encoding does not decode to its pixels");
  time_encoder(st, images().overlay_images, encode);
}
BENCHMARK(BM_EncodeOverlayLibpng)->Unit(benchmark::kMillisecond)->ComputeStatistics("min", min_of);

/// libspng with gtbuild's overlay settings (no filter, zlib level 1, filtered strategy).
void BM_EncodeOverlaySpng(benchmark::State& st) {
  auto encode = [](const RgbImage& o) {
    return spng_encode(o.data(), o.size() * 3, o.width(), o.height(), 8, SPNG_COLOR_TYPE_TRUECOLOR,
                       SPNG_FILTER_CHOICE_NONE, Z_FILTERED);
  };
  for (const RgbImage& o : images().overlay_images)
    if (decode_rgb(encode(o), "spng.png") != o) die("spng overlay encoding does not decode to its pixels");
  time_encoder(st, images().overlay_images, encode);
}
BENCHMARK(BM_EncodeOverlaySpng)->Unit(benchmark::kMillisecond)->ComputeStatistics("min", min_of);

void BM_EncodeLabelsOpenCV(benchmark::State& st) {
  Images& im = images();
  for (auto _ : st)
    for (const LabelImage& l : im.label_images) {
      std::vector<uchar> buf;
      cv::imencode(".png", cv::Mat(l.height(), l.width(), CV_16UC1, const_cast<std::uint16_t*>(l.data())), buf);
      benchmark::DoNotOptimize(buf.data());
    }
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations() * im.label_images.size()));
}
BENCHMARK(BM_EncodeLabelsOpenCV)->Unit(benchmark::kMillisecond)->ComputeStatistics("min", min_of);

}  // namespace

int main(int argc, char** argv) {
  // The allocator as gtbuild's main tunes it (as bench_outputs and
  // bench_pipeline do): without it every image buffer is faulted in afresh,
  // which on a VM with dear page faults made the overlay encoder (three
  // buffers per image) read 2.5x slower than in a build.
  tune_allocator_for_images();
  cv::setNumThreads(0);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
