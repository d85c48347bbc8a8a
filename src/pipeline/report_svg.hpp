// SVG plots and HTML text helpers of the report pages (not installed).
// Every number is formatted with a fixed format: same data, same bytes.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace gtbuild::report {

/// & < > " ' escaped for HTML text and attribute values.
std::string html(const std::string& text);
/// A relative URL path: bytes other than A-Z a-z 0-9 - . _ ~ / percent-encoded.
std::string url_path(const std::string& path);
/// `value` with `decimals` decimals ("%.*f").
std::string fixed(double value, int decimals);
/// `value` with `digits` significant digits ("%.*g").
std::string significant(double value, int digits);
/// A fraction as a percentage with `decimals` decimals ("12.3 %").
std::string percent(double fraction, int decimals = 1);
/// An integer with thin-space thousands separators.
std::string count(long long n);

/// One bar of a plot.
struct Bar {
  std::string label;
  std::optional<double> value;  ///< none: "n/a", no bar
  std::string note;             ///< optional text after the value (e.g. "3 frames")
};

struct Plot {
  std::string id;  ///< data-plot attribute (tests and anchors)
  std::string title;
  std::string unit;      ///< axis caption, e.g. "images", "pixels [%]"
  bool percent = false;  ///< values are fractions, shown as percentages
  int decimals = 0;      ///< of the value labels when !percent (< 0: 3 significant digits)
  std::string colour = "#3b78b0";
  std::vector<Bar> bars;
};

/// Categories along x, bars up (histograms, stage times).
std::string vertical_bars(const Plot& plot);
/// One row per category, bars to the right (per-sequence figures: any number of rows).
std::string horizontal_bars(const Plot& plot);

/// A grid of values: rows x columns, cells coloured from worst (light) to best (dark).
struct HeatMap {
  std::string id, title, row_axis, column_axis;
  std::vector<std::string> rows, columns;
  std::vector<std::vector<std::optional<double>>> cells;  ///< [row][column]
  bool percent = false;
  bool higher_is_better = true;
  int decimals = 3;
};
std::string heat_map(const HeatMap& map);

/// The page's stylesheet (inline <style> content).
const char* stylesheet();

}  // namespace gtbuild::report
