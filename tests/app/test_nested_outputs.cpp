// An earlier output tree must not make a later build fail (issue 21, item 6):
// a part of the dataset rebuilt into its place in OUT, then the whole again.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::paint;
using test::q;
using test::run_gtbuild;
using test::RunResult;
using test::TempDir;
namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr int W = 96, H = 72;

std::vector<DepthImage> scene(int seed) {
  std::vector<DepthImage> out{test::flat(W, H, 1.5f)};
  for (int k = 1; k < 3; ++k) {
    DepthImage d = out.back();
    const int u0 = (seed * 13 + k * 17) % (W - 30), v0 = (seed * 7 + k * 11) % (H - 25);
    paint(d, u0, v0, u0 + 24 + k, v0 + 18, 1.5f - 0.05f * static_cast<float>(k));
    out.push_back(d);
  }
  return out;
}

/// D/indoor/seq0, D/outdoor/ground/seq1, D/outdoor/ground/seq2.
void make_dataset(const fs::path& d) {
  test::write_sequence(d / "indoor/seq0", scene(0));
  test::write_sequence(d / "outdoor/ground/seq1", scene(1));
  test::write_sequence(d / "outdoor/ground/seq2", scene(2));
}

const std::string kSmall = " --set GT.minConnectedComponentSize=20 --set Output.Report=false";

RunResult build(const fs::path& data, const fs::path& out) {
  return run_gtbuild("build " + q(data) + " --out " + q(out) + kSmall);
}

/// The per-sequence files below `dir` that a build of the whole dataset writes
/// (labels, overlays, stats.json, coco.json), with their content.
std::map<std::string, std::string> sequence_outputs(const fs::path& out, const std::vector<std::string>& ids) {
  std::map<std::string, std::string> m;
  for (const std::string& id : ids)
    for (const auto& e : fs::recursive_directory_iterator(out / id))
      if (e.is_regular_file()) m[id + "/" + fs::relative(e.path(), out / id).string()] = test::slurp(e.path());
  return m;
}

const std::vector<std::string> kIds = {"indoor/seq0", "outdoor/ground/seq1", "outdoor/ground/seq2"};

TEST(NestedOutputs, PartRebuiltIntoItsPlaceThenTheWhole) {
  TempDir t;
  make_dataset(t / "D");
  ASSERT_EQ(build(t / "D", t / "N").status, 0);
  const RunResult part = build(t / "D/outdoor/ground", t / "N/outdoor/ground");
  ASSERT_EQ(part.status, 0) << part.output;
  // The reported failure: exit 2, "N/seq1/coco.json: cannot open".
  const RunResult whole = build(t / "D", t / "N");
  EXPECT_EQ(whole.status, 0) << whole.output;
  EXPECT_EQ(whole.output.find("cannot open"), std::string::npos) << whole.output;
  // The two sequences the part's build rewrote are built again (and say why); the third is reused.
  const json stats = json::parse(test::slurp(t / "N/dataset_stats.json"));
  EXPECT_EQ(stats["run"]["sequences"]["built"], 2) << stats["run"].dump();
  EXPECT_EQ(stats["run"]["sequences"]["skipped"], 1);
  EXPECT_NE(whole.output.find("written for sequence 'seq1' by another build"), std::string::npos) << whole.output;
  // What is there now is a fresh build's.
  ASSERT_EQ(build(t / "D", t / "F").status, 0);
  EXPECT_EQ(sequence_outputs(t / "N", kIds), sequence_outputs(t / "F", kIds));
  EXPECT_EQ(test::slurp(t / "N/coco.json"), test::slurp(t / "F/coco.json"));
  // And the part again, into the whole's output: its own ids again, exit 0.
  const RunResult again = build(t / "D/outdoor/ground", t / "N/outdoor/ground");
  EXPECT_EQ(again.status, 0) << again.output;
  const json part_stats = json::parse(test::slurp(t / "N/outdoor/ground/dataset_stats.json"));
  EXPECT_EQ(part_stats["run"]["sequences"]["built"], 2) << part_stats["run"].dump();
  EXPECT_EQ(json::parse(test::slurp(t / "N/outdoor/ground/seq1/stats.json"))["sequence"], "seq1");
}

TEST(NestedOutputs, OneSequenceBuiltIntoItsOwnOutputDirectory) {
  TempDir t;
  make_dataset(t / "D");
  ASSERT_EQ(build(t / "D", t / "N").status, 0);
  // Its corpus files (coco.json among them) land in N/indoor/seq0, beside the sequence's own.
  ASSERT_EQ(build(t / "D/indoor/seq0", t / "N/indoor/seq0").status, 0);
  const std::string description =
      json::parse(test::slurp(t / "N/indoor/seq0/coco.json"))["info"]["description"].get<std::string>();
  ASSERT_EQ(description.substr(description.size() - 6), "corpus") << "the case this test is about";
  const RunResult whole = build(t / "D", t / "N");
  EXPECT_EQ(whole.status, 0) << whole.output;
  EXPECT_NE(whole.output.find("N/indoor/seq0/coco.json: written for 'corpus'"), std::string::npos) << whole.output;
  ASSERT_EQ(build(t / "D", t / "F").status, 0);
  EXPECT_EQ(test::slurp(t / "N/coco.json"), test::slurp(t / "F/coco.json"));
  EXPECT_EQ(sequence_outputs(t / "N", kIds), sequence_outputs(t / "F", kIds));
}

}  // namespace
}  // namespace gtbuild
