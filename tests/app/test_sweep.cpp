// gtbuild sweep (issue 6): the grid and its errors, every point byte-identical
// to a separate `gtbuild build` of its configuration, the ranking on a reference.
#include <gtest/gtest.h>

#include <algorithm>

#include <nlohmann/json.hpp>

#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/pipeline/sweep.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::paint;
using test::read_labels;
using test::run_gtbuild;
using test::RunResult;
using test::TempDir;
namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr int W = 80, H = 60;
const Config kBase{};  // the defaults (a named object: see the report of the sweep branch)

using test::q;

/// The ConfigError message of `f`, or "" when it does not throw one.
template <class F>
std::string config_error(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// ---------------------------------------------------------------- grid

TEST(SweepGrid, ParsesTheItemAndTheValuesAsWritten) {
  const GridAxis a = parse_grid_axis(" GT.DifferenceThreshold = 0.005, 0.010 ,0.020");
  EXPECT_EQ(a.item, "GT.DifferenceThreshold");
  EXPECT_EQ(a.values, (std::vector<std::string>{"0.005", "0.010", "0.020"}));
  const GridAxis m = parse_grid_axis("Cluster.Method=pixel,planar");
  EXPECT_EQ(m.values, (std::vector<std::string>{"pixel", "planar"}));
  EXPECT_EQ(parse_grid_axis("GT.MaxDist=2.0").values.size(), 1u);
}

TEST(SweepGrid, ErrorsNameTheItemAndTheValue) {
  std::string e = config_error([] { parse_grid_axis("GT.Nope=1,2"); });
  EXPECT_TRUE(has(e, "GT.Nope") && has(e, "unknown")) << e;
  e = config_error([] { parse_grid_axis("GT.PercThreshold=0.5,2"); });
  EXPECT_TRUE(has(e, "GT.PercThreshold") && has(e, "'2'")) << e;
  e = config_error([] { parse_grid_axis("GT.MaxDist=1.4,far"); });
  EXPECT_TRUE(has(e, "GT.MaxDist") && has(e, "far")) << e;
  e = config_error([] { parse_grid_axis("GT.DifferenceThreshold=-0.01"); });
  EXPECT_TRUE(has(e, "GT.DifferenceThreshold")) << e;
  e = config_error([] { parse_grid_axis("Cluster.Method=pixel,kmeans"); });
  EXPECT_TRUE(has(e, "Cluster.Method") && has(e, "kmeans")) << e;
  for (const char* empty : {"GT.MaxDist=", "GT.MaxDist=  "}) {
    e = config_error([&] { parse_grid_axis(empty); });
    EXPECT_TRUE(has(e, "GT.MaxDist") && has(e, "empty axis")) << empty << ": " << e;
  }
  e = config_error([] { parse_grid_axis("GT.MaxDist=1.4,,2.0"); });
  EXPECT_TRUE(has(e, "GT.MaxDist") && has(e, "value 2") && has(e, "empty")) << e;
  e = config_error([] { parse_grid_axis("GT.MaxDist=1.4,"); });
  EXPECT_TRUE(has(e, "value 2") && has(e, "empty")) << e;
  e = config_error([] { parse_grid_axis("GT.DifferenceThreshold=0.01,0.010"); });
  EXPECT_TRUE(has(e, "GT.DifferenceThreshold") && has(e, "twice") && has(e, "0.010")) << e;
  e = config_error([] { parse_grid_axis("GT.MaxDist"); });
  EXPECT_TRUE(has(e, "expected ITEM=V1,V2")) << e;
  e = config_error([] { parse_grid_axis("=1,2"); });
  EXPECT_TRUE(has(e, "no item")) << e;
  e = config_error([] { parse_grid_axis("GT.MaxDist=1e999"); });
  EXPECT_TRUE(has(e, "GT.MaxDist") && has(e, "1e999")) << e;
  e = config_error([] {
    parse_grid_axis(
        std::string("GT.Max\x01"
                    "Dist=1",
                    14));
  });
  EXPECT_TRUE(has(e, "\\x01")) << e;
}

TEST(SweepGrid, CartesianProductFirstAxisSlowestWithReadableNames) {
  const std::vector<GridAxis> axes{parse_grid_axis("GT.DifferenceThreshold=0.005,0.010"),
                                   parse_grid_axis("GT.MaxDist=1.4,3.0,2.0")};
  const std::vector<SweepPoint> p = expand_grid(kBase, axes, true);
  ASSERT_EQ(p.size(), 6u);
  const std::vector<std::string> names{"tau=0.005_dmax=1.4", "tau=0.005_dmax=3.0", "tau=0.005_dmax=2.0",
                                       "tau=0.010_dmax=1.4", "tau=0.010_dmax=3.0", "tau=0.010_dmax=2.0"};
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_EQ(p[i].name, names[i]);
  EXPECT_DOUBLE_EQ(p[3].config.label.difference_threshold, 0.010);
  EXPECT_DOUBLE_EQ(p[3].config.label.max_dist, 1.4);
  // One clustering for every d_max: up to the largest, in every point's configuration.
  for (const SweepPoint& x : p) {
    EXPECT_DOUBLE_EQ(x.config.cluster.max_depth, 3.0) << x.name;
    EXPECT_EQ(x.sets.back(), "Cluster.MaxDepth=3.0") << x.name;
  }
  EXPECT_EQ(p[0].sets,
            (std::vector<std::string>{"GT.DifferenceThreshold=0.005", "GT.MaxDist=1.4", "Cluster.MaxDepth=3.0"}));
  // Not when asked, not when the user chose Cluster.MaxDepth, not for one d_max.
  for (const SweepPoint& x : expand_grid(kBase, axes, false)) EXPECT_EQ(x.config.cluster.max_depth, 0.0);
  Config chosen;
  chosen.cluster.max_depth = 2.5;
  for (const SweepPoint& x : expand_grid(chosen, axes, true)) EXPECT_EQ(x.config.cluster.max_depth, 2.5);
  for (const SweepPoint& x : expand_grid(kBase, {axes[0], parse_grid_axis("GT.MaxDist=1.4")}, true))
    EXPECT_EQ(x.config.cluster.max_depth, 0.0);
  // Items without a short name keep theirs; characters a file name cannot hold become '-'.
  const auto other = expand_grid(kBase, {parse_grid_axis("Motion.Action=warn,fail")}, true);
  EXPECT_EQ(other[0].name, "Motion.Action=warn");
}

TEST(SweepGrid, DuplicateAxisNoAxisAndInvalidPointsAreErrors) {
  std::string e = config_error([] {
    expand_grid(kBase, {parse_grid_axis("GT.MaxDist=1.4,2.0"), parse_grid_axis("GT.MaxDist=3.0")}, true);
  });
  EXPECT_TRUE(has(e, "GT.MaxDist") && has(e, "two --grid axes")) << e;
  e = config_error([] { expand_grid(kBase, {}, true); });
  EXPECT_TRUE(has(e, "at least one axis")) << e;
  // Each value is valid alone; the point breaks a cross-item rule: the point is named.
  e = config_error([] { expand_grid(kBase, {parse_grid_axis("VCCS.SeedResolution=0.05,0.004")}, true); });
  EXPECT_TRUE(has(e, "VCCS.SeedResolution=0.004") && has(e, "VCCS.VoxelResolution")) << e;
  e = config_error([] { parse_sweep_write("images"); });
  EXPECT_TRUE(has(e, "--write images")) << e;
}

TEST(SweepGrid, CommandLineErrorsExitTwoBeforeAnyOutput) {
  TempDir t;
  test::write_sequence(t / "data/seq", {test::flat(W, H, 1.5f), test::flat(W, H, 1.5f)});
  const std::string base = "sweep " + q(t / "data") + " --out " + q(t / "out") + " -q ";
  RunResult r = run_gtbuild(base + "--grid GT.Nope=1,2");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "GT.Nope")) << r.output;
  r = run_gtbuild(base + "--grid GT.PercThreshold=0.5,1.5");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "GT.PercThreshold") && has(r.output, "1.5")) << r.output;
  r = run_gtbuild(base + "--grid GT.MaxDist=");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "empty axis")) << r.output;
  r = run_gtbuild(base + "--grid GT.MaxDist=1.4 --grid GT.MaxDist=2.0");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "two --grid axes")) << r.output;
  r = run_gtbuild(base + "--grid GT.MaxDist=1.4 --write pictures");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_FALSE(fs::exists(t / "out"));
}

