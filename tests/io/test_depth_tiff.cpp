// Float depth (issue 21): 32-bit float TIFF in metres, accepted wherever a
// 16-bit depth PNG is (depth/, filtered/, raw/); 0 and NaN are undefined.
#include <gtest/gtest.h>
#include <tiffio.h>

#include <cmath>
#include <limits>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/frame_loader.hpp"
#include "gtbuild/io/image_io.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::TempDir;
namespace fs = std::filesystem;

/// A depth image whose values are not multiples of a millimetre.
DepthImage odd_depth(int w, int h) {
  DepthImage d(w, h, 0.0f);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) d(u, v) = 0.5f + 0.0001234f * static_cast<float>(u * 7 + v * 13);
  return d;
}

TEST(DepthTiff, FloatMetresRoundTripExactly) {
  DepthImage d = odd_depth(37, 23);
  d(3, 4) = std::numeric_limits<float>::quiet_NaN();
  d(5, 6) = 0.0f;
  const Bytes tiff = encode_depth_tiff(d);
  const ImageHeader h = read_image_header(tiff, "d.tif");
  EXPECT_EQ(h.format, "tiff");
  EXPECT_EQ(h.width, 37);
  EXPECT_EQ(h.height, 23);
  EXPECT_EQ(h.bit_depth, 32);
  const DepthImage back = decode_depth(tiff, 0.001, "d.tif");
  ASSERT_TRUE(back.same_size(d));
  for (int v = 0; v < 23; ++v)
    for (int u = 0; u < 37; ++u) {
      if ((u == 3 && v == 4) || (u == 5 && v == 6))
        EXPECT_EQ(back(u, v), 0.0f) << "NaN and 0 are undefined";
      else
        EXPECT_EQ(back(u, v), d(u, v));
    }
}

/// A TIFF written by libtiff directly: `bits`-bit samples of `format`, strips or tiles.
Bytes libtiff_file(const fs::path& file, int w, int h, int bits, int format, bool tiled, int channels = 1) {
  TIFF* t = TIFFOpen(file.c_str(), "w");
  TIFFSetField(t, TIFFTAG_IMAGEWIDTH, w);
  TIFFSetField(t, TIFFTAG_IMAGELENGTH, h);
  TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, channels);
  TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, bits);
  TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, format);
  TIFFSetField(t, TIFFTAG_PHOTOMETRIC, channels == 1 ? PHOTOMETRIC_MINISBLACK : PHOTOMETRIC_RGB);
  TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(t, TIFFTAG_COMPRESSION, COMPRESSION_LZW);
  const int bpp = bits / 8 * channels;
  auto value = [&](int u, int v, std::uint8_t* out) {
    if (bits == 32) {
      const float z = 1.0f + 0.001f * static_cast<float>(u + 100 * v);
      std::memcpy(out, &z, 4);
    } else if (bits == 16) {
      const std::uint16_t z = static_cast<std::uint16_t>(1000 + u + 100 * v);
      std::memcpy(out, &z, 2);
    } else {
      std::memset(out, 7, static_cast<std::size_t>(bpp));
    }
  };
  if (tiled) {
    TIFFSetField(t, TIFFTAG_TILEWIDTH, 16);
    TIFFSetField(t, TIFFTAG_TILELENGTH, 16);
    std::vector<std::uint8_t> tile(16 * 16 * static_cast<std::size_t>(bpp), 0);
    for (int y = 0; y < h; y += 16)
      for (int x = 0; x < w; x += 16) {
        for (int r = 0; r < 16; ++r)
          for (int c = 0; c < 16; ++c)
            if (x + c < w && y + r < h) value(x + c, y + r, &tile[static_cast<std::size_t>((r * 16 + c) * bpp)]);
        TIFFWriteTile(t, tile.data(), static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y), 0, 0);
      }
  } else {
    std::vector<std::uint8_t> row(static_cast<std::size_t>(w * bpp));
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) value(u, v, &row[static_cast<std::size_t>(u * bpp)]);
      TIFFWriteScanline(t, row.data(), static_cast<std::uint32_t>(v), 0);
    }
  }
  TIFFClose(t);
  return read_file(file);
}

TEST(DepthTiff, StripsTilesAnd16Bit) {
  TempDir t;
  for (bool tiled : {false, true}) {
    const DepthImage f =
        decode_depth(libtiff_file(t / "f.tif", 40, 35, 32, SAMPLEFORMAT_IEEEFP, tiled), 0.001, "f.tif");
    ASSERT_TRUE(f.same_size(40, 35));
    EXPECT_EQ(f(39, 34), 1.0f + 0.001f * static_cast<float>(39 + 3400)) << "tiled " << tiled;
    EXPECT_EQ(f(17, 2), 1.0f + 0.001f * static_cast<float>(17 + 200));
    // 16-bit unsigned: × depth_scale, like a PNG.
    const DepthImage s = decode_depth(libtiff_file(t / "s.tif", 40, 35, 16, SAMPLEFORMAT_UINT, tiled), 0.0005, "s.tif");
    EXPECT_EQ(s(39, 34), static_cast<float>((1000 + 39 + 3400) * 0.0005));
  }
}

