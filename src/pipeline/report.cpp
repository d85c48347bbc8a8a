// report/index.html of a build, the page: its head, navigation and sections in
// order (report_sections.cpp), report/run.html, the thumbnails, the staging.
#include "gtbuild/pipeline/report.hpp"

#include <unistd.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <sstream>

#include "gtbuild/io/image_io.hpp"
#include "report_sections.hpp"
#include "report_stage.hpp"
#include "report_svg.hpp"
#include "review.hpp"
#include "staging.hpp"

namespace gtbuild {
namespace fs = std::filesystem;
using report::Bar;
using report::html;
using report::Plot;
using report::url_path;
using namespace build_report;

namespace {

constexpr int kThumbnailJpegQuality = 85;

std::string page_head(const std::string& title) {
  return "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
         "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>" +
         html(title) + "</title><style>" + report::stylesheet() + "</style></head>";
}

}  // namespace

Bytes make_thumbnail(const RgbImage& overlay) {
  if (overlay.empty()) return {};
  const int w = overlay.width(), h = overlay.height();
  const int tw = std::min(kThumbnailWidth, w);
  const int th = std::max(1, static_cast<int>((static_cast<long long>(h) * tw + w / 2) / w));
  const cv::Mat src(h, w, CV_8UC3, const_cast<Rgb*>(overlay.data()));
  RgbImage out(tw, th);
  cv::Mat dst(th, tw, CV_8UC3, out.data());
  cv::resize(src, dst, dst.size(), 0, 0, cv::INTER_AREA);
  return encode_rgb_jpeg(out, kThumbnailJpegQuality);
}

std::string build_report_html(const BuildResult& r, const BuildOptions& o, const std::string& to_out) {
  const Links links{o.out, to_out, o.config.output.overlay};
  const Corpus c = corpus_of(r);
  std::ostringstream s;
  s << page_head("gtbuild report \u2014 " + o.dataset.string()) << "<body>\n";
  s << "<header><h1>gtbuild report</h1><p><code>" << html(o.dataset.string()) << "</code> \u00b7 gtbuild "
    << html(provenance().version) << "</p></header>\n";
  const ReviewQueue queue = review_queue(r, o.config);
  s << "<nav><a href=\"#review\">Frames to check (" << queue.entries.size()
    << ")</a><a href=\"#summary\">Corpus</a><a href=\"#plots\">Statistics</a>"
    << (o.reference ? "<a href=\"#quality\">Quality</a>" : "") << "<a href=\"#problems\">Failures and warnings ("
    << r.failures.size() << " / " << r.warnings.size()
    << ")</a><a href=\"#gallery\">Gallery</a><a href=\"#parameters\">Parameters</a>"
       "<a href=\"#provenance\">Provenance and this run</a></nav>\n<main>\n";
  s << review_section(queue, links) << summary_section(r, c) << plots_section(r, c);
  if (o.reference) s << quality_section(r, o, links);
  s << problems_section(r) << gallery_section(r, links) << parameters_section(o) << provenance_section(o, links);
  s << "</main></body></html>\n";
  return s.str();
}

std::string build_report_run_html(const BuildResult& r, const BuildOptions& o) {
  std::ostringstream s;
  s << page_head("gtbuild run") << "<body class=\"run\"><div class=\"plots\"><table id=\"run-facts\">";
  auto row = [&s](const std::string& k, const std::string& v) {
    s << "<tr><th>" << html(k) << "</th><td>" << html(v) << "</td></tr>";
  };
  row("output", (o.out_name.empty() ? o.out : o.out_name).string());
  row("started (UTC)", r.started_utc);
  row("finished (UTC)", r.finished_utc);
  row("wall time", report::fixed(r.wall_seconds, 2) + " s");
  row("threads", std::to_string(r.threads));
  row("sequences", std::to_string(r.built) + " built, " + std::to_string(r.skipped) + " up to date, " +
                       std::to_string(r.removed) + " removed, " + std::to_string(r.failures.size()) + " failed");
  for (const std::string& n : r.run_notes) row("note", n);
  s << "</table>";
  {
    Plot p;
    p.id = "time-per-stage";
    p.title = "Time per stage (summed over frames)";
    p.unit = "seconds";
    p.decimals = 2;
    p.colour = "#8a6bb0";
    p.bars = {{"discover", r.times.discover, ""},
              {"load", r.times.load, ""},
              {"cluster", r.times.cluster, ""},
              {"label", r.times.label, ""},
              {"write", r.times.write, ""}};
    s << report::vertical_bars(p);
  }
  s << "</div></body></html>\n";
  return s.str();
}

std::unique_ptr<StagingDir> stage_build_report(const fs::path& dir, const BuildResult& r, const BuildOptions& o) {
  // The relative URL from DIR/report/ to OUT.
  std::string to_out = "../";
  std::error_code ec;
  const fs::path rel = fs::weakly_canonical(dir, ec).lexically_relative(fs::weakly_canonical(o.out, ec));
  for (const auto& part : rel)
    if (!part.empty() && part != ".") to_out += "../";
  // DIR/.report.staging.PID, put in place by commit (the previous report stays until the swap).
  auto staging = std::make_unique<StagingDir>(dir / "report");
  write_file_atomic(staging->dir / "index.html", build_report_html(r, o, to_out), Sync::writeback);
  write_file_atomic(staging->dir / "run.html", build_report_run_html(r, o), Sync::writeback);
  return staging;
}

void write_build_report(const fs::path& dir, const BuildResult& r, const BuildOptions& o) {
  stage_build_report(dir, r, o)->commit();
}

}  // namespace gtbuild