// ---------------------------------------------------------------- identity with builds

/// Table at 1.2 m (left half) and wall at 2.5 m (right half); then box A 8 mm
/// high on the table (changed only for τ < 8 mm), box B 30 mm in front of the
/// wall (only within d_max = 3.0), box C 50 mm high on the table.
std::vector<DepthImage> table_and_wall() {
  DepthImage f0 = test::flat(W, H, 1.2f);
  paint(f0, 40, 0, W, H, 2.5f);
  DepthImage f1 = f0;
  paint(f1, 8, 8, 32, 40, 1.192f);
  DepthImage f2 = f1;
  paint(f2, 48, 16, 72, 52, 2.47f);
  DepthImage f3 = f2;
  paint(f3, 4, 44, 36, 58, 1.15f);
  return {f0, f1, f2, f3};
}

/// The background's right half moves 10 mm away with the first object: camera
/// motion at τ = 5 mm (the sequence fails), nothing at τ = 20 mm.
std::vector<DepthImage> bumped() {
  DepthImage f0 = test::flat(W, H, 1.2f), f1 = f0;
  paint(f1, 40, 0, W, H, 1.21f);
  paint(f1, 5, 5, 30, 40, 1.15f);
  DepthImage f2 = f1;
  paint(f2, 10, 42, 30, 58, 1.14f);
  return {f0, f1, f2};
}

