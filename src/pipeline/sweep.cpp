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
#include <chrono>
#include <ctime>
#include <map>
#include <mutex>
#include <set>

#include "gtbuild/changes.hpp"
#include "gtbuild/clustering.hpp"
#include "gtbuild/config_io.hpp"
#include "gtbuild/errors.hpp"
#include "gtbuild/files.hpp"
#include "gtbuild/frame_loader.hpp"
#include "gtbuild/lock.hpp"
#include "gtbuild/manifest.hpp"
#include "gtbuild/safe_paths.hpp"
#include "pipeline_internal.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
using json = nlohmann::ordered_json;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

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
std::vector<SequenceResult> sweep_sequence(const SequenceSource& sequence, const WorkGroups& groups,
                                           const std::vector<SweepPoint>& points,
                                           const std::vector<fs::path>& point_dirs, bool write_labels,
                                           StageTimes& shared, OutputFailure& output_failure,
                                           const std::function<void()>& on_frame) {
  const std::size_t n_points = points.size();
  std::vector<SequenceResult> results(n_points, start_sequence_result(sequence));
  PointFailures failures(results, output_failure);
  std::vector<std::optional<SequenceWriter>> labelers(n_points);
  for (std::size_t p = 0; p < n_points; ++p) {
    try {
      labelers[p].emplace(sequence, points[p].config, point_dirs[p] / sequence.id, results[p], write_labels);
    } catch (const std::exception& e) {
      failures.fail(p, sequence, e);
    }
  }
  std::mutex times_mutex;
  StageTimes times;                     // load + cluster of this sequence, shared by every point
  const SequenceWriter* any = nullptr;  // the edit file (hence what frame 1 needs) is the same for every point
  for (std::size_t p = 0; p < n_points && !any; ++p)
    if (!failures.failed(p)) any = &*labelers[p];

  if (any) {
    try {
      const std::size_t n = sequence.frames.size();
      std::size_t next = 0;
      const std::size_t tokens = 2 * static_cast<std::size_t>(worker_threads()) + 1;
      PipelineFailure failure;  // a frame that cannot be loaded or clustered
      tbb::parallel_pipeline(
          tokens,
          tbb::make_filter<void, SweepFramePtr>(tbb::filter_mode::serial_in_order,
                                                [&](tbb::flow_control& fc) -> SweepFramePtr {
                                                  if (next >= n || failures.all_failed() || failure.skip(next)) {
                                                    fc.stop();
                                                    return nullptr;
                                                  }
                                                  auto w = std::make_shared<SweepFrame>();
                                                  w->index = next++;
                                                  return w;
                                                }) &
              // Load and cluster once per group.
              tbb::make_filter<SweepFramePtr, SweepFramePtr>(
                  tbb::filter_mode::parallel,
                  [&](SweepFramePtr w) {
                    failure.run(w->index, [&] {
                      auto t0 = Clock::now();
                      for (const auto& [f, in] : groups.loads)
                        w->frames.push_back(std::make_shared<const Frame>(load_frame(sequence, w->index, f, in)));
                      const double t_load = seconds_since(t0);
                      t0 = Clock::now();
                      if (n_points > 1)
                        for (std::size_t l = 0; l < groups.loads.size(); ++l)
                          w->bump_memos.push_back(std::make_shared<BumpMemo>());
                      w->valid.resize(groups.valids.size());
                      if (any->frame_needs_valid(w->index))
                        for (std::size_t v = 0; v < groups.valids.size(); ++v)
                          w->valid[v] = std::make_shared<const Mask>(
                              valid_mask(w->frames[groups.valids[v].load]->depth, groups.valids[v].max_dist));
                      w->clusters.resize(groups.restricted.size());
                      if (any->frame_needs_clusters(w->index)) {
                        std::vector<std::shared_ptr<const ClusterMap>> domain(groups.clusterings.size());
                        tbb::parallel_for(std::size_t{0}, domain.size(), [&](std::size_t c) {
                          const WorkGroups::Clustering& g = groups.clusterings[c];
                          const Frame& f = *w->frames[g.load];
                          const CameraIntrinsics camera =
                              (sequence.camera_file.empty() && f.fitted_camera) ? *f.fitted_camera : sequence.camera;
                          domain[c] = std::make_shared<const ClusterMap>(
                              cluster_domain(*g.clusterer, f.depth, f.rgb, camera, g.domain_depth));
                        });
                        tbb::parallel_for(std::size_t{0}, groups.restricted.size(), [&](std::size_t r) {
                          const WorkGroups::Restricted& g = groups.restricted[r];
                          const WorkGroups::Clustering& c = groups.clusterings[g.clustering];
                          if (c.domain_depth > g.max_dist)
                            w->clusters[r] = std::make_shared<const ClusterMap>(restrict_clusters(
                                *domain[g.clustering], w->frames[c.load]->depth, c.domain_depth, g.max_dist));
                          else
                            w->clusters[r] = domain[g.clustering];
                        });
                      }
                      std::lock_guard<std::mutex> lock(times_mutex);
                      times.load += t_load;
                      times.cluster += seconds_since(t0);
                    });
                    return w;
                  }) &
              // Algorithm 1 per point, in frame order (the points in parallel).
              tbb::make_filter<SweepFramePtr, SweepFramePtr>(
                  tbb::filter_mode::serial_in_order,
                  [&](SweepFramePtr w) {
                    if (failure.skip(w->index)) return w;  // passes through after a failed frame
                    w->labelled.resize(n_points);
                    tbb::parallel_for(std::size_t{0}, n_points, [&](std::size_t p) {
                      if (failures.failed(p)) return;
                      const WorkGroups::OfPoint& g = groups.of_point[p];
                      try {
                        w->labelled[p] = labelers[p]->label(
                            FrameInput{w->index, w->frames[g.load], w->valid[g.valid], w->clusters[g.restricted],
                                       w->bump_memos.empty() ? nullptr : w->bump_memos[g.load]});
                      } catch (const std::exception& e) {
                        failures.fail(p, sequence, e);
                      }
                    });
                    // What the points took is theirs now; the token keeps only their labels.
                    w->frames.clear();
                    w->valid.clear();
                    w->clusters.clear();
                    w->bump_memos.clear();
                    return w;
                  }) &
              // Writing per point.
              tbb::make_filter<SweepFramePtr, void>(tbb::filter_mode::parallel, [&](SweepFramePtr w) {
                // Points whose labels of this frame are the same share one encoding.
                const std::vector<std::size_t> leader = encoding_leaders(*w, labelers, failures);
                std::vector<std::optional<EncodedFrame>> encoded(n_points);
                tbb::parallel_for(std::size_t{0}, n_points, [&](std::size_t p) {
                  if (leader[p] != p || failures.failed(p) || !w->labelled[p]) return;
                  try {
                    encoded[p] = labelers[p]->encode(*w->labelled[p]);
                  } catch (const std::exception& e) {
                    failures.fail(p, sequence, e);
                  }
                });
                // The time of a shared encoding is split among the points that write it.
                std::vector<std::size_t> sharing(n_points, 0);
                for (std::size_t p = 0; p < n_points; ++p)
                  if (!failures.failed(p) && w->labelled[p]) ++sharing[leader[p]];
                for (std::size_t p = 0; p < n_points; ++p)
                  if (encoded[p] && sharing[p] > 1) encoded[p]->seconds /= static_cast<double>(sharing[p]);
                tbb::parallel_for(std::size_t{0}, n_points, [&](std::size_t p) {
                  if (failures.failed(p) || !w->labelled[p]) return;
                  const std::optional<EncodedFrame>& e = encoded[leader[p]];
                  try {
                    labelers[p]->write(*w->labelled[p], e ? &*e : nullptr);  // no leader's encoding: its own
                  } catch (const std::exception& ex) {
                    failures.fail(p, sequence, ex);
                  }
                });
                w->labelled.clear();
                if (on_frame) on_frame();
              }));
      failure.rethrow();
    } catch (const std::exception& e) {
      // A frame that cannot be loaded fails the sequence at every point.
      for (std::size_t p = 0; p < n_points; ++p) failures.fail(p, sequence, e);
    }
  }
  for (std::size_t p = 0; p < n_points; ++p) {
    if (!failures.failed(p)) {
      try {
        labelers[p]->finish();
      } catch (const std::exception& e) {
        failures.fail(p, sequence, e);
      }
    }
    results[p].times = times;
    if (labelers[p]) results[p].times += labelers[p]->times();
    labelers[p].reset();  // a failed point's staging directory goes now
    if (!results[p].ok) results[p].frames.clear();
  }
  shared = times;
  return results;
}

