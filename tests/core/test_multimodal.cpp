// `multimodal`: region growing on depth, normals, colour and curvature
// (issue 4, item 2), on the hand-built scenes and against a reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "clustering_scenes.hpp"
#include "core/clustering/growing.hpp"
#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/core/normals.hpp"

namespace gtbuild {
namespace {

using namespace gtbuild::test;

// See test_planar.cpp: the contact zone of two surfaces, where the normal
// windows (radius 3) see both.
constexpr int kContactBand = 4;

std::unique_ptr<Clusterer> multimodal(const MultimodalConfig& c = {}) {
  ClusterConfig cc;
  cc.method = ClusterMethod::multimodal;
  cc.multimodal = c;
  return make_clusterer(cc);
}

// Border comparison: the thresholds apply per step and steps add up along a
// path, so the angle threshold must be below the step of a crease blurred by
// the normal window (90° over ~7 px); 5° keeps a 1.5 cm step separate.
MultimodalConfig border_config() {
  MultimodalConfig c;
  c.compare = MultimodalCompare::border;
  c.angle_threshold_deg = 5.0;
  return c;
}

struct Variant {
  std::string name;
  MultimodalConfig config;
};

struct SceneCase {
  std::string name;
  Scene (*make)(int, int);
  std::uint16_t objects;
  double min_iou;
  double max_excused;  ///< share of the object's pixels allowed in a neighbour's cluster (contact zone)  ///< see
                       ///< test_planar.cpp for the recall limits of cluster voting
};

const SceneCase kScenes[] = {
    {"two_boxes", two_boxes_scene, 2, 0.94, 0.02},
    {"sphere", sphere_scene, 1, 0.97, 0.02},
    {"box_wall", box_wall_scene, 1, 0.94, 0.02},
    {"sheet", sheet_scene, 1, 0.85, 0.05},
};

MultimodalConfig sum_config() {
  MultimodalConfig c;
  c.combine = MultimodalCombine::sum;
  return c;
}

const Variant kVariants[] = {
    {"mean_max", MultimodalConfig{}}, {"mean_sum", sum_config()}, {"border_max", border_config()}};

void PrintTo(const SceneCase& c, std::ostream* os) { *os << c.name; }
void PrintTo(const Variant& v, std::ostream* os) { *os << v.name; }

class MultimodalScenes : public ::testing::TestWithParam<std::tuple<Variant, SceneCase>> {};

TEST_P(MultimodalScenes, ClustersNeverStraddleTwoObjects) {
  const auto& [variant, c] = GetParam();
  const Scene s = c.make(640, 480);
  const Rendered r = render(s, filtered_noise(11));
  const Mask valid = valid_mask(r.depth, 2.0);
  const ClusterMap map = multimodal(variant.config)->cluster(FrameView{r.depth, r.rgb, s.camera, valid});
  check_cluster_map(map, valid, "multimodal");
  const StraddleReport st = straddling(map, r.object, kContactBand);
  EXPECT_EQ(st.violating, 0) << st.first;
  std::int64_t object_px = 0;
  for (std::size_t i = 0; i < valid.size(); ++i) object_px += valid[i] && r.object[i] != 0;
  EXPECT_LE(static_cast<double>(st.excused), c.max_excused * static_cast<double>(object_px))
      << "contact-zone pixels in a neighbour's cluster";
}

TEST_P(MultimodalScenes, LabelsOfATwoFrameSequenceMatchTheObjects) {
  const auto& [variant, c] = GetParam();
  const Scene s = c.make(640, 480);
  const SequenceRun run = run_sequence(s, c.objects, *multimodal(variant.config), filtered_noise(3));
  const Rendered& last = run.frames.back();
  const Mask valid = valid_mask(last.depth, 2.0);
  for (std::uint16_t id = 1; id <= c.objects; ++id) {
    const Overlap o =
        overlap(label_mask(run.labels.back(), static_cast<std::uint16_t>(id + 1)), object_mask(last.object, valid, id));
    EXPECT_GE(o.iou, c.min_iou) << "object " << id;
    EXPECT_GE(o.precision, 0.995) << "object " << id;
  }
}

TEST_P(MultimodalScenes, Deterministic) {
  const auto& [variant, c] = GetParam();
  const Scene s = c.make(320, 240);
  const Rendered r = render(s, filtered_noise(5));
  const Mask valid = valid_mask(r.depth, 2.0);
  const auto m = multimodal(variant.config);
  const ClusterMap a = m->cluster(FrameView{r.depth, r.rgb, s.camera, valid});
  const ClusterMap b = m->cluster(FrameView{r.depth, r.rgb, s.camera, valid});
  EXPECT_EQ(a.count, b.count);
  EXPECT_TRUE(a.ids == b.ids);
}

INSTANTIATE_TEST_SUITE_P(Scenes, MultimodalScenes,
                         ::testing::Combine(::testing::ValuesIn(kVariants), ::testing::ValuesIn(kScenes)),
                         [](const auto& test_info) {
                           return std::get<0>(test_info.param).name + "_" + std::get<1>(test_info.param).name;
                         });

// ---- reference: with Compare = border the segments are the connected
// components of the documented pixel relation; union-find over all pairs.

struct UnionFind {
  std::vector<std::int32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::int32_t find(std::int32_t x) {
    while (parent[static_cast<std::size_t>(x)] != x)
      x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    return x;
  }
  void unite(std::int32_t a, std::int32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  }
};

Eigen::Vector3f chroma(const Rgb& c) {
  const float r = c.r + 1.0f, g = c.g + 1.0f, b = c.b + 1.0f, s = r + g + b;
  return {r / s, g / s, b / s};
}

ClusterMap reference_border(const FrameView& f, const MultimodalConfig& c) {
  NormalParams p;
  p.radius = c.normal_radius;
  p.jump_sigmas = c.depth_jump_sigmas;
  p.curvature = true;
  p.max_curvature_radius = c.max_curvature_radius;
  const SurfaceMaps m = estimate_surface(f.depth, f.camera, f.valid, p);
  const int w = f.depth.width(), h = f.depth.height();
  UnionFind uf(static_cast<std::size_t>(w) * h);
  const bool rgb = !f.rgb.empty();
  auto similar = [&](std::size_t a, std::size_t b) {
    if (!m.has_normal(a) || !m.has_normal(b)) return false;
    const float dd = (m.points[a] - m.points[b]).norm() / static_cast<float>(c.distance_threshold);
    const float dr = rgb ? (chroma(f.rgb[a]) - chroma(f.rgb[b])).norm() / static_cast<float>(c.color_threshold) : 0.0f;
    const float ra = m.curvature_radius[a], rb = m.curvature_radius[b];
    const float dc = (ra >= 0 && rb >= 0) ? std::abs(ra - rb) / static_cast<float>(c.curvature_threshold) : 0.0f;
    const double angle =
        std::acos(std::clamp(static_cast<double>(m.normals[a].dot(m.normals[b])), -1.0, 1.0)) * 180.0 / M_PI;
    const double dn = angle / c.angle_threshold_deg;
    return c.combine == MultimodalCombine::max
               ? std::max({static_cast<double>(dd), static_cast<double>(dr), static_cast<double>(dc), dn}) <= 1.0
               : dd + dr + dc + dn <= 1.0;
  };
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      if (!f.valid[i]) continue;
      if (u + 1 < w && f.valid[i + 1] && !p.noise.jump(f.depth[i], f.depth[i + 1], p.jump_sigmas) && similar(i, i + 1))
        uf.unite(static_cast<std::int32_t>(i), static_cast<std::int32_t>(i + 1));
      if (v + 1 < h && f.valid[i + w] && !p.noise.jump(f.depth[i], f.depth[i + w], p.jump_sigmas) && similar(i, i + w))
        uf.unite(static_cast<std::int32_t>(i), static_cast<std::int32_t>(i + w));
    }
  ClusterMap out;
  out.ids = Image<std::int32_t>(w, h, ClusterMap::kNoCluster);
  for (std::size_t i = 0; i < out.ids.size(); ++i)
    if (f.valid[i]) out.ids[i] = uf.find(static_cast<std::int32_t>(i));
  out.count = w * h;
  canonicalize(out, f.valid);
  return out;
}

// The same partition, up to pixels whose relation to a neighbour sits exactly
// on a threshold (float vs double rounding of the angle): each cluster of `a`
// is matched to the cluster of `b` it overlaps most; the rest of its pixels differ.
void expect_same_partition(const ClusterMap& a, const ClusterMap& b) {
  ASSERT_TRUE(a.ids.same_size(b.ids));
  std::map<std::pair<std::int32_t, std::int32_t>, std::int64_t> pairs;
  std::map<std::int32_t, std::int64_t> best;
  std::int64_t total = 0;
  for (std::size_t i = 0; i < a.ids.size(); ++i) {
    ASSERT_EQ(a.ids[i] < 0, b.ids[i] < 0);
    if (a.ids[i] < 0) continue;
    const std::int64_t n = ++pairs[{a.ids[i], b.ids[i]}];
    best[a.ids[i]] = std::max(best[a.ids[i]], n);
    ++total;
  }
  std::int64_t same = 0;
  for (const auto& [id, n] : best) same += n;
  EXPECT_LE(total - same, total / 5000) << "pixels in a different cluster (of " << total << ")";
  EXPECT_NEAR(static_cast<double>(a.count), static_cast<double>(b.count), 0.002 * b.count + 2);
}

TEST(Multimodal, BorderComparisonIsTheConnectedComponentsOfThePixelRelation) {
  for (const MultimodalCombine how : {MultimodalCombine::max, MultimodalCombine::sum}) {
    const std::string combine = choice_name(how);
    Scene s = two_boxes_scene(320, 240);
    s.spheres.push_back({{0.16, 0.04, 0.68}, 0.04, {230, 140, 30}, 3});
    const Rendered r = render(s, filtered_noise(21));
    const Mask valid = valid_mask(r.depth, 2.0);
    MultimodalConfig c = border_config();
    c.combine = how;
    const FrameView f{r.depth, r.rgb, s.camera, valid};
    const ClusterMap got = multimodal(c)->cluster(f);
    const ClusterMap want = reference_border(f, c);
    EXPECT_GT(want.count, 10) << combine;
    expect_same_partition(got, want);
  }
}

// ---- reference: Compare = mean as the method states it, pixel by pixel:
// seeds flattest first; a 4-neighbour q joins when it is linked, has a normal
// and S(q, the segment's means) <= 1 (d_D to the pixel grown from); the means
// (chromaticity, normalised normal sum, curvature radius) recomputed after
// every addition. The method's grower must give the same segments, pixel for
// pixel (the default method: any faster form of it is checked here).
ClusterMap reference_mean(const FrameView& f, const MultimodalConfig& c) {
  NormalParams p;
  p.radius = c.normal_radius;
  p.jump_sigmas = c.depth_jump_sigmas;
  p.noise = NoiseModel(NoiseConfig{}, 0.0, 0.0);
  p.curvature = true;
  p.max_curvature_radius = c.max_curvature_radius;
  const Mask work = f.valid;
  const SurfaceMaps m = estimate_surface(f.depth, f.camera, f.valid, p, &work);
  const int w = f.depth.width(), h = f.depth.height();
  const bool rgb = !f.rgb.empty();
  const bool sum = c.combine == MultimodalCombine::sum;
  const float cos_tn = static_cast<float>(std::cos(c.angle_threshold_deg / 57.29577951308232));
  constexpr std::int32_t kFree = -2;
  Image<std::int32_t> ids(w, h, ClusterMap::kNoCluster);
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (work[i]) ids[i] = kFree;
  std::int32_t count = 0;
  for (const std::int32_t seed : growing::seeds_by_flatness(m, work)) {
    if (ids[static_cast<std::size_t>(seed)] != kFree) continue;
    const std::int32_t id = count++;
    Eigen::Vector3f colour_sum = Eigen::Vector3f::Zero(), normal_sum = Eigen::Vector3f::Zero();
    double radius_sum = 0.0;
    std::int64_t radius_n = 0, n = 0;
    Eigen::Vector3f mean_colour, mean_normal;
    float mean_radius = -1.0f;
    auto add = [&](std::size_t i) {
      ++n;
      if (rgb) colour_sum += chroma(f.rgb[i]);
      normal_sum += m.normals[i];
      if (m.curvature_radius[i] >= 0.0f) radius_sum += m.curvature_radius[i], ++radius_n;
      mean_colour = colour_sum / static_cast<float>(n);
      mean_normal = normal_sum.normalized();
      mean_radius = radius_n > 0 ? static_cast<float>(radius_sum / static_cast<double>(radius_n)) : -1.0f;
    };
    std::vector<std::int32_t> queue{seed};
    ids[static_cast<std::size_t>(seed)] = id;
    add(static_cast<std::size_t>(seed));
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const std::int32_t pi = queue[head];
      std::int32_t nb[4];
      const int k = growing::linked4(pi, w, m.links, nb);
      for (int j = 0; j < k; ++j) {
        const std::size_t q = static_cast<std::size_t>(nb[j]), pp = static_cast<std::size_t>(pi);
        if (ids[q] != kFree || !m.has_normal(q)) continue;
        const float dd = (m.points[q] - m.points[pp]).norm() * static_cast<float>(1.0 / c.distance_threshold);
        const float dr =
            rgb ? (chroma(f.rgb[q]) - mean_colour).norm() * static_cast<float>(1.0 / c.color_threshold) : 0.0f;
        const float rq = m.curvature_radius[q];
        const float dc = (rq >= 0.0f && mean_radius >= 0.0f)
                             ? std::abs(rq - mean_radius) * static_cast<float>(1.0 / c.curvature_threshold)
                             : 0.0f;
        const float dot = m.normals[q].dot(mean_normal);
        bool join;
        if (!sum) {
          join = dd <= 1.0f && dr <= 1.0f && dc <= 1.0f && dot >= cos_tn;
        } else {
          const float dn = std::acos(std::clamp(dot, -1.0f, 1.0f)) * 57.29577951308232f *
                           static_cast<float>(1.0 / c.angle_threshold_deg);
          join = dd + dr + dc <= 1.0f && dd + dr + dc + dn <= 1.0f;
        }
        if (!join) continue;
        ids[q] = id;
        queue.push_back(nb[j]);
        add(q);
      }
    }
  }
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] == kFree) ids[i] = count++;
  ClusterMap out;
  out.ids = std::move(ids);
  out.count = count;
  canonicalize(out, f.valid);
  return out;
}

