// End to end, per clustering method: a small synthetic corpus with exact
// references (gtbuild synth) built with the defaults and that method, then
// scored by gtbuild eval. The floors are what each method measured on this
// corpus (docs/quality.md has the large-corpus figures) less a small margin
// (0.012 of IoU, one missed instance of 36, 0.05% of background): a regression
// in labelling fails; the report's plain rules score 0.70 on the large corpus.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <ostream>

#include "gtbuild/synth/synth.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {
namespace fs = std::filesystem;
using test::TempDir;

struct Floor {
  const char* method;
  double min_mean_iou;      ///< corpus mean IoU over the reference instances
  double max_missed;        ///< share of instances with IoU < 0.5
  double max_bg_as_object;  ///< share of background pixels labelled as an object
};

void PrintTo(const Floor& f, std::ostream* os) { *os << f.method; }

class QualityFloor : public ::testing::TestWithParam<Floor> {};

TEST_P(QualityFloor, SmallSyntheticCorpus) {
  const Floor f = GetParam();
  TempDir t;
  synth::SynthConfig c;
  c.seed = 5;
  c.sequences = 4;  // one of each scene kind at least, one with raw bursts
  c.objects_min = 3;
  c.objects_max = 6;
  c.raw_share = 0.25;
  synth::write_corpus(c, t / "data", t / "ref");
  auto r = test::run_gtbuild("-q build " + test::q(t / "data") + " --out " + test::q(t / "out") +
                             " --set Cluster.Method=" + f.method +
                             " --set Output.Overlay=false --set Output.Coco=false --set Output.Report=false");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_gtbuild("-q eval --reference " + test::q(t / "ref") + " --labels " + test::q(t / "out") + " --json " +
                        test::q(t / "eval.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto s = nlohmann::json::parse(test::slurp(t / "eval.json"))["corpus"]["summary"];
  const double iou = s["mean_iou"].get<double>(), missed = s["missed_share"].get<double>(),
               bg = s["background_as_object_share"].get<double>();
  RecordProperty("mean_iou", std::to_string(iou));
  std::printf("%s: %d instances, mean IoU %.4f, missed %.4f, bg->object %.5f\n", f.method, s["instances"].get<int>(),
              iou, missed, bg);
  EXPECT_GE(s["instances"].get<int>(), 12);
  EXPECT_GE(iou, f.min_mean_iou) << f.method << ": missed " << missed << ", bg->object " << bg;
  EXPECT_LE(missed, f.max_missed) << f.method << ": mean IoU " << iou;
  EXPECT_LE(bg, f.max_bg_as_object) << f.method << ": mean IoU " << iou;
}

INSTANTIATE_TEST_SUITE_P(Methods, QualityFloor,
                         // Measured (2026-12-20, issue 18, with the label memory and the colour
                         // step): the corpus has the kinect noise profile (synth's default,
                         // docs/noise.md). Mean IoU pixel 0.9887, planar 0.9480, multimodal 0.9891,
                         // vccs 0.9735, none missed, background as object 0.011% / 0.037% / 0.010% /
                         // 0.012%; the floors are these less the same 0.012. (Before the colour
                         // step: 0.9584 / 0.8983 / 0.9662 / 0.9506.)
                         ::testing::Values(Floor{"pixel", 0.976, 0.03, 0.001}, Floor{"planar", 0.936, 0.03, 0.001},
                                           Floor{"multimodal", 0.977, 0.03, 0.001}, Floor{"vccs", 0.961, 0.03, 0.001}),
                         [](const ::testing::TestParamInfo<Floor>& p) { return std::string(p.param.method); });

}  // namespace
}  // namespace gtbuild
