// Issue 24, case 8: a full disk is the machine, not bad input. The run stops
// with exit status 3 and names the cause; what was complete stays complete,
// and the corpus files (coco.json, frames.csv, dataset_stats.json) are only
// ever replaced by complete ones. The disk is a real small tmpfs when this
// process may mount one (root, as in CI); otherwise the write path's test hook
// GTBUILD_TEST_ENOSPC makes the writes fail with ENOSPC, and the test says so.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "fault_support.hpp"

namespace gtbuild::test {
namespace {

using ::testing::HasSubstr;
using json = nlohmann::json;

const std::vector<std::string> kIds = {"seqA", "seqB", "seqC", "seqD", "seqE", "seqF"};

/// Bytes `dir` takes on a tmpfs: every file rounded up to 4 KiB pages, 4 KiB per directory.
std::uintmax_t usage(const fs::path& dir) {
  std::uintmax_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    n += e.is_regular_file() ? (e.file_size() + 4095) / 4096 * 4096 : 4096;
  return n;
}

/// Files of `dir` (recursively, leftovers included) -> content.
std::map<std::string, std::string> files(const fs::path& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) m[fs::relative(e.path(), dir).string()] = slurp(e.path());
  return m;
}

/// Every sequence output present in `out` equals the clean build's, file by file.
void expect_complete_sequences(const fs::path& out, const fs::path& clean, int* present = nullptr) {
  int n = 0;
  for (const std::string& id : kIds) {
    if (!fs::exists(out / id)) continue;
    ++n;
    EXPECT_EQ(files(out / id), files(clean / id)) << id << " is not complete";
  }
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name.rfind(".tmp.", 0) != 0 && name.find(".staging.") == std::string::npos) << "left: " << name;
  }
  if (present) *present = n;
}

/// Fill the file system of `dir` until at most `left` bytes are free.
void fill(const fs::path& dir, std::uintmax_t left) {
  std::ofstream f(dir / "filler", std::ios::binary);
  const std::string block(4096, 'x');
  while (fs::space(dir).available > left && f.write(block.data(), block.size())) f.flush();
}

std::string build_args(const fs::path& data, const fs::path& out, const std::string& extra = "") {
  return "--threads 2 build " + q(data) + " --out " + q(out) + " --set Output.Clusters=true" + kFaultSets + extra;
}

TEST(FaultDisk, AFullDiskStopsTheBuildWithExitStatus3AndKeepsWhatIsComplete) {
  // Into a 3 MB tmpfs the build exited 1 with "No space left on device" as sequence failures.
  TempDir t;
  make_fault_dataset(t / "data", kIds, 6, 3);
  ASSERT_EQ(run_gtbuild(build_args(t / "data", t / "clean")).status, 0);
  const std::uintmax_t need = usage(t / "clean");
  SmallDisk disk(t / "disk", std::to_string(need / 2));
  std::string env;
  if (!disk.mounted()) {
    std::printf("[ note ] cannot mount a tmpfs here: ENOSPC injected (GTBUILD_TEST_ENOSPC=seqD)\n");
    env = "GTBUILD_TEST_ENOSPC=seqD";
  }
  const fs::path out = disk.path() / "out";
  const RunResult r = run_gtbuild_env(env, build_args(t / "data", out));
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_THAT(r.output, HasSubstr("No space left on device (the run stopped; what was complete before is kept"));
  EXPECT_THAT(r.output, ::testing::Not(HasSubstr("internal error")));
  int present = 0;
  expect_complete_sequences(out, t / "clean", &present);
  EXPECT_LT(present, static_cast<int>(kIds.size()));
  for (const char* f : {"frames.csv", "coco.json", "dataset_stats.json"})
    EXPECT_FALSE(fs::exists(out / f)) << f << " of an incomplete corpus";
}

