// The correction round trip through the gtbuild program (issue 19,
// docs/review.md "Correcting"): build, export a task, change its masks as an
// annotator would (a program: erase part of an object, add pixels to the new
// object, relabel an object), import, rebuild: the rebuilt labels of the
// corrected frames are the corrected ones. Importing twice writes the same
// files; a damaged import file is a named error and changes nothing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/io/rle.hpp"
#include "gtbuild/pipeline/coco.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using ::testing::HasSubstr;
using json = nlohmann::json;
namespace fs = std::filesystem;
using test::q;
using test::run_gtbuild;

struct TaskImage {
  std::string name, sequence, frame;
  int index = 0;
};

std::vector<TaskImage> task_images(const fs::path& task) {
  std::vector<TaskImage> out;
  const json doc = json::parse(test::slurp(task / "task.json"));
  for (const json& im : doc.at("images"))
    out.push_back({im.at("name"), im.at("sequence"), im.at("frame"), im.at("index")});
  return out;
}

/// An annotator's export of `images` (name -> corrected labels) as CVAT
/// writes it: its own ids and category order, the images named as uploaded,
/// the first mask in uncompressed RLE, the others compressed.
std::string cvat_coco(const std::map<std::string, LabelImage>& images, int max_label) {
  json doc;
  doc["licenses"] = json::array();
  doc["info"] = json::object();
  doc["categories"] = json::array();
  for (int l = max_label; l >= 2; --l)  // reversed, ids from 100
    doc["categories"].push_back({{"id", 100 + l}, {"name", "object " + std::to_string(l)}, {"supercategory", ""}});
  doc["images"] = json::array();
  doc["annotations"] = json::array();
  int image_id = 40, annotation_id = 500;
  bool uncompressed = true;
  for (const auto& [name, labels] : images) {
    ++image_id;
    doc["images"].push_back(
        {{"id", image_id}, {"file_name", name + ".png"}, {"width", labels.width()}, {"height", labels.height()}});
    for (const ObjectMask& m : object_masks(labels)) {
      json counts = uncompressed ? json(m.counts) : json(rle_to_string(m.counts));
      uncompressed = false;
      doc["annotations"].push_back({{"id", ++annotation_id},
                                    {"image_id", image_id},
                                    {"category_id", 100 + m.label},
                                    {"segmentation", {{"size", {labels.height(), labels.width()}}, {"counts", counts}}},
                                    {"area", m.area},
                                    {"bbox", {m.bbox[0], m.bbox[1], m.bbox[2], m.bbox[3]}},
                                    {"iscrowd", 0},
                                    {"attributes", {{"occluded", false}}}});
    }
  }
  return doc.dump();
}

/// A built synthetic corpus and a task of all its frames.
struct Built {
  test::TempDir t;
  fs::path data = t / "data", out = t / "out", task = t / "task";
  Built() {
    const auto synth = run_gtbuild("-q synth --seed 5 --sequences 2 --objects 3-4 --width 160 --height 120 --out " +
                                   q(data) + " --reference " + q(t / "ref"));
    EXPECT_EQ(synth.status, 0) << synth.output;
    build();
  }
  void build() const {
    // Motion.Action=warn: a frame of this small corpus that the motion check
    // flags is still labelled (the import replays the build's configuration).
    const auto r = run_gtbuild("-q build " + q(data) + " --out " + q(out) + " --set Motion.Action=warn");
    ASSERT_EQ(r.status, 0) << r.output;
  }
  LabelImage shown(const TaskImage& im) const { return test::read_labels(task / "shown" / (im.name + ".png")); }
  LabelImage built(const TaskImage& im) const {
    return test::read_labels(out / im.sequence / "labels" / (im.frame + ".png"));
  }
};

