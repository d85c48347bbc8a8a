// Issue 24, cases 1-3: gtbuild never touches what is not its own. Inputs and
// outputs never overlap, the names of a manifest are validated before anything
// is removed, and an output-file argument is only ever a regular file. Each
// test asserts the exit status, the message and that a sentinel tree outside
// OUT is unchanged.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <nlohmann/json.hpp>

#include "fault_support.hpp"

namespace gtbuild::test {
namespace {

using ::testing::HasSubstr;
using json = nlohmann::ordered_json;

// ---------------------------------------------------------------- case 1

TEST(FaultPaths, DatasetInsideTheOutputDirectoryIsRefused) {
  // `gtbuild build W/report --out W` replaced the recordings W/report with the report.
  TempDir t;
  const fs::path w = t / "W";
  make_fault_dataset(w / "report", {"seqA"});
  const std::string before = tree_checksum(w);
  const RunResult r = run_gtbuild("build " + q(w / "report") + " --out " + q(w) + kFaultSets);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("the dataset " + (w / "report").string() + " is inside the output directory"));
  EXPECT_EQ(tree_checksum(w), before) << "nothing is written when the paths overlap";

  // A dataset W/rec that is itself the sequence "rec": OUT/rec would be the recording.
  TempDir u;
  write_sequence(u / "W" / "rec", fault_scene(1));
  const std::string before_rec = tree_checksum(u / "W");
  const RunResult rec = run_gtbuild("build " + q(u / "W" / "rec") + " --out " + q(u / "W") + kFaultSets);
  EXPECT_EQ(rec.status, 2) << rec.output;
  EXPECT_THAT(rec.output, HasSubstr("is inside the output directory"));
  EXPECT_EQ(tree_checksum(u / "W"), before_rec);
  // The same for a sweep.
  const RunResult sweep =
      run_gtbuild("sweep " + q(u / "W" / "rec") + " --out " + q(u / "W") + " --grid GT.MaxDist=1.4,2.0" + kFaultSets);
  EXPECT_EQ(sweep.status, 2) << sweep.output;
  EXPECT_THAT(sweep.output, HasSubstr("is inside the output directory"));
  EXPECT_EQ(tree_checksum(u / "W"), before_rec);
}

TEST(FaultPaths, OutputInsideAnInputAndInputsInsideTheOutputAreRefused) {
  TempDir t;
  make_fault_dataset(t / "data", {"seqA"});
  write_text(t / "out" / "edits" / "seqA.json", R"({"edits": []})");
  const std::string data_before = tree_checksum(t / "data"), out_before = tree_checksum(t / "out");
  // OUT inside the dataset (held before), also through a symbolic link to it.
  fs::create_directory_symlink(t / "data", t / "link");
  RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "link" / "out") + kFaultSets);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("the output directory is inside the dataset"));
  // --edits and --reference inside OUT.
  r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + " --edits " + q(t / "out" / "edits") +
                  kFaultSets);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--edits " + (t / "out" / "edits").string() + " is inside the output directory"));
  fs::create_directories(t / "out" / "ref");
  r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + " --reference " + q(t / "out" / "ref") +
                  kFaultSets);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("is inside the output directory"));
  fs::remove(t / "out" / "ref");
  EXPECT_EQ(tree_checksum(t / "data"), data_before);
  EXPECT_EQ(tree_checksum(t / "out"), out_before);
}

TEST(FaultPaths, SequenceNamedLikeAnOutputOfTheBuildFailsAlone) {
  // A recording called "report" was overwritten by the report (and the other way round).
  TempDir t;
  make_fault_dataset(t / "data", {"report", "seqB"});
  const std::string data_before = tree_checksum(t / "data");
  const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + kFaultSets);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("sequence id 'report' starts with 'report', a name gtbuild writes in OUT itself"));
  EXPECT_TRUE(fs::exists(t / "out" / "seqB" / "stats.json"));
  EXPECT_TRUE(fs::exists(t / "out" / "report" / "index.html"));
  EXPECT_FALSE(fs::exists(t / "out" / "report" / "labels"));
  EXPECT_EQ(tree_checksum(t / "data"), data_before);
  // The same in each point directory of a sweep: the sequence fails at every point, the other is built.
  const RunResult s =
      run_gtbuild("sweep " + q(t / "data") + " --out " + q(t / "sw") + " --grid GT.MaxDist=1.4,2.0" + kFaultSets);
  EXPECT_EQ(s.status, 1) << s.output;
  EXPECT_THAT(s.output, HasSubstr("dmax=1.4: report: "));
  EXPECT_THAT(s.output, HasSubstr("dmax=2.0: report: "));
  for (const char* point : {"dmax=1.4", "dmax=2.0"}) {
    EXPECT_TRUE(fs::exists(t / "sw" / point / "seqB" / "stats.json")) << point;
    EXPECT_FALSE(fs::exists(t / "sw" / point / "report" / "labels")) << point;
  }
  EXPECT_EQ(tree_checksum(t / "data"), data_before);
}

