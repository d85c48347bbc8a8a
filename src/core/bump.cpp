#include "gtbuild/core/bump.hpp"

#include "bump_internal.hpp"
#include "byte_words.hpp"
#include "gtbuild/core/labeler.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string_view>

namespace gtbuild {
namespace {

constexpr double kPi = 3.14159265358979323846;

void validate(const BumpConfig& c) {
  if (c.min_disturbed_pixels < 1) throw std::invalid_argument("Bump.MinDisturbedPixels must be >= 1");
  if (!(c.min_disturbed_share >= 0.0 && c.min_disturbed_share <= 1.0))
    throw std::invalid_argument("Bump.MinDisturbedShare must be in [0, 1]");
  if (!(c.max_shift > 0.0 && c.max_shift <= 1.0)) throw std::invalid_argument("Bump.MaxShift must be in (0, 1] m");
  if (!(c.max_rotation_deg >= 0.0 && c.max_rotation_deg <= 90.0))
    throw std::invalid_argument("Bump.MaxRotation must be in [0, 90] deg");
  if (!(c.min_fit > 0.0 && c.min_fit <= 1.0)) throw std::invalid_argument("Bump.MinFit must be in (0, 1]");
}

struct Pixel {
  int u, v;
};

/// A candidate motion of object j: rotation by θ about the axis n through the
/// centroid c, then translation t.
struct Motion {
  double a = 0, b = 0, h = 0;  ///< translation along e1, e2 (in the support plane) and n [m]
  double theta = 0;            ///< rotation about n [rad]
};

class ObjectFit {
 public:
  ObjectFit(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& centroid, const Eigen::Vector3f& normal,
            const DepthImage& depth, const CameraIntrinsics& camera, const LabelConfig& label_config)
      : points_(points), c_(centroid), n_(normal), depth_(depth), cam_(camera), noise_(noise_model(label_config)) {
    // A basis of the support plane.
    Eigen::Vector3f x = std::abs(n_.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
    e1_ = (x - n_ * n_.dot(x)).normalized();
    e2_ = n_.cross(e1_);
  }

  Eigen::Isometry3f transform(const Motion& m) const {
    Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
    const Eigen::Matrix3f r = Eigen::AngleAxisf(static_cast<float>(m.theta), n_).toRotationMatrix();
    t.linear() = r;
    t.translation() =
        c_ - r * c_ + static_cast<float>(m.a) * e1_ + static_cast<float>(m.b) * e2_ + static_cast<float>(m.h) * n_;
    return t;
  }

  /// R·p row by row, left to right: with the translation added after, the
  /// same floats as Isometry3f's product t·p (which adds it last, times 1). The
  /// pruned search rotates its sample once per grid angle this way.
  static Eigen::Vector3f rotate(const Eigen::Matrix3f& r, const Eigen::Vector3f& p) {
    return {r(0, 0) * p.x() + r(0, 1) * p.y() + r(0, 2) * p.z(), r(1, 0) * p.x() + r(1, 1) * p.y() + r(1, 2) * p.z(),
            r(2, 0) * p.x() + r(2, 1) * p.y() + r(2, 2) * p.z()};
  }

  /// Inliers minus free-space violations of the points (every `stride`-th)
  /// moved by `m`. The plain form: the reference of the pruned search below.
  std::int64_t score(const Motion& m, std::size_t stride, std::int64_t* inliers = nullptr,
                     std::int64_t* violated = nullptr) const {
    const Eigen::Isometry3f t = transform(m);
    const Eigen::Matrix3f r = t.linear();
    const Eigen::Vector3f shift = t.translation();
    std::int64_t in = 0, violations = 0;
    for (std::size_t i = 0; i < points_.size(); i += stride) {
      const Eigen::Vector3f y = rotate(r, points_[i]) + shift;
      if (y.z() <= 0.0f) continue;
      const Eigen::Vector2d q = cam_.project(y.cast<double>());
      const int u = static_cast<int>(std::lround(q.x())), v = static_cast<int>(std::lround(q.y()));
      if (u < 0 || v < 0 || u >= depth_.width() || v >= depth_.height()) continue;
      const float d = depth_(u, v);
      if (d <= 0.0f) continue;
      const double tol = noise_.tau(y.z());
      const double diff = static_cast<double>(d) - static_cast<double>(y.z());
      if (std::abs(diff) <= tol)
        ++in;
      else if (diff > tol)
        ++violations;  // the camera sees through where the object would be
    }
    if (inliers) *inliers = in;
    if (violated) *violated = violations;
    return in - violations;
  }

  /// The best motion on a grid. An integer score has plateaus (motions within
  /// a fraction of a pixel score the same): with `plateau_centre` the result is
  /// the mean of the grid motions of the best score, else the lowest grid index
  /// of the best score. Deterministic either way.
  ///
  /// `exhaustive` scores every motion with score() (the reference). Otherwise a
  /// motion's count stops as soon as it can no longer reach the best score
  /// found so far (by any thread): such a motion is neither the best nor on
  /// its plateau, so the result is the same motion, bit for bit, whatever the
  /// order the threads found their scores in (tested against the reference).
  Motion search(const Motion& centre, double half_shift, double shift_step, double half_h, double h_step,
                double half_theta, double theta_step, std::size_t stride, bool plateau_centre, bool exhaustive) const {
    const int na = static_cast<int>(std::lround(half_shift / shift_step));
    const int nh = static_cast<int>(std::lround(half_h / h_step));
    const int nt = theta_step > 0.0 ? static_cast<int>(std::lround(half_theta / theta_step)) : 0;
    const int sa = 2 * na + 1, sh = 2 * nh + 1, st = 2 * nt + 1;
    const std::int64_t total = static_cast<std::int64_t>(sa) * sa * sh * st;
    auto motion_at = [&](std::int64_t idx) {
      Motion m = centre;
      const int it = static_cast<int>(idx % st);
      idx /= st;
      const int ih = static_cast<int>(idx % sh);
      idx /= sh;
      const int ib = static_cast<int>(idx % sa);
      const int ia = static_cast<int>(idx / sa);
      m.a += (ia - na) * shift_step;
      m.b += (ib - na) * shift_step;
      m.h += (ih - nh) * h_step;
      m.theta += (it - nt) * theta_step;
      return m;
    };
    using Best = std::pair<std::int64_t, std::int64_t>;  // (score, -index): max keeps the lowest index on ties
    constexpr std::int64_t kPruned = std::numeric_limits<std::int64_t>::min();
    // The scores, for the plateau only (the coarse grid can be large: Bump.MaxShift 1 m, 90° is 7M motions).
    std::vector<std::int64_t> scores(plateau_centre ? static_cast<std::size_t>(total) : 0, kPruned);
    // The sample rotated by each grid angle once (θ is the fastest index): a motion then only shifts it.
    const std::vector<Eigen::Vector3f> sample = exhaustive ? std::vector<Eigen::Vector3f>{} : spread_sample(stride);
    std::vector<std::vector<Eigen::Vector3f>> rotated(exhaustive ? 0 : static_cast<std::size_t>(st));
    for (std::size_t it = 0; it < rotated.size(); ++it) {
      const Eigen::Matrix3f r = transform(motion_at(static_cast<std::int64_t>(it))).linear();
      rotated[it].reserve(sample.size());
      for (const Eigen::Vector3f& p : sample) rotated[it].push_back(rotate(r, p));
    }
    auto score_of = [&](std::int64_t idx, std::int64_t at_least) {
      return score_at_least(transform(motion_at(idx)).translation(), rotated[static_cast<std::size_t>(idx % st)],
                            at_least);
    };
    // The grid's centre (the previous estimate) first: a real score to prune against.
    const std::int64_t centre_index = ((static_cast<std::int64_t>(na) * sa + na) * sh + nh) * st + nt;
    std::atomic<std::int64_t> floor{exhaustive ? kPruned : score_of(centre_index, kPruned)};
    const Best best = tbb::parallel_reduce(
        tbb::blocked_range<std::int64_t>(0, total, 64), Best{kPruned, 0},
        [&](const tbb::blocked_range<std::int64_t>& r, Best acc) {
          for (std::int64_t i = r.begin(); i != r.end(); ++i) {
            const std::int64_t s = exhaustive ? score(motion_at(i), stride)
                                              : score_of(i, std::max(acc.first, floor.load(std::memory_order_relaxed)));
            if (s == kPruned) continue;
            if (plateau_centre) scores[static_cast<std::size_t>(i)] = s;
            acc = std::max(acc, Best{s, -i});
            std::int64_t f = floor.load(std::memory_order_relaxed);
            while (s > f && !floor.compare_exchange_weak(f, s, std::memory_order_relaxed)) {
            }
          }
          return acc;
        },
        [](const Best& x, const Best& y) { return std::max(x, y); });
    if (!plateau_centre) return motion_at(-best.second);
    Motion mean;
    mean.a = mean.b = mean.h = mean.theta = 0.0;
    std::int64_t n = 0;
    for (std::int64_t i = 0; i < total; ++i) {  // serial: a fixed order of the sums
      if (scores[static_cast<std::size_t>(i)] != best.first) continue;
      const Motion m = motion_at(i);
      mean.a += m.a, mean.b += m.b, mean.h += m.h, mean.theta += m.theta;
      ++n;
    }
    mean.a /= n, mean.b /= n, mean.h /= n, mean.theta /= n;
    return mean;
  }

 private:
  /// Every `stride`-th point (the set score() counts), ordered so that each
  /// prefix is spread over the whole object: a partial count is then a fair
  /// estimate, and a poor motion is pruned after few points.
  std::vector<Eigen::Vector3f> spread_sample(std::size_t stride) const {
    const std::size_t n = (points_.size() + stride - 1) / stride;
    std::vector<Eigen::Vector3f> out;
    out.reserve(n);
    if (n == 0) return out;
    std::size_t step = std::max<std::size_t>(1, static_cast<std::size_t>(0.618034 * static_cast<double>(n)));
    while (std::gcd(step, n) != 1) ++step;  // a permutation of 0..n-1
    for (std::size_t j = 0, k = 0; j < n; ++j, k = (k + step) % n) out.push_back(points_[k * stride]);
    return out;
  }

  /// Pixel coordinate std::lround(x) of a projection if it lies in [0, size),
  /// else -1. Exact: x - trunc(x) is exact, and a coordinate within the image
  /// is >= -0.5, where truncation towards zero and lround's halfway rule agree.
  static int pixel_index(double x, int size) {
    if (!(x > -0.5 && x < static_cast<double>(size) - 0.5)) return -1;
    int i = static_cast<int>(x);
    if (x - static_cast<double>(i) >= 0.5) ++i;
    return i;
  }

  /// score() of a motion over the sample, given as the sample rotated by the
  /// motion's angle (rotate()) and the motion's translation `shift`; or
  /// kPruned as soon as the score can no longer reach `floor` (the count so
  /// far plus one per point left < floor).
  std::int64_t score_at_least(const Eigen::Vector3f& shift, const std::vector<Eigen::Vector3f>& rotated,
                              std::int64_t floor) const {
    const int w = depth_.width(), h = depth_.height();
    const std::int64_t n = static_cast<std::int64_t>(rotated.size());
    std::int64_t score = 0;
    for (std::int64_t i = 0; i < n; ++i) {
      if ((i & 31) == 0 && score + (n - i) < floor) return std::numeric_limits<std::int64_t>::min();
      const Eigen::Vector3f y = rotated[static_cast<std::size_t>(i)] + shift;
      if (y.z() <= 0.0f) continue;
      const Eigen::Vector2d px = cam_.project(y.cast<double>());
      const int u = pixel_index(px.x(), w);
      const int v = pixel_index(px.y(), h);
      if (u < 0 || v < 0) continue;
      const float d = depth_(u, v);
      if (d <= 0.0f) continue;
      const double z = y.z();
      const double tol = noise_.tau(z);
      const double diff = static_cast<double>(d) - z;
      // +1 on the surface, -1 seen through, without a branch (half the points go either way while searching).
      score += static_cast<std::int64_t>(std::abs(diff) <= tol) - static_cast<std::int64_t>(diff > tol);
    }
    return score < floor ? std::numeric_limits<std::int64_t>::min() : score;
  }

  const std::vector<Eigen::Vector3f>& points_;
  Eigen::Vector3f c_, n_, e1_, e2_;
  const DepthImage& depth_;
  const CameraIntrinsics& cam_;
  const NoiseModel noise_;
};

/// Normal of the support under object j: a plane fitted to the background
/// pixels around j's bounding box (iteratively re-fitted to the points near
/// the plane), oriented towards the camera. Falls back to the camera's up.
Eigen::Vector3f support_normal(const BumpInputs& in, int u0, int v0, int u1, int v1) {
  const int margin = std::max(10, std::max(u1 - u0, v1 - v0) / 3);
  const int ua = std::max(0, u0 - margin), ub = std::min(in.depth.width() - 1, u1 + margin);
  // The lower half of the box and below it: the support the object rests on
  // (the camera looks down at it); above the object a wall may dominate.
  const int va = std::max(0, (v0 + v1) / 2), vb = std::min(in.depth.height() - 1, v1 + margin);
  std::vector<Eigen::Vector3f> pts;
  for (int v = va; v <= vb; v += 2)
    for (int u = ua; u <= ub; u += 2) {
      const float z = in.previous_depth(u, v);
      if (z > 0.0f && in.previous_labels(u, v) == kLabelBackground) pts.push_back(in.camera.unproject(u, v, z));
    }
  const Eigen::Vector3f fallback(0.0f, -1.0f, 0.0f);
  if (pts.size() < 30) return fallback;
  std::vector<char> use(pts.size(), 1);
  Eigen::Vector3f normal = fallback, mean = Eigen::Vector3f::Zero();
  for (int iter = 0; iter < 4; ++iter) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    std::size_t n = 0;
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (use[i]) m += pts[i].cast<double>(), ++n;
    if (n < 30) break;
    m /= static_cast<double>(n);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (use[i]) {
        const Eigen::Vector3d d = pts[i].cast<double>() - m;
        cov += d * d.transpose();
      }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    normal = es.eigenvectors().col(0).cast<float>();
    mean = m.cast<float>();
    const float keep = iter < 2 ? 0.03f : 0.015f;  // [m] from the plane
    for (std::size_t i = 0; i < pts.size(); ++i) use[i] = std::abs(normal.dot(pts[i] - mean)) <= keep;
  }
  if (normal.dot(-mean) < 0.0f) normal = -normal;  // towards the camera
  return normal.normalized();
}

BumpResult find_bumped(const BumpInputs& in, const LabelConfig& label_config, const BumpConfig& config,
                       bool exhaustive) {
  validate(config);
  require_same_size(in.previous_labels, in.depth, "find_bumped_objects");
  require_same_size(in.previous_depth, in.depth, "find_bumped_objects");
  require_same_size(in.changes.map, in.depth, "find_bumped_objects");
  BumpResult result;
  const int w = in.depth.width(), h = in.depth.height();
  std::uint16_t max_label = 0;
  for (std::size_t i = 0; i < in.previous_labels.size(); ++i) max_label = std::max(max_label, in.previous_labels[i]);
  if (max_label < 2) return result;
  if (in.disturbed) require_same_size(*in.disturbed, in.depth, "find_bumped_objects");
  // The disturbed pixels per label, where the disturbance is (few pixels: eight without one are
  // skipped at a time); then, only if some object has enough of them, its pixels (label_histogram).
  std::vector<std::int64_t> disturbed(max_label + 1u, 0);
  {
    const std::uint16_t* l = in.previous_labels.data();
    const std::size_t n = in.previous_labels.size();
    const std::uint8_t* released = in.disturbed ? in.disturbed->data() : nullptr;
    const std::uint8_t* cls = in.changes.map.data();
    auto is_disturbed = [&](std::size_t i) { return released ? released[i] != 0 : (cls[i] & kDisturbed) != 0; };
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      const std::uint64_t any = released ? bytes::word(released + i) : bytes::has(bytes::word(cls + i), kDisturbed);
      if (!any) continue;
      for (std::size_t j = i; j < i + 8; ++j) disturbed[l[j]] += is_disturbed(j);
    }
    for (; i < n; ++i) disturbed[l[i]] += is_disturbed(i);
  }
  std::vector<std::int64_t> pixels;
  for (std::uint16_t j = 2; j <= max_label && pixels.empty(); ++j)
    if (disturbed[j] >= config.min_disturbed_pixels) pixels = label_histogram(in.previous_labels, max_label);
  for (std::uint16_t j = 2; j <= max_label; ++j) {
    if (disturbed[j] < config.min_disturbed_pixels ||
        static_cast<double>(disturbed[j]) < config.min_disturbed_share * static_cast<double>(pixels[j]))
      continue;
    BumpedObject obj;
    obj.label = j;
    obj.object_pixels = pixels[j];
    obj.disturbed_pixels = disturbed[j];
    // The object's points in frame k-1.
    std::vector<Eigen::Vector3f> pts;
    int u0 = w, v0 = h, u1 = -1, v1 = -1;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        if (in.previous_labels(u, v) != j) continue;
        const float z = in.previous_depth(u, v);
        if (z <= 0.0f) continue;
        pts.push_back(in.camera.unproject(u, v, z));
        sum += pts.back().cast<double>();
        u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
      }
    obj.source_points = static_cast<std::int64_t>(pts.size());
    if (pts.size() < static_cast<std::size_t>(config.min_disturbed_pixels)) {
      result.objects.push_back(obj);
      continue;
    }
    const Eigen::Vector3f centroid = (sum / static_cast<double>(pts.size())).cast<float>();
    const NoiseModel noise = noise_model(label_config);
    const Eigen::Vector3f normal = support_normal(in, u0, v0, u1, v1);
    const ObjectFit fit(pts, centroid, normal, in.depth, in.camera, label_config);

