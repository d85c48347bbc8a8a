// Nightly regeneration: incremental builds, crash safety (real kill -9), the
// output lock, the run log, shards and merge (issue 11).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "gtbuild/io/lock.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "pipeline/stats_json.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::paint;
using test::run_gtbuild;
using test::RunResult;
using test::TempDir;
namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr int W = 96, H = 72;

/// Sequence `seed`: an empty table then `frames - 1` boxes at seed-dependent places.
std::vector<DepthImage> scene(int seed, int frames, int scale = 1) {
  const int w = W * scale, h = H * scale;
  std::vector<DepthImage> out{test::flat(w, h, 1.5f)};
  for (int k = 1; k < frames; ++k) {
    DepthImage d = out.back();
    const int u0 = scale * ((seed * 13 + k * 17) % (W - 30)), v0 = scale * ((seed * 7 + k * 11) % (H - 25));
    paint(d, u0, v0, u0 + scale * (24 + k), v0 + scale * 18, 1.5f - 0.05f * static_cast<float>(k));
    out.push_back(d);
  }
  return out;
}

void make_dataset(const fs::path& root, int sequences, int frames = 4, int scale = 1) {
  for (int i = 0; i < sequences; ++i)
    test::write_sequence(root / ("group" + std::to_string(i % 2)) / ("seq" + std::to_string(i)),
                         scene(i, frames, scale));
}

using test::q;

// The test images are small: objects of a few hundred pixels.
const std::string kSmall = " --set GT.minConnectedComponentSize=20";

/// Output files that must be identical between equivalent builds: all but the
/// run logs, the lock, shard state, dataset_stats.json's "run" section and
/// report/run.html (this run's times).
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

/// Files of one sequence's output directory.
std::map<std::string, std::string> sequence_files(const fs::path& dir) {
  std::map<std::string, std::string> m;
  if (!fs::exists(dir)) return m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) m[fs::relative(e.path(), dir).string()] = test::slurp(e.path());
  return m;
}

json run_section(const fs::path& out) { return json::parse(test::slurp(out / "dataset_stats.json"))["run"]; }

BuildOptions options(const fs::path& data, const fs::path& out) {
  BuildOptions o;
  o.dataset = data;
  o.out = out;
  o.config.label.min_component_size = 20;
  o.progress = false;
  return o;
}

TEST(Nightly, StatsJsonRoundTripsExactly) {
  TempDir t;
  test::write_sequence(t / "data/seq", scene(1, 4));
  // A raw burst instead of filtered depth for this one, and an edit file with a class name.
  const std::vector<DepthImage> frames = scene(1, 4);
  for (int n = 0; n < 3; ++n)
    for (int k = 0; k < 4; ++k)
      test::write_depth(t / "data/seq/raw" / ("000" + std::to_string(k)) / (std::to_string(n) + ".png"), frames[k]);
  test::write_text(t / "data/seq/edits.json",
                   R"({"edits": [{"op": "set_class", "label": 2, "class": "box"},
                                 {"frame": "0002", "op": "fill_polygon", "points": [[0,0],[5,0],[5,5]], "label": 3}]})");
  const BuildResult r = run_build(options(t / "data", t / "out"));
  ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);
  const std::string text = test::slurp(t / "out/seq/stats.json");
  const SequenceResult parsed = parse_sequence_stats(text, "stats.json");
  EXPECT_EQ(sequence_stats_json(parsed, Config{}), text);
  EXPECT_EQ(parsed.frames.at(1).depth_source, "raw");
  EXPECT_EQ(parsed.edits.classes.at(2), "box");
}

TEST(Nightly, SecondRunSkipsEverythingAndWritesTheSameBytes) {
  TempDir t;
  make_dataset(t / "data", 3);
  ASSERT_EQ(run_build(options(t / "data", t / "out")).exit_code(), 0);
  const auto first = outputs(t / "out");
  const BuildResult again = run_build(options(t / "data", t / "out"));
  EXPECT_EQ(again.exit_code(), 0);
  EXPECT_EQ(again.built, 0u);
  EXPECT_EQ(again.skipped, 3u);
  EXPECT_EQ(outputs(t / "out"), first);
  EXPECT_EQ(run_section(t / "out")["sequences"]["skipped"], 3);
}

