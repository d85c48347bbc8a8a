// The whole generator through its library entry point and the CLI: determinism,
// the corpus plan, the files on disk, and a build of the result.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <map>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/synth/synth.hpp"
#include "test_support.hpp"

namespace gtbuild::synth {
namespace {
namespace fs = std::filesystem;
using test::TempDir;

/// Every regular file under `root` with its bytes, by relative path.
std::map<std::string, Bytes> tree(const fs::path& root) {
  std::map<std::string, Bytes> out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) out[relative_id(e.path(), root)] = read_file(e.path());
  return out;
}

SynthConfig small_config() {
  SynthConfig c;
  c.sequences = 4;
  c.objects_min = 2;
  c.objects_max = 4;
  c.width = 160;
  c.height = 120;
  c.raw_share = 0.25;  // one of the four sequences has raw/ bursts
  return c;
}

TEST(SynthCorpus, PlanHitsTheImageCountAndTheRawShare) {
  SynthConfig c;
  const std::vector<SequencePlan> plans = plan_corpus(c);  // the default: 424 images with objects
  int images = 0, raw = 0;
  std::map<SceneType, int> types;
  for (const SequencePlan& p : plans) {
    images += p.objects;
    raw += p.raw;
    ++types[p.type];
    EXPECT_GE(p.objects, c.objects_min);
    EXPECT_LE(p.objects, c.objects_max);
    EXPECT_EQ(p.id.rfind(std::string(scene_group(p.type)) + "/seq", 0), 0u) << p.id;
  }
  EXPECT_EQ(images, 424);
  EXPECT_EQ(raw, static_cast<int>(std::lround(0.15 * static_cast<double>(plans.size()))));
  EXPECT_EQ(types.size(), 3u);
  EXPECT_GT(types[SceneType::kTable], types[SceneType::kOutdoor]);

  c.images = 23;
  c.objects_min = 4;
  c.objects_max = 6;
  int total = 0;
  for (const SequencePlan& p : plan_corpus(c)) {
    EXPECT_GE(p.objects, 4);
    EXPECT_LE(p.objects, 6);
    total += p.objects;
  }
  EXPECT_EQ(total, 23);
}

TEST(SynthCorpus, BadConfigurationNamesTheOption) {
  SynthConfig c;
  c.objects_min = 5;
  c.objects_max = 2;
  try {
    c.validate();
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--objects"), std::string::npos) << e.what();
  }
  c = SynthConfig{};
  c.raw_share = 1.5;
  EXPECT_THROW(c.validate(), ConfigError);
}

TEST(SynthCorpus, SameSeedGivesByteIdenticalFilesDifferentSeedsDiffer) {
  TempDir t;
  const SynthConfig c = small_config();
  const CorpusSummary s1 = write_corpus(c, t / "a", t / "ra");
  write_corpus(c, t / "b", t / "rb");
  const auto a = tree(t / "a"), b = tree(t / "b");
  EXPECT_EQ(a.size(), b.size());
  EXPECT_TRUE(a == b);
  EXPECT_TRUE(tree(t / "ra") == tree(t / "rb"));
  EXPECT_EQ(s1.sequences, 4);

  SynthConfig other = c;
  other.seed = 2;
  write_corpus(other, t / "c", t / "rc");
  const auto cc = tree(t / "c");
  int same = 0;
  for (const auto& [name, bytes] : cc) {
    auto it = a.find(name);
    same += it != a.end() && it->second == bytes && name.find(".png") != std::string::npos;
  }
  EXPECT_EQ(same, 0) << "a different seed gives different images";
}

TEST(SynthCorpus, ThreadCountDoesNotChangeTheFiles) {
  TempDir t;
  const std::string common = " synth --seed 5 --sequences 3 --objects 2-3 --width 160 --height 120 --raw-share 0.34";
  auto r1 = test::run_gtbuild("--threads 1 -q" + common + " --out '" + (t / "a").string() + "' --reference '" +
                              (t / "ra").string() + "'");
  ASSERT_EQ(r1.status, 0) << r1.output;
  auto r2 = test::run_gtbuild("--threads 2 -q" + common + " --out '" + (t / "b").string() + "' --reference '" +
                              (t / "rb").string() + "'");
  ASSERT_EQ(r2.status, 0) << r2.output;
  EXPECT_TRUE(tree(t / "a") == tree(t / "b"));
  EXPECT_TRUE(tree(t / "ra") == tree(t / "rb"));
}

TEST(SynthCorpus, FilesFollowTheLayoutAndTheReferenceMasksUndefinedFilteredDepth) {
  TempDir t;
  const SynthConfig c = small_config();
  const CorpusSummary s = write_corpus(c, t / "data", t / "ref");
  int raw_sequences = 0;
  for (const std::string& id : s.sequence_ids) {
    const fs::path seq = t / "data" / id, ref = t / "ref" / id;
    ASSERT_TRUE(fs::exists(seq / "camera.json")) << id;
    const auto cam = nlohmann::json::parse(test::slurp(seq / "camera.json"));
    EXPECT_NEAR(cam["fx"].get<double>(), 580.0 * 160 / 640, 5.0);
    const auto objects = nlohmann::json::parse(test::slurp(ref / "objects.json"));
    const int frames = objects["frames"].get<int>();
    ASSERT_EQ(static_cast<int>(objects["objects"].size()), frames - 1);
    const bool raw = fs::exists(seq / "raw");
    raw_sequences += raw;
    EXPECT_NE(raw, fs::exists(seq / "filtered")) << id << ": filtered/ or raw/, never both";
    for (int k = 1; k <= frames; ++k) {
      char stem[16];
      std::snprintf(stem, sizeof stem, "%04d", k - 1);
      const std::string png = std::string(stem) + ".png";
      ASSERT_TRUE(fs::exists(seq / "depth" / png)) << id << " " << stem;
      ASSERT_TRUE(fs::exists(seq / "rgb" / png)) << id << " " << stem;
      DepthImage filtered;
      if (raw) {  // the mean of the written raw frames, >= 8 defined of 15
        std::vector<DepthImage> burst;
        for (int b = 0; b < 15; ++b) {
          char name[16];
          std::snprintf(name, sizeof name, "%02d.png", b);
          const fs::path f = seq / "raw" / stem / name;
          burst.push_back(decode_depth_png(read_file(f), 0.001, f.string()));
        }
        BurstAverager avg(burst[0].width(), burst[0].height());
        for (const DepthImage& d : burst) avg.add(d);
        filtered = avg.mean(8);
        EXPECT_TRUE(burst[0] == decode_depth_png(read_file(seq / "depth" / png), 0.001, "depth"));
      } else {
        filtered = decode_depth_png(read_file(seq / "filtered" / png), 0.001, png);
      }
      const LabelImage labels = test::read_labels(ref / png);
      const DepthImage clean = decode_depth_png(read_file(ref / "depth" / png), 0.001, png);
      ASSERT_TRUE(labels.same_size(filtered));
      std::int64_t own = 0;
      for (std::size_t i = 0; i < labels.size(); ++i) {
        ASSERT_EQ(labels[i] == 0, filtered[i] == 0.0f) << id << " " << stem << " pixel " << i;
        ASSERT_LE(labels[i], k) << "labels of objects placed so far only";
        if (labels[i] != 0) {
          ASSERT_GT(clean[i], 0.0f);
          // The filtered depth is the noisy view of the reference surface (edges aside).
          own += labels[i] == k;
        }
      }
      if (k >= 2) {
        EXPECT_EQ(objects["objects"][k - 2]["pixels"].get<std::int64_t>(), own) << id << " " << stem;
      }
    }
  }
  EXPECT_EQ(raw_sequences, 1);
  const auto corpus = nlohmann::json::parse(test::slurp(t / "ref" / "corpus.json"));
  EXPECT_EQ(corpus["sequences"].get<int>(), 4);
  EXPECT_EQ(corpus["images_with_objects"].get<int>(), s.images_with_objects);
}

TEST(SynthCorpus, RefusesADirectoryWithOtherContent) {
  TempDir t;
  test::write_text(t / "data" / "mine.txt", "not a synth output");
  auto r = test::run_gtbuild("synth --sequences 1 --width 160 --height 120 --out '" + (t / "data").string() +
                             "' --reference '" + (t / "ref").string() + "'");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("not empty"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(t / "data" / "mine.txt"));
  auto nested = test::run_gtbuild("synth --sequences 1 --width 160 --height 120 --out '" + (t / "x").string() +
                                  "' --reference '" + (t / "x" / "ref").string() + "'");
  EXPECT_EQ(nested.status, 2) << nested.output;
  auto bad = test::run_gtbuild("synth --objects 7-3 --out '" + (t / "y").string() + "' --reference '" +
                               (t / "ry").string() + "'");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("--objects"), std::string::npos) << bad.output;
  // A second run over an earlier synth output replaces it.
  auto first = test::run_gtbuild("-q synth --sequences 1 --objects 1 --width 160 --height 120 --out '" +
                                 (t / "z").string() + "' --reference '" + (t / "rz").string() + "'");
  ASSERT_EQ(first.status, 0) << first.output;
  auto again = test::run_gtbuild("-q synth --sequences 1 --objects 1 --width 160 --height 120 --out '" +
                                 (t / "z").string() + "' --reference '" + (t / "rz").string() + "'");
  EXPECT_EQ(again.status, 0) << again.output;
}

TEST(SynthCorpus, GtbuildBuildsTheGeneratedCorpus) {
  TempDir t;
  SynthConfig c = small_config();
  c.width = 640;  // n_cc = 1000 px is meant for full-size images
  c.height = 480;
  write_corpus(c, t / "data", t / "ref");
  auto r = test::run_gtbuild("-q build '" + (t / "data").string() + "' --out '" + (t / "out").string() + "'");
  EXPECT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(fs::exists(t / "out" / "dataset_stats.json")) << r.output;
  const auto stats = nlohmann::json::parse(test::slurp(t / "out" / "dataset_stats.json"));
  const auto corpus = nlohmann::json::parse(test::slurp(t / "ref" / "corpus.json"));
  EXPECT_EQ(stats["sequences"]["complete"].get<int>(), 4) << stats.dump();
  EXPECT_EQ(stats["images_with_objects"].get<int>(), corpus["images_with_objects"].get<int>());
  EXPECT_GT(stats["objects_found"].get<int>(), 0) << stats.dump();
}

}  // namespace
}  // namespace gtbuild::synth