/// The annotator's changes of one frame, on its labels: the left half of its
/// largest earlier object becomes background, a 5x4 block of background next
/// to the new object joins it, and (`relabel`) object 2 is taken for object 3.
LabelImage correct(const LabelImage& shown, int k, bool relabel) {
  LabelImage c = shown;
  std::map<std::uint16_t, std::int64_t> area;
  std::map<std::uint16_t, int> umin, umax;
  for (int v = 0; v < c.height(); ++v)
    for (int u = 0; u < c.width(); ++u) {
      const std::uint16_t l = c(u, v);
      if (l < 2) continue;
      ++area[l];
      umin.try_emplace(l, u);
      umin[l] = std::min(umin[l], u);
      umax[l] = std::max(umax.try_emplace(l, u).first->second, u);
    }
  std::uint16_t largest = 0;
  for (const auto& [l, a] : area)
    if (l != k && (largest == 0 || a > area[largest])) largest = l;
  if (largest != 0) {
    const int mid = (umin[largest] + umax[largest]) / 2;
    for (int v = 0; v < c.height(); ++v)
      for (int u = 0; u <= mid; ++u)
        if (c(u, v) == largest) c(u, v) = 1;
  }
  // Background pixels beside the new object (or anywhere, when it was missed).
  int added = 0;
  for (int v = 0; v + 4 <= c.height() && added == 0; ++v)
    for (int u = 0; u + 5 <= c.width() && added == 0; ++u) {
      bool all_background = true, near_object = area[static_cast<std::uint16_t>(k)] == 0;
      for (int y = v; y < v + 4; ++y)
        for (int x = u; x < u + 5; ++x) {
          all_background = all_background && shown(x, y) == 1;
          if (x + 6 < c.width() && shown(x + 6, y) == k) near_object = true;
        }
      if (!all_background || !near_object) continue;
      for (int y = v; y < v + 4; ++y)
        for (int x = u; x < u + 5; ++x) c(x, y) = static_cast<std::uint16_t>(k);
      added = 20;
    }
  EXPECT_EQ(added, 20) << "no background block found to add";
  if (relabel)
    for (std::size_t i = 0; i < c.size(); ++i)
      if (c[i] == 2) c[i] = 3;
  return c;
}

std::int64_t differing(const LabelImage& a, const LabelImage& b) {
  std::int64_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) n += a[i] != b[i];
  return n;
}

