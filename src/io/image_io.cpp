// PNG through libpng, JPEG through libjpeg(-turbo), directly: the same
// libraries and the same calls as OpenCV's imgcodecs made before (which also
// links GDAL, GDCM, TIFF, WebP, OpenEXR... ~140 shared libraries that every
// start of the program loaded: docs/performance.md, "Start-up"). The encoders
// make the bytes OpenCV's made, the decoders the pixels OpenCV's decoded
// (tests/io/test_image_codecs.cpp checks both against OpenCV).
//
// libpng and libjpeg report errors by longjmp: the functions that call them
// hold no object with a destructor, and no C++ exception crosses their frames.
#include "gtbuild/io/image_io.hpp"

#include <libdeflate.h>
#include <png.h>
#include <tiffio.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include <jerror.h>
#include <jpeglib.h>  // after <cstdio>: it uses FILE and size_t

#include "gtbuild/config/errors.hpp"

namespace gtbuild {
namespace {

/// The 8 bytes every PNG starts with.
constexpr std::uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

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

/// The budget of `limits` (Input.MaxPixels, Input.MaxImageMiB), from the header alone.
void check_budget(const ImageHeader& h, const std::string& file, const InputConfig* limits) {
  if (!limits) return;
  const long long pixels = static_cast<long long>(h.width) * h.height;
  const std::string size = std::to_string(h.width) + "x" + std::to_string(h.height);
  if (pixels > limits->max_pixels)
    throw InputError(file, "image of " + size + " = " + std::to_string(pixels) + " pixels exceeds Input.MaxPixels = " +
                               std::to_string(limits->max_pixels) + " (refused before decoding; raise it with --set)");
  const long long bytes = pixels * h.channels * ((h.bit_depth + 7) / 8);
  if (bytes > (static_cast<long long>(limits->max_image_mib) << 20))
    throw InputError(file, "decoding the " + size + " image takes " + std::to_string((bytes + (1 << 20) - 1) >> 20) +
                               " MiB (" + std::to_string(h.channels) + " channels of " + std::to_string(h.bit_depth) +
                               " bits), more than Input.MaxImageMiB = " + std::to_string(limits->max_image_mib) +
                               " (refused before decoding)");
}

/// Whether the JPEG in `b` has its end-of-image marker after its first scan:
/// a file cut short has none (libjpeg decodes it anyway, filling the rest grey).
bool jpeg_complete(const Bytes& b) {
  std::size_t i = 2;
  while (i + 4 <= b.size()) {
    if (b[i] != 0xFF) return false;
    const std::uint8_t m = b[i + 1];
    if (m == 0xFF || m == 0xD8 || (m >= 0xD0 && m <= 0xD7) || m == 0x01) {
      i += m == 0xFF ? 1 : 2;
      continue;
    }
    if (m == 0xD9) return false;  // end of image before any scan
    if (m == 0xDA) break;         // start of scan: entropy-coded data follows
    i += 2 + be16(b.data() + i + 2);
  }
  // In entropy-coded data an 0xFF is followed by 0x00 or a restart marker: FF D9 is the end marker.
  for (std::size_t k = i; k + 1 < b.size(); ++k)
    if (b[k] == 0xFF && b[k + 1] == 0xD9) return true;
  return false;
}

// ------------------------------------------------------------ PNG decoding

constexpr std::size_t kCodecMessage = 160;  ///< bytes kept of a libpng / libjpeg error message

struct PngSource {
  const std::uint8_t* data;
  std::size_t size;
  std::size_t pos;
  char message[kCodecMessage];
};

void png_read_bytes(png_structp png, png_bytep out, png_size_t n) {
  auto* s = static_cast<PngSource*>(png_get_io_ptr(png));
  if (n > s->size - s->pos) png_error(png, "PNG input buffer is incomplete");
  std::memcpy(out, s->data + s->pos, n);
  s->pos += n;
}
void png_keep_error(png_structp png, png_const_charp message) {
  auto* s = static_cast<PngSource*>(png_get_error_ptr(png));
  std::snprintf(s->message, sizeof s->message, "%s", message);
  png_longjmp(png, 1);
}
void png_no_warning(png_structp, png_const_charp) {}  // OpenCV let libpng print them; they change nothing

enum class PngLayout {
  grey16,  ///< one 16-bit channel, native byte order
  grey8,   ///< one 8-bit channel
  rgb8,    ///< packed RGB: grey replicated, palette expanded, alpha dropped
};

/// Called after row `v` is complete (all passes read), with the row as libpng wrote it.
using PngRowDone = void (*)(void* context, int v);

/// Decodes `bytes` into `rows[0..height)` in `layout`; `done` (if any) after
/// each row. With an interlaced image every row is complete only after the
/// last pass: then `done` runs for all rows at the end. False on a libpng
/// error (its message in source.message) or when the decoded rows do not
/// have `row_bytes` bytes.
bool png_decode_rows(PngSource& source, PngLayout layout, png_uint_32 width, png_uint_32 height, png_bytep* rows,
                     std::size_t row_bytes, PngRowDone done, void* context) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &source, png_keep_error, png_no_warning);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, &source, png_read_bytes);
  png_read_info(png, info);
  const png_byte colour = png_get_color_type(png, info);
  const int depth = png_get_bit_depth(png, info);
  if (png_get_image_width(png, info) != width || png_get_image_height(png, info) != height)
    png_error(png, "decoded size differs from the header");
  // The transformations OpenCV's PngDecoder asked for, for the layouts we use.
  if (depth == 16 && layout != PngLayout::grey16) png_error(png, "16-bit data where 8-bit was expected");
  if (depth == 16) png_set_swap(png);  // PNG is big-endian
  if (layout == PngLayout::rgb8) {
    if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
    if ((colour & PNG_COLOR_MASK_COLOR) == 0) png_set_gray_to_rgb(png);
    png_set_strip_alpha(png);  // also the alpha a palette's tRNS expands to
  } else if ((colour & PNG_COLOR_MASK_COLOR) != 0 || (colour & PNG_COLOR_MASK_ALPHA) != 0) {
    png_error(png, "colour where one grey channel was expected");
  }
  const int passes = png_set_interlace_handling(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != row_bytes) png_error(png, "decoded row size differs from the header");
  if (passes == 1) {
    for (png_uint_32 v = 0; v < height; ++v) {
      png_read_row(png, rows[v], nullptr);
      if (done) done(context, static_cast<int>(v));
    }
  } else {
    png_read_image(png, rows);
    if (done)
      for (png_uint_32 v = 0; v < height; ++v) done(context, static_cast<int>(v));
  }
  png_read_end(png, nullptr);  // the chunks after the image data, to IEND (a cut file fails here too)
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