TEST(Multimodal, MeanComparisonGrowsTheSegmentsOfThePlainReference) {
  for (const MultimodalCombine how : {MultimodalCombine::max, MultimodalCombine::sum})
    for (const bool with_rgb : {true, false}) {
      Scene s = two_boxes_scene(320, 240);
      s.spheres.push_back({{0.16, 0.04, 0.68}, 0.04, {230, 140, 30}, 3});
      const Rendered r = render(s, filtered_noise(23));
      const Mask valid = valid_mask(r.depth, 2.0);
      MultimodalConfig c;
      c.combine = how;
      const RgbImage none;
      const FrameView f{r.depth, with_rgb ? r.rgb : none, s.camera, valid};
      const ClusterMap got = multimodal(c)->cluster(f);
      const ClusterMap want = reference_mean(f, c);
      const std::string what = choice_name(how) + (with_rgb ? " with rgb" : " without rgb");
      EXPECT_EQ(got.count, want.count) << what;
      EXPECT_TRUE(got.ids == want.ids) << what;
      EXPECT_GT(want.count, 10) << what;  // segments to compare, not one per scene
    }
}

TEST(Multimodal, SumIsStricterThanMaxWithBorderComparison) {
  // S_sum <= 1 implies S_max <= 1, so every sum segment lies inside a max segment.
  const Scene s = sphere_scene(320, 240);
  const Rendered r = render(s, filtered_noise(4));
  const Mask valid = valid_mask(r.depth, 2.0);
  const FrameView f{r.depth, r.rgb, s.camera, valid};
  MultimodalConfig c = border_config();
  const ClusterMap by_max = multimodal(c)->cluster(f);
  c.combine = MultimodalCombine::sum;
  const ClusterMap by_sum = multimodal(c)->cluster(f);
  std::map<std::int32_t, std::int32_t> inside;
  for (std::size_t i = 0; i < valid.size(); ++i) {
    if (!valid[i]) continue;
    const auto [it, fresh] = inside.emplace(by_sum.ids[i], by_max.ids[i]);
    ASSERT_EQ(it->second, by_max.ids[i]) << "sum segment " << by_sum.ids[i] << " spans two max segments";
  }
  EXPECT_GT(by_sum.count, by_max.count);
}