void check_sweep_paths(const SweepOptions& o) {
  std::error_code ec;
  if (o.out.empty()) throw ConfigError("--out: an output directory is required");
  if (!fs::exists(o.dataset, ec)) throw InputError(o.dataset.string(), "dataset directory does not exist");
  if (!fs::is_directory(o.dataset, ec) && !is_bag_file(o.dataset))
    throw InputError(o.dataset.string(), "dataset path is not a directory (nor a ROS .bag file)");
  require_apart(o.out, "--out", o.dataset, "the dataset");
  if (o.edits_root && !fs::is_directory(*o.edits_root, ec))
    throw ConfigError("--edits " + o.edits_root->string() + ": not a directory (no edit would be applied)");
  if (o.edits_root) require_apart(o.out, "--out", *o.edits_root, "--edits");
  if (o.reference && !fs::is_directory(*o.reference, ec))
    throw ConfigError("--reference " + o.reference->string() + ": not a directory (nothing to evaluate against)");
  if (o.reference) require_apart(o.out, "--out", *o.reference, "--reference");
  try {
    path_below(o.out, "configs/x");
  } catch (const std::invalid_argument& e) {
    throw ConfigError("--out " + o.out.string() + ": " + e.what());
  }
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

SweepResult run_sweep(const SweepOptions& options) {
  validate_config(options.base);
  std::vector<SweepPoint> points = expand_grid(options.base, options.axes, options.share_cluster_depth);
  if (options.write != SweepWrite::all)
    for (SweepPoint& p : points) {
      for (const char* item : {"Output.Overlay", "Output.Clusters", "Output.Clouds", "Output.Meshes", "Output.Coco",
                               "Output.OcidLayout", "Output.AmodalMasks", "Output.Report"}) {
        set_config_item(p.config, item, "false");
        p.sets.push_back(std::string(item) + "=false");
      }
    }
  check_sweep_paths(options);

  SweepResult result;
  result.started_utc = utc_now();
  result.threads = worker_threads();
  const auto t_start = Clock::now();
  std::error_code ec;
  fs::create_directories(options.out, ec);
  if (ec) throw ConfigError("--out " + options.out.string() + ": cannot create: " + ec.message());
  // The writer lock of OUT, exclusive; then each point directory's (below).
  WriterLock lock(options.out);
  for (const SweepPoint& p : points)
    if (const std::string why = relative_name_problem(p.name); !why.empty())
      throw ConfigError("--grid point " + p.name + ": not a directory name: " + why);
  // What a killed sweep left: temporaries, half-built point directories.
  recover_leftovers({options.out, options.out / "configs"}, false);

  auto t0 = Clock::now();
  DiscoveryOptions dopt;
  dopt.exclude.push_back(options.out);
  dopt.edits_root = options.edits_root;
  dopt.bag = options.base.bag;
  const Discovery found = discover_dataset(options.dataset, dopt);
  const double t_discover = seconds_since(t0);
  std::vector<std::string> discovery_warnings = found.warnings;
  if (options.edits_root)
    for (const fs::path& f : orphan_edit_files(*options.edits_root, found.sequences))
      discovery_warnings.push_back(f.string() + ": edit file of no sequence in " + options.dataset.string() +
                                   " (renamed or removed?): not applied");
  result.sequences_found = found.sequences.size() + found.failures.size();

  // Fresh point directories (a sweep is not incremental), each built in its
  // staging directory: the previous sweep's points and summary stay as they
  // were until every point is complete (a killed sweep leaves them intact).
  // Every point directory, old and new, is locked for the whole sweep: a
  // build into one is refused (exit 4), and none is being built into now.
  std::vector<std::unique_ptr<WriterLock>> point_locks;
  std::vector<std::unique_ptr<StagingDir>> staging;
  std::vector<fs::path> dirs;  // where each point is built: its staging directory
  for (const SweepPoint& p : points) {
    const fs::path final_dir = options.out / p.name;
    // The point's name exists (an empty directory for a new point) so that its
    // lock can be held from now on; the swap replaces it.
    if (fs::is_symlink(final_dir, ec)) fs::remove(final_dir, ec);
    fs::create_directories(final_dir, ec);
    if (ec) throw OutputError(final_dir.string(), "cannot create: " + ec.message());
    point_locks.push_back(std::make_unique<WriterLock>(final_dir));
    staging.push_back(std::make_unique<StagingDir>(final_dir));
    point_locks.push_back(std::make_unique<WriterLock>(staging.back()->dir));
    dirs.push_back(staging.back()->dir);
  }
  const WorkGroups groups = make_groups(points);
  for (const SweepPoint& p : points) result.eval_max_dist = std::max(result.eval_max_dist, p.config.label.max_dist);
  result.loads = groups.loads.size();
  result.clusterings = groups.clusterings.size();
  const bool manifests = options.write != SweepWrite::stats;
  const bool write_labels = options.write != SweepWrite::stats || options.reference.has_value();
  std::vector<std::string> prefixes;
  for (const SweepPoint& p : points) prefixes.push_back(manifest_key_prefix(p.config));

  std::int64_t total_frames = 0;
  for (const auto& s : found.sequences) total_frames += static_cast<std::int64_t>(s.frames.size());
  Progress progress(total_frames, options.progress);

  const std::size_t n_seq = found.sequences.size(), n_points = points.size();
  std::vector<std::vector<SequenceResult>> built(n_seq);                  // [sequence][point]
  std::vector<std::vector<std::optional<SequenceEntry>>> entries(n_seq);  // [sequence][point]
  std::vector<StageTimes> shared(n_seq);                                  // load + cluster per sequence
  OutputFailure output_failure;  // disk full, I/O error: the sweep stops, the previous one stays
  tbb::parallel_for(std::size_t{0}, n_seq, [&](std::size_t i) {
    const SequenceSource& s = found.sequences[i];
    entries[i].resize(n_points);
    std::vector<SequenceEntry> described;
    std::string describe_error;
    try {
      for (const fs::path& d : dirs) sequence_output_dir(d, s);  // its id names a directory of each point
    } catch (const InputError& e) {
      describe_error = e.what();
    }
    if (manifests && describe_error.empty()) {
      try {
        described.push_back(describe_sequence(s, options.dataset, prefixes[0], nullptr, false));
        for (std::size_t p = 1; p < n_points; ++p)  // the hashes of the first: only stat() again
          described.push_back(describe_sequence(s, options.dataset, prefixes[p], &described[0], false));
      } catch (const std::exception& e) {
        describe_error = e.what();
      }
    }
    if (!describe_error.empty()) {
      built[i].assign(n_points, start_sequence_result(s));
      for (SequenceResult& r : built[i]) r.error = describe_error;
      return;
    }
    if (output_failure.failed()) {
      built[i].assign(n_points, start_sequence_result(s));
      for (SequenceResult& r : built[i]) r.error = s.id + ": not built: the run stopped at an output error";
      return;
    }
    built[i] = sweep_sequence(s, groups, points, dirs, write_labels, shared[i], output_failure,
                              [&] { progress.frame_done(); });
    for (std::size_t p = 0; p < n_points; ++p) {
      SequenceResult& r = built[i][p];
      if (!r.ok) continue;
      try {  // aggregate what was written, as run_build does
        const fs::path f = dirs[p] / s.id / "stats.json";
        const StageTimes times = r.times;
        r = parse_sequence_stats(read_text_file(f), f.string());
        r.times = times;
        if (manifests) {
          described[p].outputs = list_outputs(dirs[p] / s.id);
          entries[i][p] = std::move(described[p]);
        }
      } catch (const std::exception& e) {
        r = start_sequence_result(s);
        r.error = e.what();
      }
    }
  });
  progress.finish();
  output_failure.rethrow();  // the staging directories go; the previous points and summary stay
  for (const StageTimes& t : shared) result.shared += t;

  // One build result per point, as run_build assembles it.
  const Provenance prov = provenance();
  for (std::size_t p = 0; p < n_points; ++p) {
    SweepPointResult pr;
    pr.point = points[p];
    pr.dir = options.out / points[p].name;
    BuildResult& out = pr.build;
    out.started_utc = result.started_utc;
    out.threads = result.threads;
    out.times.discover = t_discover;
    out.warnings = discovery_warnings;
    out.discovery_warnings = discovery_warnings;
    out.sequences_found = result.sequences_found;
    out.failures = found.failures;
    Manifest manifest;
    manifest.program = prov.version + " " + prov.git_commit;
    manifest.config_hash = content_hash(config_to_json(points[p].config, -1));
    manifest.warnings = discovery_warnings;
    for (std::size_t i = 0; i < n_seq; ++i) {
      SequenceResult& s = built[i][p];
      out.times += s.times;
      if (!s.ok) {
        out.failures.push_back({s.id, s.error});
        ++out.failed;
      } else {
        ++out.built;
        if (entries[i][p]) manifest.sequences.emplace(s.id, std::move(*entries[i][p]));
      }
      for (const auto& w : s.warnings) out.warnings.push_back(s.id + ": " + w);
      out.sequences.push_back(std::move(s));
    }
    if (found.sequences.empty() && found.failures.empty())
      out.failures.push_back({".", options.dataset.string() + ": no sequences found (a sequence is a directory with "
                                                              "depth/ or organized .pcd files)"});
    manifest.found = result.sequences_found;
    manifest.failures = out.failures;
    std::sort(manifest.failures.begin(), manifest.failures.end(),
              [](const auto& a, const auto& b) { return a.id < b.id; });

    BuildOptions bo;
    bo.dataset = options.dataset;
    bo.out = dirs[p];
    bo.out_name = pr.dir;
    bo.config = points[p].config;
    bo.edits_root = options.edits_root;
    bo.reference = options.reference;
    bo.progress = false;
    if (options.reference) {
      EvalOptions eval;
      eval.reference = *options.reference;
      eval.labels = dirs[p];
      eval.max_dist = points[p].config.label.max_dist;
      try {
        out.quality = run_eval(eval);
      } catch (const std::exception& e) {
        out.quality_error = e.what();
        out.warnings.push_back(std::string("--reference: not evaluated: ") + e.what());
      }
    }
    out.wall_seconds = seconds_since(t_start);
    write_corpus_outputs(out, bo, dirs[p]);
    if (manifests) write_file_atomic(dirs[p] / "manifest.json", manifest_json(manifest));
    read_figures(pr, dirs[p]);
    if (options.reference) {
      // The ranking compares every point on the same objects: the reference
      // within the largest d_max (a point with a smaller one misses the objects
      // beyond it instead of not being asked about them).
      std::optional<EvalResult> common;
      if (points[p].config.label.max_dist == result.eval_max_dist) {
        common = out.quality;
      } else {
        EvalOptions eval;
        eval.reference = *options.reference;
        eval.labels = dirs[p];
        eval.max_dist = result.eval_max_dist;
        try {
          common = run_eval(eval);
        } catch (const std::exception&) {
          // out.quality_error says why (same reference, same labels)
        }
      }
      if (common) {
        pr.mean_iou = common->quality.all.mean_iou();
        pr.missed = common->quality.all.missed;
        pr.reference_objects = common->quality.all.instances;
      }
    }
    if (options.write == SweepWrite::stats)
      for (const SequenceResult& s : out.sequences) fs::remove_all(dirs[p] / s.id / "labels", ec);
    result.points.push_back(std::move(pr));
  }
  result.ranking = rank_sweep(result.points, options.reference.has_value());
  char eval_depth[32];
  std::snprintf(eval_depth, sizeof eval_depth, "%g", result.eval_max_dist);
  const std::string by_iou =
      "fewer failed sequences, then mean IoU against the reference within d_max = " + std::string(eval_depth) +
      " m for every point (higher first), then fewer missed objects";
  result.ranked_by = options.reference ? by_iou
                                       : "no reference: fewer failed sequences, more complete sequences, then more "
                                         "objects found (a proxy; give --reference to rank by quality)";
  result.shared.discover = t_discover;
  result.wall_seconds = seconds_since(t_start);
  result.finished_utc = utc_now();
  // Every point is complete: put them in place. No summary describes the
  // points while they are swapped (a kill now leaves points and no summary,
  // never a summary of other points), then the new one is written.
  StagedFiles summary;
  summary.add(options.out / "summary.csv", sweep_summary_csv(result, options));
  summary.add(options.out / "summary.json", sweep_summary_json(result, options));
  summary.add(options.out / "summary.md", sweep_summary_md(result, options));
  summary.add(options.out / "summary.html", sweep_summary_html(result, options));
  for (const char* f : {"summary.csv", "summary.json", "summary.md", "summary.html"}) fs::remove(options.out / f, ec);
  sync_dir(options.out);
  fault_point("sweep-summary-removed", options.out);
  for (std::size_t p = 0; p < n_points; ++p) {
    write_file_atomic(options.out / "configs" / (points[p].name + ".json"), config_to_json(points[p].config) + "\n");
    staging[p]->commit(false);  // its sequences, corpus files and report were synced as they were committed
  }
  fault_point("sweep-points-committed", options.out);
  summary.commit();
  lock.release_cleanly();
  for (auto& l : point_locks) l->release_cleanly();
  return result;
}

}  // namespace gtbuild
