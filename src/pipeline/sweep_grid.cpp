// gtbuild sweep, the grid: --grid axes, the points they span, --write, the ranking of the points.
#include <algorithm>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/pipeline/sweep.hpp"

namespace gtbuild {

namespace {

std::string_view trim(std::string_view s) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

/// Printable form of user text in messages (control bytes escaped).
std::string shown(std::string_view s) {
  std::string out;
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      static constexpr char hex[] = "0123456789abcdef";
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 15];
    } else {
      out += c;
    }
  }
  return out;
}

bool is_item(const std::string& name) {
  for (const ConfigItemInfo& i : config_items())
    if (i.name == name) return true;
  return false;
}

/// A value in a directory name: characters other than [A-Za-z0-9._+-] become '-'.
std::string name_part(const std::string& v) {
  std::string s = v;
  for (char& c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                    c == '_' || c == '+' || c == '-';
    if (!ok) c = '-';
  }
  return s;
}

}  // namespace

// ---------------------------------------------------------------- the grid

GridAxis parse_grid_axis(std::string_view text) {
  const auto eq = text.find('=');
  if (eq == std::string_view::npos)
    throw ConfigError("--grid '" + shown(text) +
                      "': expected ITEM=V1,V2,... (e.g. GT.DifferenceThreshold=0.005,0.010)");
  GridAxis axis;
  axis.item = std::string(trim(text.substr(0, eq)));
  if (axis.item.empty()) throw ConfigError("--grid '" + shown(text) + "': no item before '='");
  if (!is_item(axis.item))
    throw ConfigError(shown(axis.item) + ": unknown configuration item (gtbuild config --list shows them)");
  const std::string_view list = text.substr(eq + 1);
  if (trim(list).empty()) throw ConfigError(axis.item + ": empty axis (--grid " + axis.item + "=V1,V2,...)");
  std::map<std::string, std::string> canonical;  // value as the item reads it -> as written
  std::size_t start = 0;
  for (std::size_t n = 1;; ++n) {
    const std::size_t comma = list.find(',', start);
    const std::string value(
        trim(list.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (value.empty())
      throw ConfigError(axis.item + ": value " + std::to_string(n) + " of the axis is empty (--grid '" + shown(text) +
                        "')");
    Config scratch;
    std::string c;
    try {
      set_config_item(scratch, axis.item, value);
      c = get_config_item(scratch, axis.item);
    } catch (const ConfigError& e) {
      throw ConfigError(std::string(e.what()) + " (--grid value '" + shown(value) + "')");
    } catch (const std::exception& e) {  // e.g. a number beyond double: still the item's error
      throw ConfigError(axis.item + ": cannot use '" + shown(value) + "': " + e.what());
    }
    const auto [it, fresh] = canonical.emplace(c, value);
    if (!fresh)
      throw ConfigError(axis.item + ": value " + c + " is on the axis twice ('" + shown(it->second) + "' and '" +
                        shown(value) + "')");
    axis.values.push_back(value);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return axis;
}

std::string grid_item_alias(const std::string& item) {
  static const std::map<std::string, std::string> kAliases = {{"GT.DifferenceThreshold", "tau"},
                                                              {"GT.MaxDist", "dmax"},
                                                              {"GT.PercThreshold", "alpha"},
                                                              {"GT.minConnectedComponentSize", "ncc"},
                                                              {"Cluster.Method", "method"}};
  const auto it = kAliases.find(item);
  return it == kAliases.end() ? item : it->second;
}

std::vector<SweepPoint> expand_grid(const Config& base, const std::vector<GridAxis>& axes, bool share_cluster_depth) {
  if (axes.empty()) throw ConfigError("--grid: at least one axis is required (--grid ITEM=V1,V2,...)");
  std::set<std::string> items;
  for (const GridAxis& a : axes) {
    if (a.values.empty()) throw ConfigError(a.item + ": empty axis");
    if (!items.insert(a.item).second)
      throw ConfigError(a.item + ": on two --grid axes (give all its values on one: --grid " + a.item + "=V1,V2,...)");
  }
  // One clustering for every d_max: cluster up to the largest.
  std::optional<std::string> pinned_depth;
  if (share_cluster_depth && items.count("GT.MaxDist") && !items.count("Cluster.MaxDepth") &&
      base.cluster.max_depth == 0.0) {
    const GridAxis& d =
        *std::find_if(axes.begin(), axes.end(), [](const GridAxis& a) { return a.item == "GT.MaxDist"; });
    if (d.values.size() > 1) {
      double largest = 0.0;
      std::string written;
      for (const std::string& v : d.values) {
        Config c;
        set_config_item(c, "GT.MaxDist", v);
        if (c.label.max_dist > largest) largest = c.label.max_dist, written = v;
      }
      pinned_depth = written;
    }
  }
  std::size_t total = 1;
  for (const GridAxis& a : axes) total *= a.values.size();
  std::vector<SweepPoint> points;
  points.reserve(total);
  std::map<std::string, std::size_t> names;
  for (std::size_t n = 0; n < total; ++n) {
    SweepPoint p;
    p.config = base;
    std::size_t rest = n;
    std::vector<std::size_t> pick(axes.size());
    for (std::size_t a = axes.size(); a-- > 0;) {
      pick[a] = rest % axes[a].values.size();
      rest /= axes[a].values.size();
    }
    for (std::size_t a = 0; a < axes.size(); ++a) {
      const std::string& v = axes[a].values[pick[a]];
      set_config_item(p.config, axes[a].item, v);
      p.values.push_back(v);
      p.sets.push_back(axes[a].item + "=" + v);
      p.name += (a ? "_" : "") + grid_item_alias(axes[a].item) + "=" + name_part(v);
    }
    if (pinned_depth) {
      set_config_item(p.config, "Cluster.MaxDepth", *pinned_depth);
      p.sets.push_back("Cluster.MaxDepth=" + *pinned_depth);
    }
    try {
      validate_config(p.config);
    } catch (const ConfigError& e) {
      throw ConfigError("--grid point " + p.name + ": " + e.what());
    }
    const auto [it, fresh] = names.emplace(p.name, n);
    if (!fresh)
      throw ConfigError("--grid: points " + std::to_string(it->second + 1) + " and " + std::to_string(n + 1) +
                        " would both be named " + p.name +
                        " (values that differ only in characters a directory "
                        "name cannot hold)");
    points.push_back(std::move(p));
  }
  return points;
}

SweepWrite parse_sweep_write(const std::string& text) {
  if (text == "all") return SweepWrite::all;
  if (text == "labels") return SweepWrite::labels;
  if (text == "stats") return SweepWrite::stats;
  throw ConfigError("--write " + text + ": expected all, labels or stats");
}

int SweepResult::exit_code() const {
  if (points.empty()) return 1;
  for (const SweepPointResult& p : points)
    if (p.build.exit_code() != 0 || !p.build.quality_error.empty()) return 1;
  return 0;
}

std::vector<std::size_t> rank_sweep(const std::vector<SweepPointResult>& points, bool by_reference) {
  std::vector<std::size_t> order(points.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const SweepPointResult& x = points[a];
    const SweepPointResult& y = points[b];
    // A point scored over fewer sequences is not comparable with one scored
    // over all of them (its mean IoU leaves the failed ones out): fewer failed
    // sequences first, so every point that failed one ranks below every point
    // that failed none.
    if (x.sequences_failed != y.sequences_failed) return x.sequences_failed < y.sequences_failed;
    if (by_reference) {
      if (x.mean_iou.has_value() != y.mean_iou.has_value()) return x.mean_iou.has_value();
      if (x.mean_iou && *x.mean_iou != *y.mean_iou) return *x.mean_iou > *y.mean_iou;
      const std::int64_t mx = x.missed.value_or(0), my = y.missed.value_or(0);
      return mx < my;
    }
    if (x.sequences_complete != y.sequences_complete) return x.sequences_complete > y.sequences_complete;
    return x.objects_found > y.objects_found;
  });
  return order;
}

}  // namespace gtbuild
