// Issue 24, cases 6, 7 and 9: crash consistency (docs/nightly.md, "Crash
// consistency"). Real gtbuild processes are killed (SIGKILL) or stopped
// (SIGSTOP, holding their locks) at the named points of the commit sequence
// (GTBUILD_TEST_KILL_AT / GTBUILD_TEST_STOP_AT), and what they leave is checked:
// a sequence is never absent, the next run cleans every leftover, every writer
// into OUT excludes the others, a killed sweep keeps the previous sweep.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "fault_support.hpp"

namespace gtbuild::test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using json = nlohmann::json;

bool is_leftover(const std::string& name) {
  return name.rfind(".tmp.", 0) == 0 || name.find(".staging.") != std::string::npos ||
         name.find(".old.") != std::string::npos;
}

/// The output files equivalent runs must write alike: all but the logs, the
/// locks, shard state, dataset_stats.json "run", report/run.html and the
/// leftovers of a killed run.
std::map<std::string, std::string> outputs(const fs::path& out) {
  std::map<std::string, std::string> m;
  for (auto it = fs::recursive_directory_iterator(out); it != fs::recursive_directory_iterator(); ++it) {
    const fs::directory_entry& e = *it;
    if (is_leftover(e.path().filename().string())) {
      if (e.is_directory()) it.disable_recursion_pending();
      continue;
    }
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), out).string();
    if (rel.rfind("logs/", 0) == 0 || rel.rfind("shards/", 0) == 0 ||
        e.path().filename().string().rfind(".gtbuild", 0) == 0 || e.path().filename() == "run.html")
      continue;
    std::string content = slurp(e.path());
    if (e.path().filename() == "dataset_stats.json") {
      json j = json::parse(content);
      j.erase("run");
      content = j.dump();
    }
    m[rel] = content;
  }
  return m;
}

/// Entries below `out` that a killed run leaves: .tmp.*, *.staging.*, *.old.*.
std::vector<std::string> leftovers(const fs::path& out) {
  std::vector<std::string> v;
  for (const auto& e : fs::recursive_directory_iterator(out))
    if (is_leftover(e.path().filename().string())) v.push_back(fs::relative(e.path(), out).string());
  return v;
}

const std::vector<std::string> kIds = {"seqA", "seqB", "group/seqC"};

std::string build_args(const fs::path& data, const fs::path& out, const std::string& extra = "") {
  return "--threads 2 build " + q(data) + " --out " + q(out) + kFaultSets + extra;
}

// ---------------------------------------------------------------- case 6

TEST(FaultCrash, LeftoversOfAKilledRunAreCleanedByTheNextRun) {
  // A kill -9 at a rename left OUT/.tmp.*, .report.staging.PID/ and .report.old.PID/ that no later run removed.
  TempDir t;
  make_fault_dataset(t / "data", kIds);
  ASSERT_EQ(run_gtbuild(build_args(t / "data", t / "clean")).status, 0);
  ASSERT_EQ(run_gtbuild(build_args(t / "data", t / "out")).status, 0);
  const fs::path out = t / "out";
  write_text(out / ".tmp.frames.csv.4242.17", "half");
  write_text(out / ".tmp.coco.json.4242.18", "{");
  write_text(out / ".report.staging.4242" / "index.html", "half");
  write_text(out / ".report.old.4242" / "index.html", "old");
  write_text(out / ".seqA.staging.4242" / "labels" / "0001.png", "half");
  write_text(out / "group" / ".seqC.staging.4242" / "stats.json", "half");
  write_text(out / "group" / ".tmp.x.4242.1", "half");
  write_text(out / "shards" / "0-of-2" / ".tmp.manifest.json.4242.3", "half");
  // Killed between the two renames of a commit without renameat2 (NFS): only the old output is left.
  fs::rename(out / "seqB", out / ".seqB.old.4242");
  // Not gtbuild's: untouched.
  write_text(out / "notes.txt", "mine");
  write_text(out / ".mine", "mine");
  write_text(out / ".seqA.staging.notapid" / "x", "mine");

  const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(out) + kFaultSetsLoud);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("0 built, 3 skipped")) << "seqB is restored, not rebuilt";
  EXPECT_EQ(leftovers(out), std::vector<std::string>{".seqA.staging.notapid"});
  EXPECT_EQ(slurp(out / "notes.txt"), "mine");
  EXPECT_EQ(slurp(out / ".mine"), "mine");
  const json notes = json::parse(slurp(out / "dataset_stats.json"))["run"]["notes"];
  EXPECT_THAT(notes.dump(), HasSubstr("leftovers of a killed run: 8 removed, 1 previous outputs put back"));
  fs::remove(out / "notes.txt");
  fs::remove(out / ".mine");
  fs::remove_all(out / ".seqA.staging.notapid");
  EXPECT_EQ(outputs(out), outputs(t / "clean"));
}

