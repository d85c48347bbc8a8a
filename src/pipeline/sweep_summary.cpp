// The summary of a sweep: summary.csv, summary.json, summary.md and the page summary.html.
#include <nlohmann/json.hpp>

#include <cstdio>
#include <sstream>

#include "gtbuild/pipeline/report.hpp"
#include "gtbuild/pipeline/sweep.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {

using json = nlohmann::ordered_json;

const char* write_name(SweepWrite w) {
  switch (w) {
    case SweepWrite::all:
      return "all";
    case SweepWrite::labels:
      return "labels";
    case SweepWrite::stats:
      return "stats";
  }
  return "all";
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}

/// Shell word for the reproduce command (single quotes when needed).
std::string shell_word(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._+-=/:,") ==
                        std::string::npos)
    return s;
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string build_command(const SweepOptions& o, const SweepPointResult& p) {
  std::string c = "gtbuild build " + shell_word(o.dataset.string()) + " --out " + shell_word("BUILD-" + p.point.name) +
                  " --config " + shell_word((o.out / "configs" / (p.point.name + ".json")).string());
  if (o.edits_root) c += " --edits " + shell_word(o.edits_root->string());
  return c;
}

std::string best_name(const SweepResult& r) {
  return r.ranking.empty() ? std::string() : r.points[r.ranking.front()].point.name;
}

std::string iou_text(const std::optional<double>& v) { return v ? fixed(*v, 4) : ""; }

}  // namespace

std::string sweep_summary_csv(const SweepResult& r, const SweepOptions& o) {
  std::ostringstream s;
  s << "rank,point";
  for (const GridAxis& a : o.axes) s << ',' << csv_field(a.item);
  s << ",sequences_complete,sequences_failed,objects_placed,objects_found,labelled_share,disturbed_pixels,"
       "cc_removed_pixels,mean_iou,missed_objects,reference_objects,seconds,dir\n";
  for (std::size_t rank = 0; rank < r.ranking.size(); ++rank) {
    const SweepPointResult& p = r.points[r.ranking[rank]];
    s << rank + 1 << ',' << csv_field(p.point.name);
    for (const std::string& v : p.point.values) s << ',' << csv_field(v);
    s << ',' << p.sequences_complete << ',' << p.sequences_failed << ',' << p.objects_placed << ',' << p.objects_found
      << ',' << fixed(p.labelled_share, 6) << ',' << p.disturbed_pixels << ',' << p.cc_removed_pixels << ','
      << iou_text(p.mean_iou) << ',' << (p.missed ? std::to_string(*p.missed) : "") << ','
      << (p.reference_objects ? std::to_string(*p.reference_objects) : "") << ',' << fixed(p.seconds, 3) << ','
      << csv_field(p.point.name + "/") << '\n';
  }
  return s.str();
}

