// report/index.html and the sweep summary page: content, links, offline, escaping.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <regex>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "gtbuild/pipeline/report.hpp"
#include "outputs_fixture.hpp"

namespace gtbuild {
namespace {

using json = nlohmann::json;
using test::TempDir;
namespace fs = std::filesystem;

BuildOptions options(const fs::path& data, const fs::path& out) {
  BuildOptions o;
  o.dataset = data;
  o.out = out;
  o.config.label.min_component_size = 50;
  o.progress = false;
  return o;
}

std::vector<std::string> all_matches(const std::string& text, const std::string& pattern) {
  std::vector<std::string> out;
  const std::regex re(pattern);
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it)
    out.push_back((*it)[1].str());
  return out;
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

/// "%20" etc. back to bytes.
std::string url_decode(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

std::string stat(const std::string& page, const std::string& key) {
  const std::vector<std::string> m = all_matches(page, "data-stat=\"" + key + "\">([^<]*)<");
  return m.empty() ? "<missing>" : m[0];
}

TEST(Report, StatisticsPlotsAndGalleryWithWorkingLinks) {
  TempDir t;
  test::write_fixture_sequence(t / "data/room one/a");  // a space: links must be URL-encoded
  test::write_fixture_sequence(t / "data/b", /*with_rgb=*/false);
  const BuildResult r = run_build(options(t / "data", t / "out"));
  ASSERT_EQ(r.exit_code(), 0);
  const std::string page = test::slurp(t / "out/report/index.html");

  // The corpus numbers: 2 sequences of 3 frames, 2 objects each.
  EXPECT_EQ(stat(page, "sequences_built"), "2 / 2");
  EXPECT_EQ(stat(page, "frames"), "6");
  EXPECT_EQ(stat(page, "images_with_objects"), "4");
  EXPECT_EQ(stat(page, "objects_found"), "4 / 4");
  EXPECT_EQ(stat(page, "sequences_failed"), "0");
  // Plots made here, as inline SVG.
  for (const char* plot :
       {"objects-per-image", "object-sizes", "labelled-share", "disturbed-share", "cc-removed-share"})
    EXPECT_EQ(occurrences(page, std::string("data-plot=\"") + plot + "\""), 1u) << plot;
  EXPECT_EQ(occurrences(page, "<svg class=\"plot\""), 5u);
  // Objects per image: one image with 1 object and one with 2, per sequence -> bars of 2 and 2.
  EXPECT_NE(page.find("<title>1: 2</title>"), std::string::npos);
  EXPECT_NE(page.find("<title>2: 2</title>"), std::string::npos);

  // Gallery: one thumbnail per frame, each file there and a JPEG of the frame's size (80 px: not upscaled).
  const std::vector<std::string> imgs = all_matches(page, "<img src=\"([^\"]+)\"");
  ASSERT_EQ(imgs.size(), 6u);
  for (const std::string& src : imgs) {
    EXPECT_EQ(src.rfind("../", 0), 0u) << src;
    EXPECT_NE(src.find("/thumbs/"), std::string::npos) << src;
    const fs::path file = t / "out/report" / url_decode(src);
    ASSERT_TRUE(fs::exists(file)) << file;
    const ImageHeader h = read_image_header(read_file(file), file.string());
    EXPECT_EQ(h.format, "jpeg");
    EXPECT_EQ(h.width, test::kOutW);
    EXPECT_EQ(h.height, test::kOutH);
  }
  EXPECT_NE(page.find("src=\"../room%20one/a/thumbs/0002.jpg\""), std::string::npos);
  // Links to the full overlays resolve from report/.
  const std::vector<std::string> links = all_matches(page, "<a href=\"(\\.\\./[^\"#]+)\"");
  std::size_t overlays = 0;
  for (const std::string& href : links) {
    EXPECT_TRUE(fs::exists(t / "out/report" / url_decode(href))) << href;
    overlays += href.find("/overlay/") != std::string::npos;
  }
  EXPECT_EQ(overlays, 6u);

  // Nothing from outside: no URL with a scheme or a protocol-relative one in src/href.
  for (const std::string& u : all_matches(page, "(?:src|href)=\"([^\"]*)\""))
    EXPECT_TRUE(u.find("://") == std::string::npos && u.rfind("//", 0) != 0) << u;
  EXPECT_EQ(page.find("<script"), std::string::npos);
  EXPECT_EQ(page.find("<link"), std::string::npos);

  // Parameters and provenance.
  EXPECT_NE(page.find("<tr class=\"nondefault\"><td><code>GT.minConnectedComponentSize</code></td><td><code>50"),
            std::string::npos);
  EXPECT_NE(page.find(provenance().version), std::string::npos);
  // This run's facts are in run.html, shown in a frame: index.html has no time in it.
  EXPECT_EQ(page.find(r.started_utc), std::string::npos);
  EXPECT_NE(page.find("<iframe id=\"run\" src=\"run.html\""), std::string::npos);
  const std::string run = test::slurp(t / "out/report/run.html");
  EXPECT_NE(run.find(r.started_utc), std::string::npos);
  EXPECT_NE(run.find((t / "out").string()), std::string::npos);
  EXPECT_EQ(occurrences(run, "data-plot=\"time-per-stage\""), 1u);
  EXPECT_NE(run.find("2 built, 0 up to date"), std::string::npos);
}

TEST(Report, FailuresAndWarningsWithTheirReasons) {
  TempDir t;
  test::write_fixture_sequence(t / "data/good");
  test::write_fixture_sequence(t / "data/bad<&>");
  test::write_depth(t / "data/bad<&>/depth/0002.png", test::flat(test::kOutW + 1, test::kOutH, 1.5f));
  test::write_fixture_sequence(t / "data/moved");
  // Frame 3 of "moved": the whole table moved away from the camera (1.5 -> 1.6 m).
  DepthImage far = test::fixture_frames()[2];
  for (std::size_t i = 0; i < far.size(); ++i)
    if (far[i] == 1.5f) far[i] = 1.6f;
  test::write_depth(t / "data/moved/depth/0002.png", far);
  BuildOptions o = options(t / "data", t / "out");
  o.config.motion.action = MotionAction::warn;
  const BuildResult r = run_build(o);
  ASSERT_EQ(r.exit_code(), 1);
  ASSERT_EQ(r.failures.size(), 1u);
  ASSERT_FALSE(r.warnings.empty());
  const std::string page = test::slurp(t / "out/report/index.html");
  EXPECT_EQ(stat(page, "sequences_failed"), "1");
  EXPECT_EQ(stat(page, "sequences_built"), "2 / 3");
  // The sequence id is escaped, never raw markup; the reason is shown.
  EXPECT_EQ(page.find("bad<&>"), std::string::npos);
  EXPECT_NE(page.find("<code>bad&lt;&amp;&gt;</code>"), std::string::npos);
  EXPECT_NE(page.find("/rgb/0002.png: size 80x60 differs from the depth&#39;s 81x60"), std::string::npos)
      << page.substr(page.find("id=\"failures\""), 600);
  EXPECT_NE(page.find("camera or scene moved"), std::string::npos) << "the motion warning";
  EXPECT_NE(page.find("id=\"failures\""), std::string::npos);
  EXPECT_NE(page.find("id=\"warnings\""), std::string::npos);
}

TEST(Report, QualityAgainstAReferenceWorstFramesFirst) {
  TempDir t;
  test::write_fixture_sequence(t / "data/a");
  test::write_fixture_sequence(t / "data/b");
  // Reference: the exact labels for a; for b, frame 3 says B sits elsewhere.
  const BuildResult first = run_build(options(t / "data", t / "plain"));
  ASSERT_EQ(first.exit_code(), 0);
  for (const char* seq : {"a", "b"})
    for (const char* stem : {"0000", "0001", "0002"}) {
      LabelImage ref = test::read_labels(t / "plain" / seq / "labels" / (std::string(stem) + ".png"));
      if (std::string(seq) == "b" && std::string(stem) == "0002")
        for (std::size_t i = 0; i < ref.size(); ++i)
          if (ref[i] == 3) ref[i] = 1;
      if (std::string(seq) == "b" && std::string(stem) == "0002")
        for (int v = 0; v < 10; ++v)
          for (int u = 60; u < 70; ++u) ref(u, v + 40) = 3;
      write_file_atomic(t / "ref" / seq / (std::string(stem) + ".png"), encode_label_png(ref, 1));
    }
  BuildOptions o = options(t / "data", t / "out");
  o.reference = t / "ref";
  const BuildResult r = run_build(o);
  ASSERT_EQ(r.exit_code(), 0);
  ASSERT_TRUE(r.quality.has_value()) << r.quality_error;
  const std::string page = test::slurp(t / "out/report/index.html");
  EXPECT_NE(page.find("id=\"quality\""), std::string::npos);
  EXPECT_EQ(stat(page, "q_instances"), "6");  // per sequence: A in frame 2, A and B in frame 3
  // Worst frame first: b/0002, then the perfect ones.
  const auto table = page.substr(page.find("id=\"worst-frames\""));
  const std::vector<std::string> seqs =
      all_matches(table.substr(0, table.find("</table>")), "<td><code>([^<]*)</code></td>");
  ASSERT_GE(seqs.size(), 2u);
  EXPECT_EQ(seqs[0], "b");
  const std::vector<std::string> scores =
      all_matches(table.substr(0, table.find("</table>")),
                  "<td class=\"num\">([0-9.]+)</td><td class=\"num\">[0-9]+</td><td class=\"num\">");
  ASSERT_GE(scores.size(), 2u);
  EXPECT_LT(std::stod(scores[0]), 1.0);
  EXPECT_EQ(scores[1], "1.000");
  EXPECT_EQ(occurrences(page, "data-plot=\"iou-per-sequence\""), 1u);

  // dataset_stats.json carries the same figures, without the output path (byte identity).
  const json ds = json::parse(test::slurp(t / "out/dataset_stats.json"));
  ASSERT_TRUE(ds.contains("quality"));
  EXPECT_FALSE(ds["quality"].contains("labels"));
  EXPECT_EQ(ds["run"]["reference"], (t / "ref").string());
  EXPECT_EQ(ds["quality"]["worst_frames"][0]["sequence"], "b");
  EXPECT_EQ(ds["quality"]["corpus"]["summary"]["instances"], 6);
  EXPECT_EQ(ds["quality"]["sequences_evaluated"], 2);
}

TEST(Report, ReferenceErrors) {
  TempDir t;
  test::write_fixture_sequence(t / "data/a");
  BuildOptions o = options(t / "data", t / "out");
  o.reference = t / "nowhere";
  EXPECT_THROW(run_build(o), ConfigError);  // before any work
  EXPECT_FALSE(fs::exists(t / "out"));
  fs::create_directories(t / "empty-ref");
  o.reference = t / "empty-ref";
  const BuildResult r = run_build(o);  // the build stands; the evaluation's problem is a warning
  EXPECT_EQ(r.exit_code(), 0);
  EXPECT_FALSE(r.quality.has_value());
  EXPECT_NE(r.quality_error.find("no reference sequence"), std::string::npos) << r.quality_error;
  const json ds = json::parse(test::slurp(t / "out/dataset_stats.json"));
  EXPECT_EQ(ds["quality"]["error"], r.quality_error);
  EXPECT_NE(test::slurp(t / "out/report/index.html").find("no reference sequence"), std::string::npos);
  // Through the command line: a missing reference is a bad command line (exit 2).
  const test::RunResult cli = test::run_gtbuild("--quiet build " + test::quoted(t / "data") + " --out " +
                                                test::quoted(t / "cli") + " --reference " + test::quoted(t / "none"));
  EXPECT_EQ(cli.status, 2) << cli.output;
  EXPECT_NE(cli.output.find("--reference"), std::string::npos);
}

TEST(Report, ReplacedAsAWholeAndOffWhenDisabled) {
  TempDir t;
  test::write_fixture_sequence(t / "data/a");
  test::write_fixture_sequence(t / "data/b");
  ASSERT_EQ(run_build(options(t / "data", t / "out")).exit_code(), 0);
  ASSERT_TRUE(fs::exists(t / "out/b/thumbs/0001.jpg"));
  const std::string before = test::slurp(t / "out/report/index.html");
  ASSERT_NE(before.find("../b/thumbs/0001.jpg"), std::string::npos);
  fs::remove_all(t / "data/b");
  ASSERT_EQ(run_build(options(t / "data", t / "out")).exit_code(), 0);
  const std::string after = test::slurp(t / "out/report/index.html");
  EXPECT_EQ(after.find("../b/"), std::string::npos) << "a removed sequence stays in the report";
  EXPECT_NE(after.find("../a/thumbs/0001.jpg"), std::string::npos) << "the skipped sequence's thumbnails";
  for (const auto& e : fs::directory_iterator(t / "out"))
    EXPECT_EQ(e.path().filename().string().find(".report"), std::string::npos) << e.path();
  BuildOptions o = options(t / "data", t / "off");
  o.config.output.report = false;
  ASSERT_EQ(run_build(o).exit_code(), 0);
  EXPECT_FALSE(fs::exists(t / "off/report"));
}

TEST(Report, ThumbnailIsTheOverlayDownscaled) {
  RgbImage big(640, 480, Rgb{200, 10, 10});
  for (int v = 0; v < 480; ++v)
    for (int u = 320; u < 640; ++u) big(u, v) = {10, 10, 200};
  const Bytes jpg = make_thumbnail(big);
  const RgbImage t = decode_rgb(jpg, "thumb");
  ASSERT_EQ(t.width(), kThumbnailWidth);
  ASSERT_EQ(t.height(), 120);
  EXPECT_GT(t(20, 60).r, 150);          // left half red
  EXPECT_GT(t(140, 60).b, 150);         // right half blue
  EXPECT_EQ(make_thumbnail(big), jpg);  // deterministic
  EXPECT_TRUE(make_thumbnail(RgbImage{}).empty());
}

// ---------------------------------------------------------------- sweep summary

SweepReport grid() {
  SweepReport s;
  s.title = "sweep of <corpus>";
  s.axes = {"GT.DifferenceThreshold", "GT.MaxDist"};
  s.figures = {{"mean IoU", true, false}, {"labelled", true, true}, {"seconds", false, false}};
  s.rank_by = 0;
  const char* tau[] = {"0.005", "0.010"};
  const char* dmax[] = {"1.4", "2.0", "3.0"};
  double iou[2][3] = {{0.61, 0.72, 0.70}, {0.66, 0.91, 0.88}};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) {
      SweepReportPoint p;
      p.values = {tau[i], dmax[j]};
      p.figures = {iou[i][j], 0.5 + 0.1 * j, 10.0 + i};
      p.link = std::string("tau=") + tau[i] + "_dmax=" + dmax[j] + "/report/index.html";
      s.points.push_back(p);
    }
  s.points[2].figures[0] = std::nullopt;  // a point without reference figures
  return s;
}

TEST(SweepReport, RankedBestNamedHeatMapAndPlots) {
  const std::string page = sweep_report_html(grid());
  EXPECT_NE(page.find("data-best=\"GT.DifferenceThreshold=0.010, GT.MaxDist=2.0\""), std::string::npos);
  EXPECT_NE(page.find("sweep of &lt;corpus&gt;"), std::string::npos);
  // Rows best first: 0.91, 0.88, 0.72, 0.66, 0.61, then n/a.
  const auto table = page.substr(page.find("id=\"sweep\""), page.find("</table>") - page.find("id=\"sweep\""));
  const std::vector<std::string> ious = all_matches(table, "</code></td><td class=\"num\">([^<]+)</td>");
  EXPECT_EQ(ious, (std::vector<std::string>{"0.910", "0.880", "0.720", "0.660", "0.610", "n/a"}));
  EXPECT_EQ(occurrences(table, "<tr class=\"best\">"), 1u);
  EXPECT_EQ(occurrences(page, "data-plot=\"heat-map\""), 1u);
  EXPECT_EQ(occurrences(page, "<svg class=\"plot\""), 4u);  // heat map + one per figure
  EXPECT_NE(page.find("href=\"tau%3D0.010_dmax%3D2.0/report/index.html\""), std::string::npos);
  EXPECT_EQ(sweep_report_html(grid()), page);  // deterministic
  // Lower is better: seconds ranks the 0.005 points first.
  SweepReport by_time = grid();
  by_time.rank_by = 2;
  const std::string p2 = sweep_report_html(by_time);
  EXPECT_NE(p2.find("data-best=\"GT.DifferenceThreshold=0.005, GT.MaxDist=1.4\""), std::string::npos);
}

TEST(SweepReport, MismatchedRowsAreRejected) {
  SweepReport s = grid();
  s.points[1].values.pop_back();
  EXPECT_THROW(sweep_report_html(s), std::invalid_argument);
  s = grid();
  s.points[0].figures.push_back(1.0);
  EXPECT_THROW(sweep_report_html(s), std::invalid_argument);
  s = grid();
  s.rank_by = 7;
  EXPECT_THROW(sweep_report_html(s), std::invalid_argument);
  s = grid();
  s.rank_by.reset();
  s.axes = {"GT.MaxDist"};
  for (auto& p : s.points) p.values = {p.values[1]};
  const std::string page = sweep_report_html(s);  // unranked, one axis: no heat map, grid order
  EXPECT_EQ(page.find("data-plot=\"heat-map\""), std::string::npos);
  EXPECT_EQ(page.find("data-best"), std::string::npos);
}

}  // namespace
}  // namespace gtbuild
