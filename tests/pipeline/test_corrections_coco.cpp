// parse_annotator_coco (corrections.hpp): an annotator's COCO export read
// back as corrected label images, on hand-made documents whose right answer
// is written out: RLE compressed and not, polygons in COCO's continuous
// coordinates, images matched by name, labels by category name, the frame's k.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/rle.hpp"
#include "gtbuild/pipeline/corrections.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using ::testing::HasSubstr;
using json = nlohmann::json;

constexpr int kW = 12, kH = 8;

struct Task {
  std::vector<TaskImage> images{{"s~0003", "s", "0003", 4, kW, kH, {}}};
  std::map<std::string, const TaskImage*> by_name;
  std::map<std::string, LabelImage> shown;
  Task() {
    by_name[images[0].name] = &images[0];
    LabelImage l(kW, kH, 1);
    for (int v = 0; v < 3; ++v)
      for (int u = 0; u < 3; ++u) l(u, v) = 2;  // object 2 top left
    l(11, 7) = 0;                               // a pixel without depth
    shown[images[0].name] = l;
  }
  std::map<std::string, LabelImage> parse(const json& doc) const {
    return parse_annotator_coco(doc.dump(), "cvat.json", by_name, shown);
  }
};

json document(const json& annotations, const std::string& file_name = "images/s~0003.jpg") {
  return json{{"images", {{{"id", 7}, {"file_name", file_name}, {"width", kW}, {"height", kH}}}},
              {"categories", {{{"id", 1}, {"name", "object 3"}}, {{"id", 2}, {"name", "object 2"}}}},
              {"annotations", annotations}};
}

/// The runs of the rectangle [u0, u1) x [v0, v1) in a kW x kH image.
std::vector<std::uint32_t> rect_runs(int u0, int v0, int u1, int v1) {
  Mask m(kW, kH, 0);
  for (int v = v0; v < v1; ++v)
    for (int u = u0; u < u1; ++u) m(u, v) = 1;
  return mask_runs(m);
}

LabelImage expected(const std::vector<std::tuple<int, int, int, int, std::uint16_t>>& rects) {
  LabelImage l(kW, kH, 1);
  l(11, 7) = 0;
  for (const auto& [u0, v0, u1, v1, label] : rects)
    for (int v = v0; v < v1; ++v)
      for (int u = u0; u < u1; ++u) l(u, v) = label;
  return l;
}

std::vector<std::string> pixels(const LabelImage& l) { return test::label_rows(l); }

TEST(AnnotatorCoco, PolygonsCoverThePixelsWhoseCentresAreInside) {
  const Task t;
  // A rectangle from (5, 3) to (10, 7) in continuous coordinates: columns 5..9, rows 3..6.
  const auto out = t.parse(
      document({{{"id", 1}, {"image_id", 7}, {"category_id", 1}, {"segmentation", {{5, 3, 10, 3, 10, 7, 5, 7}}}}}));
  ASSERT_EQ(out.size(), 1u);
  // Object 2, not in the annotations, is removed (background); object 3 is the rectangle.
  EXPECT_EQ(pixels(out.at("s~0003")), pixels(expected({{5, 3, 10, 7, 3}})));
}

TEST(AnnotatorCoco, CompressedAndUncompressedRleAgreeAndLaterObjectsOcclude) {
  const Task t;
  const json a = {{"id", 1},
                  {"image_id", 7},
                  {"category_id", 1},
                  {"segmentation", {{"size", {kH, kW}}, {"counts", rle_to_string(rect_runs(2, 2, 6, 5))}}}};
  const json b = {{"id", 2},
                  {"image_id", 7},
                  {"category_id", 2},
                  {"segmentation", {{"size", {kH, kW}}, {"counts", rect_runs(0, 0, 4, 4)}}}};
  // Object 2 overlaps object 3: the later object (3) is on top, whatever the order in the file.
  const auto out = t.parse(document({a, b}, "s~0003.png"));
  EXPECT_EQ(pixels(out.at("s~0003")), pixels(expected({{0, 0, 4, 4, 2}, {2, 2, 6, 5, 3}})));
}

TEST(AnnotatorCoco, AnImageWithoutAnnotationsHasItsObjectsRemoved) {
  const Task t;
  const auto out = t.parse(document(json::array()));
  EXPECT_EQ(pixels(out.at("s~0003")), pixels(expected({})));
}

TEST(AnnotatorCoco, NamedErrors) {
  const Task t;
  auto error = [&](const json& doc) {
    try {
      t.parse(doc);
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "cvat.json");
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error(document(json::array(), "other.png")),
              HasSubstr("images[0]: file_name \"other.png\" is not an image of the task"));
  json later = document({{{"id", 5}, {"image_id", 7}, {"category_id", 1}, {"segmentation", {{1, 1, 3, 1, 3, 3}}}}});
  later["categories"][0]["name"] = "object 5";
  EXPECT_THAT(error(later), HasSubstr("annotations[0] (id 5): object 5 does not exist in frame 0003 of s (k = 4"));
  json car = document({{{"id", 5}, {"image_id", 7}, {"category_id", 1}, {"segmentation", {{1, 1, 3, 1, 3, 3}}}}});
  car["categories"][0]["name"] = "car";
  EXPECT_THAT(error(car), HasSubstr("category 'car' is not a label of the task"));
  EXPECT_THAT(
      error(document(
          {{{"id", 5}, {"image_id", 7}, {"category_id", 1}, {"bbox", {1, 1, 2, 2}}, {"segmentation", json::array()}}})),
      HasSubstr("no mask (a box only?)"));
  EXPECT_THAT(error(document({{{"id", 5},
                               {"image_id", 7},
                               {"category_id", 1},
                               {"segmentation", {{"size", {kH, kW}}, {"counts", {10, 5}}}}}})),
              HasSubstr("the runs sum to 15 pixels, the image has 96"));
  EXPECT_THAT(
      error(document(
          {{{"id", 5}, {"image_id", 7}, {"category_id", 1}, {"segmentation", {{"size", {kW, kH}}, {"counts", "0"}}}}})),
      HasSubstr("an RLE mask of size [8, 12]"));
  EXPECT_THAT(
      error(document({{{"id", 5}, {"image_id", 7}, {"category_id", 1}, {"segmentation", {{1, 1, 30, 1, 3, 3}}}}})),
      HasSubstr("point (30, 1) is outside the 12x8 image"));
  EXPECT_THROW(parse_annotator_coco("{\"images\": [", "cvat.json", t.by_name, t.shown), InputError);
}

}  // namespace
}  // namespace gtbuild
