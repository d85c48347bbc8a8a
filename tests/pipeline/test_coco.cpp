// coco.json: RLE masks checked with a decoder written here from the COCO
// specification (pycocotools maskApi rleFrString / rleDecode), separately from
// the encoder, against the label PNGs.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <random>

#include "coco_rle_reference.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "gtbuild/pipeline/coco.hpp"
#include "outputs_fixture.hpp"

namespace gtbuild {
namespace {

using test::decode_counts;

using json = nlohmann::json;
using test::TempDir;
namespace fs = std::filesystem;

// ---------------------------------------------------------------- the independent decoder

/// Run lengths (0s first) over the column-major order -> a row-major mask.
Mask decode_mask(const std::vector<long long>& counts, int height, int width) {
  Mask m(width, height, 0);
  long long pos = 0;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    if (counts[i] < 0) throw std::runtime_error("negative run");
    for (long long j = 0; j < counts[i]; ++j, ++pos) {
      if (pos >= static_cast<long long>(width) * height) throw std::runtime_error("runs exceed the image");
      if (i % 2 == 1) m(static_cast<int>(pos / height), static_cast<int>(pos % height)) = 1;
    }
  }
  if (pos != static_cast<long long>(width) * height) throw std::runtime_error("runs do not cover the image");
  return m;
}

// ---------------------------------------------------------------- the encoding

TEST(CocoRle, StringsOfHandDerivedCounts) {
  // Worked by hand from the specification: 0 -> '0'; 3 -> '3'; 100 = 3·32 + 4 ->
  // (4 | 0x20) + 48 = 'T', then 3 -> '3'; 16 has bit 0x10 set, so a second
  // group follows: (16 | 0x20) + 48 = '`', then '0'; the fourth count is sent
  // as 3 - 10 = -7 = ...11001 -> 25 + 48 = 'I'.
  EXPECT_EQ(rle_to_string({0, 3, 2}), "032");
  EXPECT_EQ(rle_to_string({100}), "T3");
  EXPECT_EQ(rle_to_string({16}), "`0");
  EXPECT_EQ(rle_to_string({5, 10, 5, 3}), "5:5I");
  EXPECT_EQ(decode_counts("5:5I"), (std::vector<long long>{5, 10, 5, 3}));
  EXPECT_EQ(decode_counts("T3"), (std::vector<long long>{100}));
}

TEST(CocoRle, RoundTripOfRandomCounts) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::uint32_t> len(0, 70000);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::uint32_t> c(1 + rng() % 40);
    for (auto& x : c) x = trial % 3 == 0 ? len(rng) % 40 : len(rng);
    const std::vector<long long> back = decode_counts(rle_to_string(c));
    ASSERT_EQ(back, std::vector<long long>(c.begin(), c.end()));
  }
}

/// Brute force: the column-major runs of (labels == l).
std::vector<std::uint32_t> reference_runs(const LabelImage& labels, std::uint16_t l) {
  std::vector<std::uint32_t> runs;
  bool current = false;
  std::uint32_t n = 0;
  for (int u = 0; u < labels.width(); ++u)
    for (int v = 0; v < labels.height(); ++v) {
      const bool x = labels(u, v) == l;
      if (x != current) {
        runs.push_back(n);
        n = 0;
        current = x;
      }
      ++n;
    }
  runs.push_back(n);
  return runs;
}

TEST(CocoRle, ObjectMasksMatchBruteForceOnRandomImages) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const int w = 1 + static_cast<int>(rng() % 30), h = 1 + static_cast<int>(rng() % 30);
    LabelImage labels(w, h, 0);
    // Blobs of labels 0..6 (0 and 1 are not objects).
    for (int b = 0; b < 8; ++b) {
      const int u0 = static_cast<int>(rng() % w), v0 = static_cast<int>(rng() % h);
      const int u1 = std::min(w, u0 + 1 + static_cast<int>(rng() % 12)),
                v1 = std::min(h, v0 + 1 + static_cast<int>(rng() % 12));
      const auto l = static_cast<std::uint16_t>(rng() % 7);
      for (int v = v0; v < v1; ++v)
        for (int u = u0; u < u1; ++u) labels(u, v) = l;
    }
    const std::vector<ObjectMask> masks = object_masks(labels);
    std::size_t i = 0;
    for (std::uint16_t l = 2; l <= 6; ++l) {
      std::int64_t area = 0;
      int umin = w, umax = -1, vmin = h, vmax = -1;
      for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u)
          if (labels(u, v) == l) {
            ++area;
            umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, v), vmax = std::max(vmax, v);
          }
      if (area == 0) continue;
      ASSERT_LT(i, masks.size());
      const ObjectMask& m = masks[i++];
      ASSERT_EQ(m.label, l);
      EXPECT_EQ(m.area, area);
      EXPECT_EQ(m.counts, reference_runs(labels, l)) << "trial " << trial << " label " << l;
      EXPECT_EQ(m.bbox, (std::array<int, 4>{umin, vmin, umax - umin + 1, vmax - vmin + 1})) << trial;
    }
    EXPECT_EQ(i, masks.size());
  }
  EXPECT_TRUE(object_masks(LabelImage(5, 4, 1)).empty());
  // First pixel set: the 0s run is empty.
  LabelImage one(2, 2, 0);
  one(0, 0) = 2;
  EXPECT_EQ(object_masks(one)[0].counts, (std::vector<std::uint32_t>{0, 1, 3}));
}

