// The shipped deployment files of the nightly (deploy/, docs/nightly.md) run
// as their engines would run them, and the merge's checks of the shards
// (issue 11). The engines themselves: scripts/slurm-check.sh (a real Slurm)
// and scripts/k8s-check.sh (the manifests parsed, every pod run), both in CI.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <regex>

#include "gtbuild/io/lock.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::paint;
using test::RunResult;
using test::TempDir;
namespace fs = std::filesystem;
using json = nlohmann::json;

const fs::path kSource = GTBUILD_SOURCE_DIR;
const std::string kSmall = " --set GT.minConnectedComponentSize=20";

using test::q;

/// `sequences` sequences of 5 frames, each adding a box somewhere else.
void make_dataset(const fs::path& root, int sequences) {
  for (int i = 0; i < sequences; ++i) {
    std::vector<DepthImage> frames{test::flat(96, 72, 1.5f)};
    for (int k = 1; k < 5; ++k) {
      DepthImage d = frames.back();
      const int u0 = (i * 13 + k * 17) % 66, v0 = (i * 7 + k * 11) % 47;
      paint(d, u0, v0, u0 + 24 + k, v0 + 18, 1.5f - 0.05f * static_cast<float>(k));
      frames.push_back(d);
    }
    test::write_sequence(root / ("group" + std::to_string(i % 2)) / ("seq" + std::to_string(i)), frames);
  }
}

/// Output files that equivalent builds share: all but run logs, locks, shard
/// state, dataset_stats.json's "run" section and report/run.html.
std::map<std::string, std::string> outputs(const fs::path& out) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), out).string();
    if (rel.rfind("logs/", 0) == 0 || rel.rfind("shards/", 0) == 0 || rel.rfind(".gtbuild", 0) == 0) continue;
    if (rel == "report/run.html") continue;
    std::string content = test::slurp(e.path());
    if (rel == "dataset_stats.json") {
      json j = json::parse(content);
      j.erase("run");
      content = j.dump();
    }
    m[rel] = content;
  }
  return m;
}

/// Run a shell command line with extra environment, the engines' variables cleared first.
RunResult run_shell(const std::string& env, const std::string& command) {
  const std::string cmd =
      "env -u JOB_COMPLETION_INDEX -u GTBUILD_SHARDS -u SLURM_ARRAY_TASK_ID -u "
      "SLURM_ARRAY_TASK_MIN -u SLURM_ARRAY_TASK_COUNT -u SLURM_ARRAY_TASK_STEP " +
      env + " " + command + " 2>&1";
  return test::run_command(cmd);
}

json run_section(const fs::path& out) { return json::parse(test::slurp(out / "dataset_stats.json"))["run"]; }

/// The first capture of `pattern` in `text`, or "" when it does not occur.
std::string find(const std::string& text, const std::string& pattern) {
  std::smatch m;
  return std::regex_search(text, m, std::regex(pattern)) ? m[1].str() : "";
}

TEST(Deploy, SlurmArrayScriptBuildsOneShardPerTask) {
  TempDir t;
  make_dataset(t / "data", 5);
  const std::string script = "bash " + q(kSource / "deploy/slurm/gtbuild-array.sbatch");
  const std::string args = " " + q(t / "data") + " " + q(t / "sharded") + kSmall;
  const std::string gtbuild = std::string("GTBUILD='") + GTBUILD_BINARY + "'";
  // Not in an array task, or an array with a step: refused before any work.
  EXPECT_EQ(run_shell(gtbuild, script + args).status, 2);
  RunResult r =
      run_shell(gtbuild + " SLURM_ARRAY_TASK_ID=2 SLURM_ARRAY_TASK_COUNT=2 SLURM_ARRAY_TASK_STEP=2", script + args);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_FALSE(fs::exists(t / "sharded"));
  // An array 10-12 (Slurm numbers the tasks by their id; the shard is id - min).
  for (int i = 0; i < 3; ++i) {
    r = run_shell(gtbuild + " SLURM_ARRAY_TASK_ID=" + std::to_string(10 + i) +
                      " SLURM_ARRAY_TASK_MIN=10 SLURM_ARRAY_TASK_MAX=12 SLURM_ARRAY_TASK_COUNT=3 SLURM_CPUS_PER_TASK=1",
                  script + args);
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("task " + std::to_string(10 + i) + " = shard " + std::to_string(i) + " of 3"),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("shard " + std::to_string(i) + "/3"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::exists(t / ("sharded/shards/" + std::to_string(i) + "-of-3/manifest.json")));
  }
  // What submit.sh queues after the array: gtbuild merge OUT.
  const std::string submit = test::slurp(kSource / "deploy/slurm/submit.sh");
  EXPECT_NE(submit.find("merge $(printf '%q' \"$out\")"), std::string::npos);
  EXPECT_NE(submit.find("--dependency=\"afterany:$array_id\""), std::string::npos);
  r = test::run_gtbuild("merge " + q(t / "sharded") + " -q");
  EXPECT_EQ(r.status, 0) << r.output;
  ASSERT_EQ(test::run_gtbuild("build " + q(t / "data") + " --out " + q(t / "one") + kSmall + " -q").status, 0);
  EXPECT_EQ(outputs(t / "sharded"), outputs(t / "one"));
  // Without --array on the sbatch command line, the script's own array starts at 0.
  const std::string sbatch = test::slurp(kSource / "deploy/slurm/gtbuild-array.sbatch");
  EXPECT_EQ(find(sbatch, "\n#SBATCH --array=(0)-[0-9]+\n"), "0") << "the default array must start at 0";
}

