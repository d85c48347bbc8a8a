// The sections of report/index.html of a build (report_sections.hpp); the page
// around them is report.cpp.
#include "report_sections.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <map>
#include <optional>
#include <sstream>

#include "gtbuild/config/config_io.hpp"
#include "report_svg.hpp"
#include "review.hpp"

namespace gtbuild {
namespace fs = std::filesystem;
using report::Bar;
using report::html;
using report::Plot;
using report::url_path;

namespace build_report {

namespace {

using json = nlohmann::ordered_json;

constexpr std::size_t kWorstFrames = 10;
constexpr std::size_t kReviewShown = 100;  ///< entries of the review queue on the page (review.json has all)

// ---------------------------------------------------------------- figures of a sequence

std::int64_t placed(const FrameRecord& f) {
  return f.index >= 2 && f.index < f.label_pixels.size() ? f.label_pixels[f.index] : 0;
}
std::int64_t visible(const FrameRecord& f) {
  std::int64_t n = 0;
  for (std::size_t l = 2; l < f.label_pixels.size(); ++l) n += f.label_pixels[l] > 0;
  return n;
}
std::int64_t labelled(const FrameRecord& f) {
  std::int64_t n = 0;
  for (std::size_t l = 1; l < f.label_pixels.size(); ++l) n += f.label_pixels[l];
  return n;
}

/// Sums over the frames k >= 2 of one sequence (frame 1 has nothing to compare).
struct SequenceFigures {
  std::int64_t frames = 0, images = 0, objects_placed = 0, objects_found = 0;
  std::int64_t pixels = 0, labelled = 0, disturbed = 0, cc_removed = 0, changed = 0;
  std::int64_t edits_applied = 0, edits_stale = 0;
  std::optional<double> share(std::int64_t part) const {
    if (pixels <= 0) return std::nullopt;
    return static_cast<double>(part) / static_cast<double>(pixels);
  }
};

SequenceFigures figures_of(const SequenceResult& s) {
  SequenceFigures f;
  f.frames = static_cast<std::int64_t>(s.frames.size());
  for (const FrameRecord& r : s.frames) {
    if (r.index < 2) continue;
    ++f.images;
    ++f.objects_placed;
    f.objects_found += placed(r) > 0;
    f.pixels += r.total_pixels;
    f.labelled += labelled(r);
    f.disturbed += r.counters.changes.disturbed;
    f.cc_removed += r.counters.cc.removed_pixels;
    f.changed += r.counters.changes.changed;
  }
  for (const EditOutcome& o : s.edits.outcomes) (o.stale ? f.edits_stale : f.edits_applied) += 1;
  return f;
}

std::string opt_share(const std::optional<double>& v, int decimals = 1) {
  return v ? report::percent(*v, decimals) : "n/a";
}
std::string opt_num(const std::optional<double>& v, int decimals = 3) {
  return v ? report::fixed(*v, decimals) : "n/a";
}

std::string card(const std::string& key, const std::string& value, const std::string& label,
                 const std::string& cls = "") {
  return "<div class=\"card" + (cls.empty() ? "" : " " + cls) + "\"><div class=\"n\" data-stat=\"" + key + "\">" +
         html(value) + "</div><div class=\"l\">" + html(label) + "</div></div>";
}

// ---------------------------------------------------------------- sections

}  // namespace

Corpus corpus_of(const BuildResult& r) {
  Corpus c;
  for (const SequenceResult& s : r.sequences) {
    if (!s.ok) continue;
    ++c.built;
    const SequenceFigures f = figures_of(s);
    c.frames += f.frames;
    c.images += f.images;
    c.objects_placed += f.objects_placed;
    c.objects_found += f.objects_found;
    c.pixels += f.pixels;
    c.labelled += f.labelled;
    c.disturbed += f.disturbed;
    c.cc_removed += f.cc_removed;
    c.edits_applied += f.edits_applied;
    c.edits_stale += f.edits_stale;
    for (const FrameRecord& fr : s.frames) {
      if (fr.index < 2) continue;
      ++c.per_image[visible(fr)];
      if (placed(fr) > 0) c.sizes.push_back(placed(fr));
      c.object_pixels += labelled(fr) - (fr.label_pixels.size() > 1 ? fr.label_pixels[1] : 0);
    }
  }
  return c;
}
namespace {

/// "2 dropped (max_dist) · 1 not_found": the objects not found, by status and cause ("" when all were).
std::string not_found_summary(const std::vector<const SequenceResult*>& sequences) {
  std::map<std::string, int> by;
  for (const SequenceResult* q : sequences)
    for (const ObjectAccount& a : object_account(*q))
      if (a.status != "found" && a.status != "corrected")
        ++by[a.cause.empty() ? a.status : a.status + " (" + a.cause + ")"];
  std::string out;
  for (const auto& [k, n] : by) out += (out.empty() ? "" : " \u00b7 ") + std::to_string(n) + " " + k;
  return out;
}

}  // namespace

std::string summary_section(const BuildResult& r, const Corpus& c) {
  const auto share = [&](std::int64_t part) -> std::optional<double> {
    if (c.pixels <= 0) return std::nullopt;
    return static_cast<double>(part) / static_cast<double>(c.pixels);
  };
  std::ostringstream s;
  s << "<section id=\"summary\"><h2>Corpus</h2><div class=\"cards\">";
  s << card("sequences_built", std::to_string(c.built) + " / " + std::to_string(r.sequences_found),
            "sequences built / found");
  s << card("sequences_failed", std::to_string(r.failures.size()), "sequences failed", r.failures.empty() ? "" : "bad");
  s << card("frames", std::to_string(c.frames), "frames");
  s << card("images_with_objects", std::to_string(c.images), "images with objects (k \u2265 2)");
  s << card("objects_found", std::to_string(c.objects_found) + " / " + std::to_string(c.objects_placed),
            "objects found / placed");
  s << card("labelled_share", opt_share(share(c.labelled)), "pixels labelled (k \u2265 2)");
  s << card("object_share", opt_share(share(c.object_pixels)), "pixels on objects (k \u2265 2)");
  s << card("disturbed_pixels", report::count(c.disturbed), "disturbed pixels");
  s << card("cc_removed_pixels", report::count(c.cc_removed), "pixels removed by the CC filter");
  s << card("edits", std::to_string(c.edits_applied) + " / " + std::to_string(c.edits_stale), "edits applied / stale",
            c.edits_stale ? "warn" : "");
  s << card("warnings", std::to_string(r.warnings.size()), "warnings", r.warnings.empty() ? "" : "warn");
  if (r.quality) {
    const QualityTotals& q = r.quality->quality.all;
    s << card("mean_iou", opt_num(q.mean_iou()), "mean IoU (reference)");
    s << card("missed", std::to_string(q.missed) + " / " + std::to_string(q.instances), "objects missed (IoU < 0.5)",
              q.missed ? "warn" : "");
  }
  s << "</div>";
  std::vector<const SequenceResult*> built;
  for (const SequenceResult& q : r.sequences)
    if (q.ok) built.push_back(&q);
  const std::string missing = not_found_summary(built);
  if (!missing.empty())
    s << "<p id=\"objects-not-found\">Objects not found: " << html(missing)
      << " (each object with its reason in its sequence's account, in the gallery).</p>";
  s << "</section>\n";
  return s.str();
}

std::string plots_section(const BuildResult& r, const Corpus& c) {
  std::ostringstream s;
  s << "<section id=\"plots\"><h2>Statistics</h2><div class=\"plots\">";
  {
    Plot p;
    p.id = "objects-per-image";
    p.title = "Objects per image";
    p.unit = "images";
    const std::int64_t most = c.per_image.empty() ? 0 : c.per_image.rbegin()->first;
    for (std::int64_t n = 0; n <= most; ++n) {
      const auto it = c.per_image.find(n);
      p.bars.push_back({std::to_string(n), static_cast<double>(it == c.per_image.end() ? 0 : it->second), ""});
    }
    s << report::vertical_bars(p);
  }
  {
    Plot p;
    p.id = "object-sizes";
    p.title = "Object sizes when placed";
    p.unit = "objects";
    p.colour = "#5a8f4e";
    const std::int64_t edges[] = {0, 500, 1000, 5000, 20000};
    const char* names[] = {"<500", "500-1k", "1k-5k", "5k-20k", "\u226520k"};
    std::int64_t bins[5] = {0, 0, 0, 0, 0};
    for (std::int64_t v : c.sizes) {
      int b = 4;
      while (b > 0 && v < edges[b]) --b;
      ++bins[b];
    }
    for (int b = 0; b < 5; ++b) p.bars.push_back({std::string(names[b]) + " px", static_cast<double>(bins[b]), ""});
    s << report::vertical_bars(p);
  }
  Plot lab, dist, cc;
  lab.id = "labelled-share";
  lab.title = "Pixels labelled per sequence (k \u2265 2)";
  dist.id = "disturbed-share";
  dist.title = "Disturbed pixels per sequence";
  dist.colour = "#c0703a";
  cc.id = "cc-removed-share";
  cc.title = "Pixels removed by the CC filter per sequence";
  cc.colour = "#a04f7c";
  for (Plot* p : {&lab, &dist, &cc}) {
    p->percent = true;
    p->unit = "% of pixels";
  }
  for (const SequenceResult& q : r.sequences) {
    if (!q.ok) continue;
    const SequenceFigures f = figures_of(q);
    lab.bars.push_back({q.id, f.share(f.labelled), std::to_string(f.objects_found) + " objects"});
    dist.bars.push_back({q.id, f.share(f.disturbed), report::count(f.disturbed) + " px"});
    cc.bars.push_back({q.id, f.share(f.cc_removed), report::count(f.cc_removed) + " px"});
  }
  s << report::horizontal_bars(lab) << report::horizontal_bars(dist) << report::horizontal_bars(cc);
  s << "</div>";

  // The numbers behind the per-sequence plots.
  s << "<h3>Sequences</h3><table id=\"sequences\"><tr><th>sequence</th><th>status</th><th class=\"num\">frames</th>"
       "<th class=\"num\">objects found / placed</th><th class=\"num\">labelled</th><th class=\"num\">disturbed</th>"
       "<th class=\"num\">CC-removed</th><th class=\"num\">edits applied / stale</th><th>camera</th></tr>";
  for (const SequenceResult& q : r.sequences) {
    if (!q.ok) continue;  // with the failures below (a merge of shards knows them only from there)
    const SequenceFigures f = figures_of(q);
    s << "<tr><td><a href=\"#seq-" << html(url_path(q.id)) << "\"><code>" << html(q.id)
      << "</code></a></td><td>built</td><td class=\"num\">" << f.frames << "</td><td class=\"num\">" << f.objects_found
      << " / " << f.objects_placed;
    const std::string missing = not_found_summary({&q});
    if (!missing.empty()) s << " <span class=\"muted\">(" << html(missing) << ")</span>";
    s << "</td><td class=\"num\">" << opt_share(f.share(f.labelled)) << "</td><td class=\"num\">"
      << opt_share(f.share(f.disturbed), 2) << "</td><td class=\"num\">" << opt_share(f.share(f.cc_removed), 2)
      << "</td><td class=\"num\">" << f.edits_applied << " / " << f.edits_stale << "</td><td class=\"muted\">"
      << html(q.camera_source) << "</td></tr>";
  }
  for (const SequenceFailure& f : r.failures)
    s << "<tr><td><code>" << html(f.id) << "</code></td><td class=\"bad\">failed</td><td colspan=\"7\">"
      << html(f.message) << "</td></tr>";
  s << "</table></section>\n";
  return s.str();
}

std::string problems_section(const BuildResult& r) {
  std::ostringstream s;
  s << "<section id=\"problems\"><h2>Failures and warnings</h2>";
  if (r.failures.empty() && r.warnings.empty()) s << "<p class=\"muted\">None.</p>";
  if (!r.failures.empty()) {
    s << "<h3 class=\"bad\">" << r.failures.size() << " failed sequence" << (r.failures.size() == 1 ? "" : "s")
      << "</h3><table id=\"failures\"><tr><th>sequence</th><th>reason</th></tr>";
    for (const auto& f : r.failures)
      s << "<tr><td><code>" << html(f.id) << "</code></td><td>" << html(f.message) << "</td></tr>";
    s << "</table>";
  }
  if (!r.warnings.empty()) {
    s << "<h3 class=\"warn\">" << r.warnings.size() << " warning" << (r.warnings.size() == 1 ? "" : "s")
      << "</h3><ul id=\"warnings\">";
    for (const auto& w : r.warnings) s << "<li>" << html(w) << "</li>";
    s << "</ul>";
  }
  // Stale edits: corrections that no longer change anything (the data or the parameters moved).
  bool header = false;
  for (const SequenceResult& q : r.sequences)
    for (const EditOutcome& o : q.edits.outcomes) {
      if (!o.stale) continue;
      if (!header) {
        s << "<h3 class=\"warn\">Stale edits</h3><table id=\"stale-edits\"><tr><th>edit file</th><th>edit</th>"
             "<th>frame</th><th>reason</th></tr>";
        header = true;
      }
      s << "<tr><td><code>" << html(q.edits.file) << "</code></td><td>edits[" << o.index << "] " << html(o.op)
        << "</td><td>" << html(o.frame) << "</td><td>" << html(o.stale_reason) << "</td></tr>";
    }
  if (header) s << "</table>";
  s << "</section>\n";
  return s.str();
}
namespace {

/// The frames with the lowest scores, worst first.
void worst_frames_table(std::ostringstream& s, const EvalResult& e, const Links& links) {
  const std::vector<FrameRef> worst = worst_frames(e, kWorstFrames);
  s << "<h3>Worst frames first</h3><table id=\"worst-frames\"><tr><th></th><th>sequence</th><th>frame</th>"
       "<th class=\"num\">score</th><th class=\"num\">objects</th><th class=\"num\">mean IoU</th>"
       "<th class=\"num\">missed</th><th class=\"num\">spurious</th></tr>";
  for (const FrameRef& w : worst) {
    QualityTotals t;
    t.add(w.frame->metrics);
    const std::string& id = w.sequence->id;
    const std::string& stem = w.frame->stem;
    s << "<tr><td>";
    if (links.has_thumb(id, stem)) s << links.picture(id, stem, 56);
    s << "</td><td><code>" << html(id) << "</code></td><td>" << html(stem) << "</td><td class=\"num\">"
      << report::fixed(w.frame->metrics.score(), 3) << "</td><td class=\"num\">" << t.instances
      << "</td><td class=\"num\">" << opt_num(t.mean_iou()) << "</td><td class=\"num\">" << t.missed
      << "</td><td class=\"num\">" << t.spurious_objects << "</td></tr>";
  }
  s << "</table>";
}

}  // namespace

std::string quality_section(const BuildResult& r, const BuildOptions& o, const Links& links) {
  std::ostringstream s;
  s << "<section id=\"quality\"><h2>Quality against the reference</h2>";
  if (!r.quality) {
    s << "<p class=\"bad\">" << html(r.quality_error) << "</p></section>\n";
    return s.str();
  }
  const EvalResult& e = *r.quality;
  const QualityTotals& q = e.quality.all;
  s << "<p>Reference <code>" << html(o.reference ? o.reference->string() : "") << "</code>; d_max applied to its "
    << "depth: " << (e.max_dist ? report::fixed(*e.max_dist, 3) + " m" : std::string("none")) << ". " << e.evaluated()
    << " of " << e.sequences.size() << " reference sequences evaluated.</p><div class=\"cards\">";
  s << card("q_instances", std::to_string(q.instances), "object instances");
  s << card("q_mean_iou", opt_num(q.mean_iou()), "mean IoU");
  s << card("q_precision", opt_num(q.mean_precision()), "mean precision");
  s << card("q_recall", opt_num(q.mean_recall()), "mean recall");
  s << card("q_missed", opt_share(q.missed_share()), "missed (IoU < 0.5)");
  s << card("q_spurious", std::to_string(q.spurious_objects), "spurious objects");
  s << card("q_labelled", opt_share(q.labelled_share()), "reference pixels labelled");
  s << "</div><div class=\"plots\">";
  // The IoU plots: one style, their own bars.
  auto iou_plot = [](const char* id, const char* title) {
    Plot plot;
    plot.id = id;
    plot.title = title;
    plot.unit = "IoU";
    plot.decimals = 3;
    plot.colour = "#2f7d6d";
    return plot;
  };
  Plot p = iou_plot("iou-per-sequence", "Mean IoU per sequence");
  for (const SequenceEval& se : e.sequences)
    p.bars.push_back({se.id, se.ok ? se.quality.all.mean_iou() : std::nullopt, se.ok ? "" : "failed"});
  s << report::horizontal_bars(p);
  Plot b = iou_plot("iou-by-size", "Mean IoU by object size");
  for (std::size_t i = 0; i < kSizeBuckets; ++i)
    b.bars.push_back({std::string(size_bucket_name(i)) + " px", e.quality.by_size[i].mean_iou(),
                      std::to_string(e.quality.by_size[i].instances) + " objects"});
  s << report::vertical_bars(b);
  Plot a = iou_plot("iou-by-age", "Mean IoU by object age");
  for (std::size_t i = 0; i < kAgeClasses; ++i)
    a.bars.push_back({std::string(age_class_name(i)) == "placed" ? "placed in the frame" : "placed earlier",
                      e.quality.by_age[i].mean_iou(), std::to_string(e.quality.by_age[i].instances) + " objects"});
  s << report::vertical_bars(a) << "</div>";
  const ErosionTotals& er = e.quality.erosion;
  s << "<p id=\"erosion\">Erosion: of the pixels of the " << er.objects
    << " objects placed before the last frame of their sequence that were labelled right in their own frame and are "
       "still theirs in the last frame, "
    << opt_share(er.pooled_share()) << " are lost in the last frame (mean per object " << opt_share(er.mean_share())
    << "; " << er.eroded_objects << " objects lost more than 1%).</p>";

  worst_frames_table(s, e, links);
  if (!e.failures.empty()) {
    s << "<h3 class=\"bad\">Not evaluated</h3><table><tr><th>sequence</th><th>reason</th></tr>";
    for (const auto& f : e.failures)
      s << "<tr><td><code>" << html(f.id) << "</code></td><td>" << html(f.message) << "</td></tr>";
    s << "</table>";
  }
  if (!e.warnings.empty()) {
    s << "<ul>";
    for (const auto& w : e.warnings) s << "<li class=\"warn\">" << html(w) << "</li>";
    s << "</ul>";
  }
  s << "</section>\n";
  return s.str();
}
namespace {

std::string account_html(const SequenceResult& q);

}  // namespace

std::string gallery_section(const BuildResult& r, const Links& links) {
  std::ostringstream s;
  s << "<section id=\"gallery\"><h2>Gallery</h2><p class=\"muted\">The overlay of every frame: objects in their "
       "colour over the greyed scene, background brighter, unlabelled pixels dark. Click a picture for the full "
       "image.</p>";
  for (const SequenceResult& q : r.sequences) {
    if (!q.ok) continue;  // listed with its reason under failures
    s << "<details open id=\"seq-" << html(url_path(q.id)) << "\" class=\"sequence\" data-sequence=\"" << html(q.id)
      << "\"><summary><b><code>" << html(q.id) << "</code></b> ";
    const SequenceFigures f = figures_of(q);
    s << "<span class=\"muted\">" << f.frames << " frames, " << f.objects_found << " objects, " << q.width << "\u00d7"
      << q.height << ", labelled " << opt_share(f.share(f.labelled)) << "</span></summary>";
    for (const auto& w : q.warnings) s << "<p class=\"warn\">" << html(w) << "</p>";
    s << account_html(q);
    s << "<div class=\"gallery\">";
    for (const FrameRecord& fr : q.frames) {
      if (!links.has_thumb(q.id, fr.stem)) continue;
      s << "<figure>" << links.picture(q.id, fr.stem);
      s << "<figcaption>" << html(fr.stem) << " \u00b7 k=" << fr.index;
      if (fr.index >= 2)
        s << " \u00b7 " << visible(fr) << " obj \u00b7 +" << report::count(placed(fr)) << " px";
      else
        s << " \u00b7 empty scene";
      if (fr.edits_applied) s << " \u00b7 " << fr.edits_applied << " edit" << (fr.edits_applied == 1 ? "" : "s");
      s << "</figcaption></figure>";
    }
    s << "</div></details>";
  }
  s << "</section>\n";
  return s.str();
}

/// The review queue: the frames to check, ranked, each with its reasons and
/// its overlay with the reasons' pixels outlined (docs/review.md).
std::string review_section(const ReviewQueue& q, const Links& links) {
  std::ostringstream s;
  s << "<section id=\"review\"><h2>Frames to check</h2>";
  if (q.entries.empty()) {
    s << "<p id=\"review-none\">Nothing to check: no frame of the " << q.frames
      << " frames has a reason to be looked at (docs/review.md lists the reasons).</p>";
  } else {
    s << "<p id=\"review-count\"><b>" << q.entries.size() << "</b> of " << q.frames
      << " frames to check, highest score first (score = \u03a3 weight \u00d7 severity over the frame's reasons, "
         "docs/review.md); "
      << (q.entries.size() > kReviewShown ? "the first " + std::to_string(kReviewShown) + " here, " : std::string())
      << "all of them in <a href=\"" << html(url_path(links.to_out)) << "review.json\">review.json</a>. Each picture "
      << "is the frame's overlay with the pixels of its reasons outlined in the reason's colour; click it for the "
         "full overlay.</p><ol class=\"review\" id=\"review-queue\">";
    std::size_t rank = 0;
    for (const ReviewEntry& e : q.entries) {
      if (rank >= kReviewShown) break;
      ++rank;
      s << "<li class=\"review-entry\" id=\"review-" << html(url_path(e.sequence + "-" + e.stem))
        << "\" data-sequence=\"" << html(e.sequence) << "\" data-frame=\"" << html(e.stem) << "\" data-score=\""
        << report::fixed(e.score, 3) << "\">";
      const std::string target = links.overlays ? links.overlay(e.sequence, e.stem) : links.thumb(e.sequence, e.stem);
      const std::string img = links.overlays ? target : links.thumb(e.sequence, e.stem);
      if (links.has_thumb(e.sequence, e.stem) && e.width > 0 && e.height > 0) {
        s << "<a class=\"outlined\" href=\"" << html(url_path(target)) << "\"><img src=\"" << html(url_path(img))
          << "\" width=\"320\" height=\"" << (320 * e.height + e.width / 2) / e.width << "\" alt=\""
          << html(e.sequence + " " + e.stem) << "\"><svg viewBox=\"0 0 " << e.width << " " << e.height
          << "\" preserveAspectRatio=\"none\">";
        for (std::size_t i = 0; i < e.reasons.size(); ++i)
          for (const PixelRegion& g : e.reasons[i].regions)
            s << "<rect class=\"r" << i % 6 << "\" data-reason=\"" << html(e.reasons[i].code) << "\" x=\"" << g.x
              << "\" y=\"" << g.y << "\" width=\"" << g.width << "\" height=\"" << g.height << "\"><title>"
              << html(e.reasons[i].code + ": " + std::to_string(g.pixels) + " px") << "</title></rect>";
        s << "</svg></a>";
      }
      s << "<div><b>" << rank << ".</b> <code>" << html(e.sequence) << "</code> frame <b>" << html(e.stem)
        << "</b> (k=" << e.index << ") \u00b7 score " << report::fixed(e.score, 3) << "<ul>";
      for (std::size_t i = 0; i < e.reasons.size(); ++i) {
        const ReviewReason& r = e.reasons[i];
        s << "<li class=\"reason\" data-reason=\"" << html(r.code) << "\"><span class=\"swatch r" << i % 6
          << "\"></span><b>" << html(r.code) << "</b> (" << report::fixed(r.severity, 2) << " \u00d7 "
          << report::fixed(r.weight, 2) << "): " << html(r.text);
        if (!r.regions.empty()) s << " <span class=\"muted\">outlined: " << html(r.outline) << "</span>";
        s << "</li>";
      }
      s << "</ul></div></li>";
    }
    s << "</ol>";
  }
  s << "<h3>Sequences</h3><ul id=\"review-sequences\">";
  for (const ReviewQueue::Sequence& q2 : q.sequences) {
    s << "<li data-sequence=\"" << html(q2.id) << "\"><code>" << html(q2.id) << "</code>: ";
    if (!q2.failure.empty())
      s << "<span class=\"bad\">failed</span> \u2014 " << html(q2.failure);
    else if (q2.to_check == 0)
      s << "<span class=\"review-clean\">nothing to check</span> (" << q2.frames << " frames, " << q2.found << "/"
        << q2.placed << " objects found)";
    else
      s << q2.to_check << " of " << q2.frames << " frames to check, " << q2.found << "/" << q2.placed
        << " objects found";
    s << "</li>";
  }
  s << "</ul>";
  if (!q.sequence_edits.empty()) {
    s << "<h3 class=\"warn\">Stale edits of no frame</h3><ul>";
    for (const auto& e : q.sequence_edits)
      s << "<li><code>" << html(e.file) << "</code> edits[" << e.index << "] " << html(e.op) << ": " << html(e.reason)
        << "</li>";
    s << "</ul>";
  }
  s << "</section>\n";
  return s.str();
}
namespace {

/// What became of every placed object of a sequence: "16/20 found" and why not the others.
std::string account_html(const SequenceResult& q) {
  const std::vector<ObjectAccount> accounts = object_account(q);
  std::map<std::string, int> by;
  int found = 0;
  for (const ObjectAccount& a : accounts) {
    if (a.status == "found" || a.status == "corrected") ++found;
    ++by[a.cause.empty() ? a.status : a.status + " (" + a.cause + ")"];
  }
  std::ostringstream s;
  s << "<div class=\"account\" data-sequence=\"" << html(q.id) << "\"><p><b data-stat=\"found\">" << found << "/"
    << accounts.size() << " found</b>";
  for (const auto& [k, n] : by)
    if (k != "found") s << " \u00b7 " << n << " " << html(k);
  s << "</p>";
  if (!accounts.empty()) {
    s << "<details><summary>Objects</summary><table class=\"objects\"><tr><th class=\"num\">object</th><th>frame"
         "</th><th>status</th><th class=\"num\">pixels</th><th class=\"num\">area</th><th class=\"num\">depth</th>"
         "<th>reason</th></tr>";
    for (const ObjectAccount& a : accounts)
      s << "<tr data-object=\"" << a.label << "\" data-status=\"" << html(a.status) << "\"><td class=\"num\">"
        << a.label << "</td><td>" << html(a.frame) << "</td><td>" << html(a.status)
        << (a.cause.empty() ? "" : " (" + html(a.cause) + ")") << "</td><td class=\"num\">"
        << (a.region.pixels > 0 ? report::count(a.region.pixels) : "") << "</td><td class=\"num\">"
        << (a.region.pixels > 0 ? report::fixed(a.region.area_m2 * 1e4, 1) + " cm\u00b2" : "")
        << "</td><td class=\"num\">" << (a.region.depth_m > 0 ? report::fixed(a.region.depth_m, 2) + " m" : "")
        << "</td><td>" << html(a.reason) << "</td></tr>";
    s << "</table></details>";
  }
  s << "</div>";
  return s.str();
}

}  // namespace

std::string parameters_section(const BuildOptions& o) {
  const json eff = json::parse(config_to_json(o.config));
  const json def = json::parse(config_to_json(Config{}));
  std::ostringstream s;
  s << "<section id=\"parameters\"><h2>Parameters</h2><p class=\"muted\">The effective configuration; items that "
       "differ from the built-in default are highlighted.</p><table id=\"config\"><tr><th>item</th><th>value</th>"
       "<th>default</th><th>unit</th><th>meaning</th></tr>";
  for (const ConfigItemInfo& it : config_items()) {
    const std::string v = eff.contains(it.name) ? eff[it.name].dump() : "",
                      d = def.contains(it.name) ? def[it.name].dump() : "";
    s << "<tr" << (v != d ? " class=\"nondefault\"" : "") << "><td><code>" << html(it.name) << "</code></td><td><code>"
      << html(v) << "</code></td><td><code>" << html(d) << "</code></td><td>" << html(it.unit) << "</td><td>"
      << html(it.description) << "</td></tr>";
  }
  s << "</table></section>\n";
  return s.str();
}

std::string provenance_section(const BuildOptions& o, const Links& links) {
  const Provenance p = provenance();
  const std::string out = html(url_path(links.to_out));
  std::ostringstream s;
  s << "<section id=\"provenance\"><h2>Provenance</h2><table>";
  auto row = [&s](const std::string& k, const std::string& v) {
    s << "<tr><th>" << html(k) << "</th><td>" << html(v) << "</td></tr>";
  };
  row("gtbuild", p.version + " (" + p.git_commit + ")");
  row("libraries", "PCL " + p.pcl + ", OpenCV " + p.opencv + ", TBB " + p.tbb);
  row("dataset", o.dataset.string());
  if (o.edits_root) row("edits", o.edits_root->string());
  if (o.reference) row("reference", o.reference->string());
  s << "</table><p class=\"muted\">The same facts are in <a href=\"" << out
    << "dataset_stats.json\">dataset_stats.json</a>; one row per frame in <a href=\"" << out
    << "frames.csv\">frames.csv</a>";
  if (o.config.output.coco) s << "; COCO annotations in <a href=\"" << out << "coco.json\">coco.json</a>";
  s << ".</p><h3>This run</h3><iframe id=\"run\" src=\"run.html\" title=\"this run\"></iframe></section>\n";
  return s.str();
}

}  // namespace build_report
}  // namespace gtbuild
