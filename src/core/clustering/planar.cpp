// `planar`: planar surface segments, in the spirit of Cupec & Vidović (2016).
//
// 1. Normals from the depth image (normals.hpp).
// 2. Region growing from the flattest unassigned pixel (whose normal turns by
//    less than MaxAngle over NormalRadius px: no seeds on creases): a 4-neighbour joins
//    while it is connected (no depth jump), within PlaneDistanceSigmas·σ(z)
//    of the segment's plane and within MaxAngle of its normal; the plane is
//    refitted to the members each time the segment doubles in size.
// 3. Segments smaller than MinSegmentSize, and pixels no segment took, are
//    leftovers: they join the adjacent segment whose plane they lie on within
//    PlaneDistanceSigmas·σ(z) (closest first, spreading through connected
//    leftovers); the rest are kept as
//    connected components of their own. So every valid pixel is in a cluster
//    and curved surfaces become patches no larger than the distance allows.
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "growing.hpp"
#include "methods.hpp"

namespace gtbuild {
namespace {

constexpr std::int32_t kUnassigned = -2;  // work pixel not in a segment yet (kNoCluster = -1: not to cluster)
constexpr std::int32_t kLeftover = -3;    // member of a segment that was too small
constexpr double kDegToRad = 0.017453292519943295;
// Steps of the leftover attachment's priority (distance to the plane / allowed distance).
constexpr int kAttachBuckets = 32;

struct Plane {
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();  // unit, facing the camera
  double d = 0.0;                                // n·x = d on the plane
  double distance(const Eigen::Vector3f& x) const { return std::abs(n.dot(x.cast<double>()) - d); }
};

// Moments of a segment's points relative to its seed point (well conditioned).
struct SegmentFit {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d s1 = Eigen::Vector3d::Zero();
  Eigen::Matrix3d s2 = Eigen::Matrix3d::Zero();
  double n = 0.0;

  void add(const Eigen::Vector3f& x) {
    const Eigen::Vector3d q = x.cast<double>() - origin;
    s1 += q;
    s2 += q * q.transpose();
    n += 1.0;
  }
  // Least-squares plane (smallest eigenvector of the covariance); keeps `plane` if degenerate.
  void refit(Plane& plane) const {
    const Eigen::Vector3d mean = s1 / n;
    const Eigen::Matrix3d cov = s2 / n - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(cov);
    const Eigen::Vector3d ev = es.eigenvalues();
    if (!(ev(1) > 0.0)) return;  // collinear so far
    Eigen::Vector3d normal = es.eigenvectors().col(0);
    const Eigen::Vector3d centroid = origin + mean;
    if (normal.dot(centroid) > 0.0) normal = -normal;
    plane.n = normal;
    plane.d = normal.dot(centroid);
  }
};

class PlanarClusterer final : public Clusterer {
 public:
  PlanarClusterer(const PlanarConfig& config, const NoiseConfig& noise) : config_(config) {
    auto positive = [](double v, double hi, const char* item) {
      if (!std::isfinite(v) || v <= 0.0 || v > hi)
        throw std::invalid_argument(std::string(item) + " must be in (0, " + std::to_string(hi) + "], got " +
                                    std::to_string(v));
    };
    if (config.normal_radius < 1 || config.normal_radius > 15)
      throw std::invalid_argument("Planar.NormalRadius must be in [1, 15] px, got " +
                                  std::to_string(config.normal_radius));
    positive(config.depth_jump_sigmas, 100.0, "Planar.DepthJumpSigmas");
    positive(config.max_angle_deg, 90.0, "Planar.MaxAngle");
    positive(config.plane_distance_sigmas, 100.0, "Planar.PlaneDistanceSigmas");
    if (config.min_segment_size < 1)
      throw std::invalid_argument("Planar.MinSegmentSize must be >= 1 px, got " +
                                  std::to_string(config.min_segment_size));
    normals_.radius = config.normal_radius;
    normals_.jump_sigmas = config.depth_jump_sigmas;
    normals_.noise = NoiseModel(noise, 0.0, 0.0);
    cos_max_angle_ = std::cos(config.max_angle_deg * kDegToRad);
    max_seed_variation_ = static_cast<float>(2.0 * std::sin(0.5 * config.max_angle_deg * kDegToRad));
  }