TEST(FaultCrash, AKillAtAnyCommitPointLeavesEverySequenceCompleteAndTheNextRunCleansUp) {
  // A kill between the two renames of a sequence left OUT/<seq> absent.
  TempDir t;
  make_fault_dataset(t / "data", kIds);
  ASSERT_EQ(run_gtbuild(build_args(t / "data", t / "clean")).status, 0);
  const auto clean = outputs(t / "clean");
  // One point of each kind (two processes each: the CI budget): a file half-way
  // in a staging directory, before and after a directory swap (a sequence; the
  // report, the one swap of OUT's own names), before and between the renames of
  // the corpus files. A nested id's leftovers: LeftoversOfAKilledRunAreCleanedByTheNextRun.
  const std::vector<std::string> points = {"file-written@seqB",
                                           "commit-dir@seqA",
                                           "commit-dir-exchanged@seqA",
                                           "corpus-staged",
                                           "staged-file-commit@dataset_stats.json",
                                           "commit-dir-exchanged@report"};
  for (const std::string& point : points) {
    SCOPED_TRACE(point);
    const fs::path out = t / ("out-" + std::to_string(&point - points.data()));
    fs::copy(t / "clean", out, fs::copy_options::recursive);
    const RunResult k =
        run_gtbuild_killed("GTBUILD_TEST_KILL_AT=" + point, build_args(t / "data", out, " --force"), t / "log");
    EXPECT_EQ(k.status, -SIGKILL) << "the hook must be reached: " << k.output;
    // Killed: every sequence is complete under its name (old or new: the same bytes here).
    for (const std::string& id : kIds) {
      const fs::path dir = out / id;
      ASSERT_TRUE(fs::exists(dir / "stats.json")) << id << " is absent after a kill at " << point;
      for (const auto& [rel, content] : clean)
        if (rel.rfind(id + "/", 0) == 0) {
          EXPECT_EQ(slurp(out / rel), content) << rel;
        }
    }
    EXPECT_TRUE(fs::exists(out / "report" / "index.html"));
    for (const char* f : {"frames.csv", "dataset_stats.json", "coco.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
    // The next run: cleaned, and the same outputs as an uninterrupted run.
    const RunResult r = run_gtbuild(build_args(t / "data", out));
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(leftovers(out), std::vector<std::string>{});
    EXPECT_EQ(outputs(out), clean);
  }
}

// ---------------------------------------------------------------- case 7

TEST(FaultCrash, AFullBuildAndAShardBuildExcludeEachOther) {
  TempDir t;
  make_fault_dataset(t / "data", kIds);
  // A full build stopped half-way, holding OUT's lock.
  {
    Child full("GTBUILD_TEST_STOP_AT=commit-dir@seqB", build_args(t / "data", t / "out"), t / "full.log");
    ASSERT_TRUE(full.wait_stopped()) << slurp(t / "full.log");
    const RunResult shard = run_gtbuild(build_args(t / "data", t / "out", " --shard 0/1"));
    EXPECT_EQ(shard.status, 4) << shard.output;
    EXPECT_THAT(shard.output, HasSubstr("is being built by another gtbuild (pid"));
    const RunResult merge = run_gtbuild("merge " + q(t / "out") + " -q");
    EXPECT_NE(merge.status, 0) << merge.output;
    full.resume();
    EXPECT_EQ(full.wait(), 0) << slurp(t / "full.log");
  }
  // A shard stopped half-way: a full build and a merge are refused; the other shard runs.
  {
    Child shard0("GTBUILD_TEST_STOP_AT=corpus-staged", build_args(t / "data", t / "out2", " --shard 0/2"),
                 t / "s0.log");
    ASSERT_TRUE(shard0.wait_stopped()) << slurp(t / "s0.log");
    const RunResult full = run_gtbuild(build_args(t / "data", t / "out2"));
    EXPECT_EQ(full.status, 4) << full.output;
    EXPECT_THAT(full.output, HasSubstr("is being built by another gtbuild (shard 0-of-2: pid"));
    const RunResult shard1 = run_gtbuild(build_args(t / "data", t / "out2", " --shard 1/2"));
    EXPECT_EQ(shard1.status, 0) << shard1.output;
    const RunResult again = run_gtbuild(build_args(t / "data", t / "out2", " --shard 0/2"));
    EXPECT_EQ(again.status, 4) << again.output;
    const RunResult merge = run_gtbuild("merge " + q(t / "out2") + " -q");
    EXPECT_EQ(merge.status, 2) << merge.output;
    EXPECT_THAT(merge.output, HasSubstr("shard 0 of 2 is still running"));
    shard0.resume();
    EXPECT_EQ(shard0.wait(), 0) << slurp(t / "s0.log");
    const RunResult merged = run_gtbuild("merge " + q(t / "out2") + " -q");
    EXPECT_EQ(merged.status, 0) << merged.output;
  }
  ASSERT_EQ(run_gtbuild(build_args(t / "data", t / "clean")).status, 0);
  EXPECT_EQ(outputs(t / "out"), outputs(t / "clean"));
  EXPECT_EQ(outputs(t / "out2"), outputs(t / "clean"));
}

TEST(FaultCrash, RacingFullAndShardBuildsNeverCollide) {
  // 2 of 15 races of a full build and --shard 0/1 failed with "cannot rename into place".
  TempDir t;
  // A race either way is a few dozen milliseconds, so only a few races (CI
  // budget): the exclusion itself is asserted deterministically above.
  make_fault_dataset(t / "data", kIds, 4, 2);
  for (int i = 0; i < 4; ++i) {
    SCOPED_TRACE("race " + std::to_string(i));
    const fs::path out = t / ("out" + std::to_string(i));
    Child a("", build_args(t / "data", out, " --force"), t / "a.log");
    Child b("", build_args(t / "data", out, " --force --shard 0/1"), t / "b.log");
    const int sa = a.wait(), sb = b.wait();
    const std::string logs = slurp(t / "a.log") + slurp(t / "b.log");
    EXPECT_TRUE(sa == 0 || sa == 4) << logs;
    EXPECT_TRUE(sb == 0 || sb == 4) << logs;
    EXPECT_THAT(logs, Not(HasSubstr("cannot rename")));
  }
}

TEST(FaultCrash, ABuildIntoAPointOfARunningSweepIsRefused) {
  TempDir t;
  make_fault_dataset(t / "data", {"seqA", "seqB"});
  const std::string sweep =
      "--threads 2 sweep " + q(t / "data") + " --out " + q(t / "sw") + " --grid GT.MaxDist=1.4,2.0" + kFaultSets;
  Child running("GTBUILD_TEST_STOP_AT=commit-dir@seqB", sweep, t / "sweep.log");
  ASSERT_TRUE(running.wait_stopped()) << slurp(t / "sweep.log");
  const RunResult into_point =
      run_gtbuild("build " + q(t / "data") + " --out " + q(t / "sw" / "dmax=1.4") + kFaultSets);
  EXPECT_EQ(into_point.status, 4) << into_point.output;
  EXPECT_THAT(into_point.output, HasSubstr("is being built by another gtbuild"));
  const RunResult into_sweep = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "sw") + kFaultSets);
  EXPECT_EQ(into_sweep.status, 4) << into_sweep.output;
  running.resume();
  EXPECT_EQ(running.wait(), 0) << slurp(t / "sweep.log");
  // And a sweep while a build runs in one of its point directories.
  Child build("GTBUILD_TEST_STOP_AT=commit-dir@seqA",
              "build " + q(t / "data") + " --out " + q(t / "sw" / "dmax=2.0") + kFaultSets, t / "build.log");
  ASSERT_TRUE(build.wait_stopped()) << slurp(t / "build.log");
  const RunResult second = run_gtbuild(sweep);
  EXPECT_EQ(second.status, 4) << second.output;
  EXPECT_THAT(second.output, HasSubstr("dmax=2.0 is being built by another gtbuild"));
  build.resume();
  EXPECT_EQ(build.wait(), 0) << slurp(t / "build.log");
}