TEST(Multimodal, ColourSeparatesAndIsIgnoredWithoutRgb) {
  // A flat table painted in two colours (chromaticities 0.55/0.22 vs 0.22/0.55).
  Scene s = Scene::scaled(320, 240);
  Rendered r = render(s, filtered_noise(6));
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 320; ++u) r.rgb(u, v) = u < 160 ? Rgb{180, 70, 70} : Rgb{70, 70, 180};
  const Mask valid = valid_mask(r.depth, 2.0);
  const ClusterMap with_rgb = multimodal()->cluster(FrameView{r.depth, r.rgb, s.camera, valid});
  std::set<std::int32_t> left;
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 160; ++u) left.insert(with_rgb.at(u, v));
  for (int v = 0; v < 240; ++v)
    for (int u = 160; u < 320; ++u) ASSERT_EQ(left.count(with_rgb.at(u, v)), 0u) << "a cluster crosses the colour edge";

  const RgbImage none;
  const ClusterMap without = multimodal()->cluster(FrameView{r.depth, none, s.camera, valid});
  const std::vector<std::int64_t> sizes = without.sizes();
  EXPECT_GT(static_cast<double>(*std::max_element(sizes.begin(), sizes.end())), 0.9 * 320 * 240)
      << "without rgb the flat table is one segment";
}