/// libdeflate's (de)compressor of one call, freed on every path.
using Inflater = std::unique_ptr<libdeflate_decompressor, void (*)(libdeflate_decompressor*)>;
using Deflater = std::unique_ptr<libdeflate_compressor, void (*)(libdeflate_compressor*)>;

/// Undoes the row filter `filter` of `row` (`n` bytes, `bpp` bytes a pixel) in
/// place, `prior` the previous row unfiltered (zeros for the first). False for
/// a filter type PNG does not define.
bool unfilter_row(std::uint8_t filter, std::uint8_t* row, const std::uint8_t* prior, std::size_t n, std::size_t bpp) {
  switch (filter) {
    case 0:  // None
      return true;
    case 1:  // Sub: one running sum per byte of a pixel (no reload of what was just stored)
      if (bpp == 3) {
        std::uint8_t r = 0, g = 0, b = 0;
        for (std::size_t i = 0; i + 3 <= n; i += 3) {
          row[i] = r = static_cast<std::uint8_t>(row[i] + r);
          row[i + 1] = g = static_cast<std::uint8_t>(row[i + 1] + g);
          row[i + 2] = b = static_cast<std::uint8_t>(row[i + 2] + b);
        }
      } else if (bpp == 2) {
        std::uint8_t hi = 0, lo = 0;
        for (std::size_t i = 0; i + 2 <= n; i += 2) {
          row[i] = hi = static_cast<std::uint8_t>(row[i] + hi);
          row[i + 1] = lo = static_cast<std::uint8_t>(row[i + 1] + lo);
        }
      } else {
        for (std::size_t i = bpp; i < n; ++i) row[i] = static_cast<std::uint8_t>(row[i] + row[i - bpp]);
      }
      return true;
    case 2:  // Up
      for (std::size_t i = 0; i < n; ++i) row[i] = static_cast<std::uint8_t>(row[i] + prior[i]);
      return true;
    case 3:  // Average
      for (std::size_t i = 0; i < n; ++i) {
        const unsigned left = i >= bpp ? row[i - bpp] : 0u;
        row[i] = static_cast<std::uint8_t>(row[i] + ((left + prior[i]) >> 1));
      }
      return true;
    case 4:  // Paeth
      for (std::size_t i = 0; i < n; ++i) {
        const int a = i >= bpp ? row[i - bpp] : 0, b = prior[i], c = i >= bpp ? prior[i - bpp] : 0;
        const int pa = std::abs(b - c), pb = std::abs(a - c), pc = std::abs(a + b - 2 * c);
        const int pred = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
        row[i] = static_cast<std::uint8_t>(row[i] + pred);
      }
      return true;
    default:
      return false;
  }
}