  std::string name() const override { return "planar"; }

  ClusterMap cluster(const FrameView& frame) const override {
    const Mask work = growing::work_mask(frame);
    const SurfaceMaps maps = estimate_surface(frame.depth, frame.camera, frame.valid, normals_, &work);
    Segmentation seg(frame, work, maps, config_, normals_.noise, cos_max_angle_);
    for (const std::int32_t seed : growing::seeds_by_flatness(maps, work)) {
      if (maps.variation[static_cast<std::size_t>(seed)] > max_seed_variation_) break;  // flattest first
      if (seg.ids[static_cast<std::size_t>(seed)] == kUnassigned) seg.grow(seed);
    }
    seg.attach_leftovers();
    seg.keep_remaining_leftovers();
    return growing::finish(std::move(seg.ids), seg.count(), frame, work);
  }

 private:
  // State of one frame's segmentation.
  struct Segmentation {
    const FrameView& frame;
    const Mask& work;
    const SurfaceMaps& maps;
    const PlanarConfig& config;
    const NoiseModel noise;
    const double cos_max_angle;
    const int w;
    Image<std::int32_t> ids;
    std::vector<Plane> planes;  // per segment id; leftover components get none
    std::int32_t extra = 0;     // leftover components kept as clusters
    std::vector<std::int32_t> queue;

    Segmentation(const FrameView& f, const Mask& wk, const SurfaceMaps& m, const PlanarConfig& c, const NoiseModel& n,
                 double cos_angle)
        : frame(f),
          work(wk),
          maps(m),
          config(c),
          noise(n),
          cos_max_angle(cos_angle),
          w(f.depth.width()),
          ids(f.depth.width(), f.depth.height(), ClusterMap::kNoCluster) {
      for (std::size_t i = 0; i < ids.size(); ++i)
        if (work[i]) ids[i] = kUnassigned;
      queue.reserve(ids.size());
    }

    std::int32_t count() const { return static_cast<std::int32_t>(planes.size()) + extra; }

    double max_distance(std::int32_t i) const {
      return config.plane_distance_sigmas * noise.sigma(frame.depth[static_cast<std::size_t>(i)]);
    }

    void grow(std::int32_t seed) {
      const std::int32_t id = static_cast<std::int32_t>(planes.size());
      const std::size_t s = static_cast<std::size_t>(seed);
      Plane plane;
      plane.n = maps.normals[s].cast<double>();
      plane.d = plane.n.dot(maps.points[s].cast<double>());
      SegmentFit fit;
      fit.origin = maps.points[s].cast<double>();
      queue.clear();
      queue.push_back(seed);
      ids[s] = id;
      fit.add(maps.points[s]);
      double next_refit = 8.0;
      for (std::size_t head = 0; head < queue.size(); ++head) {
        const std::int32_t p = queue[head];
        std::int32_t nb[4];
        const int k = growing::linked4(p, w, maps.links, nb);
        for (int j = 0; j < k; ++j) {
          const std::int32_t q = nb[j];
          const std::size_t qi = static_cast<std::size_t>(q);
          if (ids[qi] != kUnassigned || !maps.has_normal(qi)) continue;
          if (plane.distance(maps.points[qi]) > max_distance(q)) continue;
          if (plane.n.dot(maps.normals[qi].cast<double>()) < cos_max_angle) continue;
          ids[qi] = id;
          queue.push_back(q);
          fit.add(maps.points[qi]);
          if (fit.n >= next_refit) {
            fit.refit(plane);
            next_refit *= 2.0;
          }
        }
      }
      if (static_cast<std::int64_t>(queue.size()) < config.min_segment_size) {
        for (const std::int32_t p : queue) ids[static_cast<std::size_t>(p)] = kLeftover;
        return;
      }
      if (fit.n >= 3.0) fit.refit(plane);
      planes.push_back(plane);
    }

