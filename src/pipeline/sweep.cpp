// gtbuild sweep: the grid, the shared work per sequence, one build result per point.
#include "gtbuild/sweep.hpp"
#include "gtbuild/json_checks.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>
#include <xxhash.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <map>
#include <mutex>
#include <set>

#include "build_steps.hpp"
#include "failures.hpp"
#include "gtbuild/changes.hpp"
#include "gtbuild/clustering.hpp"
#include "gtbuild/config_io.hpp"
#include "gtbuild/errors.hpp"
#include "gtbuild/files.hpp"
#include "gtbuild/frame_loader.hpp"
#include "gtbuild/lock.hpp"
#include "gtbuild/manifest.hpp"
#include "gtbuild/safe_paths.hpp"
#include "run.hpp"
#include "sequence_writer.hpp"
#include "staging.hpp"
#include "stats_json.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {

using json = nlohmann::ordered_json;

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

/// The values of the items whose name starts with one of `prefixes` (except `skip`), in registry order.
std::string items_key(const Config& c, const std::vector<std::string>& prefixes, const std::string& skip = "") {
  std::string key;
  for (const ConfigItemInfo& i : config_items()) {
    if (i.name == skip) continue;
    for (const std::string& p : prefixes)
      if (i.name.compare(0, p.size(), p) == 0) {
        key += i.name + "=" + get_config_item(c, i.name) + "\n";
        break;
      }
  }
  return key;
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

// ---------------------------------------------------------------- shared work

namespace {

/// Which shared product each point uses: loaded frames (by Filter.*), domain
/// clusterings (by the clustering items and the depth they cover), clusterings
/// restricted to a d_max, valid masks per d_max.
struct WorkGroups {
  struct Clustering {
    std::size_t load = 0;
    double domain_depth = 0.0;
    std::unique_ptr<Clusterer> clusterer;
  };
  struct Restricted {
    std::size_t clustering = 0;
    double max_dist = 0.0;
  };
  struct Valid {
    std::size_t load = 0;
    double max_dist = 0.0;
  };
  struct OfPoint {
    std::size_t load = 0, restricted = 0, valid = 0;
  };
  std::vector<std::pair<FilterConfig, InputConfig>> loads;
  std::vector<Clustering> clusterings;
  std::vector<Restricted> restricted;
  std::vector<Valid> valids;
  std::vector<OfPoint> of_point;
};

template <class Key>
std::size_t group_of(std::map<Key, std::size_t>& index, const Key& key, bool& fresh) {
  const auto [it, inserted] = index.emplace(key, index.size());
  fresh = inserted;
  return it->second;
}

WorkGroups make_groups(const std::vector<SweepPoint>& points) {
  WorkGroups g;
  std::map<std::string, std::size_t> loads, clusterings;
  std::map<std::pair<std::size_t, double>, std::size_t> restricted, valids;
  for (const SweepPoint& p : points) {
    const Config& c = p.config;
    WorkGroups::OfPoint o;
    bool fresh = false;
    const std::string load_key = items_key(c, {"Filter.", "Input."});
    o.load = group_of(loads, load_key, fresh);
    if (fresh) g.loads.emplace_back(c.filter, c.input);
    const double domain = cluster_domain_depth(c.cluster, c.label.max_dist);
    char depth[40];
    std::snprintf(depth, sizeof depth, "%a", domain);  // exact
    const std::string cluster_key =
        load_key + items_key(c, {"Cluster.", "VCCS.", "Planar.", "Multimodal.", "Noise."}, "Cluster.MaxDepth") +
        "domain=" + depth;
    const std::size_t cl = group_of(clusterings, cluster_key, fresh);
    if (fresh) g.clusterings.push_back({o.load, domain, make_clusterer(c.cluster, c.label.noise)});
    o.restricted = group_of(restricted, std::make_pair(cl, c.label.max_dist), fresh);
    if (fresh) g.restricted.push_back({cl, c.label.max_dist});
    o.valid = group_of(valids, std::make_pair(o.load, c.label.max_dist), fresh);
    if (fresh) g.valids.push_back({o.load, c.label.max_dist});
    g.of_point.push_back(o);
  }
  return g;
}

/// One frame of one sequence with everything the points share.
struct SweepFrame {
  std::size_t index = 0;
  std::vector<std::shared_ptr<const Frame>> frames;         ///< per load group
  std::vector<std::shared_ptr<const Mask>> valid;           ///< per valid group
  std::vector<std::shared_ptr<const ClusterMap>> clusters;  ///< per restricted group
  std::vector<std::shared_ptr<BumpMemo>> bump_memos;     ///< per load group: motions found by one point, for the others
  std::vector<std::shared_ptr<LabelledFrame>> labelled;  ///< per point
};
using SweepFramePtr = std::shared_ptr<SweepFrame>;

/// The first failure of each point (later ones, e.g. of frames still being written, are dropped).
class PointFailures {
 public:
  PointFailures(std::vector<SequenceResult>& results, OutputFailure& output)
      : results_(results), output_(output), failed_(new std::atomic<bool>[results.size()]) {
    for (std::size_t p = 0; p < results.size(); ++p) failed_[p] = false;
  }
  bool failed(std::size_t p) const { return failed_[p].load(); }
  bool all_failed() const {
    for (std::size_t p = 0; p < results_.size(); ++p)
      if (!failed(p)) return false;
    return true;
  }
  void fail(std::size_t p, const std::string& message) {
    bool expected = false;
    if (!failed_[p].compare_exchange_strong(expected, true)) return;
    results_[p].ok = false;
    results_[p].error = message;
  }
  /// From a catch block: an OutputError (disk full) also stops the sweep.
  void fail(std::size_t p, const SequenceSource& sequence, const std::exception& e) {
    if (dynamic_cast<const OutputError*>(&e)) output_.record(sequence.id, std::current_exception());
    fail(p, sequence_failure_message(sequence, e));
  }

 private:
  std::vector<SequenceResult>& results_;
  OutputFailure& output_;
  std::unique_ptr<std::atomic<bool>[]> failed_;
};

/// For each point, the first point that encodes frame `w` to the same bytes:
/// same output settings, same loaded frame (colour and depth) and the same
/// labels (64-bit hash, then compared). Itself when there is none.
std::vector<std::size_t> encoding_leaders(const SweepFrame& w,
                                          const std::vector<std::optional<SequenceWriter>>& labelers,
                                          const PointFailures& failures) {
  const std::size_t n = w.labelled.size();
  std::vector<std::uint64_t> hash(n, 0);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t p) {
    if (w.labelled[p] && !failures.failed(p)) {
      const LabelImage& l = w.labelled[p]->labels;
      hash[p] = XXH3_64bits(l.data(), l.size() * sizeof(std::uint16_t));
    }
  });
  std::vector<std::size_t> leader(n);
  for (std::size_t p = 0; p < n; ++p) {
    leader[p] = p;
    if (!w.labelled[p] || failures.failed(p)) continue;
    const LabelledFrame& a = *w.labelled[p];
    for (std::size_t q = 0; q < p; ++q) {
      if (leader[q] != q || !w.labelled[q] || failures.failed(q) || hash[q] != hash[p]) continue;
      const LabelledFrame& b = *w.labelled[q];
      if (a.input.frame == b.input.frame && labelers[p]->encodes_like(*labelers[q]) &&
          a.labels.width() == b.labels.width() && a.labels.height() == b.labels.height() &&
          std::equal(a.labels.data(), a.labels.data() + a.labels.size(), b.labels.data())) {
        leader[p] = q;
        break;
      }
    }
  }
  return leader;
}

