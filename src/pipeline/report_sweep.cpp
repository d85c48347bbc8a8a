// The summary page of a parameter sweep (rendered for `gtbuild sweep`).
#include <algorithm>
#include <numeric>
#include <set>
#include <sstream>
#include <stdexcept>

#include "gtbuild/pipeline/report.hpp"
#include "report_svg.hpp"

namespace gtbuild {
using report::html;
using report::url_path;

namespace {

std::string figure_text(const SweepFigure& f, const std::optional<double>& v) {
  if (!v) return "n/a";
  if (f.share) return report::percent(*v);
  const double a = std::abs(*v);
  if (a == std::floor(a) && a < 1e12) return report::fixed(*v, 0);
  return report::fixed(*v, a >= 100 ? 1 : 3);
}

std::string point_name(const SweepReport& r, const SweepReportPoint& p) {
  std::string s;
  for (std::size_t i = 0; i < r.axes.size(); ++i) s += (i ? ", " : "") + r.axes[i] + "=" + p.values[i];
  return s.empty() ? "(default)" : s;
}

/// Point indices, best first by figure `k` (points without the figure last), grid order for ties.
std::vector<std::size_t> ranking(const SweepReport& r, std::size_t k) {
  std::vector<std::size_t> order(r.points.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  const bool higher = r.figures[k].higher_is_better;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const auto& va = r.points[a].figures[k];
    const auto& vb = r.points[b].figures[k];
    if (!va || !vb) return va.has_value() && !vb.has_value();
    return higher ? *va > *vb : *va < *vb;
  });
  return order;
}

/// A point with the wrong number of values or figures, or a ranking by no figure: std::invalid_argument.
void check_report(const SweepReport& r) {
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    if (r.points[i].values.size() != r.axes.size())
      throw std::invalid_argument("sweep_report_html: point " + std::to_string(i) + " has " +
                                  std::to_string(r.points[i].values.size()) + " values for " +
                                  std::to_string(r.axes.size()) + " axes");
    if (r.points[i].figures.size() != r.figures.size())
      throw std::invalid_argument("sweep_report_html: point " + std::to_string(i) + " has " +
                                  std::to_string(r.points[i].figures.size()) + " figures for " +
                                  std::to_string(r.figures.size()));
  }
  if (r.rank_by && *r.rank_by >= r.figures.size())
    throw std::invalid_argument("sweep_report_html: rank_by " + std::to_string(*r.rank_by) + " is not a figure");
}

/// The table of the points in `order` (the first one marked when `has_best`).
void points_section(std::ostringstream& s, const SweepReport& r, const std::vector<std::size_t>& order, bool has_best) {
  s << "<section id=\"points\"><h2>Points" << (r.rank_by ? ", best first by " + html(r.figures[*r.rank_by].name) : "")
    << "</h2><table id=\"sweep\"><tr>" << (r.rank_by ? "<th class=\"num\">rank</th>" : "");
  for (const std::string& a : r.axes) s << "<th><code>" << html(a) << "</code></th>";
  for (const SweepFigure& f : r.figures)
    s << "<th class=\"num\">" << html(f.name) << (f.higher_is_better ? " \u2191" : " \u2193") << "</th>";
  s << "<th></th></tr>";
  for (std::size_t rank = 0; rank < order.size(); ++rank) {
    const SweepReportPoint& p = r.points[order[rank]];
    s << "<tr" << (has_best && rank == 0 ? " class=\"best\"" : "") << ">";
    if (r.rank_by) s << "<td class=\"num\">" << rank + 1 << "</td>";
    for (const std::string& v : p.values) s << "<td><code>" << html(v) << "</code></td>";
    for (std::size_t k = 0; k < r.figures.size(); ++k)
      s << "<td class=\"num\">" << figure_text(r.figures[k], p.figures[k]) << "</td>";
    s << "<td>" << (p.link.empty() ? "" : "<a href=\"" + html(url_path(p.link)) + "\">report</a>") << "</td></tr>";
  }
  s << "</table></section>\n";
}

