#include "report_svg.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>

namespace gtbuild::report {

namespace {
/// Length of the well-formed UTF-8 sequence at text[i] (lead byte >= 0x80), 0 if it is none.
std::size_t utf8_length(const std::string& text, std::size_t i) {
  const auto c = static_cast<unsigned char>(text[i]);
  const std::size_t n = (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
  if (n == 0 || i + n > text.size()) return 0;
  std::uint32_t cp = n == 2 ? (c & 0x1Fu) : n == 3 ? (c & 0x0Fu) : (c & 0x07u);
  for (std::size_t k = 1; k < n; ++k) {
    const auto d = static_cast<unsigned char>(text[i + k]);
    if ((d >> 6) != 0x2) return 0;
    cp = (cp << 6) | (d & 0x3Fu);
  }
  const std::uint32_t min[] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < min[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}
}  // namespace

std::string html(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (static_cast<unsigned char>(c) >= 0x80) {
      // Bytes that are not UTF-8 (quoted from a damaged file) would make the
      // page invalid: each becomes U+FFFD, the replacement character.
      const std::size_t n = utf8_length(text, i);
      if (n == 0) {
        out += "\xEF\xBF\xBD";
      } else {
        out.append(text, i, n);
        i += n - 1;
      }
      continue;
    }
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string url_path(const std::string& path) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : path) {
    if (std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~' || c == '/') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

std::string fixed(double value, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

std::string significant(double value, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, value);
  return buf;
}

std::string percent(double fraction, int decimals) { return fixed(100.0 * fraction, decimals) + " %"; }

std::string count(long long n) {
  std::string digits = std::to_string(n < 0 ? -n : n), out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += "\u2009";
    out += digits[i];
  }
  return n < 0 ? "-" + out : out;
}

namespace {

/// Axis from 0 to `top` in `ticks` steps of a 1-2-5 size.
struct Scale {
  double top = 1.0, step = 0.25;
  explicit Scale(double max_value) {
    if (!(max_value > 0.0) || !std::isfinite(max_value)) max_value = 1.0;
    const double raw = max_value / 4.0;
    const double p10 = std::pow(10.0, std::floor(std::log10(raw)));
    const double f = raw / p10;
    step = (f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 5.0 ? 5.0 : 10.0) * p10;
    top = std::ceil(max_value / step - 1e-9) * step;
  }
};

std::string value_text(const Plot& p, double v) {
  if (p.percent) return percent(v, v < 0.01 ? 2 : 1);
  return p.decimals < 0 ? significant(v, 3) : fixed(v, p.decimals);
}

std::string tick_text(const Plot& p, double v, double step) {
  const auto decimals = [](double st) { return st < 0.1 ? 2 : st < 1 ? 1 : 0; };
  if (p.percent) return fixed(v * 100.0, decimals(step * 100.0));
  return fixed(v, decimals(step));
}

double max_value(const Plot& p) {
  double m = 0.0;
  for (const Bar& b : p.bars)
    if (b.value) m = std::max(m, *b.value);
  return m;
}

std::string svg_open(const Plot& p, int w, int h) {
  std::ostringstream s;
  s << "<svg class=\"plot\" data-plot=\"" << html(p.id) << "\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w
    << "\" height=\"" << h << "\" viewBox=\"0 0 " << w << ' ' << h << "\" role=\"img\" aria-label=\"" << html(p.title)
    << "\"><title>" << html(p.title) << "</title>"
    << "<text class=\"t\" x=\"4\" y=\"15\">" << html(p.title) << "</text>";
  return s.str();
}

std::string truncate(const std::string& s, std::size_t n) {
  if (s.size() <= n) return s;
  return "\u2026" + s.substr(s.size() - (n - 1));  // keep the end: sequence paths differ at the end
}

}  // namespace

std::string vertical_bars(const Plot& p) {
  const int n = std::max<int>(1, static_cast<int>(p.bars.size()));
  const bool rotate = n > 8;
  const int left = 52, right = 12, top = 28, bottom = rotate ? 70 : 40;
  const int slot = std::max(18, std::min(70, 360 / n));
  const int pw = slot * n, ph = 160;
  const int w = left + pw + right, h = top + ph + bottom;
  const Scale sc(max_value(p));
  std::ostringstream s;
  s << svg_open(p, w, h);
  for (double t = 0.0; t <= sc.top + 1e-9; t += sc.step) {
    const double y = top + ph - ph * t / sc.top;
    s << "<line class=\"g\" x1=\"" << left << "\" x2=\"" << left + pw << "\" y1=\"" << fixed(y, 1) << "\" y2=\""
      << fixed(y, 1) << "\"/><text class=\"a\" x=\"" << left - 4 << "\" y=\"" << fixed(y + 3, 1)
      << "\" text-anchor=\"end\">" << tick_text(p, t, sc.step) << "</text>";
  }
  s << "<text class=\"a\" transform=\"translate(12 " << top + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
    << html(p.unit) << "</text>";
  for (int i = 0; i < static_cast<int>(p.bars.size()); ++i) {
    const Bar& b = p.bars[static_cast<std::size_t>(i)];
    const double x = left + slot * i + slot * 0.15, bw = slot * 0.7;
    const double cx = left + slot * i + slot * 0.5;
    if (b.value) {
      const double bh = ph * std::max(0.0, *b.value) / sc.top;
      s << "<rect fill=\"" << p.colour << "\" x=\"" << fixed(x, 1) << "\" y=\"" << fixed(top + ph - bh, 1)
        << "\" width=\"" << fixed(bw, 1) << "\" height=\"" << fixed(bh, 1) << "\"><title>" << html(b.label) << ": "
        << value_text(p, *b.value) << (b.note.empty() ? "" : " (" + html(b.note) + ")") << "</title></rect>";
      s << "<text class=\"v\" x=\"" << fixed(cx, 1) << "\" y=\"" << fixed(top + ph - bh - 3, 1)
        << "\" text-anchor=\"middle\">" << value_text(p, *b.value) << "</text>";
    }
    if (rotate)
      s << "<text class=\"a\" transform=\"translate(" << fixed(cx + 3, 1) << ' ' << top + ph + 10
        << ") rotate(-40)\" text-anchor=\"end\">" << html(truncate(b.label, 14)) << "</text>";
    else
      s << "<text class=\"a\" x=\"" << fixed(cx, 1) << "\" y=\"" << top + ph + 14 << "\" text-anchor=\"middle\">"
        << html(truncate(b.label, 12)) << "</text>";
  }
  s << "<line class=\"x\" x1=\"" << left << "\" x2=\"" << left + pw << "\" y1=\"" << top + ph << "\" y2=\"" << top + ph
    << "\"/></svg>";
  return s.str();
}

std::string horizontal_bars(const Plot& p) {
  std::size_t longest = 4;
  for (const Bar& b : p.bars) longest = std::max(longest, std::min<std::size_t>(b.label.size(), 36));
  const int left = 10 + static_cast<int>(longest) * 6, pw = 260, right = 120, top = 30, row = 18;
  const int n = static_cast<int>(p.bars.size());
  const int w = left + pw + right, h = top + row * std::max(n, 1) + 32;
  const Scale sc(max_value(p));
  std::ostringstream s;
  s << svg_open(p, w, h);
  const int bottom = top + row * std::max(n, 1);
  for (double t = 0.0; t <= sc.top + 1e-9; t += sc.step) {
    const double x = left + pw * t / sc.top;
    s << "<line class=\"g\" x1=\"" << fixed(x, 1) << "\" x2=\"" << fixed(x, 1) << "\" y1=\"" << top << "\" y2=\""
      << bottom << "\"/><text class=\"a\" x=\"" << fixed(x, 1) << "\" y=\"" << bottom + 12
      << "\" text-anchor=\"middle\">" << tick_text(p, t, sc.step) << "</text>";
  }
  s << "<text class=\"a\" x=\"" << left + pw << "\" y=\"" << bottom + 25 << "\" text-anchor=\"end\">" << html(p.unit)
    << "</text>";
  for (int i = 0; i < n; ++i) {
    const Bar& b = p.bars[static_cast<std::size_t>(i)];
    const int y = top + row * i;
    s << "<text class=\"a\" x=\"" << left - 4 << "\" y=\"" << y + 13 << "\" text-anchor=\"end\">"
      << html(truncate(b.label, 36)) << "<title>" << html(b.label) << "</title></text>";
    if (b.value) {
      const double bw = pw * std::max(0.0, *b.value) / sc.top;
      s << "<rect fill=\"" << p.colour << "\" x=\"" << left << "\" y=\"" << y + 3 << "\" width=\"" << fixed(bw, 1)
        << "\" height=\"" << row - 6 << "\"><title>" << html(b.label) << ": " << value_text(p, *b.value)
        << "</title></rect><text class=\"v\" x=\"" << fixed(left + bw + 4, 1) << "\" y=\"" << y + 13 << "\">"
        << value_text(p, *b.value) << (b.note.empty() ? "" : " \u00b7 " + html(b.note)) << "</text>";
    } else {
      s << "<text class=\"v\" x=\"" << left + 4 << "\" y=\"" << y + 13 << "\">n/a"
        << (b.note.empty() ? "" : " \u00b7 " + html(b.note)) << "</text>";
    }
  }
  s << "<line class=\"x\" x1=\"" << left << "\" x2=\"" << left << "\" y1=\"" << top << "\" y2=\"" << bottom
    << "\"/></svg>";
  return s.str();
}

std::string heat_map(const HeatMap& m) {
  std::size_t longest = 4;
  for (const std::string& r : m.rows) longest = std::max(longest, std::min<std::size_t>(r.size(), 16));
  const int cw = 78, ch = 30, top = 50, left = 16 + 7 * static_cast<int>(longest);
  const int w = left + cw * static_cast<int>(m.columns.size()) + 12;
  const int h = top + ch * static_cast<int>(m.rows.size()) + 12;
  double lo = 0, hi = 0;
  bool any = false;
  for (const auto& r : m.cells)
    for (const auto& c : r)
      if (c) {
        lo = any ? std::min(lo, *c) : *c;
        hi = any ? std::max(hi, *c) : *c;
        any = true;
      }
  std::ostringstream s;
  s << "<svg class=\"plot\" data-plot=\"" << html(m.id) << "\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w
    << "\" height=\"" << h << "\" viewBox=\"0 0 " << w << ' ' << h << "\" role=\"img\" aria-label=\"" << html(m.title)
    << "\"><title>" << html(m.title) << "</title><text class=\"t\" x=\"4\" y=\"15\">" << html(m.title) << "</text>"
    << "<text class=\"a\" x=\"" << left << "\" y=\"32\">" << html(m.column_axis) << " \u2192</text>"
    << "<text class=\"a\" x=\"4\" y=\"" << top - 4 << "\">" << html(m.row_axis) << " \u2193</text>";
  for (std::size_t j = 0; j < m.columns.size(); ++j)
    s << "<text class=\"a\" x=\"" << left + cw * static_cast<int>(j) + cw / 2 << "\" y=\"" << top - 4
      << "\" text-anchor=\"middle\">" << html(m.columns[j]) << "</text>";
  for (std::size_t i = 0; i < m.rows.size(); ++i) {
    const int y = top + ch * static_cast<int>(i);
    s << "<text class=\"a\" x=\"" << left - 4 << "\" y=\"" << y + ch / 2 + 4 << "\" text-anchor=\"end\">"
      << html(m.rows[i]) << "</text>";
    for (std::size_t j = 0; j < m.columns.size(); ++j) {
      const int x = left + cw * static_cast<int>(j);
      const std::optional<double> v = i < m.cells.size() && j < m.cells[i].size() ? m.cells[i][j] : std::nullopt;
      double t = 0.0;
      if (v && hi > lo) t = (*v - lo) / (hi - lo);
      if (v && !(hi > lo)) t = 1.0;
      if (!m.higher_is_better) t = 1.0 - t;
      // light (worst) -> dark blue (best)
      const int r = static_cast<int>(std::lround(236 - t * (236 - 31)));
      const int g = static_cast<int>(std::lround(242 - t * (242 - 78)));
      const int b = static_cast<int>(std::lround(250 - t * (250 - 137)));
      char fill[16];
      std::snprintf(fill, sizeof fill, "#%02x%02x%02x", r, g, b);
      const std::string text = !v ? "n/a" : m.percent ? percent(*v) : fixed(*v, m.decimals);
      s << "<rect x=\"" << x + 1 << "\" y=\"" << y + 1 << "\" width=\"" << cw - 2 << "\" height=\"" << ch - 2
        << "\" fill=\"" << (v ? fill : "#ffffff") << "\" stroke=\"#cbd5e1\"><title>" << html(m.rows[i]) << ", "
        << html(m.columns[j]) << ": " << text << "</title></rect><text x=\"" << x + cw / 2 << "\" y=\""
        << y + ch / 2 + 4 << "\" text-anchor=\"middle\" class=\"" << (v && t > 0.55 ? "hl" : "hd") << "\">" << text
        << "</text>";
    }
  }
  s << "</svg>";
  return s.str();
}

const char* stylesheet() {
  return R"css(
:root { --fg: #1d2733; --muted: #5b6877; --line: #d8dee6; --accent: #3b78b0; --bad: #b3261e; --warn: #8a5a00; }
* { box-sizing: border-box; }
body { font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; color: var(--fg);
       margin: 0; background: #f6f8fa; }
header { background: #1f3b57; color: #fff; padding: 14px 24px; }
header h1 { margin: 0; font-size: 20px; }
header p { margin: 4px 0 0; color: #cfe0f1; font-size: 13px; }
nav { padding: 6px 24px; background: #fff; border-bottom: 1px solid var(--line); font-size: 13px; }
nav a { margin-right: 14px; color: var(--accent); text-decoration: none; }
main { padding: 12px 24px 40px; }
section { background: #fff; border: 1px solid var(--line); border-radius: 6px; padding: 10px 16px 14px; margin: 14px 0; }
h2 { font-size: 16px; margin: 4px 0 10px; }
h3 { font-size: 14px; margin: 12px 0 6px; }
.cards { display: flex; flex-wrap: wrap; gap: 8px; }
.card { border: 1px solid var(--line); border-radius: 5px; padding: 6px 10px; min-width: 120px; background: #fbfcfd; }
.card .n { font-size: 18px; font-weight: 600; }
.card .l { color: var(--muted); font-size: 12px; }
.plots { display: flex; flex-wrap: wrap; gap: 14px; align-items: flex-start; }
svg.plot { background: #fff; border: 1px solid var(--line); border-radius: 4px; }
svg .t { font-size: 13px; font-weight: 600; fill: var(--fg); }
svg .a { font-size: 10px; fill: var(--muted); }
svg .v { font-size: 10px; fill: var(--fg); }
svg .g { stroke: #e6eaef; stroke-width: 1; }
svg .x { stroke: #8a96a3; stroke-width: 1; }
svg .hl { font-size: 11px; fill: #fff; }
svg .hd { font-size: 11px; fill: var(--fg); }
table { border-collapse: collapse; font-size: 13px; }
th, td { border-bottom: 1px solid var(--line); padding: 3px 10px 3px 0; text-align: left; vertical-align: top; }
th { color: var(--muted); font-weight: 600; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.nondefault td { background: #fff7e0; }
tr.best td { background: #e6f2e6; font-weight: 600; }
.bad { color: var(--bad); }
.warn { color: var(--warn); }
.muted { color: var(--muted); }
code { font-size: 12px; }
.gallery { display: flex; flex-wrap: wrap; gap: 8px; }
ol.review { padding-left: 0; list-style: none; }
li.review-entry { display: flex; gap: 14px; align-items: flex-start; border-bottom: 1px solid var(--line); padding: 8px 0; }
a.outlined { position: relative; display: block; flex: none; line-height: 0; }
a.outlined img { display: block; background: #222; }
a.outlined svg { position: absolute; left: 0; top: 0; width: 100%; height: 100%; }
a.outlined rect { fill: none; stroke-width: 2; vector-effect: non-scaling-stroke; }
.swatch { display: inline-block; width: 10px; height: 10px; border: 2px solid; margin-right: 5px; vertical-align: -1px; }
.r0 { stroke: #ff3b30; border-color: #ff3b30; } .r1 { stroke: #ffcc00; border-color: #ffcc00; }
.r2 { stroke: #34c7ff; border-color: #34c7ff; } .r3 { stroke: #ff8ad8; border-color: #ff8ad8; }
.r4 { stroke: #7dff6b; border-color: #7dff6b; } .r5 { stroke: #ffffff; border-color: #999; }
figure { margin: 0; font-size: 11px; color: var(--muted); }
figure img { display: block; border: 1px solid var(--line); background: #222; }
figcaption { max-width: 160px; }
details > summary { cursor: pointer; }
iframe#run { width: 100%; height: 290px; border: 1px solid var(--line); border-radius: 4px; background: #fff; }
body.run { background: #fff; margin: 0; padding: 6px 8px; }
body.run table { margin-right: 24px; }
)css";
}

}  // namespace gtbuild::report