void make_dataset(const fs::path& root) {
  test::write_sequence(root / "lab/a", table_and_wall());
  test::write_sequence(root / "lab/bumped", bumped());
  std::vector<DepthImage> b = table_and_wall();
  std::reverse(b.begin() + 1, b.end());  // the objects in another order
  test::write_sequence(root / "other/b", b);
}

/// Every output file of a build directory except the run's own facts: logs,
/// lock, dataset_stats.json's "run" section and report/run.html.
std::map<std::string, std::string> outputs_of(const fs::path& out) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), out).string();
    if (rel.rfind("logs/", 0) == 0 || e.path().filename().string().rfind(".gtbuild", 0) == 0) continue;
    if (rel == "report/run.html") continue;
    std::string content = test::slurp(e.path());
    if (e.path().filename() == "dataset_stats.json") {
      json j = json::parse(content);
      j.erase("run");
      content = j.dump();
    }
    m[rel] = content;
  }
  return m;
}

void expect_same_outputs(const fs::path& sweep_point, const fs::path& build) {
  const auto a = outputs_of(sweep_point), b = outputs_of(build);
  std::vector<std::string> only_a, only_b, differ;
  for (const auto& [name, content] : a) {
    const auto it = b.find(name);
    if (it == b.end())
      only_a.push_back(name);
    else if (it->second != content)
      differ.push_back(name);
  }
  for (const auto& [name, content] : b)
    if (!a.count(name)) only_b.push_back(name);
  auto list = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += " " + x;
    return s;
  };
  EXPECT_TRUE(only_a.empty() && only_b.empty() && differ.empty())
      << sweep_point << " vs " << build << "\n only in the sweep:" << list(only_a)
      << "\n only in the build:" << list(only_b) << "\n differ:" << list(differ);
  EXPECT_GT(a.size(), 20u);
}

json summary(const fs::path& out) { return json::parse(test::slurp(out / "summary.json")); }

Bytes labels_of(const fs::path& dir, const std::string& seq, const std::string& stem) {
  return read_file(dir / seq / "labels" / (stem + ".png"));
}