// ---------------------------------------------------------------- coco.json of a build

BuildOptions options(const fs::path& data, const fs::path& out) {
  BuildOptions o;
  o.dataset = data;
  o.out = out;
  o.config.label.min_component_size = 50;
  o.progress = false;
  return o;
}

TEST(CocoJson, MasksDecodeToTheLabelImages) {
  TempDir t;
  test::write_fixture_sequence(t / "data/room/a");
  test::write_fixture_sequence(t / "data/room/b", /*with_rgb=*/false);
  const BuildResult r = run_build(options(t / "data", t / "out"));
  ASSERT_EQ(r.exit_code(), 0);
  const json coco = json::parse(test::slurp(t / "out/coco.json"));
  ASSERT_EQ(coco["images"].size(), 6u);
  ASSERT_EQ(coco["categories"].size(), 1u);
  EXPECT_EQ(coco["categories"][0]["name"], "object");
  std::map<long long, json> images;
  for (const json& im : coco["images"]) images[im["id"].get<long long>()] = im;
  // Image files: rgb in the dataset, else the overlay in the output.
  for (const auto& [id, im] : images) {
    const fs::path root = im["file_root"] == "dataset" ? t / "data" : t / "out";
    EXPECT_TRUE(fs::exists(root / im["file_name"].get<std::string>())) << im.dump();
    EXPECT_EQ(im["width"], test::kOutW);
    EXPECT_EQ(im["height"], test::kOutH);
  }
  EXPECT_EQ(images[2]["file_name"], "room/a/rgb/0001.png");
  EXPECT_EQ(images[5]["file_name"], "room/b/overlay/0001.png");
  EXPECT_EQ(images[5]["file_root"], "output");
  // What a trainer needs besides: the depth image (here depth/ of the dataset), its scale, the intrinsics.
  const CameraIntrinsics cam = test::fixture_camera();
  for (const auto& [id, im] : images) {
    EXPECT_EQ(im["depth_file_root"], "dataset");
    EXPECT_EQ(im["depth_file_name"],
              im["sequence"].get<std::string>() + "/depth/" + im["frame"].get<std::string>() + ".png");
    EXPECT_TRUE(fs::exists(t / "data" / im["depth_file_name"].get<std::string>()));
    EXPECT_EQ(im["depth_scale"], 0.001);
    EXPECT_EQ(im["intrinsics"], json({{"fx", cam.fx}, {"fy", cam.fy}, {"cx", cam.cx}, {"cy", cam.cy}}));
  }

  // Every object of every label image has exactly one annotation, and its mask is the label's pixels.
  std::map<std::pair<long long, int>, const json*> by_object;
  for (const json& a : coco["annotations"]) {
    EXPECT_EQ(a["iscrowd"], 0);
    EXPECT_EQ(a["category_id"], 1);
    by_object[{a["image_id"].get<long long>(), a["object_label"].get<int>()}] = &a;
  }
  std::size_t objects = 0;
  for (const auto& [id, im] : images) {
    const LabelImage labels = test::read_labels(t / "out" / im["labels_file"].get<std::string>());
    for (int l = 2; l <= 3; ++l) {
      std::int64_t area = 0;
      int umin = 1 << 20, vmin = 1 << 20, umax = -1, vmax = -1;
      for (int v = 0; v < labels.height(); ++v)
        for (int u = 0; u < labels.width(); ++u)
          if (labels(u, v) == l) {
            ++area;
            umin = std::min(umin, u), vmin = std::min(vmin, v), umax = std::max(umax, u), vmax = std::max(vmax, v);
          }
      const auto it = by_object.find({id, l});
      if (area == 0) {
        EXPECT_EQ(it, by_object.end());
        continue;
      }
      ASSERT_NE(it, by_object.end()) << "image " << id << " label " << l;
      const json& a = *it->second;
      ++objects;
      EXPECT_EQ(a["segmentation"]["size"], json::array({labels.height(), labels.width()}));
      const Mask m =
          decode_mask(decode_counts(a["segmentation"]["counts"].get<std::string>()), labels.height(), labels.width());
      for (int v = 0; v < labels.height(); ++v)
        for (int u = 0; u < labels.width(); ++u) ASSERT_EQ(m(u, v) == 1, labels(u, v) == l) << u << "," << v;
      EXPECT_EQ(a["area"], area);
      EXPECT_EQ(a["bbox"], json::array({umin, vmin, umax - umin + 1, vmax - vmin + 1}));
    }
  }
  EXPECT_EQ(objects, 2u * 3);  // per sequence: A in frame 2, A and B in frame 3
  EXPECT_EQ(coco["annotations"].size(), objects);
  // Box B of sequence a in frame 3, with A's occluded part: known from the scene.
  const json& b = *by_object.at({3, 3});
  EXPECT_EQ(b["bbox"], json::array({40, 20, 30, 35}));
  EXPECT_EQ(by_object.at({3, 2})->at("area"), 40 * 30 - 10 * 20);
}

