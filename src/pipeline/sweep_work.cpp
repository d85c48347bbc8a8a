// gtbuild sweep, the shared work per sequence: load and cluster once per group, label and write per point.
#include "sweep_work.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>
#include <xxhash.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <mutex>
#include <optional>
#include <string>

#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/core/changes.hpp"
#include "gtbuild/io/frame_loader.hpp"
#include "run.hpp"
#include "sequence_writer.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {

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

template <class Key>
std::size_t group_of(std::map<Key, std::size_t>& index, const Key& key, bool& fresh) {
  const auto [it, inserted] = index.emplace(key, index.size());
  fresh = inserted;
  return it->second;
}

}  // namespace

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

namespace {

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
    const std::vector<std::optional<ObjectSurface>> surfaces = object_surfaces(w);
    tbb::parallel_for(std::size_t{0}, n_points_, [&](std::size_t p) {
      if (failures_.failed(p) || !w.labelled[p]) return;
      const std::optional<EncodedFrame>& e = encoded[leader[p]];
      const std::optional<ObjectSurface>& surface = surfaces[groups_.of_point[p].load];
      try {
        // no leader's encoding: its own
        labelers_[p]->write(*w.labelled[p], e ? &*e : nullptr, surface ? &*surface : nullptr);
      } catch (const std::exception& ex) {
        failures_.fail(p, sequence_, ex);
      }
    });
    w.labelled.clear();
  }

  /// Per load group: the surface of the frame's new object around its pixels
  /// at every point of the group (the descriptor's normals, computed once; the
  /// points of a load group share the frame's depth and camera).
  std::vector<std::optional<ObjectSurface>> object_surfaces(const SweepFrame& w) const {
    std::vector<std::optional<ObjectSurface>> surfaces(groups_.loads.size());
    if (w.index < 1) return surfaces;
    for (std::size_t g = 0; g < surfaces.size(); ++g) {
      std::vector<const LabelImage*> labels;
      const DepthImage* depth = nullptr;
      const CameraIntrinsics* camera = nullptr;
      for (std::size_t p = 0; p < n_points_; ++p) {
        if (groups_.of_point[p].load != g || failures_.failed(p) || !w.labelled[p]) continue;
        labels.push_back(&w.labelled[p]->labels);
        depth = &w.labelled[p]->input.frame->depth;
        camera = &labelers_[p]->camera();
      }
      if (labels.size() < 2) continue;
      try {
        surfaces[g] = object_surface(labels, *depth, *camera, static_cast<std::uint16_t>(w.index + 1));
      } catch (const std::exception&) {
        // none shared: each point computes its own, and fails on its own if it must
      }
    }
    return surfaces;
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

}  // namespace

/// One sequence at every point (SequenceSweep).
std::vector<SequenceResult> sweep_sequence(const SequenceSource& sequence, const WorkGroups& groups,
                                           const std::vector<SweepPoint>& points,
                                           const std::vector<fs::path>& point_dirs, bool write_labels,
                                           StageTimes& shared, OutputFailure& output_failure,
                                           const std::function<void()>& on_frame) {
  SequenceSweep sweep(sequence, groups, points, point_dirs, write_labels, output_failure);
  return sweep.run(shared, on_frame);
}

}  // namespace gtbuild