/// A τ × d_max sweep with planar clustering (whose segments depend on the depth
/// the clustering covers) and the cluster maps written: every point equals
/// `gtbuild build --config OUT/configs/<point>.json`. (Until issue 18 the
/// bumped sequence failed the camera-motion check at τ = 5 mm; judged against
/// the noise model it is labelled at every point.)
TEST(Sweep, EveryPointIsByteIdenticalToASeparateBuild) {
  TempDir t;
  make_dataset(t / "data");
  const std::string sets =
      " --set GT.minConnectedComponentSize=50 --set Cluster.Method=planar --set Output.Clusters=true";
  const RunResult sweep = run_gtbuild("--threads 2 sweep " + q(t / "data") + " --out " + q(t / "sw") + sets +
                                      " --grid GT.DifferenceThreshold=0.005,0.020 --grid GT.MaxDist=1.4,3.0 -q");
  EXPECT_EQ(sweep.status, 0) << sweep.output;
  const json s = summary(t / "sw");
  EXPECT_EQ(s["shared_work"]["decodes_per_frame"], 1);
  EXPECT_EQ(s["shared_work"]["clusterings_per_frame"], 1);  // Cluster.MaxDepth = 3.0 for every point
  ASSERT_EQ(s["points"].size(), 4u);
  for (const std::string name :
       {"tau=0.005_dmax=1.4", "tau=0.005_dmax=3.0", "tau=0.020_dmax=1.4", "tau=0.020_dmax=3.0"}) {
    SCOPED_TRACE(name);
    const fs::path build = t / ("build-" + name);
    const RunResult r = run_gtbuild("--threads 1 build " + q(t / "data") + " --out " + q(build) + " --config " +
                                    q(t / "sw/configs" / (name + ".json")) + " -q");
    EXPECT_EQ(r.status, 0) << r.output;
    expect_same_outputs(t / "sw" / name, build);
    // The sweep's point is a complete build output: an incremental build of it has nothing to do.
    const RunResult again = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "sw" / name) + " --config " +
                                        q(t / "sw/configs" / (name + ".json")));
    EXPECT_TRUE(has(again.output, "0 built")) << again.output;
  }
  // The grid matters: τ decides box A, d_max box B.
  EXPECT_NE(labels_of(t / "sw/tau=0.005_dmax=3.0", "lab/a", "0001"),
            labels_of(t / "sw/tau=0.020_dmax=3.0", "lab/a", "0001"));
  EXPECT_NE(labels_of(t / "sw/tau=0.020_dmax=1.4", "lab/a", "0002"),
            labels_of(t / "sw/tau=0.020_dmax=3.0", "lab/a", "0002"));
  EXPECT_TRUE(fs::exists(t / "sw/tau=0.005_dmax=3.0/lab/bumped/labels/0002.png"));
  EXPECT_TRUE(fs::exists(t / "sw/tau=0.020_dmax=3.0/lab/bumped/labels/0002.png"));
}

/// --separate-dmax-clustering: Cluster.MaxDepth stays 0, each d_max clusters
/// only up to itself, and every point equals a plain build with --set.
TEST(Sweep, SeparateDmaxClusteringEqualsPlainBuilds) {
  TempDir t;
  make_dataset(t / "data");
  const std::string sets =
      " --set GT.minConnectedComponentSize=50 --set Cluster.Method=planar --set Output.Clusters=true";
  const RunResult sweep = run_gtbuild("sweep " + q(t / "data") + " --out " + q(t / "sw") + sets +
                                      " --grid GT.MaxDist=1.4,3.0 --grid GT.DifferenceThreshold=0.020 "
                                      "--separate-dmax-clustering -q");
  EXPECT_EQ(sweep.status, 0) << sweep.output;
  EXPECT_EQ(summary(t / "sw")["shared_work"]["clusterings_per_frame"], 2);
  for (const std::string d : {"1.4", "3.0"}) {
    const std::string name = "dmax=" + d + "_tau=0.020";
    const fs::path build = t / ("build-" + d);
    const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(build) + sets + " --set GT.MaxDist=" + d +
                                    " --set GT.DifferenceThreshold=0.020 -q");
    EXPECT_EQ(r.status, 0) << r.output;
    expect_same_outputs(t / "sw" / name, build);
  }
}

