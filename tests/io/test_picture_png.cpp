// encode_picture_png (the overlays): libpng directly at level 1, OpenCV at the
// other levels. Both must decode to the very pixels given; libpng's error path
// (a longjmp back into the encoder) must end in an exception, not a crash.
#include <gtest/gtest.h>

#include <random>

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

TEST(PicturePng, SameImageSameBytes) {
  const RgbImage img = random_picture(64, 48, 9);
  EXPECT_EQ(encode_picture_png(img, 1), encode_picture_png(img, 1));
}

TEST(PicturePng, LibpngErrorsBecomeExceptions) {
  EXPECT_THROW(encode_picture_png(RgbImage(), 1), std::runtime_error);
  // Wider than libpng's default limit (1,000,000 px): png_set_IHDR fails and
  // longjmps back into the encoder.
  EXPECT_THROW(encode_picture_png(RgbImage(1'000'001, 1), 1), std::runtime_error);
}

}  // namespace
}  // namespace gtbuild