// ---------------------------------------------------------------- case 9

TEST(FaultCrash, AKilledSweepKeepsThePreviousPointsAndSummary) {
  // A killed sweep had deleted the previous point directories while the old summary.md described them.
  TempDir t;
  make_fault_dataset(t / "data", {"seqA", "seqB"});
  const std::string sweep =
      "--threads 2 sweep " + q(t / "data") + " --out " + q(t / "sw") + " --grid GT.MaxDist=1.4,2.0" + kFaultSets;
  ASSERT_EQ(run_gtbuild(sweep).status, 0);
  const auto before = outputs(t / "sw");
  ASSERT_TRUE(before.count("summary.md"));
  // Another sweep of the same points (other values), killed while its points are built.
  const std::string other = sweep + " --set GT.minConnectedComponentSize=25";
  RunResult k = run_gtbuild_killed("GTBUILD_TEST_KILL_AT=commit-dir@seqB", other, t / "log");
  ASSERT_EQ(k.status, -SIGKILL) << k.output;
  EXPECT_EQ(outputs(t / "sw"), before) << "the previous sweep is intact";
  // Killed while its points are swapped in: no summary, never the previous one.
  k = run_gtbuild_killed("GTBUILD_TEST_KILL_AT=sweep-points-committed", other, t / "log");
  ASSERT_EQ(k.status, -SIGKILL) << k.output;
  for (const char* f : {"summary.csv", "summary.json", "summary.md", "summary.html"})
    EXPECT_FALSE(fs::exists(t / "sw" / f)) << f;
  EXPECT_TRUE(fs::exists(t / "sw" / "dmax=1.4" / "seqA" / "stats.json"));
  // The next sweep completes and cleans up.
  const RunResult r = run_gtbuild(other);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(leftovers(t / "sw"), std::vector<std::string>{});
  EXPECT_TRUE(fs::exists(t / "sw" / "summary.md"));
  EXPECT_NE(outputs(t / "sw"), before);
}

}  // namespace
}  // namespace gtbuild::test