TEST(FaultPaths, NoWriteThroughASymbolicLinkInTheOutputDirectory) {
  TempDir t;
  make_fault_dataset(t / "data", {"group/x", "other"});
  Sentinel victim(t / "victim");
  fs::create_directories(t / "out");
  fs::create_directory_symlink(victim.path(), t / "out" / "group");
  const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + kFaultSets);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr((t / "out" / "group").string() + ": a symbolic link in the output directory"));
  EXPECT_TRUE(fs::exists(t / "out" / "other" / "stats.json"));
  EXPECT_TRUE(fs::is_symlink(t / "out" / "group"));
  EXPECT_EQ(victim.now(), victim.before());

  // OUT/logs a link out of OUT: the run does not start.
  TempDir u;
  make_fault_dataset(u / "data", {"seqA"});
  Sentinel logs(u / "elsewhere");
  fs::create_directories(u / "out");
  fs::create_directory_symlink(logs.path(), u / "out" / "logs");
  const RunResult l = run_gtbuild("build " + q(u / "data") + " --out " + q(u / "out") + kFaultSets);
  EXPECT_EQ(l.status, 2) << l.output;
  EXPECT_THAT(l.output, HasSubstr("logs: a symbolic link in the output directory"));
  EXPECT_EQ(logs.now(), logs.before());
}

TEST(FaultPaths, DatasetLinkIntoTheOutputIsNotReadAsRecordings) {
  TempDir t;
  make_fault_dataset(t / "data", {"seqA"});
  const std::string base = "build " + q(t / "data") + " --out " + q(t / "out") + kFaultSets;
  ASSERT_EQ(run_gtbuild(base).status, 0);
  fs::create_directory_symlink(t / "out" / "seqA", t / "data" / "mirror");
  const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + kFaultSetsLoud);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("leads into the output directory"));
  EXPECT_FALSE(fs::exists(t / "out" / "mirror"));
}

// ---------------------------------------------------------------- case 2

/// A complete build of seqA into `out`.
void build_seqa(const TempDir& t, const fs::path& out) {
  if (!fs::exists(t / "data")) make_fault_dataset(t / "data", {"seqA"});
  ASSERT_EQ(run_gtbuild("build " + q(t / "data") + " --out " + q(out) + kFaultSets).status, 0);
}

/// The manifest of `out` with the entry `entry` added (seqA's, with outputs {`output`}).
void add_entry(const fs::path& out, const std::string& entry, const std::string& output = "stats.json") {
  json m = json::parse(slurp(out / "manifest.json"));
  json e = m["sequences"]["seqA"];
  e["outputs"] = json::array({output});
  m["sequences"][entry] = e;
  write_text(out / "manifest.json", m.dump(1));
}

TEST(FaultPaths, ManifestSequenceNamesAreValidatedBeforeAnythingIsRemoved) {
  // "../victim" or an absolute path was removed ("1 removed", exit 0); "." or "" emptied OUT; ".." OUT's parent.
  // The other kinds of bad names: SafePaths.RelativeNames (tests/io), in-process.
  TempDir t;
  Sentinel victim(t / "victim");
  build_seqa(t, t / "clean");
  int n = 0;
  for (const std::string kind : {"../victim", "absolute", ".", "", "..", "report"}) {
    SCOPED_TRACE("manifest sequence '" + kind + "'");
    const fs::path out = t / ("out" + std::to_string(n++));  // a copy of a complete output
    fs::copy(t / "clean", out, fs::copy_options::recursive);
    const std::string id = kind == "absolute" ? victim.path().string() : kind;
    add_entry(out, id);
    const std::string out_before = tree_checksum(out);
    const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(out) + kFaultSets);
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("manifest.json: corrupt manifest (delete it to build every sequence again): "
                                    "sequence '" +
                                    id + "'"));
    EXPECT_EQ(victim.now(), victim.before());
    EXPECT_EQ(tree_checksum(out), out_before) << "nothing done";
  }
}

TEST(FaultPaths, ManifestOutputNamesAreValidated) {
  TempDir t;
  Sentinel victim(t / "victim");
  build_seqa(t, t / "out");
  add_entry(t / "out", "gone", "../victim/notes.txt");
  const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + kFaultSets);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("output of gone '../victim/notes.txt' has a '..' component"));
  EXPECT_EQ(victim.now(), victim.before());
}

