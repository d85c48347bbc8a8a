// `planar`: planar surface segments (issue 4, item 1), on the hand-built scenes.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <map>
#include <set>
#include <string>

#include "clustering_scenes.hpp"
#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/core/normals.hpp"

namespace gtbuild {
namespace {

using namespace gtbuild::test;

// Minority pixels of a cluster are excused within this many pixels of the
// cluster's majority object: the normal window (radius 3) straddles the
// contact line there, and those pixels lie within a few mm of the other
// object's surface (under τ_GT: no vote can tell them apart anyway).
constexpr int kContactBand = 4;

std::unique_ptr<Clusterer> planar(const PlanarConfig& c = {}) {
  ClusterConfig cc;
  cc.method = ClusterMethod::planar;
  cc.planar = c;
  return make_clusterer(cc);
}

struct SceneCase {
  std::string name;
  Scene (*make)(int, int);
  std::uint16_t objects;
  double min_iou;
  double max_excused;  ///< share of the object's pixels allowed in a neighbour's cluster (contact zone)  ///< per
                       ///< object, see the comment of each case
};

// The sheet is thin: all of its 1.5 cm front face lies in the contact zone,
// and its lower part (within the plane distance of the table) may join the
// table's segment; those pixels are within τ_GT of the table and never change.
// Recall limits: cluster voting is all or nothing, so a face whose lower part
// is within τ_GT of the table (a box's lowest 1 cm, the sheet's 1.5 cm front
// edge) is either taken whole or left; the sheet's front face has too few
// changed pixels to vote, which costs it ~10% of its pixels.
const SceneCase kScenes[] = {
    {"two_boxes", two_boxes_scene, 2, 0.97, 0.02},
    {"sphere", sphere_scene, 1, 0.97, 0.02},
    {"box_wall", box_wall_scene, 1, 0.97, 0.02},
    {"sheet", sheet_scene, 1, 0.85, 0.05},
};

void PrintTo(const SceneCase& c, std::ostream* os) { *os << c.name; }

class PlanarScenes : public ::testing::TestWithParam<SceneCase> {};

TEST_P(PlanarScenes, ClustersNeverStraddleTwoObjects) {
  const SceneCase& c = GetParam();
  const Scene s = c.make(640, 480);
  const Rendered r = render(s, filtered_noise(11));
  const Mask valid = valid_mask(r.depth, 2.0);
  const ClusterMap map = planar()->cluster(FrameView{r.depth, r.rgb, s.camera, valid});
  check_cluster_map(map, valid, "planar");  // every valid pixel, and only those
  const StraddleReport st = straddling(map, r.object, kContactBand);
  EXPECT_EQ(st.violating, 0) << st.first;
  std::int64_t object_px = 0;
  for (std::size_t i = 0; i < valid.size(); ++i) object_px += valid[i] && r.object[i] != 0;
  EXPECT_LE(static_cast<double>(st.excused), c.max_excused * static_cast<double>(object_px))
      << "contact-zone pixels in a neighbour's cluster";
}

TEST_P(PlanarScenes, LabelsOfATwoFrameSequenceMatchTheObjects) {
  const SceneCase& c = GetParam();
  const Scene s = c.make(640, 480);
  const SequenceRun run = run_sequence(s, c.objects, *planar(), filtered_noise(3));
  const Rendered& last = run.frames.back();
  const Mask valid = valid_mask(last.depth, 2.0);
  for (std::uint16_t id = 1; id <= c.objects; ++id) {
    const Overlap o =
        overlap(label_mask(run.labels.back(), static_cast<std::uint16_t>(id + 1)), object_mask(last.object, valid, id));
    EXPECT_GE(o.iou, c.min_iou) << "object " << id;
    EXPECT_GE(o.precision, 0.995) << "object " << id << ": background or another object taken along";
  }
}

TEST_P(PlanarScenes, Deterministic) {
  const SceneCase& c = GetParam();
  const Scene s = c.make(320, 240);
  const Rendered r = render(s, filtered_noise(5));
  const Mask valid = valid_mask(r.depth, 2.0);
  const auto m = planar();
  const ClusterMap a = m->cluster(FrameView{r.depth, r.rgb, s.camera, valid});
  const ClusterMap b = m->cluster(FrameView{r.depth, r.rgb, s.camera, valid});
  EXPECT_EQ(a.count, b.count);
  EXPECT_TRUE(a.ids == b.ids);
}

INSTANTIATE_TEST_SUITE_P(Scenes, PlanarScenes, ::testing::ValuesIn(kScenes),
                         [](const auto& test_info) { return test_info.param.name; });

// Reference: without noise, the true planar faces of boxes on a table in front
// of a wall are the right segmentation. Each visible face (and the table and
// the wall) must be one cluster holding nearly all of the face, and no cluster
// may hold two faces beyond the contact band.
TEST(Planar, NoiseFreeFacesAreTheSegments) {
  Scene s = two_boxes_scene(640, 480);
  s.wall = true;
  s.wall_z = 1.2;
  const Rendered r = render(s, {0.0, false, 0, 1});
  const Mask valid = valid_mask(r.depth, 2.0);
  const ClusterMap map = planar()->cluster(FrameView{r.depth, r.rgb, s.camera, valid});
  std::map<std::uint16_t, std::map<std::int32_t, std::int64_t>> per_face;
  for (std::size_t i = 0; i < valid.size(); ++i)
    if (valid[i]) ++per_face[r.surface[i]][map.ids[i]];
  int faces = 0;
  for (const auto& [face, clusters] : per_face) {
    std::int64_t total = 0, best = 0;
    for (const auto& [id, n] : clusters) {
      total += n;
      best = std::max(best, n);
    }
    if (total < 200) continue;  // faces seen edge-on
    ++faces;
    EXPECT_GE(static_cast<double>(best), 0.97 * static_cast<double>(total)) << "face " << face << " is split";
  }
  EXPECT_GE(faces, 6) << "table, wall and at least two faces per box";
  const StraddleReport st = straddling(map, r.surface, kContactBand);
  EXPECT_EQ(st.violating, 0) << st.first;
}

// Reference check of the plane criterion: each segment is planar, i.e. its
// pixels lie within the allowed distance of the segment's least-squares plane
// (a few may not: the plane is refitted as the segment grows, and leftovers
// join by distance only).
TEST(Planar, SegmentsAreFlatToTheirDistanceThreshold) {
  Scene s = two_boxes_scene(640, 480);
  s.spheres.push_back({{0.16, 0.04, 0.68}, 0.04, {230, 140, 30}, 3});
  const Rendered r = render(s, filtered_noise(9));
  const Mask valid = valid_mask(r.depth, 2.0);
  PlanarConfig cfg;
  const ClusterMap map = planar(cfg)->cluster(FrameView{r.depth, r.rgb, s.camera, valid});
  std::vector<std::vector<Eigen::Vector3d>> pts(static_cast<std::size_t>(map.count));
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u)
      if (valid(u, v))
        pts[static_cast<std::size_t>(map.at(u, v))].push_back(s.camera.unproject(u, v, r.depth(u, v)).cast<double>());
  int checked = 0;
  for (const auto& p : pts) {
    if (p.size() < 100) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& q : p) mean += q;
    mean /= static_cast<double>(p.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& q : p) cov += (q - mean) * (q - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    const Eigen::Vector3d n = es.eigenvectors().col(0);
    std::size_t far = 0;
    for (const auto& q : p)
      if (std::abs(n.dot(q - mean)) > cfg.plane_distance_sigmas * NoiseModel().sigma(q.z())) ++far;
    EXPECT_LT(static_cast<double>(far), 0.03 * static_cast<double>(p.size())) << "segment of " << p.size() << " px";
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

TEST(Planar, CurvedObjectsBecomeSeveralPatches) {
  const Scene s = sphere_scene(640, 480);
  const Rendered r = render(s, filtered_noise(13));
  const Mask valid = valid_mask(r.depth, 2.0);
  const ClusterMap map = planar()->cluster(FrameView{r.depth, r.rgb, s.camera, valid});
  std::map<std::int32_t, std::int64_t> on_sphere;
  std::int64_t sphere_px = 0;
  for (std::size_t i = 0; i < valid.size(); ++i)
    if (valid[i] && r.object[i] == 1) ++on_sphere[map.ids[i]], ++sphere_px;
  std::int64_t largest = 0, patches = 0;
  for (const auto& [id, n] : on_sphere) {
    largest = std::max(largest, n);
    if (n >= 50) ++patches;
  }
  EXPECT_GE(patches, 3) << "a sphere is not a plane";
  EXPECT_LT(static_cast<double>(largest), 0.6 * static_cast<double>(sphere_px));
}

TEST(Planar, DoesNotGrowAcrossADepthJump) {
  // Two parallel planes 1.5 cm apart, facing the camera at 0.9 m: the same
  // normal, and each within the other's plane distance... except for the jump.
  DepthImage d(160, 120, 0.9f);
  for (int v = 0; v < 120; ++v)
    for (int u = 80; u < 160; ++u) d(u, v) = 0.885f;
  const Mask valid = valid_mask(d, 2.0);
  const RgbImage none;
  const CameraIntrinsics cam = test::Scene::scaled(160, 120).camera;
  PlanarConfig cfg;
  cfg.plane_distance_sigmas = 20.0;  // 35 mm: the planes alone would not separate them
  const ClusterMap map = planar(cfg)->cluster(FrameView{d, none, cam, valid});
  std::set<std::int32_t> left, right;
  for (int v = 0; v < 120; ++v)
    for (int u = 0; u < 160; ++u) (u < 80 ? left : right).insert(map.at(u, v));
  for (std::int32_t id : left) EXPECT_EQ(right.count(id), 0u) << "cluster " << id << " crosses the 15 mm step";
}

TEST(Planar, OnlyValidPixelsAndAllOfThem) {
  Scene s = two_boxes_scene(320, 240);
  Rendered r = render(s, filtered_noise(2));
  // Holes: a dark patch on the table, a far region beyond d_max.
  for (int v = 150; v < 170; ++v)
    for (int u = 40; u < 90; ++u) r.depth(u, v) = 0.0f;
  const Mask valid = valid_mask(r.depth, 1.0);
  const ClusterMap map = planar()->cluster(FrameView{r.depth, r.rgb, s.camera, valid});
  EXPECT_NO_THROW(check_cluster_map(map, valid, "planar"));
  std::int64_t invalid = 0;
  for (std::size_t i = 0; i < valid.size(); ++i) invalid += !valid[i];
  EXPECT_GT(invalid, 5000);
}

TEST(Planar, ParametersOutOfRangeAreRejectedWithTheItemName) {
  Config c;
  for (const auto& [item, value] : std::vector<std::pair<std::string, std::string>>{{"Planar.NormalRadius", "0"},
                                                                                    {"Planar.NormalRadius", "2.5"},
                                                                                    {"Planar.DepthJumpSigmas", "0"},
                                                                                    {"Planar.MaxAngle", "-5"},
                                                                                    {"Planar.MaxAngle", "91"},
                                                                                    {"Planar.PlaneDistanceSigmas", "0"},
                                                                                    {"Planar.MinSegmentSize", "0"}}) {
    try {
      set_config_item(c, item, value);
      ADD_FAILURE() << item << "=" << value << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(item), std::string::npos) << e.what();
    }
  }
  set_config_item(c, "Planar.MaxAngle", "20");
  EXPECT_DOUBLE_EQ(c.cluster.planar.max_angle_deg, 20.0);
  set_config_item(c, "Cluster.Method", "planar");
  EXPECT_EQ(make_clusterer(c.cluster)->name(), "planar");
  // A struct filled by code is checked by the method too.
  PlanarConfig bad;
  bad.max_angle_deg = 0.0;
  try {
    planar(bad);
    ADD_FAILURE() << "accepted Planar.MaxAngle = 0";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Planar.MaxAngle"), std::string::npos);
  }
}

}  // namespace
}  // namespace gtbuild