/// --write labels and --write stats: the labels and statistics of the full point, less on disk.
TEST(Sweep, WriteLabelsAndStatsKeepTheFigures) {
  TempDir t;
  make_dataset(t / "data");
  const std::string common = "sweep " + q(t / "data") + " --set GT.minConnectedComponentSize=50 " +
                             "--grid GT.DifferenceThreshold=0.005,0.020 -q --out ";
  EXPECT_EQ(run_gtbuild(common + q(t / "all")).status, 0);
  EXPECT_EQ(run_gtbuild(common + q(t / "labels") + " --write labels").status, 0);
  EXPECT_EQ(run_gtbuild(common + q(t / "stats") + " --write stats").status, 0);
  const std::string p = "tau=0.020";
  EXPECT_EQ(labels_of(t / "all" / p, "lab/a", "0003"), labels_of(t / "labels" / p, "lab/a", "0003"));
  EXPECT_FALSE(fs::exists(t / "labels" / p / "lab/a/overlay"));
  EXPECT_FALSE(fs::exists(t / "labels" / p / "report"));
  EXPECT_FALSE(fs::exists(t / "stats" / p / "lab/a/labels"));
  EXPECT_FALSE(fs::exists(t / "stats" / p / "manifest.json"));
  EXPECT_EQ(test::slurp(t / "all" / p / "lab/a/stats.json"), test::slurp(t / "stats" / p / "lab/a/stats.json"));
  EXPECT_EQ(test::slurp(t / "all" / p / "frames.csv"), test::slurp(t / "stats" / p / "frames.csv"));
}

// ---------------------------------------------------------------- ranking

/// The exact labels of table_and_wall() as a reference, with its depth: only
/// τ = 5 mm with d_max = 3.0 finds every object (A needs τ < 8 mm, B needs
/// d_max > 2.5 m).
void write_reference(const fs::path& ref) {
  const std::vector<DepthImage> f = table_and_wall();
  LabelImage s(W, H, 1);
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (k > 0)
      for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u)
          if (f[k](u, v) < f[k - 1](u, v) - 0.005f) s(u, v) = static_cast<std::uint16_t>(k + 1);
    char stem[24];
    std::snprintf(stem, sizeof stem, "%04zu", k);
    write_file_atomic(ref / "lab/a" / (std::string(stem) + ".png"), encode_label_png(s, 1));
    test::write_depth(ref / "lab/a/depth" / (std::string(stem) + ".png"), f[k]);  // true depth: d_max applies
  }
}

TEST(Sweep, RanksByMeanIouAgainstTheReferenceAndNamesTheBest) {
  TempDir t;
  test::write_sequence(t / "data/lab/a", table_and_wall());
  write_reference(t / "ref");
  const RunResult r = run_gtbuild("sweep " + q(t / "data") + " --out " + q(t / "sw") + " --reference " + q(t / "ref") + test::handmade() +
                                  " --set GT.minConnectedComponentSize=50" +
                                  " --grid GT.DifferenceThreshold=0.020,0.005 --grid GT.MaxDist=1.4,3.0");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(has(r.output, "best point: tau=0.005_dmax=3.0")) << r.output;
  const json s = summary(t / "sw");
  EXPECT_EQ(s["best"], "tau=0.005_dmax=3.0");
  ASSERT_EQ(s["points"].size(), 4u);
  EXPECT_EQ(s["points"][0]["name"], "tau=0.005_dmax=3.0");
  EXPECT_NEAR(s["points"][0]["mean_iou"].get<double>(), 1.0, 1e-9);
  EXPECT_EQ(s["points"][0]["missed_objects"], 0);
  // Instances are objects per frame: A in 3 frames, B in 2, C in 1. Missing A
  // costs 3 of 6, missing B 2 of 6.
  EXPECT_EQ(s["points"][0]["reference_objects"], 6);
  EXPECT_EQ(s["points"][1]["name"], "tau=0.005_dmax=1.4");
  EXPECT_NEAR(s["points"][1]["mean_iou"].get<double>(), 4.0 / 6.0, 1e-9);
  EXPECT_EQ(s["points"][2]["name"], "tau=0.020_dmax=3.0");
  EXPECT_NEAR(s["points"][2]["mean_iou"].get<double>(), 3.0 / 6.0, 1e-9);
  EXPECT_EQ(s["points"][3]["name"], "tau=0.020_dmax=1.4");
  EXPECT_NEAR(s["points"][3]["mean_iou"].get<double>(), 1.0 / 6.0, 1e-9);
  EXPECT_EQ(s["points"][3]["missed_objects"], 5);
  // The same ranking in the CSV, the Markdown table and the page.
  const std::string csv = test::slurp(t / "sw/summary.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "rank,point,GT.DifferenceThreshold,GT.MaxDist,sequences_complete,sequences_failed,objects_placed,"
            "objects_found,labelled_share,disturbed_pixels,cc_removed_pixels,mean_iou,missed_objects,"
            "reference_objects,seconds,dir");
  EXPECT_TRUE(has(csv, "\n1,tau=0.005_dmax=3.0,0.005,3.0,1,0,3,3,")) << csv;
  EXPECT_TRUE(has(csv, "\n4,tau=0.020_dmax=1.4,0.020,1.4,1,0,3,1,")) << csv;
  const std::string md = test::slurp(t / "sw/summary.md");
  EXPECT_TRUE(has(md, "**Best point: tau=0.005_dmax=3.0** (mean IoU 1.0000, 0 of 6 objects missed)")) << md;
  EXPECT_LT(md.find("| 1 | [tau=0.005_dmax=3.0]"), md.find("| 4 | [tau=0.020_dmax=1.4]")) << md;
  const std::string html = test::slurp(t / "sw/summary.html");
  EXPECT_TRUE(has(html, "data-best=\"GT.DifferenceThreshold=0.005, GT.MaxDist=3.0\"")) << html.substr(0, 2000);
  EXPECT_TRUE(has(html, "href=\"tau%3D0.005_dmax%3D3.0/report/index.html\""));  // '=' URL-encoded
  // The ranking evaluates every point within the largest d_max (B counts as
  // missed at d_max = 1.4); the point's own dataset_stats.json has the
  // evaluation within its d_max, as gtbuild build --reference writes it: B is
  // beyond 1.4 m, so of A (3 frames) and C (1 frame) only C is found.
  EXPECT_TRUE(has(s["ranked_by"].get<std::string>(), "within d_max = 3 m")) << s["ranked_by"];
  const json ds = json::parse(test::slurp(t / "sw/tau=0.020_dmax=1.4/dataset_stats.json"));
  EXPECT_EQ(ds["quality"]["corpus"]["summary"]["instances"], 4) << ds["quality"].dump();
  EXPECT_NEAR(ds["quality"]["corpus"]["summary"]["mean_iou"].get<double>(), 1.0 / 4.0, 1e-9) << ds["quality"].dump();
}