    // Coarse to fine: 1 cm and 3° steps on a subsample, then 2.5 mm and 1° on all points.
    const double max_theta = config.max_rotation_deg * kPi / 180.0;
    const std::size_t coarse_stride = std::max<std::size_t>(1, pts.size() / 600);
    const std::size_t fine_stride = std::max<std::size_t>(1, pts.size() / 3000);
    // The same points, normal, τ and ranges in this frame (another labelling of it): the same motion.
    std::optional<BumpMemo::Key> key;
    std::uint64_t hash = 0;
    std::optional<BumpMemo::Found> known;
    if (in.memo && !exhaustive) {
      key.emplace();
      key->params = {label_config.difference_threshold,
                     label_config.depth_quadratic,
                     config.max_shift,
                     config.max_rotation_deg,
                     in.camera.fx,
                     in.camera.fy,
                     in.camera.cx,
                     in.camera.cy};
      key->points.reserve(3 + 3 * pts.size());
      key->points.insert(key->points.end(), {normal.x(), normal.y(), normal.z()});
      for (const Eigen::Vector3f& p : pts) key->points.insert(key->points.end(), {p.x(), p.y(), p.z()});
      const auto bytes = [](const auto& v) {
        return std::hash<std::string_view>{}(
            std::string_view(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(v[0])));
      };
      hash = bytes(key->points) ^ (bytes(key->params) * 0x9e3779b97f4a7c15ull);
      known = in.memo->find(*key, hash);
    }
    Motion m;
    if (known) {
      m.a = known->a, m.b = known->b, m.h = known->h, m.theta = known->theta;
    } else {
      m = fit.search(Motion{}, config.max_shift, 0.01, 0.01, 0.01, max_theta, 3.0 * kPi / 180.0, coarse_stride, false,
                     exhaustive);
      m = fit.search(m, 0.01, 0.0025, 0.005, 0.0025, 2.0 * kPi / 180.0, 1.0 * kPi / 180.0, fine_stride, true,
                     exhaustive);
      if (key) in.memo->put(std::move(*key), hash, BumpMemo::Found{m.a, m.b, m.h, m.theta});
    }