TEST(Nightly, OnlyWhatChangedIsRebuilt) {
  TempDir t;
  make_dataset(t / "data", 4);
  ASSERT_EQ(run_build(options(t / "data", t / "out")).exit_code(), 0);
  // One depth frame changes content; one file is only touched; one sequence disappears.
  DepthImage d = scene(0, 4)[3];
  paint(d, 60, 40, 90, 70, 1.2f);  // the last frame: one more object, nothing moves away
  test::write_depth(t / "data/group0/seq0/depth/0003.png", d);
  fs::last_write_time(t / "data/group1/seq1/depth/0001.png",
                      fs::last_write_time(t / "data/group1/seq1/depth/0001.png") + std::chrono::seconds(5));
  fs::remove_all(t / "data/group1/seq3");
  const BuildResult r = run_build(options(t / "data", t / "out"));
  EXPECT_EQ(r.exit_code(), 0);
  EXPECT_EQ(r.built, 1u);    // seq0
  EXPECT_EQ(r.skipped, 2u);  // seq1 (same content, new mtime), seq2
  EXPECT_EQ(r.removed, 1u);  // seq3
  EXPECT_FALSE(fs::exists(t / "out/group1/seq3"));
  const json run = run_section(t / "out");
  EXPECT_EQ(run["sequences"]["built"], 1);
  EXPECT_EQ(run["sequences"]["removed"], 1);
  // The result equals a fresh build of the changed dataset.
  ASSERT_EQ(run_build(options(t / "data", t / "fresh")).exit_code(), 0);
  EXPECT_EQ(outputs(t / "out"), outputs(t / "fresh"));
  // A missing output file, a changed configuration, --force: rebuilt.
  fs::remove(t / "out/group0/seq2/overlay/0001.png");
  EXPECT_EQ(run_build(options(t / "data", t / "out")).built, 1u);
  BuildOptions other = options(t / "data", t / "out");
  other.config.label.difference_threshold = 0.02;
  EXPECT_EQ(run_build(other).built, 3u);
  other.force = true;
  EXPECT_EQ(run_build(other).built, 3u);
  // An edit file is an input too.
  test::write_text(t / "data/group0/seq2/edits.json", R"({"edits": [{"op": "set_class", "label": 2, "class": "x"}]})");
  const BuildResult e = run_build(other = options(t / "data", t / "out"));
  EXPECT_EQ(e.built, 3u) << "config changed back, so all three; the edit file alone:";
  test::write_text(t / "data/group0/seq2/edits.json", R"({"edits": [{"op": "set_class", "label": 2, "class": "y"}]})");
  EXPECT_EQ(run_build(options(t / "data", t / "out")).built, 1u);
}

TEST(Nightly, SecondBuildIntoTheSameOutputFailsAtOnce) {
  TempDir t;
  make_dataset(t / "data", 1);
  fs::create_directories(t / "out");
  {
    OutputLock held(t / "out", ".gtbuild.lock");
    const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + " -q" + kSmall);
    EXPECT_EQ(r.status, 4) << r.output;
    EXPECT_NE(r.output.find("is being built by another gtbuild (pid " + std::to_string(::getpid())),
              std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(t / "out/group0"));
  }
  // A lock record left by a killed run: taken over, and the run says so.
  test::write_text(t / "out/.gtbuild.lock", "pid 999999 on elsewhere since 2026-01-01T00:00:00Z");
  const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + " -q" + kSmall);
  EXPECT_EQ(r.status, 0) << r.output;
  const json run = run_section(t / "out");
  ASSERT_EQ(run["notes"].size(), 1u);
  EXPECT_NE(run["notes"][0].get<std::string>().find("pid 999999"), std::string::npos);
}