/// The plain PNGs of recorders and of gtbuild itself decoded with libdeflate's
/// inflate, which is 2-3x zlib's (docs/performance.md, "PNG through libdeflate"): not
/// interlaced, in the very layout asked for (16-bit grey, 8-bit grey, 8-bit
/// RGB), no palette, every chunk's CRC right, the image data one zlib stream
/// (its Adler-32 checked) of exactly the filtered rows' size. False, having
/// written nothing `done` was called for, for anything else: libpng then
/// decodes it with its own checks, conversions and messages.
bool png_decode_plain(const Bytes& b, PngLayout layout, png_uint_32 width, png_uint_32 height, png_bytep* rows,
                      std::size_t row_bytes, PngRowDone done, void* context) {
  const std::size_t size = b.size();
  if (size < 8 + 25 || std::memcmp(b.data(), kPngSignature, 8) != 0 || std::memcmp(b.data() + 12, "IHDR", 4) != 0 ||
      be32(b.data() + 8) != 13)
    return false;
  const std::uint8_t* ihdr = b.data() + 16;
  const int depth = ihdr[8], colour = ihdr[9];
  const bool wanted = layout == PngLayout::grey16  ? depth == 16 && colour == 0
                      : layout == PngLayout::grey8 ? depth == 8 && colour == 0
                                                   : depth == 8 && colour == 2;
  if (!wanted || be32(ihdr) != width || be32(ihdr + 4) != height || ihdr[10] != 0 || ihdr[11] != 0 || ihdr[12] != 0)
    return false;
  const std::size_t bpp = layout == PngLayout::grey16 ? 2 : layout == PngLayout::grey8 ? 1 : 3;
  if (row_bytes != bpp * width) return false;

  // libpng's limits of a chunk's length (png_check_chunk_length): the image
  // data's size plus zlib's overhead for IDAT, PNG_USER_CHUNK_MALLOC_MAX for
  // the others. A longer chunk is libpng's to refuse.
  const std::size_t filtered_size = (row_bytes + 1) * height;
  const std::size_t overhead_factor = std::min<std::size_t>(row_bytes + 1, 32566);
  const std::size_t idat_limit =
      std::min<std::size_t>(filtered_size + 6 + 5 * (filtered_size / overhead_factor + 1), 0x7fffffffu);
#ifdef PNG_USER_CHUNK_MALLOC_MAX
  constexpr std::size_t kOtherLimit = PNG_USER_CHUNK_MALLOC_MAX;
#else
  constexpr std::size_t kOtherLimit = 8000000;
#endif
  const auto is_letter = [](std::uint8_t c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); };

  // The chunks: each name and CRC checked, the IDAT chunks' data gathered (one chunk: used where it is).
  const std::uint8_t* stream = nullptr;
  std::size_t stream_size = 0;
  std::vector<std::uint8_t> gathered;
  bool idat_seen = false, idat_ended = false, iend = false;
  for (std::size_t pos = 8; !iend;) {
    if (size - pos < 12) return false;
    const std::uint32_t len = be32(b.data() + pos);
    if (len > 0x7fffffffu || size - pos - 12 < len) return false;
    const std::uint8_t* type = b.data() + pos + 4;
    if (!is_letter(type[0]) || !is_letter(type[1]) || !is_letter(type[2]) || !is_letter(type[3])) return false;
    const bool is_idat = std::memcmp(type, "IDAT", 4) == 0;
    if (len > (is_idat ? idat_limit : kOtherLimit)) return false;
    if (libdeflate_crc32(0, type, 4 + std::size_t{len}) != be32(type + 4 + len)) return false;
    if (is_idat) {
      if (idat_ended) return false;  // image data in two runs of chunks
      if (!idat_seen) {
        stream = type + 4;
        stream_size = len;
      } else {
        if (gathered.empty()) gathered.assign(stream, stream + stream_size);
        gathered.insert(gathered.end(), type + 4, type + 4 + len);
      }
      idat_seen = true;
    } else {
      idat_ended = idat_seen;
      if (std::memcmp(type, "IEND", 4) == 0) {
        if (len != 0) return false;
        iend = true;
      } else if (pos > 8 && (type[0] & 0x20) == 0) {
        return false;  // a critical chunk (PLTE, or one PNG does not define): libpng's to judge
      }
    }
    pos += 12 + std::size_t{len};
  }
  if (!idat_seen) return false;
  if (!gathered.empty()) {
    stream = gathered.data();
    stream_size = gathered.size();
  }

  const std::size_t filtered_row = row_bytes + 1;
  std::vector<std::uint8_t> pixels(filtered_size);  // with the compressed data gathered: the decoding's extra memory
  const Inflater inflater(libdeflate_alloc_decompressor(), libdeflate_free_decompressor);
  if (!inflater) return false;
  if (libdeflate_zlib_decompress(inflater.get(), stream, stream_size, pixels.data(), pixels.size(), nullptr) !=
      LIBDEFLATE_SUCCESS)
    return false;
  // Every row's filter type first, so that a bad one falls back before any row was handed on.
  for (png_uint_32 v = 0; v < height; ++v)
    if (pixels[v * filtered_row] > 4) return false;
  const std::vector<std::uint8_t> zeros(row_bytes, 0);
  for (png_uint_32 v = 0; v < height; ++v) {
    std::uint8_t* row = pixels.data() + v * filtered_row + 1;
    unfilter_row(row[-1], row, v == 0 ? zeros.data() : row - filtered_row, row_bytes, bpp);
    if (layout == PngLayout::grey16) {
      std::uint8_t* out = rows[v];
      for (std::size_t i = 0; i < row_bytes; i += 2) {  // PNG is big-endian
        out[i] = row[i + 1];
        out[i + 1] = row[i];
      }
    } else {
      std::memcpy(rows[v], row, row_bytes);
    }
    if (done) done(context, static_cast<int>(v));
  }
  return true;
}

/// Decodes the PNG of header `h` into `rows`; throws InputError(file) on failure.
void decode_png(const Bytes& bytes, const std::string& file, const ImageHeader& h, PngLayout layout,
                std::vector<png_bytep>& rows, std::size_t row_bytes, PngRowDone done = nullptr,
                void* context = nullptr) {
  if (png_decode_plain(bytes, layout, static_cast<png_uint_32>(h.width), static_cast<png_uint_32>(h.height),
                       rows.data(), row_bytes, done, context))
    return;
  PngSource source{bytes.data(), bytes.size(), 0, {}};
  if (!png_decode_rows(source, layout, static_cast<png_uint_32>(h.width), static_cast<png_uint_32>(h.height),
                       rows.data(), row_bytes, done, context))
    throw InputError(file, "corrupt or truncated png: decoding failed (" +
                               std::string(source.message[0] ? source.message : "libpng: out of memory") + ")");
}

template <class T>
std::vector<png_bytep> row_pointers(Image<T>& image) {
  std::vector<png_bytep> rows(static_cast<std::size_t>(image.height()));
  for (int v = 0; v < image.height(); ++v)
    rows[static_cast<std::size_t>(v)] = reinterpret_cast<png_bytep>(image.row(v));
  return rows;
}

/// Depth rows: libpng writes the 16-bit units into the first half of each
/// float row; they become metres in place, from the right (the float at u
/// covers the units at 2u and 2u + 1, which are converted by then).
struct DepthRows {
  DepthImage* image;
  double scale;
};
void depth_row_done(void* context, int v) {
  auto* c = static_cast<DepthRows*>(context);
  float* row = c->image->row(v);
  const auto* units = reinterpret_cast<const unsigned char*>(row);
  for (int u = c->image->width() - 1; u >= 0; --u) {
    std::uint16_t d;
    std::memcpy(&d, units + 2 * static_cast<std::size_t>(u), sizeof d);
    row[u] = static_cast<float>(d * c->scale);
  }
}

/// 8-bit label rows widened to 16 bits in place, from the right.
void label8_row_done(void* context, int v) {
  auto* image = static_cast<LabelImage*>(context);
  std::uint16_t* row = image->row(v);
  const auto* bytes = reinterpret_cast<const unsigned char*>(row);
  for (int u = image->width() - 1; u >= 0; --u) row[u] = bytes[u];
}

// ------------------------------------------------------------ JPEG decoding