TEST(CocoJson, AmodalMasksDecodeToTheAmodalPngsAndTheHiddenPart) {
  TempDir t;
  test::write_fixture_sequence(t / "data/room/a");
  BuildOptions o = options(t / "data", t / "out");
  o.config.output.amodal_masks = true;
  o.config.output.ocid_layout = true;
  ASSERT_EQ(run_build(o).exit_code(), 0);
  const json coco = json::parse(test::slurp(t / "out/coco.json"));
  std::map<long long, json> images;
  for (const json& im : coco["images"]) images[im["id"].get<long long>()] = im;
  std::size_t checked = 0;
  for (const json& a : coco["annotations"]) {
    const json& im = images.at(a["image_id"].get<long long>());
    const std::string stem = im["frame"].get<std::string>();
    const int label = a["object_label"].get<int>();
    ASSERT_TRUE(a.contains("amodal_segmentation")) << a.dump();
    const Mask amodal =
        decode_mask(decode_counts(a["amodal_segmentation"]["counts"].get<std::string>()), test::kOutH, test::kOutW);
    // The same mask as amodal/<stem>/<label>.png ...
    const LabelImage png = test::read_labels(t / "out/room/a/amodal" / stem / (std::to_string(label) + ".png"));
    const LabelImage labels = test::read_labels(t / "out" / im["labels_file"].get<std::string>());
    std::int64_t area = 0, visible = 0;
    for (int v = 0; v < test::kOutH; ++v)
      for (int u = 0; u < test::kOutW; ++u) {
        ASSERT_EQ(amodal(u, v) == 1, png(u, v) == 255) << stem << " " << label << " " << u << "," << v;
        if (labels(u, v) == label) {
          ASSERT_EQ(amodal(u, v), 1);  // the visible mask is in it
        }
        area += amodal(u, v);
        visible += labels(u, v) == label;
      }
    EXPECT_EQ(a["amodal_area"], area);
    EXPECT_DOUBLE_EQ(a["occlusion_rate"].get<double>(), static_cast<double>(area - visible) / area);
    ++checked;
  }
  EXPECT_EQ(checked, 3u);
  // Frame 3: box B hides 10 x 20 px of box A (40 x 30 px): A's amodal mask is its whole box.
  for (const json& a : coco["annotations"])
    if (images.at(a["image_id"].get<long long>())["frame"] == "0002" && a["object_label"] == 2) {
      EXPECT_EQ(a["amodal_area"], 40 * 30);
      EXPECT_EQ(a["amodal_bbox"], json::array({10, 10, 40, 30}));
      EXPECT_DOUBLE_EQ(a["occlusion_rate"].get<double>(), 200.0 / 1200.0);
      EXPECT_EQ(a["area"], 1000);
    }
  // With the OCID layout the images and depth are in the output: the corpus is usable alone.
  for (const auto& [id, im] : images) {
    EXPECT_EQ(im["file_root"], "output");
    EXPECT_EQ(im["depth_file_root"], "output");
    EXPECT_EQ(im["file_name"], "room/a/rgb/" + im["frame"].get<std::string>() + ".png");
    EXPECT_TRUE(fs::exists(t / "out" / im["file_name"].get<std::string>()));
    EXPECT_TRUE(fs::exists(t / "out" / im["depth_file_name"].get<std::string>()));
  }
}