TEST(Corrections, CvatRoundTripRebuildsTheCorrectedLabels) {
  Built b;
  const auto e = run_gtbuild("-q export " + q(b.data) + " --out " + q(b.out) + " --to " + q(b.task) + " --all");
  ASSERT_EQ(e.status, 0) << e.output;
  for (const char* f : {"task.json", "config.json", "cvat_labels.json", "annotations/instances_default.json"})
    EXPECT_TRUE(fs::exists(b.task / f)) << f;
  const std::vector<TaskImage> images = task_images(b.task);
  ASSERT_GT(images.size(), 6u);
  // The exported annotations are the labels: every object of every frame, by "object <label>".
  const json coco = json::parse(test::slurp(b.task / "annotations/instances_default.json"));
  ASSERT_EQ(coco.at("images").size(), images.size());
  std::size_t objects = 0;
  int max_label = 2;
  for (const TaskImage& im : images) {
    objects += object_masks(b.shown(im)).size();
    max_label = std::max(max_label, im.index);
    EXPECT_TRUE(fs::exists(b.task / "images" / (im.name + ".png"))) << im.name;
  }
  EXPECT_EQ(coco.at("annotations").size(), objects);
  EXPECT_EQ(coco.at("categories").size(), static_cast<std::size_t>(max_label - 1));

  // The annotator corrects two frames of the first sequence (k >= 3) and one of the second.
  std::map<std::string, LabelImage> corrected;
  std::map<std::string, const TaskImage*> by_name;
  std::string first_sequence = images.front().sequence;
  int in_first = 0, in_second = 0;
  for (const TaskImage& im : images) {
    if (im.index < 3) continue;
    const bool first = im.sequence == first_sequence;
    if ((first && in_first >= 2) || (!first && in_second >= 1)) continue;
    (first ? in_first : in_second)++;
    corrected.emplace(im.name, correct(b.shown(im), im.index, first && in_first == 2));
    by_name[im.name] = &im;
  }
  ASSERT_EQ(corrected.size(), 3u);
  for (const auto& [name, c] : corrected) ASSERT_GE(differing(c, b.shown(*by_name[name])), 20) << name;
  const fs::path upload = b.t / "cvat-export.json";
  test::write_text(upload, cvat_coco(corrected, max_label));

  const auto imp = run_gtbuild("edits import " + q(b.data) + " --task " + q(b.task) + " --from " + q(upload));
  ASSERT_EQ(imp.status, 0) << imp.output;
  EXPECT_THAT(imp.output, HasSubstr("imported"));
  const fs::path edits1 = b.data / images.front().sequence / "edits.json";
  ASSERT_TRUE(fs::exists(edits1)) << imp.output;
  ASSERT_TRUE(fs::exists(b.data / images.front().sequence / "edits.masks"));
  const auto check = run_gtbuild("edits check " + q(b.data));
  EXPECT_EQ(check.status, 0) << check.output;

  b.build();
  for (const auto& [name, c] : corrected) {
    const LabelImage rebuilt = b.built(*by_name[name]);
    EXPECT_EQ(differing(rebuilt, c), 0) << name << ": the rebuilt labels are not the corrected ones";
  }
  // Frames before the first corrected one are as they were.
  int first_corrected = 1 << 20;
  for (const auto& [name, im] : by_name)
    if (im->sequence == first_sequence) first_corrected = std::min(first_corrected, im->index);
  for (const TaskImage& im : images) {
    if (im.sequence == first_sequence && im.index < first_corrected) {
      EXPECT_EQ(differing(b.built(im), b.shown(im)), 0) << im.name;
    }
  }
  // The mask edits are applied and fresh (their bases are the labels they act on).
  const json stats = json::parse(test::slurp(b.out / first_sequence / "stats.json"));
  EXPECT_EQ(stats.at("edits").at("stale"), 0) << stats.at("edits").dump();
  EXPECT_GE(stats.at("edits").at("applied").get<int>(), 2);

  // Imported twice: the same files, the same labels.
  const std::string text = test::slurp(edits1), masks = test::slurp(b.data / first_sequence / "edits.masks");
  const auto again = run_gtbuild("-q edits import " + q(b.data) + " --task " + q(b.task) + " --from " + q(upload));
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(test::slurp(edits1), text);
  EXPECT_EQ(test::slurp(b.data / first_sequence / "edits.masks"), masks);

  // CVAT's download as it is: a zip holding annotations/instances_default.json (the same corrections).
  const fs::path zip = b.t / "cvat-export.zip";
  const auto zipped = test::run_command(
      "python3 -c \"import sys, zipfile; z = zipfile.ZipFile(sys.argv[1], 'w', "
      "zipfile.ZIP_DEFLATED); z.write(sys.argv[2], "
      "'annotations/instances_default.json'); z.close()\" " +
      q(zip) + " " + q(upload) + " 2>&1");
  ASSERT_EQ(zipped.status, 0) << zipped.output;
  const auto from_zip = run_gtbuild("-q edits import " + q(b.data) + " --task " + q(b.task) + " --from " + q(zip));
  ASSERT_EQ(from_zip.status, 0) << from_zip.output;
  EXPECT_EQ(test::slurp(edits1), text);
  const std::string zip_bytes = test::slurp(zip);
  test::write_text(zip, zip_bytes.substr(0, zip_bytes.size() - 30));  // its central directory cut off
  const auto bad_zip = run_gtbuild("edits import " + q(b.data) + " --task " + q(b.task) + " --from " + q(zip));
  EXPECT_EQ(bad_zip.status, 2) << bad_zip.output;
  EXPECT_THAT(bad_zip.output, HasSubstr(zip.string() + ": not a zip archive"));
  EXPECT_EQ(test::slurp(edits1), text);

  // A damaged import file: a named error, nothing changed.
  const std::string good = test::slurp(upload);
  test::write_text(upload, good.substr(0, good.size() / 2));
  const auto damaged = run_gtbuild("edits import " + q(b.data) + " --task " + q(b.task) + " --from " + q(upload));
  EXPECT_EQ(damaged.status, 2) << damaged.output;
  EXPECT_THAT(damaged.output, HasSubstr(upload.string() + ": invalid JSON"));
  EXPECT_EQ(test::slurp(edits1), text);
  // A label the task does not have, and an object that does not exist yet in its frame.
  json doc = json::parse(good);
  doc["categories"][0]["name"] = "car";
  test::write_text(upload, doc.dump());
  const auto car = run_gtbuild("edits import " + q(b.data) + " --task " + q(b.task) + " --from " + q(upload));
  EXPECT_EQ(car.status, 2) << car.output;
  EXPECT_THAT(car.output, HasSubstr("category 'car' is not a label of the task"));
  doc = json::parse(good);
  for (json& a : doc["annotations"]) a["category_id"] = 100 + max_label;
  test::write_text(upload, doc.dump());
  const auto later = run_gtbuild("edits import " + q(b.data) + " --task " + q(b.task) + " --from " + q(upload));
  EXPECT_EQ(later.status, 2) << later.output;
  EXPECT_THAT(later.output, HasSubstr("does not exist in frame"));
  EXPECT_EQ(test::slurp(edits1), text);
  EXPECT_EQ(test::slurp(b.data / first_sequence / "edits.masks"), masks);

  // The mask file is an input of the incremental build: lost, the sequence fails (its output stays).
  fs::rename(b.data / first_sequence / "edits.masks", b.t / "kept.masks");
  const auto lost = run_gtbuild("-q build " + q(b.data) + " --out " + q(b.out) + " --set Motion.Action=warn");
  EXPECT_EQ(lost.status, 1) << lost.output;
  EXPECT_THAT(lost.output, HasSubstr("mask: its mask file cannot be read"));
  for (const auto& [name, c] : corrected)
    EXPECT_EQ(differing(b.built(*by_name[name]), c), 0) << name << ": the previous output must stay";
}