std::string sweep_summary_json(const SweepResult& r, const SweepOptions& o) {
  json j;
  j["dataset"] = o.dataset.string();
  j["out"] = o.out.string();
  j["reference"] = o.reference ? json(o.reference->string()) : json();
  j["write"] = write_name(o.write);
  json axes = json::array();
  for (const GridAxis& a : o.axes) axes.push_back(json{{"item", a.item}, {"values", a.values}});
  j["axes"] = axes;
  j["ranked_by"] = r.ranked_by;
  j["evaluated_within_dmax"] = o.reference ? json(r.eval_max_dist) : json();
  j["best"] = r.ranking.empty() ? json() : json(best_name(r));
  j["shared_work"] = json{{"decodes_per_frame", r.loads},  {"clusterings_per_frame", r.clusterings},
                          {"points", r.points.size()},     {"discover_seconds", r.shared.discover},
                          {"load_seconds", r.shared.load}, {"cluster_seconds", r.shared.cluster}};
  j["run"] = json{{"started", r.started_utc},
                  {"finished", r.finished_utc},
                  {"wall_seconds", r.wall_seconds},
                  {"threads", r.threads}};
  json points = json::array();
  for (std::size_t rank = 0; rank < r.ranking.size(); ++rank) {
    const SweepPointResult& p = r.points[r.ranking[rank]];
    json values = json::object();
    for (std::size_t a = 0; a < o.axes.size(); ++a) values[o.axes[a].item] = p.point.values[a];
    json failures = json::array();
    for (const auto& f : p.build.failures) failures.push_back(json{{"sequence", f.id}, {"reason", f.message}});
    json x;
    x["rank"] = rank + 1;
    x["name"] = p.point.name;
    x["dir"] = p.point.name + "/";
    x["values"] = values;
    x["sets"] = p.point.sets;
    x["config"] = "configs/" + p.point.name + ".json";
    x["build_command"] = build_command(o, p);
    x["sequences_complete"] = p.sequences_complete;
    x["sequences_failed"] = p.sequences_failed;
    x["objects_placed"] = p.objects_placed;
    x["objects_found"] = p.objects_found;
    x["labelled_share"] = p.labelled_share;
    x["disturbed_pixels"] = p.disturbed_pixels;
    x["cc_removed_pixels"] = p.cc_removed_pixels;
    x["mean_iou"] = p.mean_iou ? json(*p.mean_iou) : json();
    x["missed_objects"] = p.missed ? json(*p.missed) : json();
    x["reference_objects"] = p.reference_objects ? json(*p.reference_objects) : json();
    if (!p.build.quality_error.empty()) x["quality_error"] = p.build.quality_error;
    x["seconds"] = p.seconds;
    x["failures"] = failures;
    points.push_back(x);
  }
  j["points"] = points;
  return j.dump(1) + "\n";
}

std::string sweep_summary_md(const SweepResult& r, const SweepOptions& o) {
  std::ostringstream s;
  s << "# Sweep of " << o.dataset.string() << "\n\n";
  s << r.points.size() << " points over";
  for (const GridAxis& a : o.axes) {
    s << " `" << a.item << "` (";
    for (std::size_t i = 0; i < a.values.size(); ++i) s << (i ? ", " : "") << a.values[i];
    s << ")";
  }
  s << "; " << r.sequences_found << " sequences";
  if (o.reference) s << "; reference " << o.reference->string();
  s << ".\n\n";
  if (!r.ranking.empty()) {
    const SweepPointResult& b = r.points[r.ranking.front()];
    s << "**Best point: " << b.point.name << "**";
    if (b.mean_iou)
      s << " (mean IoU " << fixed(*b.mean_iou, 4) << ", " << b.missed.value_or(0) << " of "
        << b.reference_objects.value_or(0) << " objects missed)";
    else
      s << " (" << b.objects_found << " of " << b.objects_placed << " objects found, " << b.sequences_complete
        << " sequences complete)";
    s << ". Ranked by " << r.ranked_by << ".\n\n";
  }
  s << "| rank | point |";
  for (const GridAxis& a : o.axes) s << " `" << a.item << "` |";
  s << " complete | failed | objects found | labelled | disturbed px | CC-removed px |";
  if (o.reference) s << " mean IoU | missed |";
  s << " seconds |\n|---:|---|";
  for (std::size_t a = 0; a < o.axes.size(); ++a) s << "---:|";
  s << "---:|---:|---:|---:|---:|---:|";
  if (o.reference) s << "---:|---:|";
  s << "---:|\n";
  for (std::size_t rank = 0; rank < r.ranking.size(); ++rank) {
    const SweepPointResult& p = r.points[r.ranking[rank]];
    s << "| " << rank + 1 << " | [" << p.point.name << "](" << p.point.name << "/) |";
    for (const std::string& v : p.point.values) s << " " << v << " |";
    s << " " << p.sequences_complete << " | " << p.sequences_failed << " | " << p.objects_found << " / "
      << p.objects_placed << " | " << fixed(100.0 * p.labelled_share, 1) << "% | " << p.disturbed_pixels << " | "
      << p.cc_removed_pixels << " |";
    if (o.reference)
      s << " " << (p.mean_iou ? fixed(*p.mean_iou, 4) : "n/a") << " | "
        << (p.missed ? std::to_string(*p.missed) : "n/a") << " |";
    s << " " << fixed(p.seconds, 1) << " |\n";
  }
  bool any_failed = false;
  for (const SweepPointResult& p : r.points) any_failed = any_failed || !p.build.failures.empty();
  if (any_failed) {
    s << "\n## Failed sequences\n\nA point that failed a sequence ranks below every point that failed none (its "
         "figures leave that sequence out).\n\n";
    for (std::size_t i : r.ranking) {
      const SweepPointResult& p = r.points[i];
      if (p.build.failures.empty()) continue;
      s << "- " << p.point.name << ": " << p.build.failures.size() << " sequence"
        << (p.build.failures.size() == 1 ? "" : "s") << " failed\n";
      for (const SequenceFailure& f : p.build.failures) s << "  - `" << f.id << "`: " << f.message << "\n";
    }
  }
  s << "\n*seconds*: the point's own work (Algorithm 1 and writing), summed over frames. Shared by all points, once: "
    << r.loads << " decode" << (r.loads == 1 ? "" : "s") << " and " << r.clusterings << " clustering"
    << (r.clusterings == 1 ? "" : "s") << " per frame, " << fixed(r.shared.load, 1) << " s loading and "
    << fixed(r.shared.cluster, 1) << " s clustering; the whole sweep took " << fixed(r.wall_seconds, 1) << " s on "
    << r.threads << " threads.\n\n";
  if (!r.ranking.empty()) {
    const SweepPointResult& b = r.points[r.ranking.front()];
    s << "A point's directory is what a separate build with its configuration writes (`configs/<point>.json`):\n\n"
      << "    " << build_command(o, b) << "\n\n";
    bool pinned = false;
    for (const std::string& set : b.point.sets) pinned = pinned || set.rfind("Cluster.MaxDepth=", 0) == 0;
    if (pinned)
      s << "Every point clusters up to the largest d_max (Cluster.MaxDepth is set in its configuration), so that "
           "one clustering serves all d_max values.\n";
  }
  return s.str();
}