TEST(Nightly, RunLogHasOneEventPerSequence) {
  TempDir t;
  make_dataset(t / "data", 3);
  test::write_text(t / "data/group0/seq2/depth/0003.png", "broken");
  const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + " -q" + kSmall);
  EXPECT_EQ(r.status, 1);
  std::vector<fs::path> logs;
  for (const auto& e : fs::directory_iterator(t / "out/logs")) logs.push_back(e.path());
  ASSERT_EQ(logs.size(), 1u);
  std::istringstream in(test::slurp(logs[0]));
  std::map<std::string, std::string> status;
  std::string line, first, last;
  while (std::getline(in, line)) {
    const json j = json::parse(line);
    if (first.empty()) first = j["event"];
    last = j["event"];
    if (j.contains("sequence")) status[j["sequence"]] = j["event"];
  }
  EXPECT_EQ(first, "start");
  EXPECT_EQ(last, "end");
  EXPECT_EQ(status["group0/seq0"], "built");
  EXPECT_EQ(status["group1/seq1"], "built");
  EXPECT_EQ(status["group0/seq2"], "failed");
}

/// Run the real binary and SIGKILL it after `delay`; returns true if it was
/// still running (i.e. really killed).
bool run_and_kill(const std::string& args, std::chrono::milliseconds delay) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", (std::string("exec '") + GTBUILD_BINARY + "' " + args + " >/dev/null 2>&1").c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::this_thread::sleep_for(delay);
  const bool killed = ::kill(pid, SIGKILL) == 0;
  int st = 0;
  ::waitpid(pid, &st, 0);
  return killed && WIFSIGNALED(st);
}

TEST(Nightly, KilledBuildsLeaveOldOrNewOutputAndResumeToTheSameBytes) {
  TempDir t;
  make_dataset(t / "data", 6, 10, 4);  // 384x288: long enough to be killed while writing
  const std::string data = q(t / "data");
  // Reference outputs: the old configuration, and the new one built without interruption.
  const std::string old_cfg = " --set GT.minConnectedComponentSize=20 --set Output.Overlay=false -q --threads 2";
  const std::string new_cfg = " --set GT.minConnectedComponentSize=20 -q --threads 2";
  ASSERT_EQ(run_gtbuild("build " + data + " --out " + q(t / "old") + old_cfg).status, 0);
  ASSERT_EQ(run_gtbuild("build " + data + " --out " + q(t / "new") + new_cfg).status, 0);
  std::vector<std::string> ids;
  for (int i = 0; i < 6; ++i) ids.push_back("group" + std::to_string(i % 2) + "/seq" + std::to_string(i));
  std::map<std::string, std::map<std::string, std::string>> old_files, new_files;
  for (const auto& id : ids) {
    old_files[id] = sequence_files(t / "old" / id);
    new_files[id] = sequence_files(t / "new" / id);
    ASSERT_NE(old_files[id].size(), new_files[id].size()) << "the two configurations must differ for " << id;
  }
  // Time one uninterrupted run to spread the kill points over it.
  const auto t0 = std::chrono::steady_clock::now();
  fs::copy(t / "old", t / "timing", fs::copy_options::recursive);
  ASSERT_EQ(run_gtbuild("build " + data + " --out " + q(t / "timing") + new_cfg).status, 0);
  const auto full = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0);
  int killed = 0, mixed = 0;
  // Six kill points, in the middle of each sixth of the run (each costs a kill
  // and a resumed build: this is the suite's longest test under ASan).
  constexpr int kPoints = 6;
  for (int point = 0; point < kPoints; ++point) {
    const fs::path out = t / ("k" + std::to_string(point));
    fs::copy(t / "old", out, fs::copy_options::recursive);
    const auto delay = std::chrono::milliseconds(full.count() * (2 * point + 1) / (2 * kPoints));
    killed += run_and_kill("build " + data + " --out " + q(out) + new_cfg, delay);
    // Every sequence is either at its old or at its new complete output.
    int at_new = 0;
    for (const auto& id : ids) {
      const auto now = sequence_files(out / id);
      EXPECT_TRUE(now == old_files[id] || now == new_files[id])
          << id << " is half-written after a kill at " << delay.count() << " ms";
      at_new += now == new_files[id];
    }
    mixed += at_new > 0 && at_new < static_cast<int>(ids.size());
    // The next run finishes the job: byte-identical to the uninterrupted build.
    const RunResult resumed = run_gtbuild("build " + data + " --out " + q(out) + new_cfg);
    EXPECT_EQ(resumed.status, 0) << resumed.output;
    EXPECT_EQ(outputs(out), outputs(t / "new")) << "after a kill at " << delay.count() << " ms";
  }
  EXPECT_GE(killed, kPoints / 2) << "most kill points must hit a running build (of " << full.count() << " ms)";
  EXPECT_GE(mixed, 1) << "some kill must fall between two sequences' commits";
}