struct JpegErrors {
  jpeg_error_mgr pub;
  std::jmp_buf jump;
  char message[kCodecMessage];  ///< the error, or the first warning about the image data
  bool damaged;                 ///< libjpeg warned that image data is missing or corrupt
};
void jpeg_keep_error(j_common_ptr cinfo) {
  auto* e = reinterpret_cast<JpegErrors*>(cinfo->err);
  char text[JMSG_LENGTH_MAX] = {};
  (*cinfo->err->format_message)(cinfo, text);
  std::snprintf(e->message, sizeof e->message, "%s", text);
  std::longjmp(e->jump, 1);
}
/// libjpeg's warnings: those that mean the image data is cut or corrupt (it
/// then decodes grey or garbage for the rest) make the decode fail; the
/// others (extraneous bytes between markers...) change nothing. None is
/// printed.
void jpeg_keep_warning(j_common_ptr cinfo, int level) {
  if (level >= 0) return;  // trace messages
  auto* e = reinterpret_cast<JpegErrors*>(cinfo->err);
  const int code = cinfo->err->msg_code;
  if (e->damaged ||
      (code != JWRN_HIT_MARKER && code != JWRN_JPEG_EOF && code != JWRN_HUFF_BAD_CODE && code != JWRN_MUST_RESYNC))
    return;
  e->damaged = true;
  char text[JMSG_LENGTH_MAX] = {};
  (*cinfo->err->format_message)(cinfo, text);
  std::snprintf(e->message, sizeof e->message, "%s", text);
}

/// The whole file is in memory: a source that never suspends. At the end of
/// the data it hands libjpeg an EOI marker: a file cut inside its image data
/// then makes the decoder warn (JWRN_HIT_MARKER), one that only lacks its
/// final EOI decodes completely.
void jpeg_init_source(j_decompress_ptr) {}
boolean jpeg_fill_input(j_decompress_ptr cinfo) {
  static const JOCTET kEoi[2] = {0xFF, JPEG_EOI};
  cinfo->src->next_input_byte = kEoi;
  cinfo->src->bytes_in_buffer = 2;
  return TRUE;
}
void jpeg_skip_input(j_decompress_ptr cinfo, long count) {
  jpeg_source_mgr* s = cinfo->src;
  if (count <= 0) return;
  if (static_cast<std::size_t>(count) > s->bytes_in_buffer) {
    jpeg_fill_input(cinfo);
    return;
  }
  s->next_input_byte += count;
  s->bytes_in_buffer -= static_cast<std::size_t>(count);
}
void jpeg_term_source(j_decompress_ptr) {}

/// OpenCV's CMYK (Adobe: inverted) to RGB.
void cmyk_to_rgb(const JSAMPLE* cmyk, Rgb* out, int width) {
  for (int u = 0; u < width; ++u, cmyk += 4) {
    const int k = cmyk[3];
    out[u] = {static_cast<std::uint8_t>(k - ((255 - cmyk[0]) * k >> 8)),
              static_cast<std::uint8_t>(k - ((255 - cmyk[1]) * k >> 8)),
              static_cast<std::uint8_t>(k - ((255 - cmyk[2]) * k >> 8))};
  }
}

enum class JpegResult { ok, failed, size };

/// Decodes a JPEG of `width` x `height` into `out` (RGB; grey replicated;
/// CMYK/YCCK converted as OpenCV did). libjpeg's defaults (islow DCT, fancy
/// upsampling) as OpenCV used them. `scanline` holds width x 4 samples.
JpegResult jpeg_decode_rows(const Bytes& bytes, RgbImage& out, JSAMPLE* scanline, JpegErrors& errors) {
  jpeg_decompress_struct cinfo;
  jpeg_source_mgr source;
  cinfo.err = jpeg_std_error(&errors.pub);
  errors.pub.error_exit = jpeg_keep_error;
  errors.pub.emit_message = jpeg_keep_warning;
  if (setjmp(errors.jump)) {
    jpeg_destroy_decompress(&cinfo);
    return JpegResult::failed;
  }
  jpeg_create_decompress(&cinfo);
  source.next_input_byte = bytes.data();
  source.bytes_in_buffer = bytes.size();
  source.init_source = jpeg_init_source;
  source.fill_input_buffer = jpeg_fill_input;
  source.skip_input_data = jpeg_skip_input;
  source.resync_to_restart = jpeg_resync_to_restart;
  source.term_source = jpeg_term_source;
  cinfo.src = &source;
  jpeg_read_header(&cinfo, TRUE);
  if (cinfo.image_width != static_cast<JDIMENSION>(out.width()) ||
      cinfo.image_height != static_cast<JDIMENSION>(out.height())) {
    jpeg_destroy_decompress(&cinfo);
    return JpegResult::size;
  }
  const bool cmyk = cinfo.num_components == 4;
  const bool grey = cinfo.num_components == 1;
  cinfo.out_color_space = cmyk ? JCS_CMYK : grey ? JCS_GRAYSCALE : JCS_RGB;
  jpeg_start_decompress(&cinfo);
  const int w = out.width();
  while (cinfo.output_scanline < cinfo.output_height) {
    const int v = static_cast<int>(cinfo.output_scanline);
    Rgb* row = out.row(v);
    JSAMPROW target = cmyk || grey ? scanline : reinterpret_cast<JSAMPROW>(row);
    if (jpeg_read_scanlines(&cinfo, &target, 1) != 1) break;
    if (cmyk) {
      cmyk_to_rgb(scanline, row, w);
    } else if (grey) {
      for (int u = 0; u < w; ++u) row[u] = {scanline[u], scanline[u], scanline[u]};
    }
  }
  const bool complete = cinfo.output_scanline == cinfo.output_height;
  if (complete) jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  return complete && !errors.damaged ? JpegResult::ok : JpegResult::failed;
}

