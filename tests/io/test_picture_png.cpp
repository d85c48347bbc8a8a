// encode_picture_png (the overlays): gtbuild's own chunks around libdeflate
// at level 1, libpng at the other levels. Both must decode to the very pixels
// given, by gtbuild's decoder and by OpenCV's; a picture PNG readers refuse
// must end in an exception, not a file.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <stdexcept>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/image_io.hpp"

namespace gtbuild {
namespace {

RgbImage random_picture(int w, int h, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255), flat(0, 3);
  RgbImage img(w, h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      // Runs of one colour (as in an overlay) and noise (the greyed photo).
      if (u > 0 && flat(rng) != 0)
        img(u, v) = img(u - 1, v);
      else
        img(u, v) = {static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng)),
                     static_cast<std::uint8_t>(byte(rng))};
    }
  return img;
}

TEST(PicturePng, DecodesToThePixelsGivenAtEveryLevel) {
  const RgbImage img = random_picture(123, 45, 3);
  for (const int level : {1, 2, 6, 9}) {
    const Bytes png = encode_picture_png(img, level);
    ASSERT_GT(png.size(), 8u);
    EXPECT_EQ(png[1], 'P') << "level " << level;
    const RgbImage back = decode_rgb(png, "picture.png");
    ASSERT_EQ(back.width(), img.width());
    ASSERT_EQ(back.height(), img.height());
    EXPECT_TRUE(std::equal(img.data(), img.data() + img.size(), back.data())) << "level " << level;
  }
}

TEST(PicturePng, OpenCvDecodesLevelOneToThePixelsGiven) {
  for (const auto& [w, h] : {std::pair{1, 1}, std::pair{640, 48}, std::pair{97, 301}}) {
    SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h));
    const RgbImage img = random_picture(w, h, static_cast<std::uint32_t>(w + h));
    const Bytes png = encode_picture_png(img, 1);
    const cv::Mat bgr = cv::imdecode(
        cv::Mat(1, static_cast<int>(png.size()), CV_8UC1, const_cast<std::uint8_t*>(png.data())), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(bgr.type(), CV_8UC3);
    ASSERT_EQ(bgr.cols, w);
    ASSERT_EQ(bgr.rows, h);
    int differ = 0;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const cv::Vec3b p = bgr.at<cv::Vec3b>(v, u);
        const Rgb q = img(u, v);
        differ += p[2] != q.r || p[1] != q.g || p[0] != q.b;
      }
    EXPECT_EQ(differ, 0);
  }
}

TEST(PicturePng, ADamagedChunkFailsItsCrc) {
  const Bytes png = encode_picture_png(random_picture(64, 48, 5), 1);
  ASSERT_NO_THROW(decode_rgb(png, "picture.png"));
  ASSERT_TRUE(decode_plain_png(png).has_value());
  Bytes damaged = png;
  damaged[8 + 25 + 8 + 10] ^= 0x01;                     // a byte of the IDAT data (after the signature and IHDR)
  EXPECT_FALSE(decode_plain_png(damaged).has_value());  // not plain: libpng's to refuse
  EXPECT_THROW(decode_rgb(damaged, "picture.png"), InputError);
  Bytes header = png;
  header[8 + 8 + 3] ^= 0x01;  // the width in IHDR: its CRC no longer matches
  EXPECT_FALSE(decode_plain_png(header).has_value());
  EXPECT_THROW(decode_rgb(header, "picture.png"), InputError);
}

TEST(PicturePng, SameImageSameBytes) {
  const RgbImage img = random_picture(64, 48, 9);
  EXPECT_EQ(encode_picture_png(img, 1), encode_picture_png(img, 1));
}

TEST(PicturePng, PicturesReadersRefuseAreNotWritten) {
  for (const int level : {1, 2}) {
    EXPECT_THROW(encode_picture_png(RgbImage(), level), std::runtime_error);
    // Wider than PNG readers' default limit (1,000,000 px): refused at level 1,
    // and at the other levels png_set_IHDR fails and longjmps back into the encoder.
    EXPECT_THROW(encode_picture_png(RgbImage(1'000'001, 1), level), std::runtime_error);
    EXPECT_THROW(encode_picture_png(RgbImage(1, 1'000'001), level), std::runtime_error);
    // The same for the other encoders (gtbuild writes level 1 above 16 kB of rows itself).
    EXPECT_THROW(encode_label_png(LabelImage(1'000'001, 1), level), std::runtime_error);
    EXPECT_THROW(encode_label_png(LabelImage(1, 1'000'001), level), std::runtime_error);
    EXPECT_THROW(encode_grey8_png(Image<std::uint8_t>(1'000'001, 1), level), std::runtime_error);
    EXPECT_THROW(encode_rgb_png(RgbImage(1, 1'000'001), level), std::runtime_error);
  }
}

}  // namespace
}  // namespace gtbuild
