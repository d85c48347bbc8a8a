// The ranking of a sweep's points: a point that failed a sequence is scored
// over fewer sequences (its mean IoU leaves them out), so it ranks below every
// point that failed none, whatever its figures; the summary names each
// failure and its reason.
#include <gtest/gtest.h>

#include "gtbuild/pipeline/sweep.hpp"

namespace gtbuild {
namespace {

SweepPointResult point(const std::string& name, std::int64_t failed, std::optional<double> iou, std::int64_t missed,
                       std::int64_t found) {
  SweepPointResult p;
  p.point.name = name;
  p.point.values = {name};
  p.sequences_complete = 8 - failed;
  p.sequences_failed = failed;
  p.objects_found = found;
  p.mean_iou = iou;
  p.missed = missed;
  for (std::int64_t i = 0; i < failed; ++i)
    p.build.failures.push_back({"seq" + std::to_string(i), "seq" + std::to_string(i) + "/depth/0003.png: corrupt"});
  return p;
}

TEST(SweepRanking, PointsWithFailedSequencesRankBelowEveryPointWithout) {
  // The best mean IoU belongs to a point that failed 3 of 8 sequences (scored over the other 5).
  const std::vector<SweepPointResult> points = {point("a", 0, 0.80, 4, 30), point("b", 3, 0.97, 0, 18),
                                                point("c", 0, 0.85, 2, 31), point("d", 1, 0.90, 1, 27),
                                                point("e", 0, std::nullopt, 0, 0)};
  // With a reference: no failure first (by IoU; no IoU last), then 1 failure, then 3.
  EXPECT_EQ(rank_sweep(points, true), (std::vector<std::size_t>{2, 0, 4, 3, 1}));
  // Without: no failure first (more objects found first), then 1, then 3.
  EXPECT_EQ(rank_sweep(points, false), (std::vector<std::size_t>{2, 0, 4, 3, 1}));
}

TEST(SweepRanking, TiesKeepTheGridOrder) {
  const std::vector<SweepPointResult> points = {point("a", 1, 0.9, 1, 5), point("b", 0, 0.9, 1, 5),
                                                point("c", 1, 0.9, 1, 5), point("d", 0, 0.9, 1, 5)};
  EXPECT_EQ(rank_sweep(points, true), (std::vector<std::size_t>{1, 3, 0, 2}));
}

TEST(SweepRanking, SummaryNamesEachPointsFailuresAndWhy) {
  SweepResult r;
  r.points = {point("a", 0, 0.80, 4, 30), point("b", 2, 0.97, 0, 18)};
  r.ranking = rank_sweep(r.points, true);
  r.ranked_by = "test";
  SweepOptions o;
  o.dataset = "/data";
  o.axes = {GridAxis{"GT.DifferenceThreshold", {"a", "b"}}};
  o.reference = "/ref";
  const std::string md = sweep_summary_md(r, o);
  EXPECT_NE(md.find("**Best point: a**"), std::string::npos) << md;
  EXPECT_NE(md.find("## Failed sequences"), std::string::npos) << md;
  EXPECT_NE(md.find("- b: 2 sequences failed\n  - `seq0`: seq0/depth/0003.png: corrupt\n"
                    "  - `seq1`: seq1/depth/0003.png: corrupt\n"),
            std::string::npos)
      << md;
  EXPECT_EQ(md.find("- a:"), std::string::npos) << md;
  // The page orders its points by the same first key.
  const std::string html = sweep_summary_html(r, o);
  EXPECT_NE(html.find("data-best=\"GT.DifferenceThreshold=a\""), std::string::npos) << html.substr(0, 3000);
  // Without failures the summary has no such section.
  r.points[1] = point("b", 0, 0.97, 0, 18);
  r.ranking = rank_sweep(r.points, true);
  EXPECT_EQ(sweep_summary_md(r, o).find("Failed sequences"), std::string::npos);
}

}  // namespace
}  // namespace gtbuild