    std::int64_t in_fit = 0, in_identity = 0, viol_fit = 0;
    const std::int64_t score_fit = fit.score(m, 1, &in_fit, &viol_fit);
    const std::int64_t score_identity = fit.score(Motion{}, 1, &in_identity);
    obj.inliers = in_fit;
    obj.identity_inliers = in_identity;
    // Of the points that are seen after the motion (not hidden behind a nearer
    // surface, e.g. the new object), the share on the new surface.
    obj.fit = in_fit + viol_fit > 0 ? static_cast<double>(in_fit) / static_cast<double>(in_fit + viol_fit) : 0.0;
    const Eigen::Isometry3f t = fit.transform(m);
    obj.shift_m = static_cast<double>((t * centroid - centroid).norm());
    obj.rotation_deg = m.theta * 180.0 / kPi;
    // Accepted when the moved object is seen where it should be, and explains
    // at least half of its disturbed pixels better than staying in place.
    obj.accepted = obj.fit >= config.min_fit && in_fit >= config.min_disturbed_pixels &&
                   2 * (score_fit - score_identity) >= obj.disturbed_pixels;
    if (obj.accepted) {
      if (result.moved.empty()) result.moved = LabelImage(w, h, 0);
      // Where the object is now: frame-k pixels whose point, moved back, lands
      // on j's surface of frame k-1.
      int qa = w, qb = -1, ra = h, rb = -1;
      for (const Eigen::Vector3f& p : pts) {
        const Eigen::Vector3f y = t * p;
        if (y.z() <= 0.0f) continue;
        const Eigen::Vector2d q = in.camera.project(y.cast<double>());
        const int u = static_cast<int>(std::lround(q.x())), v = static_cast<int>(std::lround(q.y()));
        qa = std::min(qa, u), qb = std::max(qb, u), ra = std::min(ra, v), rb = std::max(rb, v);
      }
      qa = std::max(0, qa - 3), qb = std::min(w - 1, qb + 3), ra = std::max(0, ra - 3), rb = std::min(h - 1, rb + 3);
      const Eigen::Isometry3f back = t.inverse();
      for (int v = ra; v <= rb; ++v)
        for (int u = qa; u <= qb; ++u) {
          if (!(in.changes.map(u, v) & kValid) || result.moved(u, v) != 0) continue;
          const Eigen::Vector3f x = back * in.camera.unproject(u, v, in.depth(u, v));
          if (x.z() <= 0.0f) continue;
          const Eigen::Vector2d q = in.camera.project(x.cast<double>());
          const int pu = static_cast<int>(std::lround(q.x())), pv = static_cast<int>(std::lround(q.y()));
          if (pu < 0 || pv < 0 || pu >= w || pv >= h || in.previous_labels(pu, pv) != j) continue;
          const float z = in.previous_depth(pu, pv);
          if (z > 0.0f && std::abs(static_cast<double>(z) - x.z()) <= noise.tau(x.z())) {
            result.moved(u, v) = j;
            ++obj.moved_pixels;
          }
        }
      result.moved_pixels += obj.moved_pixels;
    }
    result.objects.push_back(obj);
  }
  return result;
}

}  // namespace