TEST(Deploy, KubernetesIndexedJobSetsTheEnvironmentGtbuildReads) {
  const std::string yaml = test::slurp(kSource / "deploy/kubernetes/gtbuild-nightly.yaml");
  EXPECT_NE(yaml.find("\n  completionMode: Indexed\n"), std::string::npos);
  const std::string completions = find(yaml, "\n  completions: ([0-9]+)\n");
  const std::string parallelism = find(yaml, "\n  parallelism: ([0-9]+)\n");
  const std::string shards = find(yaml, "- name: GTBUILD_SHARDS\n +value: \"([0-9]+)\"\n");
  ASSERT_FALSE(completions.empty());
  EXPECT_EQ(parallelism, completions);
  EXPECT_EQ(shards, completions) << "GTBUILD_SHARDS must equal completions";
  // The pods' args: build DATA --out OUT --shard auto, with the Dockerfile's entrypoint.
  const std::string args = find(yaml, "\n +args: (\\[.*\\])\n");
  const json argv = json::parse(args);  // a YAML flow sequence of quoted strings is JSON
  std::vector<std::string> a = argv.get<std::vector<std::string>>();
  const auto build = std::find(a.begin(), a.end(), "build");
  ASSERT_NE(build, a.end()) << args;
  const auto shard = std::find(a.begin(), a.end(), "--shard");
  ASSERT_TRUE(shard != a.end() && shard + 1 != a.end() && shard[1] == "auto") << args;
  EXPECT_NE(test::slurp(kSource / "Dockerfile").find("ENTRYPOINT [\"gtbuild\"]"), std::string::npos);
  // Each index as Kubernetes starts it: JOB_COMPLETION_INDEX set, GTBUILD_SHARDS from the manifest.
  TempDir t;
  make_dataset(t / "data", 4);
  const int n = std::stoi(completions);
  const std::string cmd = "'" + std::string(GTBUILD_BINARY) + "' -q build " + q(t / "data") + " --out " + q(t / "out") +
                          kSmall + " --shard auto";
  for (int i = 0; i < n; ++i) {
    const RunResult r = run_shell("JOB_COMPLETION_INDEX=" + std::to_string(i) + " GTBUILD_SHARDS=" + shards, cmd);
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_TRUE(fs::exists(t / ("out/shards/" + std::to_string(i) + "-of-" + shards + "/manifest.json")));
  }
  const std::string merge = test::slurp(kSource / "deploy/kubernetes/gtbuild-merge.yaml");
  const auto out_flag = std::find(a.begin(), a.end(), "--out");
  ASSERT_TRUE(out_flag != a.end() && out_flag + 1 != a.end()) << args;
  EXPECT_NE(merge.find("args: [\"merge\", \"" + out_flag[1] + "\"]"), std::string::npos)
      << "the merge Job must run gtbuild merge on the shards' OUT";
  const RunResult m = test::run_gtbuild("merge " + q(t / "out") + " -q");
  EXPECT_EQ(m.status, 0) << m.output;
  EXPECT_EQ(run_section(t / "out")["sequences"]["built"], 4);
}