std::string error_of(const Bytes& b) {
  try {
    decode_depth(b, 0.001, "/data/depth/0001.tif");
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/data/depth/0001.tif");
    return e.reason();
  }
  ADD_FAILURE() << "accepted";
  return "";
}

TEST(DepthTiff, BadFilesAreNamedWithTheReason) {
  TempDir t;
  EXPECT_NE(error_of(libtiff_file(t / "a.tif", 8, 8, 8, SAMPLEFORMAT_UINT, false)).find("32-bit float"),
            std::string::npos);
  EXPECT_NE(error_of(libtiff_file(t / "b.tif", 8, 8, 32, SAMPLEFORMAT_IEEEFP, false, 3)).find("one channel"),
            std::string::npos);
  DepthImage neg = odd_depth(8, 8);
  neg(2, 5) = -0.5f;
  EXPECT_NE(error_of(encode_depth_tiff(neg)).find("pixel (2, 5)"), std::string::npos);
  DepthImage inf = odd_depth(8, 8);
  inf(1, 1) = std::numeric_limits<float>::infinity();
  EXPECT_NE(error_of(encode_depth_tiff(inf)).find("pixel (1, 1)"), std::string::npos);
  Bytes cut = encode_depth_tiff(odd_depth(64, 64));
  cut.resize(cut.size() / 2);
  EXPECT_NE(error_of(cut).find("TIFF"), std::string::npos);
  Bytes header_only = {'I', 'I', 42, 0, 8, 0, 0, 0};
  EXPECT_NE(error_of(header_only).find("TIFF"), std::string::npos);
}

TEST(DepthTiff, AcceptedWhereverPngIs) {
  // The same scene as 16-bit PNG (millimetres) and as float TIFF of the same
  // values: depth/, filtered/ and raw/ decode to the same metres.
  TempDir t;
  std::vector<DepthImage> frames = {test::flat(24, 18, 1.5f), test::flat(24, 18, 1.5f)};
  test::paint(frames[1], 4, 4, 12, 10, 1.25f);
  for (DepthImage& d : frames)
    for (std::size_t i = 0; i < d.size(); ++i) d[i] = static_cast<float>(std::lround(d[i] / 0.001) * 0.001);
  for (const char* form : {"depth", "filtered", "raw"}) {
    const std::string seq = std::string("seq_") + form;  // not "depth": that would make png/ a sequence
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const std::string stem = "000" + std::to_string(k);
      test::write_depth(t / "png" / seq / "depth" / (stem + ".png"), frames[k]);
      write_file_atomic(t / "tif" / seq / "depth" / (stem + ".tif"), encode_depth_tiff(frames[k]));
      if (std::string(form) == "filtered") {
        test::write_depth(t / "png" / seq / "filtered" / (stem + ".png"), frames[k]);
        write_file_atomic(t / "tif" / seq / "filtered" / (stem + ".tiff"), encode_depth_tiff(frames[k]));
      }
      if (std::string(form) == "raw")
        for (int n = 0; n < 3; ++n) {
          test::write_depth(t / "png" / seq / "raw" / stem / (std::to_string(n) + ".png"), frames[k]);
          write_file_atomic(t / "tif" / seq / "raw" / stem / (std::to_string(n) + ".tif"),
                            encode_depth_tiff(frames[k]));
        }
    }
  }
  const Discovery png = discover_dataset(t / "png"), tif = discover_dataset(t / "tif");
  ASSERT_EQ(png.sequences.size(), 3u);
  ASSERT_EQ(tif.sequences.size(), 3u) << (tif.failures.empty() ? "" : tif.failures[0].message);
  for (std::size_t s = 0; s < 3; ++s)
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const Frame a = load_frame(png.sequences[s], k, FilterConfig{});
      const Frame b = load_frame(tif.sequences[s], k, FilterConfig{});
      EXPECT_EQ(a.depth_source, b.depth_source);
      EXPECT_EQ(a.depth, b.depth) << tif.sequences[s].id << " frame " << k;
    }
  EXPECT_EQ(tif.sequences[1].frames[0].filtered->extension(), ".tiff");
}

TEST(DepthTiff, AnUnexpectedFileNamesBothAcceptedForms) {
  TempDir t;
  test::write_depth(t / "seq/depth/0000.png", test::flat(8, 8, 1.0f));
  test::write_text(t / "seq/depth/0001.exr", "x");
  const Discovery d = discover_dataset(t.path());
  ASSERT_EQ(d.failures.size(), 1u);
  EXPECT_NE(d.failures[0].message.find("PNG or TIFF"), std::string::npos) << d.failures[0].message;
}

}  // namespace
}  // namespace gtbuild