std::optional<BumpMemo::Found> BumpMemo::find(const Key& key, std::uint64_t hash) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto [first, last] = entries_.equal_range(hash);
  for (auto it = first; it != last; ++it)
    if (it->second.first == key) {
      ++hits_;
      return it->second.second;
    }
  ++misses_;
  return std::nullopt;
}

void BumpMemo::put(Key key, std::uint64_t hash, const Found& found) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto [first, last] = entries_.equal_range(hash);
  for (auto it = first; it != last; ++it)
    if (it->second.first == key) return;  // found meanwhile by another labelling: the same motion
  entries_.emplace(hash, std::make_pair(std::move(key), found));
}

std::int64_t BumpMemo::hits() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return hits_;
}

std::int64_t BumpMemo::misses() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return misses_;
}

BumpResult find_bumped_objects(const BumpInputs& in, const LabelConfig& label_config, const BumpConfig& config) {
  return find_bumped(in, label_config, config, false);
}

BumpResult find_bumped_objects_reference(const BumpInputs& in, const LabelConfig& label_config,
                                         const BumpConfig& config) {
  return find_bumped(in, label_config, config, true);
}

void apply_bumps(LabelImage& labels, BumpResult& bumps, const LabelImage& previous_labels, const DepthImage& depth,
                 const DepthImage& background_depth, const LabelConfig& label_config) {
  if (bumps.moved.empty()) return;
  require_same_size(labels, bumps.moved, "apply_bumps");
  require_same_size(labels, previous_labels, "apply_bumps");
  require_same_size(labels, depth, "apply_bumps");
  const bool memory = !background_depth.empty();
  if (memory) require_same_size(labels, background_depth, "apply_bumps");
  std::uint16_t max_label = 0;
  for (const BumpedObject& o : bumps.objects) max_label = std::max(max_label, o.label);
  std::vector<char> moved_label(max_label + 1u, 0);
  std::vector<std::int64_t> restored(max_label + 1u, 0);
  for (const BumpedObject& o : bumps.objects)
    if (o.accepted) moved_label[o.label] = 1;
  const float dmax = static_cast<float>(label_config.max_dist);
  const NoiseModel noise = noise_model(label_config);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const std::uint16_t m = bumps.moved[i];
    if (m != 0) {
      labels[i] = m;
      continue;
    }
    const std::uint16_t p = previous_labels[i];
    if (p > max_label || !moved_label[p] || !memory) continue;
    // Vacated by a moved object: background again where the depth is the background's.
    if (labels[i] != p && labels[i] != kLabelNone) continue;  // taken by the new object
    const float z = depth[i], b = background_depth[i];
    if (z > 0.0f && z <= dmax && b > 0.0f && std::abs(static_cast<double>(z) - b) <= noise.tau(z, b)) {
      labels[i] = kLabelBackground;
      ++restored[p];
    }
  }
  for (BumpedObject& o : bumps.objects) o.restored_background = o.label <= max_label ? restored[o.label] : 0;
}

void update_background_depth(DepthImage& memory, const LabelImage& labels, const DepthImage& depth) {
  require_same_size(labels, depth, "update_background_depth");
  if (memory.empty()) memory = DepthImage(depth.width(), depth.height(), 0.0f);
  require_same_size(memory, depth, "update_background_depth");
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (labels[i] == kLabelBackground && depth[i] > 0.0f) memory[i] = depth[i];
}

}  // namespace gtbuild