/// One sequence at every point: the pipeline of build_sequence with the load
/// and clustering done once per group and Algorithm 1 + writing per point.
class SequenceSweep {
 public:
  SequenceSweep(const SequenceSource& sequence, const WorkGroups& groups, const std::vector<SweepPoint>& points,
                const std::vector<fs::path>& point_dirs, bool write_labels, OutputFailure& output_failure)
      : sequence_(sequence),
        groups_(groups),
        n_points_(points.size()),
        results_(n_points_, start_sequence_result(sequence)),
        failures_(results_, output_failure),
        labelers_(n_points_) {
    for (std::size_t p = 0; p < n_points_; ++p) {
      try {
        labelers_[p].emplace(sequence, points[p].config, point_dirs[p] / sequence.id, results_[p], write_labels);
      } catch (const std::exception& e) {
        failures_.fail(p, sequence, e);
      }
    }
    for (std::size_t p = 0; p < n_points_ && !any_; ++p)
      if (!failures_.failed(p)) any_ = &*labelers_[p];
  }

  /// The sequence through the pipeline, then each point finished. `shared`: load + cluster of the sequence.
  std::vector<SequenceResult> run(StageTimes& shared, const std::function<void()>& on_frame) {
    if (any_) {
      try {
        pipeline(on_frame);
      } catch (const std::exception& e) {
        // A frame that cannot be loaded fails the sequence at every point.
        for (std::size_t p = 0; p < n_points_; ++p) failures_.fail(p, sequence_, e);
      }
    }
    for (std::size_t p = 0; p < n_points_; ++p) {
      if (!failures_.failed(p)) {
        try {
          labelers_[p]->finish();
        } catch (const std::exception& e) {
          failures_.fail(p, sequence_, e);
        }
      }
      results_[p].times = times_;
      if (labelers_[p]) results_[p].times += labelers_[p]->times();
      labelers_[p].reset();  // a failed point's staging directory goes now
      if (!results_[p].ok) results_[p].frames.clear();
    }
    shared = times_;
    return std::move(results_);
  }