TEST(Multimodal, PixelsWithoutNormalAreClustersOfTheirOwn) {
  // An isolated valid pixel in a hole has no neighbours to fit a plane to.
  Scene s = Scene::scaled(160, 120);
  Rendered r = render(s, filtered_noise(8));
  for (int v = 40; v < 60; ++v)
    for (int u = 40; u < 60; ++u)
      if (u != 50 || v != 50) r.depth(u, v) = 0.0f;
  const Mask valid = valid_mask(r.depth, 2.0);
  const ClusterMap map = multimodal()->cluster(FrameView{r.depth, r.rgb, s.camera, valid});
  check_cluster_map(map, valid, "multimodal");
  EXPECT_EQ(map.sizes()[static_cast<std::size_t>(map.at(50, 50))], 1);
}

TEST(Multimodal, ParametersOutOfRangeAreRejectedWithTheItemName) {
  Config c;
  for (const auto& [item, value] :
       std::vector<std::pair<std::string, std::string>>{{"Multimodal.NormalRadius", "0"},
                                                        {"Multimodal.NormalRadius", "16"},
                                                        {"Multimodal.DepthJumpSigmas", "-1"},
                                                        {"Multimodal.ColorThreshold", "0"},
                                                        {"Multimodal.DistanceThreshold", "0"},
                                                        {"Multimodal.DistanceThreshold", "2"},
                                                        {"Multimodal.AngleThreshold", "0"},
                                                        {"Multimodal.AngleThreshold", "181"},
                                                        {"Multimodal.CurvatureThreshold", "-0.1"},
                                                        {"Multimodal.MaxCurvatureRadius", "0"},
                                                        {"Multimodal.Combine", "avg"},
                                                        {"Multimodal.Compare", "seed"}}) {
    try {
      set_config_item(c, item, value);
      ADD_FAILURE() << item << "=" << value << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(item), std::string::npos) << e.what();
    }
  }
  set_config_item(c, "Multimodal.Compare", "border");
  set_config_item(c, "Multimodal.Combine", "sum");
  EXPECT_EQ(c.cluster.multimodal.compare, MultimodalCompare::border);
  EXPECT_EQ(c.cluster.multimodal.combine, MultimodalCombine::sum);
  MultimodalConfig bad;
  bad.combine = static_cast<MultimodalCombine>(2);  // no such value: a cast, not a configuration
  try {
    multimodal(bad);
    ADD_FAILURE() << "accepted Multimodal.Combine = 2";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Multimodal.Combine"), std::string::npos);
  }
}

}  // namespace
}  // namespace gtbuild