TEST(Corrections, PaintedLabelPngsComeBackAsMaskEdits) {
  Built b;
  // One frame by name; the annotator paints the task's copy of its labels.
  const json stats = json::parse(test::slurp(b.out / "dataset_stats.json"));
  const std::string sequence = stats.at("per_sequence").at(0).at("sequence");
  const std::string stem = "0003";
  ASSERT_TRUE(fs::exists(b.out / sequence / "labels" / (stem + ".png")));
  const auto e = run_gtbuild("-q export " + q(b.data) + " --out " + q(b.out) + " --to " + q(b.task) + " --frame " +
                             sequence + "/" + stem);
  ASSERT_EQ(e.status, 0) << e.output;
  const std::vector<TaskImage> images = task_images(b.task);
  ASSERT_EQ(images.size(), 1u);
  const TaskImage& im = images[0];
  const LabelImage c = correct(b.shown(im), im.index, false);
  write_file_atomic(b.task / "labels" / (im.name + ".png"), encode_label_png(c, 1));
  const auto imp =
      run_gtbuild("-q edits import " + q(b.data) + " --task " + q(b.task) + " --from " + q(b.task / "labels"));
  ASSERT_EQ(imp.status, 0) << imp.output;
  b.build();
  EXPECT_EQ(differing(b.built(im), c), 0);
  // A painted label above the frame's k is refused, naming the pixel.
  LabelImage bad = c;
  bad(3, 4) = static_cast<std::uint16_t>(im.index + 1);
  write_file_atomic(b.task / "labels" / (im.name + ".png"), encode_label_png(bad, 1));
  const auto refused =
      run_gtbuild("edits import " + q(b.data) + " --task " + q(b.task) + " --from " + q(b.task / "labels"));
  EXPECT_EQ(refused.status, 2) << refused.output;
  EXPECT_THAT(refused.output, HasSubstr("pixel [3, 4] has label " + std::to_string(im.index + 1)));
}

TEST(Corrections, ExportTakesTheReviewQueueAndNeverOverwrites) {
  Built b;
  const auto e = run_gtbuild("-q export " + q(b.data) + " --out " + q(b.out) + " --to " + q(b.task));
  ASSERT_EQ(e.status, 0) << e.output;
  std::set<std::pair<std::string, std::string>> queued, exported;
  const json review = json::parse(test::slurp(b.out / "review.json"));
  for (const json& q : review.at("queue")) queued.emplace(q.at("sequence"), q.at("frame"));
  for (const TaskImage& im : task_images(b.task)) exported.emplace(im.sequence, im.frame);
  EXPECT_EQ(exported, queued);
  const auto again = run_gtbuild("-q export " + q(b.data) + " --out " + q(b.out) + " --to " + q(b.task));
  EXPECT_EQ(again.status, 2) << again.output;
  EXPECT_THAT(again.output, HasSubstr("exists"));
}

}  // namespace
}  // namespace gtbuild