 private:
  void pipeline(const std::function<void()>& on_frame) {
    const std::size_t tokens = 2 * static_cast<std::size_t>(worker_threads()) + 1;
    tbb::parallel_pipeline(
        tokens, tbb::make_filter<void, SweepFramePtr>(tbb::filter_mode::serial_in_order,
                                                      [&](tbb::flow_control& fc) { return next_frame(fc); }) &
                    // Load and cluster once per group.
                    tbb::make_filter<SweepFramePtr, SweepFramePtr>(tbb::filter_mode::parallel,
                                                                   [&](SweepFramePtr w) {
                                                                     failure_.run(w->index,
                                                                                  [&] { load_and_cluster(*w); });
                                                                     return w;
                                                                   }) &
                    // Algorithm 1 per point, in frame order (the points in parallel).
                    tbb::make_filter<SweepFramePtr, SweepFramePtr>(tbb::filter_mode::serial_in_order,
                                                                   [&](SweepFramePtr w) {
                                                                     // passes through after a failed frame
                                                                     if (!failure_.skip(w->index)) label(*w);
                                                                     return w;
                                                                   }) &
                    // Writing per point.
                    tbb::make_filter<SweepFramePtr, void>(tbb::filter_mode::parallel, [&](SweepFramePtr w) {
                      write(*w);
                      if (on_frame) on_frame();
                    }));
    failure_.rethrow();
  }

  SweepFramePtr next_frame(tbb::flow_control& fc) {
    if (next_ >= sequence_.frames.size() || failures_.all_failed() || failure_.skip(next_)) {
      fc.stop();
      return nullptr;
    }
    auto w = std::make_shared<SweepFrame>();
    w->index = next_++;
    return w;
  }