// The max mode tests d_D <= 1 and d_R <= 1 on squared distances against
// squared_bound: the same decision as sqrt(s) * k <= 1 for every float s.
TEST(Multimodal, SquaredBoundDecidesAsTheSquareRootDoes) {
  std::mt19937 rng(7);
  for (const float t : {0.01f, 0.05f, 0.0123f, 1.0f, 3.7f, 1e-4f, 250.0f}) {
    const float k = 1.0f / t;
    SCOPED_TRACE("threshold " + std::to_string(t));
    const float b = gtbuild::growing::squared_bound(k);
    EXPECT_LE(std::sqrt(b) * k, 1.0f);
    EXPECT_GT(std::sqrt(std::nextafter(b, INFINITY)) * k, 1.0f);
    EXPECT_NEAR(b, t * t, 1e-5f * t * t);
    // Squared distances around the bound, a few float steps either way, and
    // spread over many decades.
    std::vector<float> s;
    float x = b, y = b;
    for (int i = 0; i < 64; ++i) {
      s.push_back(x);
      s.push_back(y);
      x = std::nextafter(x, INFINITY);
      y = std::nextafter(y, 0.0f);
    }
    std::uniform_real_distribution<float> decade(-8.0f, 4.0f);
    for (int i = 0; i < 20000; ++i) s.push_back(t * t * std::pow(10.0f, decade(rng)));
    s.push_back(0.0f);
    s.push_back(INFINITY);
    for (const float v : s) ASSERT_EQ(std::sqrt(v) * k <= 1.0f, v <= b) << v;
  }
  EXPECT_THROW(gtbuild::growing::squared_bound(0.0f), std::invalid_argument);
  EXPECT_THROW(gtbuild::growing::squared_bound(INFINITY), std::invalid_argument);
}