/// The grid of two axes as a map of the ranking figure: rows = first axis, columns = second.
std::string grid_heat_map(const SweepReport& r) {
  report::HeatMap m;
  m.id = "heat-map";
  m.title = r.figures[*r.rank_by].name + " over the grid";
  m.row_axis = r.axes[0];
  m.column_axis = r.axes[1];
  m.percent = r.figures[*r.rank_by].share;
  m.higher_is_better = r.figures[*r.rank_by].higher_is_better;
  for (const SweepReportPoint& p : r.points) {
    if (std::find(m.rows.begin(), m.rows.end(), p.values[0]) == m.rows.end()) m.rows.push_back(p.values[0]);
    if (std::find(m.columns.begin(), m.columns.end(), p.values[1]) == m.columns.end()) m.columns.push_back(p.values[1]);
  }
  m.cells.assign(m.rows.size(), std::vector<std::optional<double>>(m.columns.size()));
  for (const SweepReportPoint& p : r.points) {
    const auto i = static_cast<std::size_t>(std::find(m.rows.begin(), m.rows.end(), p.values[0]) - m.rows.begin());
    const auto j =
        static_cast<std::size_t>(std::find(m.columns.begin(), m.columns.end(), p.values[1]) - m.columns.begin());
    m.cells[i][j] = p.figures[*r.rank_by];
  }
  return report::heat_map(m);
}

/// The figures per point: the grid's heat map (two axes, ranked), one bar chart per figure.
void plots_section(std::ostringstream& s, const SweepReport& r) {
  s << "<section id=\"plots\"><h2>Figures per point</h2><div class=\"plots\">";
  if (r.axes.size() == 2 && r.rank_by) s << grid_heat_map(r);
  for (std::size_t k = 0; k < r.figures.size(); ++k) {
    report::Plot p;
    p.id = "figure-" + std::to_string(k);
    p.title = r.figures[k].name + (r.figures[k].higher_is_better ? " (higher is better)" : " (lower is better)");
    p.percent = r.figures[k].share;
    p.unit = r.figures[k].share ? "%" : "";
    p.decimals = -1;
    for (const SweepReportPoint& pt : r.points) p.bars.push_back({point_name(r, pt), pt.figures[k], ""});
    s << report::horizontal_bars(p);
  }
  s << "</div></section>\n";
}

}  // namespace

std::string sweep_report_html(const SweepReport& r) {
  check_report(r);
  std::vector<std::size_t> order(r.points.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  if (r.rank_by) order = ranking(r, *r.rank_by);
  const bool has_best = r.rank_by && !order.empty() && r.points[order.front()].figures[*r.rank_by].has_value();

  std::ostringstream s;
  s << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << html(r.title) << "</title><style>"
    << report::stylesheet() << "</style></head><body>\n<header><h1>" << html(r.title) << "</h1><p>" << r.points.size()
    << " points over " << r.axes.size() << " axes";
  for (const std::string& a : r.axes) s << " \u00b7 <code>" << html(a) << "</code>";
  s << "</p></header>\n<main>\n";
  if (!r.notes.empty()) {
    s << "<section id=\"notes\">";
    for (const std::string& n : r.notes) s << "<p>" << html(n) << "</p>";
    s << "</section>\n";
  }
  if (has_best) {
    const SweepReportPoint& b = r.points[order.front()];
    s << "<section id=\"best\"><h2>Best point</h2><p data-best=\"" << html(point_name(r, b)) << "\"><b>"
      << html(point_name(r, b)) << "</b>: " << html(r.figures[*r.rank_by].name) << " "
      << figure_text(r.figures[*r.rank_by], b.figures[*r.rank_by]);
    if (!b.link.empty()) s << " \u00b7 <a href=\"" << html(url_path(b.link)) << "\">report</a>";
    s << "</p></section>\n";
  }
  points_section(s, r, order, has_best);
  plots_section(s, r);
  s << "</main></body></html>\n";
  return s.str();
}

}  // namespace gtbuild