  void load_and_cluster(SweepFrame& w) {
    auto t0 = RunClock::now();
    for (const auto& [f, in] : groups_.loads)
      w.frames.push_back(std::make_shared<const Frame>(load_frame(sequence_, w.index, f, in)));
    const double t_load = seconds_since(t0);
    t0 = RunClock::now();
    if (n_points_ > 1)
      for (std::size_t l = 0; l < groups_.loads.size(); ++l) w.bump_memos.push_back(std::make_shared<BumpMemo>());
    w.valid.resize(groups_.valids.size());
    if (any_->frame_needs_valid(w.index))
      for (std::size_t v = 0; v < groups_.valids.size(); ++v)
        w.valid[v] = std::make_shared<const Mask>(
            valid_mask(w.frames[groups_.valids[v].load]->depth, groups_.valids[v].max_dist));
    w.clusters.resize(groups_.restricted.size());
    if (any_->frame_needs_clusters(w.index)) cluster(w);
    std::lock_guard<std::mutex> lock(times_mutex_);
    times_.load += t_load;
    times_.cluster += seconds_since(t0);
  }

  /// Each domain clustering once, then restricted to each d_max.
  void cluster(SweepFrame& w) const {
    std::vector<std::shared_ptr<const ClusterMap>> domain(groups_.clusterings.size());
    tbb::parallel_for(std::size_t{0}, domain.size(), [&](std::size_t c) {
      const WorkGroups::Clustering& g = groups_.clusterings[c];
      const Frame& f = *w.frames[g.load];
      const CameraIntrinsics camera =
          (sequence_.camera_file.empty() && f.fitted_camera) ? *f.fitted_camera : sequence_.camera;
      domain[c] =
          std::make_shared<const ClusterMap>(cluster_domain(*g.clusterer, f.depth, f.rgb, camera, g.domain_depth));
    });
    tbb::parallel_for(std::size_t{0}, groups_.restricted.size(), [&](std::size_t r) {
      const WorkGroups::Restricted& g = groups_.restricted[r];
      const WorkGroups::Clustering& c = groups_.clusterings[g.clustering];
      if (c.domain_depth > g.max_dist)
        w.clusters[r] = std::make_shared<const ClusterMap>(
            restrict_clusters(*domain[g.clustering], w.frames[c.load]->depth, c.domain_depth, g.max_dist));
      else
        w.clusters[r] = domain[g.clustering];
    });
  }

  void label(SweepFrame& w) {
    w.labelled.resize(n_points_);
    tbb::parallel_for(std::size_t{0}, n_points_, [&](std::size_t p) {
      if (failures_.failed(p)) return;
      const WorkGroups::OfPoint& g = groups_.of_point[p];
      try {
        w.labelled[p] =
            labelers_[p]->label(FrameInput{w.index, w.frames[g.load], w.valid[g.valid], w.clusters[g.restricted],
                                           w.bump_memos.empty() ? nullptr : w.bump_memos[g.load]});
      } catch (const std::exception& e) {
        failures_.fail(p, sequence_, e);
      }
    });
    // What the points took is theirs now; the token keeps only their labels.
    w.frames.clear();
    w.valid.clear();
    w.clusters.clear();
    w.bump_memos.clear();
  }

  void write(SweepFrame& w) {
    // Points whose labels of this frame are the same share one encoding.
    const std::vector<std::size_t> leader = encoding_leaders(w, labelers_, failures_);
    std::vector<std::optional<EncodedFrame>> encoded(n_points_);
    tbb::parallel_for(std::size_t{0}, n_points_, [&](std::size_t p) {
      if (leader[p] != p || failures_.failed(p) || !w.labelled[p]) return;
      try {
        encoded[p] = labelers_[p]->encode(*w.labelled[p]);
      } catch (const std::exception& e) {
        failures_.fail(p, sequence_, e);
      }
    });
    // The time of a shared encoding is split among the points that write it.
    std::vector<std::size_t> sharing(n_points_, 0);
    for (std::size_t p = 0; p < n_points_; ++p)
      if (!failures_.failed(p) && w.labelled[p]) ++sharing[leader[p]];
    for (std::size_t p = 0; p < n_points_; ++p)
      if (encoded[p] && sharing[p] > 1) encoded[p]->seconds /= static_cast<double>(sharing[p]);
    tbb::parallel_for(std::size_t{0}, n_points_, [&](std::size_t p) {
      if (failures_.failed(p) || !w.labelled[p]) return;
      const std::optional<EncodedFrame>& e = encoded[leader[p]];
      try {
        labelers_[p]->write(*w.labelled[p], e ? &*e : nullptr);  // no leader's encoding: its own
      } catch (const std::exception& ex) {
        failures_.fail(p, sequence_, ex);
      }
    });
    w.labelled.clear();
  }