TEST(Nightly, ShardsMergedEqualOneBuild) {
  TempDir t;
  make_dataset(t / "data", 7, 5);
  test::write_text(t / "data/group0/seq4/depth/0002.png", "broken");  // a failure goes to one shard
  const std::string data = q(t / "data"), cfg = " --set GT.minConnectedComponentSize=20 -q";
  EXPECT_EQ(run_gtbuild("build " + data + " --out " + q(t / "one") + cfg).status, 1);
  int failed_shards = 0;
  for (int i = 0; i < 3; ++i) {
    const int st =
        run_gtbuild("build " + data + " --out " + q(t / "sharded") + cfg + " --shard " + std::to_string(i) + "/3").status;
    EXPECT_TRUE(st == 0 || st == 1) << "shard " << i;
    failed_shards += st == 1;
  }
  EXPECT_EQ(failed_shards, 1) << "the broken sequence belongs to exactly one shard";
  const RunResult merged = run_gtbuild("merge " + q(t / "sharded") + " -q");
  EXPECT_EQ(merged.status, 1) << merged.output;  // the failed sequence is reported by the merge
  EXPECT_EQ(outputs(t / "sharded"), outputs(t / "one"));
  // Every sequence was built by exactly one shard.
  std::set<std::string> seen;
  std::size_t total = 0;
  for (int i = 0; i < 3; ++i) {
    const json m = json::parse(test::slurp(t / ("sharded/shards/" + std::to_string(i) + "-of-3/manifest.json")));
    for (const auto& [id, e] : m["sequences"].items()) {
      seen.insert(id);
      ++total;
    }
  }
  EXPECT_EQ(total, seen.size());
  EXPECT_EQ(seen.size(), 6u);
}

TEST(Nightly, ShardArguments) {
  TempDir t;
  make_dataset(t / "data", 2);
  const std::string base = "build " + q(t / "data") + " --out " + q(t / "out") + kSmall + " -q --shard ";
  EXPECT_EQ(run_gtbuild(base + "3/3").status, 2);
  EXPECT_EQ(run_gtbuild(base + "x/3").status, 2);
  EXPECT_EQ(run_gtbuild(base + "1").status, 2);
  RunResult r = run_gtbuild(base + "auto");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("JOB_COMPLETION_INDEX"), std::string::npos);
  r = test::run_gtbuild_env("SLURM_ARRAY_TASK_ID=5 SLURM_ARRAY_TASK_MIN=4 SLURM_ARRAY_TASK_COUNT=2", base + "auto");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(t / "out/shards/1-of-2/manifest.json"));
  r = test::run_gtbuild_env("JOB_COMPLETION_INDEX=0 GTBUILD_SHARDS=2", base + "auto");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(t / "out/shards/0-of-2/manifest.json"));
  EXPECT_EQ(run_gtbuild("merge " + q(t / "out") + " -q").status, 0);
  EXPECT_TRUE(fs::exists(t / "out/dataset_stats.json"));
  // A missing shard is named.
  fs::remove_all(t / "out/shards/1-of-2");
  r = run_gtbuild("merge " + q(t / "out"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("shard 1 of 2 is missing"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace gtbuild
