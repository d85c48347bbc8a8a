// The synthetic generator's geometry and reference labels, on small scenes built
// by hand whose right answer follows from the pinhole model (u = cx + fx x / z).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "gtbuild/synth/synth.hpp"

namespace gtbuild::synth {
namespace {

constexpr double kF = 580.0;
constexpr int kW = 320, kH = 240;
constexpr double kCx = 159.5, kCy = 119.5;

// Camera frame = world frame: x right, y down, z forward.
SceneSpec empty_scene() {
  SceneSpec s;
  s.camera.width = kW;
  s.camera.height = kH;
  s.camera.intrinsics.fx = s.camera.intrinsics.fy = kF;
  s.camera.intrinsics.cx = kCx;
  s.camera.intrinsics.cy = kCy;
  s.camera.pose = Pose{};
  s.camera.projector = Eigen::Vector3d(0.075, 0, 0);
  return s;
}

Primitive plane_facing_camera(double z) {
  Primitive p;
  p.shape = Shape::kPlane;
  p.pose.translation = Eigen::Vector3d(0, 0, z);
  p.size = Eigen::Vector3d::Zero();
  return p;
}

// A floor below the camera: the plane y = h (y points down), local z = -y.
Primitive floor_at(double h) {
  Primitive p;
  p.shape = Shape::kPlane;
  p.pose.rotation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  p.pose.translation = Eigen::Vector3d(0, h, 0);
  p.size = Eigen::Vector3d::Zero();
  return p;
}

SceneObject box_at(const Eigen::Vector3d& centre, const Eigen::Vector3d& half) {
  SceneObject o;
  o.kind = "box";
  o.pose.translation = centre;
  Primitive b;
  b.shape = Shape::kBox;
  b.size = half;
  o.parts.push_back(b);
  return o;
}

int col(double x, double z) { return static_cast<int>(std::lround(kCx + kF * x / z)); }
int row(double y, double z) { return static_cast<int>(std::lround(kCy + kF * y / z)); }

TEST(SynthRender, ObjectInFrontOfBackground) {
  SceneSpec s = empty_scene();
  s.background.push_back(plane_facing_camera(2.0));
  s.objects.push_back(box_at({0, 0, 1.5}, {0.1, 0.1, 0.1}));  // front face z = 1.4: |u - cx| <= 41.4 px

  const RenderedFrame f1 = render_frame(s, 1);
  for (int u : {0, 80, kW - 1})
    for (int v : {0, 120, kH - 1}) {
      EXPECT_EQ(f1.labels(u, v), 1) << u << "," << v;
      EXPECT_NEAR(f1.depth(u, v), 2.0, 1e-5);  // z-depth of a fronto-parallel plane is the same everywhere
    }

  const RenderedFrame f2 = render_frame(s, 2);
  EXPECT_EQ(f2.labels(160, 120), 2);
  EXPECT_NEAR(f2.depth(160, 120), 1.4, 1e-5);
  EXPECT_EQ(f2.labels(col(0.1, 1.4) - 1, 120), 2);  // just inside the front face's right edge
  EXPECT_EQ(f2.labels(col(0.1, 1.4) + 2, 120), 1);  // just outside: the wall
  EXPECT_NEAR(f2.depth(col(0.1, 1.4) + 2, 120), 2.0, 1e-5);
  EXPECT_EQ(f2.labels(160, row(-0.1, 1.4) - 2), 1);
  EXPECT_EQ(f2.labels(160, row(-0.1, 1.4) + 1), 2);
  // Exactly the pixels whose centre ray meets the front face carry the label.
  std::int64_t n = 0, expected = 0;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      n += f2.labels(u, v) == 2;
      const double x = (u - kCx) / kF * 1.4, y = (v - kCy) / kF * 1.4;
      expected += std::fabs(x) <= 0.1 && std::fabs(y) <= 0.1;
    }
  EXPECT_EQ(n, expected);
}

TEST(SynthRender, LaterObjectOccludesEarlier) {
  SceneSpec s = empty_scene();
  s.background.push_back(plane_facing_camera(2.0));
  s.objects.push_back(box_at({0, 0, 1.5}, {0.1, 0.1, 0.1}));       // label 2, front z = 1.4, u in cx +- 41
  s.objects.push_back(box_at({0.1, 0, 1.0}, {0.05, 0.05, 0.05}));  // label 3, front z = 0.95, u in cx + [30.5, 91.6]
  const int both = col(0.059, 0.95);                               // seen through both objects
  ASSERT_GT(both - kCx, 31);
  ASSERT_LT(both - kCx, 41);

  const RenderedFrame f2 = render_frame(s, 2);
  EXPECT_EQ(f2.labels(both, 120), 2);
  EXPECT_NEAR(f2.depth(both, 120), 1.4, 1e-5);

  const RenderedFrame f3 = render_frame(s, 3);
  EXPECT_EQ(f3.labels(both, 120), 3);  // the later, nearer object hides the earlier one
  EXPECT_NEAR(f3.depth(both, 120), 0.95, 1e-5);
  EXPECT_EQ(f3.labels(col(-0.05, 1.4), 120), 2);  // the earlier object is still seen where it is not hidden
  EXPECT_EQ(f3.labels(col(0.14, 0.95), 120), 3);  // the new one also covers wall
  EXPECT_EQ(f3.labels(col(0.4, 2.0), 120), 1);
}

TEST(SynthRender, StackedObjectOnTopOfEarlierOne) {
  SceneSpec s = empty_scene();
  s.background.push_back(floor_at(0.3));
  s.objects.push_back(box_at({0, 0.25, 2.0}, {0.2, 0.05, 0.2}));    // on the floor, top at y = 0.2
  s.objects.push_back(box_at({0, 0.15, 2.0}, {0.05, 0.05, 0.05}));  // on top of it
  s.objects.back().support = 1;

  const RenderedFrame f3 = render_frame(s, 3);
  const int u = col(0, 2.0);
  EXPECT_EQ(f3.labels(u, row(0.15, 1.95)), 3);  // front face of the top box
  EXPECT_NEAR(f3.depth(u, row(0.15, 1.95)), 1.95, 1e-5);
  EXPECT_EQ(f3.labels(u, row(0.25, 1.8)), 2);  // front face of the box below
  EXPECT_NEAR(f3.depth(u, row(0.25, 1.8)), 1.8, 1e-5);
  EXPECT_EQ(f3.labels(u, row(0.08, 1.95)), 1);  // above the stack: the floor far behind
  // The top box hides part of the lower box's top face, which frame 2 shows.
  const RenderedFrame f2 = render_frame(s, 2);
  const int v_top = row(0.2, 2.0);  // ray through the top face near z = 2.0, and the top box's front face
  EXPECT_EQ(f2.labels(u, v_top), 2);
  EXPECT_NEAR(f2.depth(u, v_top), 0.2 / ((v_top - kCy) / kF), 1e-5);
  EXPECT_EQ(f3.labels(u, v_top), 3);
  EXPECT_NEAR(f3.depth(u, v_top), 1.95, 1e-5);
}

TEST(SynthRender, ProjectorShadowLiesOnTheProjectorsFarSide) {
  // Projector 7.5 cm to the right (+x) of the IR camera: a box at 1 m casts a shadow
  // on the wall at 2 m on its left, visible between the projections of x = -0.2934 m
  // (the wall point the box's front-left edge hides from the projector) and the box's
  // own silhouette at x = -0.1 m on z = 0.95: u in [cx - 85.1, cx - 61.05).
  SceneSpec s = empty_scene();
  s.background.push_back(plane_facing_camera(2.0));
  s.objects.push_back(box_at({0, 0, 1.0}, {0.1, 0.1, 0.05}));
  const RenderedFrame f = render_frame(s, 2);
  const int v = 120;
  const double left = kCx + kF * (0.075 - 0.175 * 2.0 / 0.95) / 2.0;  // 85.1 px left of the centre
  const double silhouette = kCx - kF * 0.1 / 0.95;
  int shadow_left = 0, shadow_right = 0;
  for (int u = 0; u < kW; ++u) {
    if (!f.shadow(u, v)) continue;
    EXPECT_EQ(f.labels(u, v), 1) << "only the wall is shadowed, u = " << u;
    if (u < kCx) {
      ++shadow_left;
      EXPECT_GE(u, std::floor(left)) << u;
      EXPECT_LT(u, silhouette) << u;
    } else {
      ++shadow_right;
    }
  }
  EXPECT_EQ(shadow_right, 0);
  EXPECT_NEAR(shadow_left, silhouette - left, 1.5);
  // The same holds above and below the box's centre row, within its height.
  EXPECT_EQ(f.shadow(static_cast<int>((left + silhouette) / 2), row(0.05, 0.95)), 1);
  EXPECT_EQ(f.shadow(static_cast<int>(kCx + 70), 120), 0);

  // The sensor never reports depth there.
  const Sensor sensor(f, s, SensorModel{}, NoiseKey{7, 0, 2});
  const DepthImage d = sensor.frame(0);
  for (int u = 0; u < kW; ++u)
    if (f.shadow(u, v)) {
      EXPECT_EQ(d(u, v), 0.0f) << u;
    }
}

TEST(SynthRender, ShapesMatchTheirAnalyticSurfaces) {
  // A sphere, an upright cylinder and a blob without waves (an ellipsoid) in front of a wall.
  SceneSpec s = empty_scene();
  s.background.push_back(plane_facing_camera(3.0));
  SceneObject sphere = box_at({-0.3, 0, 1.5}, {0, 0, 0});
  sphere.parts[0].shape = Shape::kSphere;
  sphere.parts[0].size = Eigen::Vector3d::Constant(0.1);
  SceneObject cylinder = box_at({0.0, 0, 1.5}, {0, 0, 0});
  cylinder.parts[0].shape = Shape::kCylinder;
  cylinder.parts[0].size = Eigen::Vector3d(0.08, 0.08, 0.1);
  cylinder.pose.rotation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();  // axis along y
  SceneObject blob = box_at({0.3, 0, 1.5}, {0, 0, 0});
  blob.parts[0].shape = Shape::kBlob;
  blob.parts[0].size = Eigen::Vector3d(0.1, 0.06, 0.08);
  s.objects = {sphere, cylinder, blob};
  const RenderedFrame f = render_frame(s, 4);
  const CameraIntrinsics& c = s.camera.intrinsics;
  for (int v = 60; v < 180; v += 3) {
    for (int u = 0; u < kW; u += 3) {
      const Eigen::Vector3d d((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0);
      // Sphere: |t d - centre| = r; cylinder (axis y): (t dx)^2 + (t dz - 1.5)^2 = r^2 with |t dy| <= h;
      // ellipsoid: sum ((t d - centre) / axes)^2 = 1. Nearest root of each.
      auto nearest_root = [](double a, double b, double cc) {
        const double disc = b * b - 4 * a * cc;
        return disc < 0 ? -1.0 : (-b - std::sqrt(disc)) / (2 * a);
      };
      const Eigen::Vector3d cs(-0.3, 0, 1.5), cb(0.3, 0, 1.5), ax(0.1, 0.06, 0.08);
      const double ts = nearest_root(d.squaredNorm(), -2 * d.dot(cs), cs.squaredNorm() - 0.01);
      double tc = nearest_root(d.x() * d.x() + d.z() * d.z(), -2 * 1.5 * d.z(), 1.5 * 1.5 - 0.0064);
      if (tc > 0 && std::fabs(tc * d.y()) > 0.1) tc = -1;  // beyond the caps (caps face up/down: not seen here)
      const Eigen::Vector3d dq = d.cwiseQuotient(ax), cq = cb.cwiseQuotient(ax);
      const double tb = nearest_root(dq.squaredNorm(), -2 * dq.dot(cq), cq.squaredNorm() - 1);
      double t = 3.0;
      int label = 1;
      for (auto [tt, l] : {std::pair{ts, 2}, std::pair{tc, 3}, std::pair{tb, 4}})
        if (tt > 0 && tt < t) t = tt, label = l;
      EXPECT_EQ(f.labels(u, v), label) << u << "," << v;
      if (f.labels(u, v) == label) {
        EXPECT_NEAR(f.depth(u, v), t, 2e-5) << u << "," << v;
      }
    }
  }
}

TEST(SynthRender, ReferenceIsZeroExactlyWhereFilteredDepthIsUndefined) {
  SynthConfig config;
  config.width = 320;
  config.height = 240;
  for (const SequencePlan& plan : plan_corpus([&] {
         SynthConfig c = config;
         c.sequences = 3;
         return c;
       }())) {
    const SceneSpec scene = make_scene(config, plan);
    const int k = scene.frames();
    const RenderedFrame r = render_frame(scene, k);
    const Sensor sensor(r, scene, config.sensor,
                        NoiseKey{config.seed, static_cast<std::uint32_t>(plan.index), static_cast<std::uint32_t>(k)});
    const DepthImage filtered = sensor.burst(config.burst, config.min_defined).filtered;
    const LabelImage ref = reference_labels(r, filtered);
    std::int64_t undefined = 0;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      ASSERT_EQ(ref[i] == 0, filtered[i] == 0.0f) << plan.id << " pixel " << i;
      if (ref[i] != 0) {
        ASSERT_EQ(ref[i], r.labels[i]);
      }
      undefined += ref[i] == 0;
    }
    EXPECT_GT(undefined, 0) << plan.id;  // shadows, edges, range: a real sensor never sees everything
    EXPECT_LT(undefined, static_cast<std::int64_t>(ref.size()) * 6 / 10) << plan.id;
  }
}

TEST(SynthRender, IncrementalRenderingEqualsFullRendering) {
  SynthConfig config;
  config.width = 240;
  config.height = 180;
  config.bump_probability = 1.0;  // a bump in every frame that allows one
  config.objects_min = config.objects_max = 6;
  config.sequences = 3;
  int bumps = 0;
  for (const SequencePlan& plan : plan_corpus(config)) {
    const SceneSpec scene = make_scene(config, plan);
    bumps += static_cast<int>(scene.bumps.size());
    SequenceRenderer renderer(scene);
    for (int k = 1; k <= scene.frames(); ++k) {
      const RenderedFrame& inc = renderer.render(k);
      const RenderedFrame full = render_frame(scene, k);
      ASSERT_TRUE(inc.depth == full.depth) << plan.id << " frame " << k;
      ASSERT_TRUE(inc.labels == full.labels) << plan.id << " frame " << k;
      ASSERT_TRUE(inc.rgb == full.rgb) << plan.id << " frame " << k;
      ASSERT_TRUE(inc.shadow == full.shadow) << plan.id << " frame " << k;
      ASSERT_TRUE(inc.incidence == full.incidence) << plan.id << " frame " << k;
      ASSERT_TRUE(inc.ir_dropout == full.ir_dropout) << plan.id << " frame " << k;
    }
  }
  EXPECT_GT(bumps, 0);
}

TEST(SynthRender, BumpedObjectIsSeenAtItsNewPlaceWithItsOwnLabel) {
  SceneSpec s = empty_scene();
  s.background.push_back(plane_facing_camera(2.0));
  s.objects.push_back(box_at({-0.2, 0, 1.5}, {0.05, 0.05, 0.05}));
  s.objects.push_back(box_at({0.2, 0, 1.5}, {0.05, 0.05, 0.05}));
  Bump b;
  b.frame = 3;
  b.object = 0;
  b.shift = Eigen::Vector3d(0.04, 0, 0);
  s.bumps.push_back(b);
  const RenderedFrame f2 = render_frame(s, 2), f3 = render_frame(s, 3);
  const int old_left = col(-0.235, 1.45), new_right = col(-0.115, 1.45);
  EXPECT_EQ(f2.labels(old_left, 120), 2);
  EXPECT_EQ(f3.labels(old_left, 120), 1);  // uncovered: farther than before (disturbed in Algorithm 1)
  EXPECT_EQ(f2.labels(new_right, 120), 1);
  EXPECT_EQ(f3.labels(new_right, 120), 2);  // its own label at the new place
  EXPECT_EQ(f3.labels(col(0.2, 1.45), 120), 3);
}

Mask labels_equal(const LabelImage& l, std::uint16_t label) {
  Mask m(l.width(), l.height(), 0);
  for (std::size_t i = 0; i < l.size(); ++i) m[i] = l[i] == label;
  return m;
}

TEST(SynthAmodal, TheHiddenPartOfAnEarlierObjectIsInItsAmodalMask) {
  SceneSpec s = empty_scene();
  s.background.push_back(plane_facing_camera(2.0));
  s.objects.push_back(box_at({0, 0, 1.5}, {0.1, 0.1, 0.1}));       // label 2
  s.objects.push_back(box_at({0.1, 0, 1.0}, {0.05, 0.05, 0.05}));  // label 3, hides part of 2
  const RenderedFrame f2 = render_frame(s, 2), f3 = render_frame(s, 3);
  const Mask amodal2 = amodal_mask(s, 3, 2);
  // With object 3 removed, frame 3 is frame 2: object 2's amodal mask is its mask there.
  EXPECT_EQ(amodal2, labels_equal(f2.labels, 2));
  const int both = col(0.059, 0.95);
  EXPECT_EQ(f3.labels(both, 120), 3);
  EXPECT_EQ(amodal2(both, 120), 1);  // hidden, but in the amodal mask
  // It contains the visible part, and the newest object's amodal mask is its visible mask.
  std::int64_t visible = 0, hidden = 0;
  for (std::size_t i = 0; i < amodal2.size(); ++i) {
    if (f3.labels[i] == 2) {
      EXPECT_EQ(amodal2[i], 1);
    }
    visible += f3.labels[i] == 2;
    hidden += amodal2[i] && f3.labels[i] == 3;
  }
  EXPECT_GT(visible, 0);
  EXPECT_GT(hidden, 0);
  EXPECT_EQ(amodal_mask(s, 3, 3), labels_equal(f3.labels, 3));
  EXPECT_THROW(amodal_mask(s, 2, 3), std::invalid_argument);  // object 3 is not placed before frame 3
}

TEST(SynthAmodal, AnEarlierObjectInFrontStillHidesALaterOne) {
  // The later object 3 stands behind object 2: removing later objects reveals nothing of it.
  SceneSpec s = empty_scene();
  s.background.push_back(plane_facing_camera(2.0));
  s.objects.push_back(box_at({0.1, 0, 1.0}, {0.05, 0.05, 0.05}));  // label 2, near
  s.objects.push_back(box_at({0, 0, 1.5}, {0.1, 0.1, 0.1}));       // label 3, farther, partly hidden by 2
  const RenderedFrame f3 = render_frame(s, 3);
  EXPECT_EQ(amodal_mask(s, 3, 3), labels_equal(f3.labels, 3));
  EXPECT_EQ(amodal_mask(s, 3, 2), labels_equal(f3.labels, 2));
}

TEST(SynthAmodal, ABumpedObjectsAmodalMaskIsAtItsNewPlace) {
  SceneSpec s = empty_scene();
  s.background.push_back(plane_facing_camera(2.0));
  s.objects.push_back(box_at({-0.2, 0, 1.5}, {0.05, 0.05, 0.05}));
  s.objects.push_back(box_at({0.2, 0, 1.5}, {0.05, 0.05, 0.05}));
  Bump b;
  b.frame = 3;
  b.object = 0;
  b.shift = Eigen::Vector3d(0.04, 0, 0);
  s.bumps.push_back(b);
  const RenderedFrame f3 = render_frame(s, 3);
  EXPECT_EQ(amodal_mask(s, 3, 2), labels_equal(f3.labels, 2));  // nothing hides it; at its new place
}

TEST(SynthScene, ObjectsRestOnTheSupportOrOnTheObjectBelow) {
  SynthConfig config;
  config.width = 320;
  config.height = 240;
  config.sequences = 12;
  config.objects_min = 6;
  config.objects_max = 10;
  int stacked = 0;
  for (const SequencePlan& plan : plan_corpus(config)) {
    const SceneSpec scene = make_scene(config, plan);
    ASSERT_EQ(static_cast<int>(scene.objects.size()), plan.objects);
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
      const SceneObject& o = scene.objects[i];
      // Lowest point of the object: the support function along -z of every part.
      const int k = scene.frames();
      const Pose pose = object_pose(scene, static_cast<int>(i), k);
      double lowest = 1e9;
      for (const Primitive& p : o.parts) {
        const Pose world = pose * p.pose;
        const Eigen::Vector3d nl = world.rotation.transpose() * -Eigen::Vector3d::UnitZ();
        double e = 0;
        switch (p.shape) {
          case Shape::kBox:
            e = p.size.cwiseProduct(nl.cwiseAbs()).sum();
            break;
          case Shape::kCylinder:
            e = p.size.z() * std::fabs(nl.z()) + p.size.x() * std::hypot(nl.x(), nl.y());
            break;
          case Shape::kSphere:
            e = p.size.x();
            break;
          default:
            e = std::nan("");
            break;
        }
        if (std::isnan(e)) {  // blobs: sample the surface densely
          e = -1e9;
          for (int a = 0; a <= 90; ++a)
            for (int b = 0; b < 180; ++b) {
              const double th = M_PI * a / 90, ph = 2 * M_PI * b / 180;
              const Eigen::Vector3d m(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
              double f = 1;
              for (const BlobWave& w : p.waves) f += w.amplitude * std::sin(w.frequency.dot(m) + w.phase);
              e = std::max(e, p.size.cwiseProduct(m).dot(nl) * f);
            }
        }
        lowest = std::min(lowest, world.translation.z() - e);
      }
      double base = scene.support_height;
      if (o.support > 0) {
        ++stacked;
        ASSERT_LT(o.support, static_cast<int>(i) + 1) << "rests on an earlier object";
        const SceneObject& below = scene.objects[static_cast<std::size_t>(o.support - 1)];
        const Pose bp = object_pose(scene, o.support - 1, k);
        ASSERT_EQ(below.parts.size(), 1u);
        const Primitive& p = below.parts[0];
        const Pose world = bp * p.pose;
        const Eigen::Vector3d nl = world.rotation.transpose() * Eigen::Vector3d::UnitZ();
        base = world.translation.z() + (p.shape == Shape::kBox
                                            ? p.size.cwiseProduct(nl.cwiseAbs()).sum()
                                            : p.size.z() * std::fabs(nl.z()) + p.size.x() * std::hypot(nl.x(), nl.y()));
      }
      EXPECT_NEAR(lowest, base, 0.0015) << plan.id << " object " << i + 1 << " (" << o.kind << ")";
    }
  }
  EXPECT_GT(stacked, 0);
}

}  // namespace
}  // namespace gtbuild::synth