std::string sweep_summary_html(const SweepResult& r, const SweepOptions& o) {
  SweepReport rep;
  rep.title = "sweep of " + o.dataset.string();
  for (const GridAxis& a : o.axes) rep.axes.push_back(a.item);
  // The first figure, by which the page orders its points (stably): rank_sweep's first key.
  rep.figures.push_back({"sequences failed", false, false});
  if (o.reference) {
    rep.figures.push_back({"mean IoU", true, false});
    rep.figures.push_back({"missed objects", false, false});
  } else {
    rep.figures.push_back({"sequences complete", true, false});
  }
  rep.figures.push_back({"objects found", true, false});
  rep.figures.push_back({"labelled share", true, true});
  rep.figures.push_back({"disturbed pixels", false, false});
  rep.figures.push_back({"CC-removed pixels", false, false});
  rep.figures.push_back({"seconds (own work)", false, false});
  rep.rank_by = 0;  // the points come in ranking order: a stable sort by the first key keeps it
  const bool reports = o.write == SweepWrite::all && !r.points.empty() && r.points.front().point.config.output.report;
  for (std::size_t i : r.ranking) {
    const SweepPointResult& p = r.points[i];
    SweepReportPoint x;
    x.values = p.point.values;
    x.figures.push_back(static_cast<double>(p.sequences_failed));
    if (o.reference) {
      x.figures.push_back(p.mean_iou);
      x.figures.push_back(p.missed ? std::optional<double>(static_cast<double>(*p.missed)) : std::nullopt);
    } else {
      x.figures.push_back(static_cast<double>(p.sequences_complete));
    }
    x.figures.push_back(static_cast<double>(p.objects_found));
    x.figures.push_back(p.labelled_share);
    x.figures.push_back(static_cast<double>(p.disturbed_pixels));
    x.figures.push_back(static_cast<double>(p.cc_removed_pixels));
    x.figures.push_back(p.seconds);
    if (reports) x.link = p.point.name + "/report/index.html";
    rep.points.push_back(std::move(x));
  }
  rep.notes.push_back("Ranked by " + r.ranked_by + ".");
  rep.notes.push_back(std::to_string(r.loads) + " decode(s) and " + std::to_string(r.clusterings) +
                      " clustering(s) per frame shared by " + std::to_string(r.points.size()) + " points.");
  if (o.reference) rep.notes.push_back("Reference: " + o.reference->string());
  return sweep_report_html(rep);
}

}  // namespace gtbuild