TEST(CocoRle, RegionMasksMatchBruteForce) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 100; ++trial) {
    const int w = 1 + static_cast<int>(rng() % 25), h = 1 + static_cast<int>(rng() % 25);
    Mask m(w, h, 0);
    for (int b = 0; b < 3; ++b) {
      const int u0 = static_cast<int>(rng() % w), v0 = static_cast<int>(rng() % h);
      for (int v = v0; v < std::min(h, v0 + 1 + static_cast<int>(rng() % 9)); ++v)
        for (int u = u0; u < std::min(w, u0 + 1 + static_cast<int>(rng() % 9)); ++u) m(u, v) = 1;
    }
    if (trial % 10 == 0) m.fill(0);
    const RegionMask r = mask_region(m);
    const ObjectMask rle = region_rle(5, r, w, h);
    LabelImage as_labels(w, h, 0);
    for (std::size_t i = 0; i < m.size(); ++i) as_labels[i] = m[i] ? 5 : 0;
    EXPECT_EQ(rle.counts, reference_runs(as_labels, 5)) << "trial " << trial;
    if (r.pixels > 0) {
      const ObjectMask same = object_masks(as_labels).at(0);
      EXPECT_EQ(rle.bbox, same.bbox);
      EXPECT_EQ(rle.area, same.area);
    }
    const Mask back = decode_mask(decode_counts(rle_to_string(rle.counts)), h, w);
    EXPECT_EQ(back, m);
  }
}

TEST(CocoJson, PerSequenceFilesAndARootThatIsASequence) {
  TempDir t;
  test::write_fixture_sequence(t / "seq");
  // The dataset root is the sequence itself: its id is the directory's name.
  const BuildResult r = run_build(options(t / "seq", t / "out"));
  ASSERT_EQ(r.exit_code(), 0);
  const json one = json::parse(test::slurp(t / "out/seq/coco.json"));
  EXPECT_EQ(one["images"][1]["file_name"], "rgb/0001.png");
  EXPECT_EQ(one["images"][1]["file_root"], "sequence");
  EXPECT_EQ(one["images"][1]["labels_file"], "labels/0001.png");
  EXPECT_EQ(one["annotations"].size(), 3u);
  const json corpus = json::parse(test::slurp(t / "out/coco.json"));
  ASSERT_EQ(corpus["images"].size(), 3u);
  for (const json& im : corpus["images"]) {
    EXPECT_EQ(im["file_root"], "dataset");
    EXPECT_TRUE(fs::exists(t / "seq" / im["file_name"].get<std::string>())) << im.dump();
    EXPECT_TRUE(fs::exists(t / "out" / im["labels_file"].get<std::string>())) << im.dump();
  }
  // The corpus file is the sequence's, renumbered and re-rooted: same masks.
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_EQ(corpus["annotations"][i]["segmentation"], one["annotations"][i]["segmentation"]);
  // ... with its keys in the sequence file's order (id first), not sorted.
  auto keys = [](const nlohmann::ordered_json& o) {
    std::vector<std::string> k;
    for (auto it = o.begin(); it != o.end(); ++it) k.push_back(it.key());
    return k;
  };
  const auto one_ordered = nlohmann::ordered_json::parse(test::slurp(t / "out/seq/coco.json"));
  const auto corpus_ordered = nlohmann::ordered_json::parse(test::slurp(t / "out/coco.json"));
  EXPECT_EQ(keys(corpus_ordered["images"][0]), keys(one_ordered["images"][0]));
  EXPECT_EQ(keys(corpus_ordered["annotations"][0]), keys(one_ordered["annotations"][0]));
  EXPECT_EQ(keys(corpus_ordered["images"][0]).front(), "id");
}

TEST(CocoJson, CategoriesFromClassNamesOfEdits) {
  TempDir t;
  test::write_fixture_sequence(t / "data/seq");
  test::write_text(t / "data/seq/edits.json", R"({"edits": [{"op": "set_class", "label": 3, "class": "mug"}]})");
  const BuildResult r = run_build(options(t / "data", t / "out"));
  ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);
  const json coco = json::parse(test::slurp(t / "out/coco.json"));
  ASSERT_EQ(coco["categories"].size(), 2u);
  EXPECT_EQ(coco["categories"][0]["name"], "mug");
  EXPECT_EQ(coco["categories"][1]["name"], "object");
  for (const json& a : coco["annotations"]) EXPECT_EQ(a["category_id"], a["object_label"] == 3 ? 1 : 2) << a.dump();
}

TEST(CocoJson, OffWhenDisabledAndFailedSequencesLeftOut) {
  TempDir t;
  test::write_fixture_sequence(t / "data/good");
  test::write_fixture_sequence(t / "data/bad");
  test::write_depth(t / "data/bad/depth/0002.png", test::flat(test::kOutW + 1, test::kOutH, 1.5f));
  BuildOptions o = options(t / "data", t / "out");
  const BuildResult r = run_build(o);
  ASSERT_EQ(r.exit_code(), 1);
  const json coco = json::parse(test::slurp(t / "out/coco.json"));
  for (const json& im : coco["images"]) EXPECT_EQ(im["sequence"], "good");
  EXPECT_EQ(coco["images"].size(), 3u);
  o.config.output.coco = false;
  run_build(options(t / "data", t / "out2"));
  o.out = t / "out3";
  run_build(o);
  EXPECT_FALSE(fs::exists(t / "out3/coco.json"));
}

}  // namespace
}  // namespace gtbuild