RgbImage decode_jpeg(const Bytes& bytes, const std::string& file, const ImageHeader& h) {
  if (h.channels != 1 && h.channels != 3 && h.channels != 4)
    throw InputError(file, "colour image with " + std::to_string(h.channels) + " channels");
  RgbImage out(h.width, h.height);
  std::vector<JSAMPLE> scanline(static_cast<std::size_t>(h.width) * 4);
  JpegErrors errors{};
  switch (jpeg_decode_rows(bytes, out, scanline.data(), errors)) {
    case JpegResult::ok:
      return out;
    case JpegResult::size:
      throw InputError(file, "decoded size differs from the header");
    case JpegResult::failed:
      break;
  }
  throw InputError(file, "corrupt or truncated jpeg: decoding failed (" +
                             std::string(errors.message[0] ? errors.message : "the image data ends early") + ")");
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
// libtiff's messages are printf formats with their arguments (the attribute
// lets the compiler check vsnprintf's use of them).
__attribute__((format(printf, 4, 0))) int tiff_error(TIFF*, void* user, const char* module, const char* fmt,
                                                     va_list ap) {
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
  if (b.empty()) throw InputError(file, "empty file");
  if (b.size() >= 8 && std::memcmp(b.data(), kPngSignature, 8) == 0) return png_header(b, file);
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return jpeg_header(b, file);
  if (is_tiff(b)) {
    TiffMemory m;
    m.in = &b;
    const TiffPtr t = tiff_open(m, "rm", file);
    return tiff_layout(t.get(), file).header;
  }
  throw InputError(file, "not a PNG, JPEG or TIFF file");
}

DepthImage decode_depth_tiff(const Bytes& bytes, double depth_scale, const std::string& file,
                             const InputConfig* limits) {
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
  check_budget(h, file, limits);  // before the image is allocated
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

DepthImage decode_depth(const Bytes& bytes, double depth_scale, const std::string& file, const InputConfig* limits) {
  if (is_tiff(bytes)) return decode_depth_tiff(bytes, depth_scale, file, limits);
  return decode_depth_png(bytes, depth_scale, file, limits);
}

DepthImage decode_depth_png(const Bytes& bytes, double depth_scale, const std::string& file,
                            const InputConfig* limits) {
  const ImageHeader h = read_image_header(bytes, file);
  if (h.format != "png") throw InputError(file, "depth must be a PNG, got " + h.format);
  if (h.channels != 1)
    throw InputError(file, "depth must have one channel, got " + std::to_string(h.channels) + " channels");
  if (h.bit_depth != 16) throw InputError(file, "depth must be 16-bit, got " + std::to_string(h.bit_depth) + "-bit");
  check_dimensions(h, file);
  check_budget(h, file, limits);  // before the image is allocated
  DepthImage d(h.width, h.height, 0.0f);
  std::vector<png_bytep> rows = row_pointers(d);
  DepthRows context{&d, depth_scale};
  decode_png(bytes, file, h, PngLayout::grey16, rows, 2 * static_cast<std::size_t>(h.width), depth_row_done, &context);
  return d;
}

RgbImage decode_rgb(const Bytes& bytes, const std::string& file, const InputConfig* limits) {
  const ImageHeader h = read_image_header(bytes, file);
  if (h.bit_depth != 8)
    throw InputError(file, "colour image must be 8-bit, got " + std::to_string(h.bit_depth) + "-bit");
  check_dimensions(h, file);
  check_budget(h, file, limits);  // before the image is allocated
  if (h.format == "jpeg") {
    if (!jpeg_complete(bytes))
      throw InputError(file, "truncated JPEG: no end-of-image marker after the image data (copy the file again)");
    return decode_jpeg(bytes, file, h);
  }
  RgbImage out(h.width, h.height);
  std::vector<png_bytep> rows = row_pointers(out);
  decode_png(bytes, file, h, PngLayout::rgb8, rows, 3 * static_cast<std::size_t>(h.width));
  return out;
}

LabelImage decode_label_png(const Bytes& bytes, const std::string& file) {
  const ImageHeader h = read_image_header(bytes, file);
  if (h.format != "png") throw InputError(file, "labels must be a PNG");
  if (h.channels != 1) throw InputError(file, "labels must have one channel, got " + std::to_string(h.channels));
  if (h.bit_depth != 16 && h.bit_depth != 8)
    throw InputError(file, "labels must be 8- or 16-bit, got " + std::to_string(h.bit_depth) + "-bit");
  check_dimensions(h, file);
  LabelImage out(h.width, h.height, 0);
  std::vector<png_bytep> rows = row_pointers(out);
  if (h.bit_depth == 16)
    decode_png(bytes, file, h, PngLayout::grey16, rows, 2 * static_cast<std::size_t>(h.width));
  else
    decode_png(bytes, file, h, PngLayout::grey8, rows, static_cast<std::size_t>(h.width), label8_row_done, &out);
  return out;
}

std::optional<std::vector<std::uint8_t>> decode_plain_png(const Bytes& png) {
  if (png.size() < 8 + 25 || std::memcmp(png.data() + 12, "IHDR", 4) != 0) return std::nullopt;
  const std::uint32_t w = be32(png.data() + 16), h = be32(png.data() + 20);
  const int depth = png[24], colour = png[25];
  const PngLayout layout = depth == 16 ? PngLayout::grey16 : colour == 2 ? PngLayout::rgb8 : PngLayout::grey8;
  if (w == 0 || h == 0 || w > static_cast<std::uint32_t>(kMaxImageSide) ||
      h > static_cast<std::uint32_t>(kMaxImageSide) || static_cast<long long>(w) * h > kMaxImagePixels)
    return std::nullopt;
  const std::size_t row_bytes = std::size_t{w} * (layout == PngLayout::grey16 ? 2 : layout == PngLayout::rgb8 ? 3 : 1);
  std::vector<std::uint8_t> samples(row_bytes * h);
  std::vector<png_bytep> rows(h);
  for (std::uint32_t v = 0; v < h; ++v) rows[v] = samples.data() + v * row_bytes;
  if (!png_decode_plain(png, layout, w, h, rows.data(), row_bytes, nullptr, nullptr)) return std::nullopt;
  return samples;
}

// ------------------------------------------------------------ PNG encoding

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

/// How a PNG is compressed.
struct PngSettings {
  int level;     ///< zlib level
  int strategy;  ///< zlib strategy
  int filters;   ///< libpng row filters (PNG_FILTER_*), 0: libpng's default (adaptive)
};

/// OpenCV's PngEncoder settings: its speed setting when no level is asked for
/// (level 1 here: zlib's fastest level, the SUB row filter, the RLE
/// strategy); an explicit level keeps libpng's adaptive filters with zlib's
/// default strategy. Level 1 (the default) is that speed setting: an explicit
/// level makes libpng try all five row filters on every row, for label and
/// cluster images 4x the time for larger files, for overlays 1.6x the time
/// for 25% smaller files (docs/performance.md, "PNG encoding").
PngSettings opencv_png_settings(int compression) {
  if (compression == 1) return {Z_BEST_SPEED, Z_RLE, PNG_FILTER_SUB};
  return {compression < 0 ? 0 : compression > 9 ? 9 : compression, Z_DEFAULT_STRATEGY, 0};
}

/// One PNG of `height` rows of `row(v)`; libpng's error path is a longjmp back
/// here, so no object with a destructor lives in this function (the caller
/// owns `out` and `rows`). `colour`: PNG_COLOR_TYPE_GRAY or _RGB; 16-bit
/// samples in native order. False on error.
bool write_png(png_uint_32 width, png_uint_32 height, int bit_depth, int colour, const png_bytep* rows,
               const PngSettings& s, Bytes* out) {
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
  if (s.filters != 0) png_set_filter(png, PNG_FILTER_TYPE_BASE, s.filters);
  png_set_compression_level(png, s.level);
  png_set_compression_strategy(png, s.strategy);
  png_set_IHDR(png, info, width, height, bit_depth, colour, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (bit_depth == 16) png_set_swap(png);  // native little-endian samples to PNG's big-endian
  png_write_image(png, const_cast<png_bytepp>(rows));
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return true;
}

void put_be32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

/// Appends one PNG chunk: length, type, data, CRC-32 of type and data.
void put_chunk(Bytes& out, const char (&type)[5], const std::uint8_t* data, std::size_t size) {
  const std::size_t at = out.size();
  out.resize(at + 12 + size);
  put_be32(out.data() + at, static_cast<std::uint32_t>(size));
  std::memcpy(out.data() + at + 4, type, 4);
  if (size > 0) std::memcpy(out.data() + at + 8, data, size);
  put_be32(out.data() + at + 8 + size, libdeflate_crc32(0, out.data() + at + 4, 4 + size));
}

/// libpng's default limit of a side (1,000,000 px, what libpng-based readers
/// accept; gtbuild's own decoders accept 16,384): gtbuild's own writers write
/// nothing larger.
constexpr int kPngMaxSide = 1'000'000;

/// A whole PNG of one zlib stream: signature, IHDR, the stream in IDAT chunks
/// of at most `idat_bytes`, IEND.
Bytes png_file(int width, int height, int bit_depth, int colour, const std::uint8_t* stream, std::size_t size,
               std::size_t idat_bytes) {
  if (idat_bytes == 0) throw std::logic_error("png_file: IDAT chunks of 0 bytes");
  std::uint8_t ihdr[13];
  put_be32(ihdr, static_cast<std::uint32_t>(width));
  put_be32(ihdr + 4, static_cast<std::uint32_t>(height));
  ihdr[8] = static_cast<std::uint8_t>(bit_depth);
  ihdr[9] = static_cast<std::uint8_t>(colour);
  ihdr[10] = 0;  // compression: deflate
  ihdr[11] = 0;  // filter method 0
  ihdr[12] = 0;  // not interlaced
  Bytes out;
  out.reserve(sizeof kPngSignature + 25 + size + 12 * (size / idat_bytes + 2));
  out.insert(out.end(), kPngSignature, kPngSignature + sizeof kPngSignature);
  put_chunk(out, "IHDR", ihdr, sizeof ihdr);
  for (std::size_t at = 0; at < size; at += idat_bytes)
    put_chunk(out, "IDAT", stream + at, std::min(idat_bytes, size - at));
  put_chunk(out, "IEND", nullptr, 0);
  return out;
}

/// Level 1's bytes written without libpng: the SUB filter on every row and
/// zlib's level 1 with the RLE strategy over the filtered rows, in IDAT chunks
/// of 8,192 bytes (libpng's default buffer) - the bytes libpng writes with
/// these settings (ImageCodecs.PngEncodersMakeOpenCVsBytesAtEveryLevel), in
/// about half its time: the byte swap and the filter are one pass that g++
/// vectorises (libpng filters byte by byte), and the zlib stream's Adler-32 is
/// libdeflate's (zlib's own was 12% of the encoding): zlib deflates raw
/// (windowBits -15), gtbuild writes the zlib header and trailer
/// (docs/performance.md, "Label PNGs without libpng"). Only for images of more
/// than 16,384 filtered bytes: below that libpng narrows zlib's window to the
/// image and writes another header (png_deflate_claim); those stay libpng's.
constexpr std::size_t kLibpngIdatBytes = 8192;
constexpr std::size_t kLibpngSmallImage = 16384;

template <class T>
Bytes encode_sub_rle_png(const Image<T>& image, int bit_depth, int colour) {
  constexpr std::size_t bpp = sizeof(T);  // bytes per pixel: 1 (grey), 2 (16-bit grey), 3 (RGB)
  static_assert(bpp >= 1 && bpp <= 3);
  const std::size_t stride = static_cast<std::size_t>(image.width()) * bpp;
  const std::size_t rows = static_cast<std::size_t>(image.height());
  const std::size_t size = (stride + 1) * rows;
  const std::unique_ptr<std::uint8_t[]> filtered(new std::uint8_t[size]);  // each byte written below
  std::vector<std::uint16_t> be(bpp == 2 ? stride / 2 : 0);                // one row's SUB in file order (bpp 2)
  for (std::size_t v = 0; v < rows; ++v) {
    std::uint8_t* dst = filtered.get() + v * (stride + 1);
    // SUB: each byte minus the byte one pixel to its left; none in a column
    // of one pixel (libpng drops SUB there, png_write_start_row).
    dst[0] = image.width() == 1 ? 0 : 1;
    ++dst;
    const T* row = image.row(static_cast<int>(v));
    if constexpr (bpp == 2) {
      // 16-bit samples, big-endian in the file: of x and its left neighbour
      // y, the bytes (hi x - hi y, lo x - lo y), stored as the native word
      // (lo << 8) | hi; lo x - lo y is the low byte of x - y.
      be[0] = static_cast<std::uint16_t>((std::uint32_t{row[0]} << 8) | (row[0] >> 8));
      for (std::size_t u = 1; u < be.size(); ++u) {
        const std::uint32_t x = row[u], y = row[u - 1];  // unsigned: x - y wraps, no negative shifted
        be[u] = static_cast<std::uint16_t>(((x - y) << 8) | (((x >> 8) - (y >> 8)) & 0xFFu));
      }
      std::memcpy(dst, be.data(), stride);
    } else {
      const std::uint8_t* src = reinterpret_cast<const std::uint8_t*>(row);
      for (std::size_t i = 0; i < bpp && i < stride; ++i) dst[i] = src[i];
      for (std::size_t i = bpp; i < stride; ++i) dst[i] = static_cast<std::uint8_t>(src[i] - src[i - bpp]);
    }
  }
  z_stream zs{};
  if (deflateInit2(&zs, Z_BEST_SPEED, Z_DEFLATED, -15, 8, Z_RLE) != Z_OK)
    throw std::runtime_error("PNG encoding failed: out of memory (zlib)");
  const std::unique_ptr<z_stream, int (*)(z_stream*)> end(&zs, deflateEnd);
  // The zlib stream: header (window 32 KiB, level flags 0 as zlib writes for
  // level 1), the raw deflate, the Adler-32 of the filtered rows. Label images
  // deflate to about 1% of their size: the buffer starts at 1/16 and grows.
  std::vector<std::uint8_t> stream(std::max<std::size_t>(size / 16, 4096));
  stream[0] = 0x78;
  stream[1] = 0x01;
  zs.next_in = filtered.get();
  zs.avail_in = static_cast<uInt>(size);
  for (;;) {
    zs.next_out = stream.data() + 2 + zs.total_out;
    zs.avail_out = static_cast<uInt>(stream.size() - 6 - zs.total_out);
    const int z = deflate(&zs, Z_FINISH);
    if (z == Z_STREAM_END) break;
    if (z != Z_OK && z != Z_BUF_ERROR) throw std::runtime_error("PNG encoding failed (zlib)");
    stream.resize(stream.size() * 2);
  }
  const std::size_t packed = 2 + zs.total_out;
  put_be32(stream.data() + packed, libdeflate_adler32(1, filtered.get(), size));
  return png_file(image.width(), image.height(), bit_depth, colour, stream.data(), packed + 4, kLibpngIdatBytes);
}

template <class T>
Bytes encode_png(const Image<T>& image, int bit_depth, int colour, const PngSettings& s) {
  if (image.empty()) throw std::runtime_error("PNG encoding failed: empty image");
  if (s.level == Z_BEST_SPEED && s.strategy == Z_RLE && s.filters == PNG_FILTER_SUB &&
      (static_cast<std::size_t>(image.width()) * sizeof(T) + 1) * static_cast<std::size_t>(image.height()) >
          kLibpngSmallImage &&
      image.width() <= kPngMaxSide && image.height() <= kPngMaxSide &&  // larger: libpng's error
      image.size() * sizeof(T) < (std::size_t{1} << 31))                // zlib counts input in 32 bits
    return encode_sub_rle_png(image, bit_depth, colour);
  std::vector<png_bytep> rows(static_cast<std::size_t>(image.height()));
  for (int v = 0; v < image.height(); ++v)
    rows[static_cast<std::size_t>(v)] = reinterpret_cast<png_bytep>(const_cast<T*>(image.row(v)));
  Bytes out;
  out.reserve(image.size() * sizeof(T) / 2);
  if (!write_png(static_cast<png_uint_32>(image.width()), static_cast<png_uint_32>(image.height()), bit_depth, colour,
                 rows.data(), s, &out))
    throw std::runtime_error("PNG encoding failed (libpng)");
  return out;
}
}  // namespace

Bytes encode_label_png(const LabelImage& labels, int compression) {
  return encode_png(labels, 16, PNG_COLOR_TYPE_GRAY, opencv_png_settings(compression));
}

Bytes encode_grey8_png(const Image<std::uint8_t>& grey, int compression) {
  return encode_png(grey, 8, PNG_COLOR_TYPE_GRAY, opencv_png_settings(compression));
}

Bytes encode_depth_png(const DepthImage& depth, double depth_scale, int compression) {
  Image<std::uint16_t> units(depth.width(), depth.height());
  for (int v = 0; v < depth.height(); ++v) {
    const float* src = depth.row(v);
    std::uint16_t* dst = units.row(v);
    for (int u = 0; u < depth.width(); ++u) {
      const double d = std::round(static_cast<double>(src[u]) / depth_scale);
      dst[u] = d <= 0.0 ? 0 : d >= 65535.0 ? 65535 : static_cast<std::uint16_t>(d);
    }
  }
  return encode_png(units, 16, PNG_COLOR_TYPE_GRAY, opencv_png_settings(compression));
}

Bytes encode_rgb_png(const RgbImage& rgb, int compression) {
  return encode_png(rgb, 8, PNG_COLOR_TYPE_RGB, opencv_png_settings(compression));
}

Bytes encode_picture_png(const RgbImage& rgb, int compression) {
  if (compression != 1) return encode_rgb_png(rgb, compression);
  // Level 1: the rows unfiltered, deflated whole by libdeflate's fastest
  // level, in one IDAT chunk: for these greyed photographs 1.9-2.4x faster
  // than zlib's level 1 with its filtered strategy (through libpng, before)
  // and 9% smaller (docs/performance.md, "PNG through libdeflate"). The chunks are the
  // PNG standard's: signature, IHDR, IDAT, IEND.
  if (rgb.empty()) throw std::runtime_error("PNG encoding failed: empty image");
  // A larger picture would be written but could not be read back.
  if (rgb.width() > kPngMaxSide || rgb.height() > kPngMaxSide)
    throw std::runtime_error("PNG encoding failed: " + std::to_string(rgb.width()) + "x" +
                             std::to_string(rgb.height()) + " is larger than PNG readers accept (1,000,000 px a side)");
  const std::size_t stride = static_cast<std::size_t>(rgb.width()) * 3;
  const std::size_t rows = static_cast<std::size_t>(rgb.height());
  std::vector<std::uint8_t> filtered((stride + 1) * rows);  // filter byte 0 (none), then the row
  for (std::size_t v = 0; v < rows; ++v) {
    std::uint8_t* dst = filtered.data() + v * (stride + 1);
    dst[0] = 0;
    std::memcpy(dst + 1, rgb.row(static_cast<int>(v)), stride);
  }
  const Deflater deflater(libdeflate_alloc_compressor(1), libdeflate_free_compressor);
  if (!deflater) throw std::runtime_error("PNG encoding failed: out of memory (libdeflate)");
  std::vector<std::uint8_t> idat(libdeflate_zlib_compress_bound(deflater.get(), filtered.size()));
  const std::size_t packed =
      libdeflate_zlib_compress(deflater.get(), filtered.data(), filtered.size(), idat.data(), idat.size());
  if (packed == 0 || packed > 0x7fffffffu) throw std::runtime_error("PNG encoding failed (libdeflate)");
  return png_file(rgb.width(), rgb.height(), 8, 2 /* RGB */, idat.data(), packed, packed);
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

// ------------------------------------------------------------ JPEG encoding

namespace {
struct JpegSink {
  jpeg_destination_mgr pub;
  Bytes* out;
  JOCTET buffer[4096];
};
void jpeg_init_sink(j_compress_ptr cinfo) {
  auto* s = reinterpret_cast<JpegSink*>(cinfo->dest);
  s->pub.next_output_byte = s->buffer;
  s->pub.free_in_buffer = sizeof s->buffer;
}
/// Appends a chunk; false when out of memory (then the caller's longjmp).
bool append_chunk(JpegSink* s, std::size_t n) {
  try {
    s->out->insert(s->out->end(), s->buffer, s->buffer + n);
  } catch (...) {
    return false;
  }
  return true;
}
boolean jpeg_empty_sink(j_compress_ptr cinfo) {
  auto* s = reinterpret_cast<JpegSink*>(cinfo->dest);
  if (!append_chunk(s, sizeof s->buffer)) ERREXIT(cinfo, JERR_OUT_OF_MEMORY);
  s->pub.next_output_byte = s->buffer;
  s->pub.free_in_buffer = sizeof s->buffer;
  return TRUE;
}
void jpeg_term_sink(j_compress_ptr cinfo) {
  auto* s = reinterpret_cast<JpegSink*>(cinfo->dest);
  if (!append_chunk(s, sizeof s->buffer - s->pub.free_in_buffer)) ERREXIT(cinfo, JERR_OUT_OF_MEMORY);
}

/// OpenCV's JpegEncoder with only a quality given: libjpeg's defaults
/// (4:2:0, islow DCT, standard Huffman tables, JFIF header), baseline
/// quantisation tables. False on error.
bool write_jpeg(const RgbImage& rgb, int quality, JpegSink& sink, JpegErrors& errors) {
  jpeg_compress_struct cinfo;
  cinfo.err = jpeg_std_error(&errors.pub);
  errors.pub.error_exit = jpeg_keep_error;
  errors.pub.emit_message = jpeg_keep_warning;
  if (setjmp(errors.jump)) {
    jpeg_destroy_compress(&cinfo);
    return false;
  }
  jpeg_create_compress(&cinfo);
  sink.pub.init_destination = jpeg_init_sink;
  sink.pub.empty_output_buffer = jpeg_empty_sink;
  sink.pub.term_destination = jpeg_term_sink;
  cinfo.dest = &sink.pub;
  cinfo.image_width = static_cast<JDIMENSION>(rgb.width());
  cinfo.image_height = static_cast<JDIMENSION>(rgb.height());
  cinfo.input_components = 3;
  cinfo.in_color_space = JCS_RGB;
  jpeg_set_defaults(&cinfo);
  cinfo.restart_interval = 0;
  jpeg_set_quality(&cinfo, quality < 0 ? 0 : quality > 100 ? 100 : quality, TRUE);
  jpeg_start_compress(&cinfo, TRUE);
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = reinterpret_cast<JSAMPROW>(const_cast<Rgb*>(rgb.row(static_cast<int>(cinfo.next_scanline))));
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  return true;
}
}  // namespace

Bytes encode_rgb_jpeg(const RgbImage& rgb, int quality) {
  if (rgb.empty()) throw std::runtime_error("JPEG encoding failed: empty image");
  Bytes out;
  JpegSink sink{};
  sink.out = &out;
  JpegErrors errors{};
  if (!write_jpeg(rgb, quality, sink, errors))
    throw std::runtime_error(std::string("JPEG encoding failed: ") + errors.message);
  return out;
}

}  // namespace gtbuild