TEST(Sweep, WithoutAReferenceTheDocumentedOrder) {
  TempDir t;
  make_dataset(t / "data");
  const RunResult r = run_gtbuild("sweep " + q(t / "data") + " --out " + q(t / "sw") +
                                  " --set GT.minConnectedComponentSize=50 --grid GT.DifferenceThreshold=0.005,0.020"
                                  " --grid GT.MaxDist=1.4,3.0 -q");
  EXPECT_EQ(r.status, 0) << r.output;  // since issue 18 no point fails the bumped sequence (the motion check
                                       // judges against the noise model): the ranking is by objects found
  const json s = summary(t / "sw");
  ASSERT_EQ(s["points"].size(), 4u);
  // The documented order: fewer failed, more complete, more objects found, then the grid order.
  std::vector<std::string> names;
  for (const auto& p : s["points"]) names.push_back(p["name"]);
  const std::vector<std::string> grid{"tau=0.005_dmax=1.4", "tau=0.005_dmax=3.0", "tau=0.020_dmax=1.4",
                                      "tau=0.020_dmax=3.0"};
  auto grid_index = [&](const std::string& n) { return std::find(grid.begin(), grid.end(), n) - grid.begin(); };
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(s["points"][i]["sequences_complete"], 3) << names[i];
  for (std::size_t i = 0; i + 1 < 4; ++i) {
    const int a = s["points"][i]["objects_found"], b = s["points"][i + 1]["objects_found"];
    EXPECT_GE(a, b) << names[i] << " before " << names[i + 1];
    if (a == b) {
      EXPECT_LT(grid_index(names[i]), grid_index(names[i + 1])) << names[i] << " before " << names[i + 1];
    }
  }
  // The grid matters: τ = 5 mm finds box A's small changes that τ = 20 mm does not.
  EXPECT_GT(s["points"][0]["objects_found"].get<int>(), s["points"][3]["objects_found"].get<int>());
  EXPECT_TRUE(s["points"][0]["mean_iou"].is_null());
  EXPECT_TRUE(has(s["ranked_by"].get<std::string>(), "no reference"));
}

}  // namespace
}  // namespace gtbuild
