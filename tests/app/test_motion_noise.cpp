// The camera-motion check judges pixels against the noise model (issue 18):
// no static synthetic sequence (realistic noise, the camera fixed, nothing
// bumped) fails as "camera or scene moved" at any τ_GT from 3 mm to 20 mm and
// any d_max up to 4 m, from its burst means (filtered/, as written) or from
// its single frames (depth/). The real moved-camera fixture is still refused
// (RealFixtures.KinectMovedIsRefusedInBothInputFormsWithTheDefaults).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "gtbuild/synth/synth.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;
using test::q;
using test::TempDir;

void expect_no_failure(const fs::path& data, const fs::path& out) {
  const auto r = test::run_gtbuild("-q --threads 2 sweep " + q(data) + " --out " + q(out) +
                                   " --write stats --grid GT.DifferenceThreshold=0.003,0.005,0.01,0.02"
                                   " --grid GT.MaxDist=2.0,3.0,4.0");
  EXPECT_EQ(r.status, 0) << r.output;
  const json s = json::parse(test::slurp(out / "summary.json"));
  ASSERT_EQ(s["points"].size(), 12u);
  for (const auto& p : s["points"]) {
    EXPECT_EQ(p["sequences_failed"], 0) << p["name"] << ": " << p["failures"].dump();
    EXPECT_EQ(p["sequences_complete"], 6) << p["name"];
  }
}

TEST(MotionCheck, NoStaticSequenceFailsAtAnyTauOrMaxDist) {
  TempDir t;
  synth::SynthConfig c;
  c.seed = 3;
  c.sequences = 6;  // table, floor, outdoor, then drawn (the floor scenes reach 4 m and more)
  c.objects_min = 2;
  c.objects_max = 3;
  c.raw_share = 0.0;
  c.bump_probability = 0.0;
  synth::write_corpus(c, t / "data", t / "ref");
  expect_no_failure(t / "data", t / "sweep");
  // The single frames: the burst means removed.
  std::vector<fs::path> filtered;
  for (const auto& e : fs::recursive_directory_iterator(t / "data"))
    if (e.is_directory() && e.path().filename() == "filtered") filtered.push_back(e.path());
  for (const fs::path& f : filtered) fs::remove_all(f);
  expect_no_failure(t / "data", t / "sweep-single");
}

}  // namespace
}  // namespace gtbuild