TEST(NightlyMerge, CountsTheShardsWorkAndRefusesUnfinishedShards) {
  TempDir t;
  make_dataset(t / "data", 5);
  const std::string build = "build " + q(t / "data") + " --out " + q(t / "out") + kSmall + " -q --shard ";
  ASSERT_EQ(test::run_gtbuild(build + "0/2").status, 0);
  ASSERT_EQ(test::run_gtbuild(build + "1/2").status, 0);
  RunResult r = test::run_gtbuild("merge " + q(t / "out") + " -q");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto shard_built = [&](int i) {
    return json::parse(test::slurp(
        t / ("out/shards/" + std::to_string(i) + "-of-2/dataset_stats.json")))["run"]["sequences"]["built"]
        .get<int>();
  };
  EXPECT_GT(shard_built(0), 0);
  EXPECT_GT(shard_built(1), 0);
  EXPECT_EQ(run_section(t / "out")["sequences"]["built"], 5) << "the night's work is both shards' work";
  EXPECT_EQ(run_section(t / "out")["sequences"]["skipped"], 0);
  // The next night: nothing changed, both shards skip everything.
  ASSERT_EQ(test::run_gtbuild(build + "0/2").status, 0);
  ASSERT_EQ(test::run_gtbuild(build + "1/2").status, 0);
  ASSERT_EQ(test::run_gtbuild("merge " + q(t / "out") + " -q").status, 0);
  EXPECT_EQ(run_section(t / "out")["sequences"]["built"], 0);
  EXPECT_EQ(run_section(t / "out")["sequences"]["skipped"], 5);
  const auto merged = outputs(t / "out");
  {
    // Shard 1 still running (this process holds its lock): the merge waits for nobody and says so.
    OutputLock running(t / "out", ".gtbuild.shard-1-of-2.lock");
    r = test::run_gtbuild("merge " + q(t / "out"));
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("shard 1 of 2 is still running (pid " + std::to_string(::getpid())), std::string::npos)
        << r.output;
  }  // ... and now "killed": the lock is dropped without a clean end, its record stays.
  r = test::run_gtbuild("merge " + q(t / "out"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("shard 1 of 2 did not finish (pid " + std::to_string(::getpid())), std::string::npos)
      << r.output;
  EXPECT_EQ(outputs(t / "out"), merged) << "a refused merge changes nothing";
  // The shard run again (it resumes), then the merge goes through.
  ASSERT_EQ(test::run_gtbuild(build + "1/2").status, 0);
  r = test::run_gtbuild("merge " + q(t / "out") + " -q");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(outputs(t / "out"), merged);
}

TEST(NightlyMerge, RefusesShardsThatDividedAnotherDataset) {
  TempDir t;
  make_dataset(t / "data", 4);
  const std::string build = "build " + q(t / "data") + " --out " + q(t / "out") + kSmall + " -q --shard ";
  ASSERT_EQ(test::run_gtbuild(build + "0/2").status, 0);
  ASSERT_EQ(test::run_gtbuild(build + "1/2").status, 0);
  ASSERT_EQ(test::run_gtbuild("merge " + q(t / "out") + " -q").status, 0);
  // A new recording; only shard 0 runs the next night (shard 1's results are last night's).
  make_dataset(t / "data", 6);
  ASSERT_EQ(test::run_gtbuild(build + "0/2").status, 0);
  RunResult r = test::run_gtbuild("merge " + q(t / "out"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("divided another state of the dataset than shard 0"), std::string::npos) << r.output;
  ASSERT_EQ(test::run_gtbuild(build + "1/2").status, 0);
  r = test::run_gtbuild("merge " + q(t / "out") + " -q");
  EXPECT_EQ(r.status, 0) << r.output;
  ASSERT_EQ(test::run_gtbuild("build " + q(t / "data") + " --out " + q(t / "one") + kSmall + " -q").status, 0);
  EXPECT_EQ(outputs(t / "out"), outputs(t / "one"));
}

TEST(NightlyMerge, ProbeLockSeesHeldKilledAndCleanLocks) {
  TempDir t;
  EXPECT_FALSE(probe_lock(t.path(), "x.lock").held);
  EXPECT_TRUE(probe_lock(t.path(), "x.lock").record.empty());
  {
    OutputLock held(t.path(), "x.lock");
    const LockState s = probe_lock(t.path(), "x.lock");
    EXPECT_TRUE(s.held);
    EXPECT_NE(s.record.find("pid " + std::to_string(::getpid())), std::string::npos) << s.record;
  }
  LockState s = probe_lock(t.path(), "x.lock");
  EXPECT_FALSE(s.held);
  EXPECT_FALSE(s.record.empty()) << "no clean end: the record stays";
  {
    OutputLock again(t.path(), "x.lock");
    EXPECT_TRUE(again.interrupted()) << "probing did not change the record";
    again.release_cleanly();
  }
  s = probe_lock(t.path(), "x.lock");
  EXPECT_FALSE(s.held);
  EXPECT_TRUE(s.record.empty());
}

}  // namespace
}  // namespace gtbuild