TEST(FaultPaths, MergeValidatesTheShardManifests) {
  TempDir t;
  Sentinel victim(t / "victim");
  make_fault_dataset(t / "data", {"seqA", "seqB"});
  for (const char* s : {"0/2", "1/2"})
    ASSERT_EQ(run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + " --shard " + s + kFaultSets).status,
              0);
  const fs::path mf = t / "out" / "shards" / "0-of-2" / "manifest.json";
  json m = json::parse(slurp(mf));
  m["sequences"]["../victim"] = m["sequences"].begin().value();
  write_text(mf, m.dump(1));
  const RunResult r = run_gtbuild("merge " + q(t / "out") + " -q");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("0-of-2/manifest.json: corrupt manifest"));
  EXPECT_THAT(r.output, HasSubstr("sequence '../victim' has a '..' component"));
  EXPECT_EQ(victim.now(), victim.before());
}

TEST(FaultPaths, ASequenceThatBecameAGroupKeepsItsNewSequences) {
  // "group" was a sequence; now group/x is one: removing group's old output must not remove group/x's.
  TempDir t;
  write_sequence(t / "data" / "group", fault_scene(0));
  const std::string base = "build " + q(t / "data") + " --out " + q(t / "out") + kFaultSets;
  ASSERT_EQ(run_gtbuild(base).status, 0);
  fs::remove_all(t / "data" / "group");
  write_sequence(t / "data" / "group" / "x", fault_scene(1));
  const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + kFaultSetsLoud);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("1 removed"));
  EXPECT_TRUE(fs::exists(t / "out" / "group" / "x" / "stats.json"));
  EXPECT_FALSE(fs::exists(t / "out" / "group" / "stats.json"));
  EXPECT_FALSE(fs::exists(t / "out" / "group" / "labels"));
}

// ---------------------------------------------------------------- case 3

struct EvalSetup {
  TempDir t;
  std::string args;
  EvalSetup() {
    make_fault_dataset(t / "data", {"seqA"});
    const RunResult b = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + kFaultSets);
    if (b.status != 0) throw std::runtime_error(b.output);
    // The build's own labels as the reference: every figure is perfect.
    for (const auto& e : fs::directory_iterator(t / "out" / "seqA" / "labels")) {
      fs::create_directories(t / "ref" / "seqA");
      fs::copy_file(e.path(), t / "ref" / "seqA" / e.path().filename());
    }
    args = "eval --reference " + q(t / "ref") + " --labels " + q(t / "out") + " -q --json ";
  }
};

TEST(FaultPaths, EvalJsonReplacesOnlyARegularFile) {
  EvalSetup s;
  const fs::path f = s.t / "figures.json";
  write_text(f, "old");
  RunResult r = run_gtbuild(s.args + q(f));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(json::accept(slurp(f)));
  EXPECT_FALSE(fs::is_symlink(f));
  // "-": the JSON on stdout.
  r = run_command("'" + std::string(GTBUILD_BINARY) + "' " + s.args + "- 2>/dev/null");
  EXPECT_EQ(r.status, 0);
  EXPECT_TRUE(json::accept(r.output)) << r.output;
}

TEST(FaultPaths, EvalJsonRefusesLinksFifosDevicesDirectoriesAndMissingDirectories) {
  EvalSetup s;
  Sentinel victim(s.t / "victim");
  // A symbolic link: neither replaced nor followed.
  const fs::path link = s.t / "link.json";
  fs::create_symlink(victim.path() / "notes.txt", link);
  RunResult r = run_gtbuild(s.args + q(link));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--json " + link.string() + ": is a symbolic link"));
  EXPECT_TRUE(fs::is_symlink(link));
  // A FIFO.
  const fs::path fifo = s.t / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  r = run_gtbuild(s.args + q(fifo));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("not a regular file (a FIFO)"));
  EXPECT_TRUE(fs::is_fifo(fifo));
  // A device node (a copy of /dev/null, so that nothing real is at risk; needs root).
  const fs::path dev = s.t / "null";
  if (::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) {
    r = run_gtbuild(s.args + q(dev));
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("not a regular file (a device)"));
    EXPECT_TRUE(fs::is_character_file(dev));
  } else {
    std::printf("[ note ] no device node test: mknod needs root here\n");
  }
  // A directory; a missing directory (not created).
  r = run_gtbuild(s.args + q(s.t / "out"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("not a regular file (a directory)"));
  r = run_gtbuild(s.args + q(s.t / "no" / "such" / "f.json"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("the directory " + (s.t / "no" / "such").string() + " does not exist"));
  EXPECT_FALSE(fs::exists(s.t / "no"));
  // Inside the reference (an input).
  r = run_gtbuild(s.args + q(s.t / "ref" / "figures.json"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("inside the reference"));
  EXPECT_FALSE(fs::exists(s.t / "ref" / "figures.json"));
  EXPECT_EQ(victim.now(), victim.before());
}

}  // namespace
}  // namespace gtbuild::test