  const SequenceSource& sequence_;
  const WorkGroups& groups_;
  const std::size_t n_points_;
  std::vector<SequenceResult> results_;
  PointFailures failures_;
  std::vector<std::optional<SequenceWriter>> labelers_;
  const SequenceWriter* any_ = nullptr;  ///< the edit file (hence what frame 1 needs) is the same for every point
  PipelineFailure failure_;              ///< a frame that cannot be loaded or clustered
  std::size_t next_ = 0;                 ///< the next frame to enter the pipeline
  std::mutex times_mutex_;
  StageTimes times_;  ///< load + cluster of this sequence, shared by every point
};

/// One sequence at every point (SequenceSweep).
std::vector<SequenceResult> sweep_sequence(const SequenceSource& sequence, const WorkGroups& groups,
                                           const std::vector<SweepPoint>& points,
                                           const std::vector<fs::path>& point_dirs, bool write_labels,
                                           StageTimes& shared, OutputFailure& output_failure,
                                           const std::function<void()>& on_frame) {
  SequenceSweep sweep(sequence, groups, points, point_dirs, write_labels, output_failure);
  return sweep.run(shared, on_frame);
}

void check_sweep_paths(const SweepOptions& o) {
  check_input_paths(o.out, o.dataset, o.edits_root);
  check_reference_path(o.out, o.reference);
  check_own_dirs(o.out, {"configs/x"}, "--out " + o.out.string());
}

/// The figures of the summary, from what the point's dataset_stats.json in `dir` says.
void read_figures(SweepPointResult& p, const fs::path& dir) {
  const BuildResult& b = p.build;
  p.sequences_failed = static_cast<std::int64_t>(b.failures.size());
  p.seconds = 0.0;
  for (const SequenceResult& s : b.sequences) {
    if (s.ok) ++p.sequences_complete;
    p.seconds += s.times.label + s.times.write;
  }
  const fs::path file = dir / "dataset_stats.json";
  const json j = parse_checked_json<json>(read_text_file(file));
  p.objects_placed = j.at("objects_placed").get<std::int64_t>();
  p.objects_found = j.at("objects_found").get<std::int64_t>();
  p.labelled_share = j.at("labelled_share").get<double>();
  p.disturbed_pixels = j.at("disturbed_pixels").get<std::int64_t>();
  p.cc_removed_pixels = j.at("cc_removed_pixels").get<std::int64_t>();
}

}  // namespace

// ---------------------------------------------------------------- the run