TEST(FaultDisk, AFullDiskDuringARebuildReplacesNoCompleteCorpusFile) {
  // With a complete earlier output and little space left, a --force rebuild rewrote
  // coco.json with 0 images and frames.csv with only its header.
  TempDir t;
  make_fault_dataset(t / "data", kIds, 6, 3);
  ASSERT_EQ(run_gtbuild(build_args(t / "data", t / "clean")).status, 0);
  const std::uintmax_t need = usage(t / "clean");
  SmallDisk disk(t / "disk", std::to_string(need * 3));
  const fs::path out = disk.path() / "out";
  ASSERT_EQ(run_gtbuild(build_args(t / "data", out)).status, 0);
  const auto before = files(out);
  std::string env;
  if (disk.mounted()) {
    fill(disk.path(), 64 * 1024);
  } else {
    std::printf("[ note ] cannot mount a tmpfs here: ENOSPC injected (GTBUILD_TEST_ENOSPC=labels)\n");
    env = "GTBUILD_TEST_ENOSPC=labels";
  }
  const RunResult r = run_gtbuild_env(env, build_args(t / "data", out, " --force"));
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_THAT(r.output, HasSubstr("No space left on device"));
  for (const char* f : {"frames.csv", "coco.json", "dataset_stats.json", "report/index.html", "report/run.html"})
    EXPECT_EQ(slurp(out / f), before.at(f)) << f << " was replaced";
  int present = 0;
  expect_complete_sequences(out, t / "clean", &present);
  EXPECT_EQ(present, static_cast<int>(kIds.size()));
  // Space again: the next run completes.
  fs::remove(disk.path() / "filler");
  const RunResult again = run_gtbuild(build_args(t / "data", out));
  EXPECT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(slurp(out / "frames.csv"), slurp(t / "clean" / "frames.csv"));
  EXPECT_EQ(slurp(out / "coco.json"), slurp(t / "clean" / "coco.json"));
}

TEST(FaultDisk, AWriteErrorInTheCorpusFilesReplacesNoneOfThem) {
  // Injected (deterministic): coco.json cannot be written, after frames.csv and dataset_stats.json were.
  TempDir t;
  make_fault_dataset(t / "data", {"seqA", "seqB"});
  const std::string args = build_args(t / "data", t / "out");
  ASSERT_EQ(run_gtbuild(args).status, 0);
  const auto before = files(t / "out");
  write_sequence(t / "data" / "seqC", fault_scene(5));
  // The corpus file only (a sequence's is OUT/.<seq>.staging.PID/coco.json).
  const RunResult r = run_gtbuild_env("GTBUILD_TEST_ENOSPC=" + q(t / "out" / "coco.json"), args);
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_THAT(r.output, HasSubstr("coco.json: write error: No space left on device"));
  for (const char* f : {"frames.csv", "dataset_stats.json", "report/index.html"})
    EXPECT_EQ(slurp(t / "out" / f), before.at(f)) << f;
  EXPECT_TRUE(fs::exists(t / "out" / "seqC" / "stats.json"));
  // The manifest has seqC: the next run skips it and writes the corpus with it.
  const RunResult again =
      run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + " --set Output.Clusters=true" + kFaultSetsLoud);
  EXPECT_EQ(again.status, 0) << again.output;
  EXPECT_THAT(again.output, HasSubstr("0 built, 3 skipped"));
  EXPECT_THAT(slurp(t / "out" / "frames.csv"), HasSubstr("seqC"));
}

TEST(FaultDisk, AFullDiskDuringASweepKeepsThePreviousSweep) {
  TempDir t;
  make_fault_dataset(t / "data", {"seqA", "seqB"});
  const std::string sweep =
      "--threads 2 sweep " + q(t / "data") + " --out " + q(t / "sw") + " --grid GT.MaxDist=1.4,2.0" + kFaultSets;
  ASSERT_EQ(run_gtbuild(sweep).status, 0);
  const auto before = files(t / "sw");
  const RunResult r = run_gtbuild_env("GTBUILD_TEST_ENOSPC=seqB", sweep + " --set GT.minConnectedComponentSize=25");
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_THAT(r.output, HasSubstr("No space left on device"));
  auto now = files(t / "sw");
  for (auto it = now.begin(); it != now.end();)  // lock records say who ran last
    it = it->first.find(".gtbuild.lock") != std::string::npos ? now.erase(it) : std::next(it);
  auto was = before;
  for (auto it = was.begin(); it != was.end();)
    it = it->first.find(".gtbuild.lock") != std::string::npos ? was.erase(it) : std::next(it);
  EXPECT_EQ(now, was);
}

}  // namespace
}  // namespace gtbuild::test
