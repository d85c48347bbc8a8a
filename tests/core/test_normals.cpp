#include <gtest/gtest.h>

#include <tbb/task_arena.h>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <vector>

#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/normals.hpp"
#include "synthetic_scene.hpp"

namespace gtbuild {
namespace {

using test::render;
using test::RenderOptions;
using test::Scene;

double angle_deg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const double c = std::clamp(static_cast<double>(a.normalized().dot(b.normalized())), -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

// The table's normal in camera coordinates: world up seen by the scene's camera.
Eigen::Vector3f table_normal(const Scene& s) {
  const double p = s.pitch_deg * M_PI / 180.0;
  return Eigen::Vector3f(0.0f, static_cast<float>(-std::cos(p)), static_cast<float>(-std::sin(p)));
}

Scene objects_scene(int w, int h) {
  Scene s = Scene::scaled(w, h);
  s.wall = true;
  s.boxes.push_back({{-0.12, 0.05, 0.75}, {0.10, 0.10, 0.14}, 20.0, {200, 60, 40}, 1});
  s.boxes.push_back({{0.15, 0.0075, 0.70}, {0.20, 0.015, 0.15}, -10.0, {40, 60, 200}, 2});
  s.spheres.push_back({{0.02, 0.05, 0.90}, 0.05, {60, 160, 60}, 3});
  return s;
}

// ---- brute-force reference: the documented window rule by direct sums
// (interior: average gradients; edge: least-squares plane by Eigen's solver)

struct RefFit {
  bool ok = false;
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();
};

RefFit reference_fit(const DepthImage& depth, const CameraIntrinsics& cam, const Mask& valid, const NormalParams& p,
                     int u, int v) {
  const int w = depth.width(), h = depth.height();
  auto is_mark = [&](int uu, int vv) {
    if (!valid(uu, vv)) return true;
    const int du[4] = {-1, 1, 0, 0}, dv[4] = {0, 0, -1, 1};
    for (int k = 0; k < 4; ++k) {
      const int a = uu + du[k], b = vv + dv[k];
      if (a < 0 || b < 0 || a >= w || b >= h) continue;
      if (!valid(a, b) || p.noise.jump(depth(uu, vv), depth(a, b), p.jump_sigmas)) return true;
    }
    return false;
  };
  // Chessboard distance to the nearest mark (rings), the border counting as a mark.
  int d = std::min({u + 1, v + 1, w - u, h - v});
  for (int r = 0; r < d; ++r) {
    bool found = false;
    for (int dv = -r; dv <= r && !found; ++dv)
      for (int du = -r; du <= r && !found; ++du)
        if (std::max(std::abs(du), std::abs(dv)) == r && is_mark(u + du, v + dv)) found = true;
    if (found) {
      d = r;
      break;
    }
  }
  RefFit f;
  if (d >= 2) {
    // Interior: cross product of the window's average gradients, by direct sums.
    const int r = std::min(p.radius, d - 1);
    Eigen::Vector3d left = Eigen::Vector3d::Zero(), right = left, top = left, bottom = left;
    for (int dv = -r; dv <= r; ++dv)
      for (int du = -r; du <= r; ++du) {
        const Eigen::Vector3d q = cam.unproject(u + du, v + dv, depth(u + du, v + dv)).cast<double>();
        if (du < 0) left += q;
        if (du > 0) right += q;
        if (dv < 0) top += q;
        if (dv > 0) bottom += q;
      }
    Eigen::Vector3d n = (bottom - top).cross(right - left).normalized();
    if (n.dot(cam.unproject(u, v, depth(u, v)).cast<double>()) > 0) n = -n;
    f.ok = true;
    f.normal = n.cast<float>();
    return f;
  }
  // Edge: least-squares plane (Eigen's solver) over the 5x5 window's pixels
  // reached from the centre without a step across a jump (flood fill).
  std::vector<Eigen::Vector3d> pts;
  {
    const int r = std::min(p.radius, 2);
    std::vector<std::pair<int, int>> stack{{u, v}};
    std::vector<std::pair<int, int>> seen{{u, v}};
    while (!stack.empty()) {
      const auto [a, b] = stack.back();
      stack.pop_back();
      pts.push_back(cam.unproject(a, b, depth(a, b)).cast<double>());
      const int du[4] = {-1, 1, 0, 0}, dv[4] = {0, 0, -1, 1};
      for (int k = 0; k < 4; ++k) {
        const int c = a + du[k], e = b + dv[k];
        if (std::abs(c - u) > r || std::abs(e - v) > r || c < 0 || e < 0 || c >= w || e >= h || !valid(c, e)) continue;
        if (std::find(seen.begin(), seen.end(), std::make_pair(c, e)) != seen.end()) continue;
        if (p.noise.jump(depth(a, b), depth(c, e), p.jump_sigmas)) continue;
        seen.emplace_back(c, e);
        stack.emplace_back(c, e);
      }
    }
  }
  if (pts.size() < 4) return f;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& q : pts) mean += q;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& q : pts) cov += (q - mean) * (q - mean).transpose();
  cov /= static_cast<double>(pts.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  const Eigen::Vector3d ev = es.eigenvalues();
  if (4.0 * ev(1) * ev(2) < 0.04 * (ev(1) + ev(2)) * (ev(1) + ev(2))) return f;
  Eigen::Vector3f n = es.eigenvectors().col(0).cast<float>();
  if (n.dot(cam.unproject(u, v, depth(u, v))) > 0) n = -n;
  f.ok = true;
  f.normal = n;
  return f;
}

TEST(Normals, DepthJumpsFollowTheNoiseModel) {
  const NoiseModel noise;  // σ(1 m) = 0.1 mm + 0.6 · 2.85 mm = 1.81 mm: 4 σ is 7.2 mm
  EXPECT_FALSE(noise.jump(1.0f, 1.007f, 4.0));
  EXPECT_TRUE(noise.jump(1.0f, 1.008f, 4.0));
  EXPECT_TRUE(noise.jump(1.008f, 1.0f, 4.0));  // symmetric
  EXPECT_FALSE(noise.jump(1.0f, 1.012f, 4.0, 2));
  EXPECT_TRUE(noise.jump(2.0f, 2.03f, 4.0));  // σ(2 m) = 6.9 mm: 4 σ = 27.5 mm
  EXPECT_FALSE(noise.jump(2.0f, 2.027f, 4.0));
}

TEST(Normals, PlaneWithoutNoiseHasTheAnalyticNormal) {
  // (At 160x120 the far table is so oblique that neighbouring rows differ by
  // more than the jump threshold; 320x240 is a realistic pixel footprint.)
  Scene s = Scene::scaled(320, 240);
  const auto r = render(s, {0.0, false, 0, 1});
  const Mask valid = valid_mask(r.depth, 5.0);
  const SurfaceMaps m = estimate_surface(r.depth, s.camera, valid, NormalParams{});
  const Eigen::Vector3f expected = table_normal(s);
  int checked = 0;
  for (std::size_t i = 0; i < valid.size(); ++i) {
    if (!valid[i]) continue;
    ASSERT_TRUE(m.has_normal(i)) << "pixel " << i;
    EXPECT_LT(angle_deg(m.normals[i], expected), 0.01) << "pixel " << i;
    EXPECT_LT(m.variation[i], 1e-4f) << "the normal does not turn on a plane";
    EXPECT_LT(m.normals[i].dot(m.points[i]), 0.0f) << "normals face the camera";
    ++checked;
  }
  EXPECT_EQ(checked, 320 * 240);
}

TEST(Normals, MatchBruteForcePlaneFitPerPixel) {
  const Scene s = objects_scene(160, 120);
  const auto r = render(s, {0.3, true, 0, 7});
  const Mask valid = valid_mask(r.depth, 2.0);
  NormalParams p;
  p.radius = 3;
  const SurfaceMaps m = estimate_surface(r.depth, s.camera, valid, p);
  int compared = 0, edge_fits = 0;
  double worst = 0.0;
  for (int v = 0; v < r.depth.height(); ++v) {
    for (int u = 0; u < r.depth.width(); ++u) {
      if (!valid(u, v)) continue;
      const RefFit ref = reference_fit(r.depth, s.camera, valid, p, u, v);
      const std::size_t i = static_cast<std::size_t>(v) * r.depth.width() + u;
      ASSERT_EQ(ref.ok, m.has_normal(i)) << "at (" << u << ", " << v << ")";
      if (!ref.ok) continue;
      double a = angle_deg(ref.normal, m.normals[i]);
      // A surface seen edge-on (normal ⟂ ray) has no "camera side": either sign is right.
      if (std::abs(m.normals[i].dot(m.points[i].normalized())) < 1e-3) a = std::min(a, 180.0 - a);
      worst = std::max(worst, a);
      ++compared;
      if (m.edge[i]) ++edge_fits;
    }
  }
  EXPECT_LT(worst, 0.05) << "largest angle to the brute-force fit [deg]";
  EXPECT_GT(compared, 15000);
  EXPECT_GT(edge_fits, 300) << "the scene must exercise the fits at depth jumps";
}

TEST(Normals, WindowsDoNotCrossDepthJumps) {
  // A 1.5 cm sheet on the table: its top at the jump keeps the table's
  // orientation (a blended window would tilt it towards the step).
  Scene s = Scene::scaled(320, 240);
  s.boxes.push_back({{0.0, 0.0075, 0.80}, {0.25, 0.015, 0.20}, 0.0, {40, 60, 200}, 1});
  const auto r = render(s, {0.0, false, 0, 1});
  const Mask valid = valid_mask(r.depth, 2.0);
  const SurfaceMaps m = estimate_surface(r.depth, s.camera, valid, NormalParams{});
  const Eigen::Vector3f up = table_normal(s);
  int edges = 0;
  for (std::size_t i = 0; i < valid.size(); ++i) {
    if (!valid[i] || !m.edge[i] || r.object[i] != 1) continue;
    // Pixels of the top face at its jumps (back and side edges), 2 cm or more
    // behind its front crease (where the top meets the front face smoothly).
    const Eigen::Vector3d x = test::to_world(s, m.points[i]);
    if (std::abs(x.y() - 0.015) > 0.001 || x.z() < 0.72) continue;
    ASSERT_TRUE(m.has_normal(i));
    EXPECT_LT(angle_deg(m.normals[i], up), 1.0) << "pixel " << i;
    ++edges;
  }
  EXPECT_GT(edges, 100);
}

TEST(Normals, CurvatureRadiusOfASphere) {
  Scene s = Scene::scaled(320, 240);
  s.spheres.push_back({{0.0, 0.06, 0.65}, 0.06, {60, 160, 60}, 1});
  const auto r = render(s, {0.0, false, 0, 1});
  const Mask valid = valid_mask(r.depth, 2.0);
  NormalParams p;
  p.curvature = true;
  p.max_curvature_radius = 0.5;
  const SurfaceMaps m = estimate_surface(r.depth, s.camera, valid, p);
  std::vector<float> sphere, table;
  for (std::size_t i = 0; i < valid.size(); ++i) {
    if (!valid[i] || m.edge[i] || m.curvature_radius[i] < 0.0f) continue;
    (r.object[i] == 1 ? sphere : table).push_back(m.curvature_radius[i]);
  }
  ASSERT_GT(sphere.size(), 500u);
  std::nth_element(sphere.begin(), sphere.begin() + sphere.size() / 2, sphere.end());
  EXPECT_NEAR(sphere[sphere.size() / 2], 0.06, 0.006) << "median radius on the sphere";
  // A plane has the maximum radius (but for table pixels whose baseline reaches the sphere).
  const auto flat = std::count(table.begin(), table.end(), 0.5f);
  EXPECT_GT(static_cast<double>(flat), 0.99 * static_cast<double>(table.size()));
}

TEST(Normals, RegionGivesBitIdenticalValues) {
  const Scene s = objects_scene(160, 120);
  const auto r = render(s, {0.3, true, 0, 3});
  const Mask valid = valid_mask(r.depth, 2.0);
  NormalParams p;
  p.curvature = true;
  const SurfaceMaps all = estimate_surface(r.depth, s.camera, valid, p);
  Mask where(160, 120, 0);
  for (int v = 30; v < 90; ++v)
    for (int u = 40; u < 110; ++u) where(u, v) = 1;
  const SurfaceMaps part = estimate_surface(r.depth, s.camera, valid, p, &where);
  int n = 0;
  for (std::size_t i = 0; i < where.size(); ++i) {
    if (!where[i] || !valid[i]) continue;
    ASSERT_EQ(all.normals[i], part.normals[i]) << "pixel " << i;
    ASSERT_EQ(all.variation[i], part.variation[i]);
    ASSERT_EQ(all.curvature_radius[i], part.curvature_radius[i]);
    ++n;
  }
  EXPECT_GT(n, 3000);
  // Outside the region (beyond the curvature baseline) nothing is computed.
  EXPECT_FALSE(part.has_normal(5 * 160 + 5));
}

TEST(Normals, SameWhateverTheThreadCount) {
  const Scene s = objects_scene(320, 240);
  const auto r = render(s, {0.3, true, 0, 3});
  const Mask valid = valid_mask(r.depth, 2.0);
  NormalParams p;
  p.curvature = true;
  SurfaceMaps one, two;
  tbb::task_arena(1).execute([&] { one = estimate_surface(r.depth, s.camera, valid, p); });
  tbb::task_arena(2).execute([&] { two = estimate_surface(r.depth, s.camera, valid, p); });
  EXPECT_TRUE(one.normals == two.normals);
  EXPECT_TRUE(one.variation == two.variation);
  EXPECT_TRUE(one.curvature_radius == two.curvature_radius);
}

TEST(Normals, RejectsBadParameters) {
  DepthImage d(8, 8, 1.0f);
  Mask valid(8, 8, 1);
  NormalParams p;
  p.radius = 0;
  EXPECT_THROW(estimate_surface(d, CameraIntrinsics{}, valid, p), std::invalid_argument);
  p = NormalParams{};
  p.jump_sigmas = -1.0;
  EXPECT_THROW(estimate_surface(d, CameraIntrinsics{}, valid, p), std::invalid_argument);
  EXPECT_THROW(estimate_surface(d, CameraIntrinsics{}, Mask(7, 8, 1), NormalParams{}), std::invalid_argument);
}

}  // namespace
}  // namespace gtbuild