    // Leftovers join the adjacent segment whose plane they lie on, those
    // closest to a plane first (relative to their allowed distance, in
    // kAttachBuckets steps; first come first served within a step), spreading
    // through connected leftovers. A monotone bucket queue: O(1) per offer.
    void attach_leftovers() {
      struct Candidate {
        std::int32_t pixel, segment;
      };
      std::vector<std::vector<Candidate>> buckets(kAttachBuckets);
      int current = 0;
      auto offer = [&](std::int32_t q, std::int32_t seg) {
        const double cost =
            planes[static_cast<std::size_t>(seg)].distance(maps.points[static_cast<std::size_t>(q)]) / max_distance(q);
        if (!(cost <= 1.0)) return;
        const int b = std::max(current, std::min(kAttachBuckets - 1, static_cast<int>(cost * kAttachBuckets)));
        buckets[static_cast<std::size_t>(b)].push_back({q, seg});
      };
      const std::int32_t n = static_cast<std::int32_t>(ids.size());
      for (std::int32_t q = 0; q < n; ++q) {
        if (!is_leftover(q)) continue;
        std::int32_t nb[4];
        const int k = growing::linked4(q, w, maps.links, nb);
        for (int j = 0; j < k; ++j) {
          const std::int32_t seg = ids[static_cast<std::size_t>(nb[j])];
          if (seg >= 0) offer(q, seg);
        }
      }
      for (current = 0; current < kAttachBuckets; ++current) {
        std::vector<Candidate>& bucket = buckets[static_cast<std::size_t>(current)];
        for (std::size_t next = 0; next < bucket.size(); ++next) {  // the bucket grows while it is read
          const Candidate c = bucket[next];
          if (!is_leftover(c.pixel)) continue;
          ids[static_cast<std::size_t>(c.pixel)] = c.segment;
          std::int32_t nb[4];
          const int k = growing::linked4(c.pixel, w, maps.links, nb);
          for (int j = 0; j < k; ++j)
            if (is_leftover(nb[j])) offer(nb[j], c.segment);
        }
        std::vector<Candidate>().swap(bucket);
      }
    }

    // What is still left: connected components (no depth jump) of their own.
    void keep_remaining_leftovers() {
      const std::int32_t n = static_cast<std::int32_t>(ids.size());
      for (std::int32_t s = 0; s < n; ++s) {
        if (!is_leftover(s)) continue;
        const std::int32_t id = count();
        ++extra;
        queue.clear();
        queue.push_back(s);
        ids[static_cast<std::size_t>(s)] = id;
        for (std::size_t head = 0; head < queue.size(); ++head) {
          std::int32_t nb[4];
          const int k = growing::linked4(queue[head], w, maps.links, nb);
          for (int j = 0; j < k; ++j) {
            if (!is_leftover(nb[j])) continue;
            ids[static_cast<std::size_t>(nb[j])] = id;
            queue.push_back(nb[j]);
          }
        }
      }
    }

    bool is_leftover(std::int32_t i) const {
      const std::int32_t id = ids[static_cast<std::size_t>(i)];
      return id == kUnassigned || id == kLeftover;
    }
  };

  PlanarConfig config_;
  NormalParams normals_;
  double cos_max_angle_ = 0.0;
  float max_seed_variation_ = 0.0f;  // a seed's normal turns by at most MaxAngle over NormalRadius px (chord)
};

}  // namespace

std::unique_ptr<Clusterer> make_planar_clusterer(const PlanarConfig& config, const NoiseConfig& noise) {
  return std::make_unique<PlanarClusterer>(config, noise);
}

}  // namespace gtbuild