namespace {

/// The grid's points; with --write labels or stats, each with every output but the labels off.
std::vector<SweepPoint> sweep_points(const SweepOptions& options) {
  std::vector<SweepPoint> points = expand_grid(options.base, options.axes, options.share_cluster_depth);
  if (options.write != SweepWrite::all)
    for (SweepPoint& p : points) {
      for (const char* item : {"Output.Overlay", "Output.Clusters", "Output.Clouds", "Output.Meshes", "Output.Coco",
                               "Output.OcidLayout", "Output.AmodalMasks", "Output.Report"}) {
        set_config_item(p.config, item, "false");
        p.sets.push_back(std::string(item) + "=false");
      }
    }
  return points;
}

/// Where the points are built: fresh point directories (a sweep is not
/// incremental), each built in its staging directory: the previous sweep's
/// points and summary stay as they were until every point is complete (a
/// killed sweep leaves them intact). Every point directory, old and new, is
/// locked for the whole sweep: a build into one is refused (exit 4), and none
/// is being built into now.
struct PointDirs {
  std::vector<std::unique_ptr<WriterLock>> locks;
  std::vector<std::unique_ptr<StagingDir>> staging;
  std::vector<fs::path> dirs;  ///< where each point is built: its staging directory
};

PointDirs stage_points(const fs::path& out, const std::vector<SweepPoint>& points) {
  PointDirs d;
  std::error_code ec;
  for (const SweepPoint& p : points) {
    const fs::path final_dir = out / p.name;
    // The point's name exists (an empty directory for a new point) so that its
    // lock can be held from now on; the swap replaces it.
    if (fs::is_symlink(final_dir, ec)) fs::remove(final_dir, ec);
    fs::create_directories(final_dir, ec);
    if (ec) throw OutputError(final_dir.string(), "cannot create: " + ec.message());
    d.locks.push_back(std::make_unique<WriterLock>(final_dir));
    d.staging.push_back(std::make_unique<StagingDir>(final_dir));
    d.locks.push_back(std::make_unique<WriterLock>(d.staging.back()->dir));
    d.dirs.push_back(d.staging.back()->dir);
  }
  return d;
}

/// What every step of a sweep reads.
struct SweepPlan {
  const SweepOptions& options;
  const std::vector<SweepPoint>& points;
  const WorkGroups& groups;
  const std::vector<fs::path>& dirs;  ///< where each point is built
  bool manifests = true;              ///< each point has its manifest (not with --write stats)
  bool write_labels = true;
  std::vector<std::string> prefixes;  ///< of each point's manifest keys
};

/// The sequences at every point: [sequence][point].
struct SweepBuilt {
  std::vector<std::vector<SequenceResult>> results;
  std::vector<std::vector<std::optional<SequenceEntry>>> entries;
  std::vector<StageTimes> shared;  ///< load + cluster per sequence
};

/// The manifest entry of `s` at every point (empty without manifests); "" or why it cannot be built.
std::string describe_at_points(const SequenceSource& s, const SweepPlan& plan, std::vector<SequenceEntry>& described) {
  try {
    for (const fs::path& d : plan.dirs) sequence_output_dir(d, s);  // its id names a directory of each point
  } catch (const InputError& e) {
    return e.what();
  }
  if (!plan.manifests) return "";
  try {
    described.push_back(describe_sequence(s, plan.options.dataset, plan.prefixes[0], nullptr, false));
    for (std::size_t p = 1; p < plan.points.size(); ++p)  // the hashes of the first: only stat() again
      described.push_back(describe_sequence(s, plan.options.dataset, plan.prefixes[p], &described[0], false));
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

/// One sequence at every point, each complete one aggregated from what was written, as run_build does.
void sweep_one(const SequenceSource& s, const SweepPlan& plan, SequenceLoop& loop, SweepBuilt& built, std::size_t i) {
  const std::size_t n_points = plan.points.size();
  built.entries[i].resize(n_points);
  std::vector<SequenceEntry> described;
  const std::string describe_error = describe_at_points(s, plan, described);
  if (!describe_error.empty()) {
    built.results[i].assign(n_points, start_sequence_result(s));
    for (SequenceResult& r : built.results[i]) r.error = describe_error;
    return;
  }
  built.results[i] = sweep_sequence(s, plan.groups, plan.points, plan.dirs, plan.write_labels, built.shared[i],
                                    loop.output_failure(), [&] { loop.frame_done(); });
  for (std::size_t p = 0; p < n_points; ++p) {
    SequenceResult& r = built.results[i][p];
    if (!r.ok) continue;
    try {
      const fs::path f = plan.dirs[p] / s.id / "stats.json";
      const StageTimes times = r.times;
      r = parse_sequence_stats(read_text_file(f), f.string());
      r.times = times;
      if (plan.manifests) {
        described[p].outputs = list_outputs(plan.dirs[p] / s.id);
        built.entries[i][p] = std::move(described[p]);
      }
    } catch (const std::exception& e) {
      r = start_sequence_result(s);
      r.error = e.what();
    }
  }
}

/// Every sequence at every point, the sequences in parallel. Throws the
/// output error that stopped it (the previous points and summary stay).
SweepBuilt sweep_sequences(const Discovery& found, const SweepPlan& plan) {
  const std::size_t n_seq = found.sequences.size();
  SweepBuilt built;
  built.results.resize(n_seq);
  built.entries.resize(n_seq);
  built.shared.resize(n_seq);
  SequenceLoop loop(all_of(found.sequences), plan.options.progress);
  loop.run([&](std::size_t i) { sweep_one(found.sequences[i], plan, loop, built, i); },
           [&](std::size_t i, const std::string& why) {
             built.results[i].assign(plan.points.size(), start_sequence_result(found.sequences[i]));
             for (SequenceResult& r : built.results[i]) r.error = why;
           });
  loop.output_failure().rethrow();  // the staging directories go
  return built;
}

/// The ranking's figures of point `p`: its labels evaluated within the
/// largest d_max (a point with a smaller one misses the objects beyond it
/// instead of not being asked about them), so that every point is compared on the same objects.
void rank_figures(SweepPointResult& pr, const SweepPlan& plan, std::size_t p, double eval_max_dist) {
  std::optional<EvalResult> common;
  if (plan.points[p].config.label.max_dist == eval_max_dist)
    common = pr.build.quality;
  else  // no evaluation: pr.build.quality_error says why (same reference, same labels)
    common = evaluate_labels(*plan.options.reference, plan.dirs[p], eval_max_dist);
  if (common) {
    pr.mean_iou = common->quality.all.mean_iou();
    pr.missed = common->quality.all.missed;
    pr.reference_objects = common->quality.all.instances;
  }
}

/// Point `p`'s build result and manifest, as run_build assembles them, its
/// corpus files written into its directory, its figures read back.
SweepPointResult point_result(const SweepPlan& plan, std::size_t p, SweepBuilt& built, const RunDiscovery& found,
                              const SweepResult& result, RunClock::time_point t_start) {
  const SweepOptions& options = plan.options;
  const SweepPoint& point = plan.points[p];
  SweepPointResult pr;
  pr.point = point;
  pr.dir = options.out / point.name;
  BuildResult& out = pr.build;
  out.started_utc = result.started_utc;
  out.threads = result.threads;
  out.times.discover = found.seconds;
  out.warnings = found.warnings;
  out.discovery_warnings = found.warnings;
  out.sequences_found = result.sequences_found;
  out.failures = found.found.failures;
  Manifest manifest = start_manifest(point.config, found.warnings);
  for (std::size_t i = 0; i < built.results.size(); ++i) {
    SequenceResult& s = built.results[i][p];
    count_sequence(out, s, true);
    if (s.ok && built.entries[i][p]) manifest.sequences.emplace(s.id, std::move(*built.entries[i][p]));
    out.sequences.push_back(std::move(s));
  }
  note_no_sequences(out, found.found, options.dataset);
  close_manifest(manifest, result.sequences_found, out.failures);

  BuildOptions bo;
  bo.dataset = options.dataset;
  bo.out = plan.dirs[p];
  bo.out_name = pr.dir;
  bo.config = point.config;
  bo.edits_root = options.edits_root;
  bo.reference = options.reference;
  bo.progress = false;
  if (options.reference) evaluate_run(out, *options.reference, plan.dirs[p], point.config.label.max_dist);
  finish_run(out, t_start, bo, plan.dirs[p], plan.manifests ? &manifest : nullptr, nullptr);
  read_figures(pr, plan.dirs[p]);
  if (options.reference) rank_figures(pr, plan, p, result.eval_max_dist);
  std::error_code ec;
  if (options.write == SweepWrite::stats)
    for (const SequenceResult& s : out.sequences) fs::remove_all(plan.dirs[p] / s.id / "labels", ec);
  return pr;
}

/// The ranking of the points and the sentence that says how it was made.
void rank_points(SweepResult& result, const SweepOptions& options) {
  result.ranking = rank_sweep(result.points, options.reference.has_value());
  char eval_depth[32];
  std::snprintf(eval_depth, sizeof eval_depth, "%g", result.eval_max_dist);
  const std::string by_iou =
      "fewer failed sequences, then mean IoU against the reference within d_max = " + std::string(eval_depth) +
      " m for every point (higher first), then fewer missed objects";
  result.ranked_by = options.reference ? by_iou
                                       : "no reference: fewer failed sequences, more complete sequences, then more "
                                         "objects found (a proxy; give --reference to rank by quality)";
}

/// Every point is complete: put them in place. No summary describes the
/// points while they are swapped (a kill now leaves points and no summary,
/// never a summary of other points), then the new one is written.
void commit_sweep(const SweepResult& result, const SweepOptions& options, const std::vector<SweepPoint>& points,
                  PointDirs& dirs) {
  std::error_code ec;
  StagedFiles summary;
  summary.add(options.out / "summary.csv", sweep_summary_csv(result, options));
  summary.add(options.out / "summary.json", sweep_summary_json(result, options));
  summary.add(options.out / "summary.md", sweep_summary_md(result, options));
  summary.add(options.out / "summary.html", sweep_summary_html(result, options));
  for (const char* f : {"summary.csv", "summary.json", "summary.md", "summary.html"}) fs::remove(options.out / f, ec);
  sync_dir(options.out);
  fault_point("sweep-summary-removed", options.out);
  for (std::size_t p = 0; p < points.size(); ++p) {
    write_file_atomic(options.out / "configs" / (points[p].name + ".json"), config_to_json(points[p].config) + "\n");
    dirs.staging[p]->commit(false);  // its sequences, corpus files and report were synced as they were committed
  }
  fault_point("sweep-points-committed", options.out);
  summary.commit();
}

}  // namespace

SweepResult run_sweep(const SweepOptions& options) {
  validate_config(options.base);
  const std::vector<SweepPoint> points = sweep_points(options);
  check_sweep_paths(options);
  SweepResult result;
  result.started_utc = utc_now();
  result.threads = worker_threads();
  const auto t_start = RunClock::now();
  create_out_dir(options.out);
  // The writer lock of OUT, exclusive; then each point directory's (stage_points).
  WriterLock lock(options.out);
  for (const SweepPoint& p : points)
    if (const std::string why = relative_name_problem(p.name); !why.empty())
      throw ConfigError("--grid point " + p.name + ": not a directory name: " + why);
  // What a killed sweep left: temporaries, half-built point directories.
  recover_leftovers({options.out, options.out / "configs"}, false);
  const RunDiscovery found = discover_run(options.dataset, options.out, options.edits_root, options.base.bag);
  result.sequences_found = found.found.sequences.size() + found.found.failures.size();

  PointDirs dirs = stage_points(options.out, points);
  const WorkGroups groups = make_groups(points);
  for (const SweepPoint& p : points) result.eval_max_dist = std::max(result.eval_max_dist, p.config.label.max_dist);
  result.loads = groups.loads.size();
  result.clusterings = groups.clusterings.size();
  std::vector<std::string> prefixes;
  for (const SweepPoint& p : points) prefixes.push_back(manifest_key_prefix(p.config));
  const SweepPlan plan{options,
                       points,
                       groups,
                       dirs.dirs,
                       options.write != SweepWrite::stats,
                       options.write != SweepWrite::stats || options.reference.has_value(),
                       std::move(prefixes)};

  SweepBuilt built = sweep_sequences(found.found, plan);
  for (const StageTimes& t : built.shared) result.shared += t;
  // One build result per point, as run_build assembles it.
  for (std::size_t p = 0; p < points.size(); ++p)
    result.points.push_back(point_result(plan, p, built, found, result, t_start));
  rank_points(result, options);
  result.shared.discover = found.seconds;
  result.wall_seconds = seconds_since(t_start);
  result.finished_utc = utc_now();
  commit_sweep(result, options, points, dirs);
  lock.release_cleanly();
  for (auto& l : dirs.locks) l->release_cleanly();
  return result;
}

}  // namespace gtbuild
