// vote_analysis: where the pixels of a newly placed object go, and what the
// clusters that hold the lost ones are made of (issue 18 item 6: why cluster
// voting adds nothing over the per-pixel path).
//
//   vote_analysis REFDIR OUTDIR
//
// OUTDIR is a build with Output.Clusters=true (clusters/<stem>.png), REFDIR its
// reference (gtbuild synth). For every frame k >= 2 and the object placed in
// it (label k), over its reference pixels within the build's clustering:
//   - labelled k (found) or not (lost);
//   - the cluster of each pixel: its reference composition (share of
//     background among its pixels with a reference label >= 1) and whether it
//     voted (all its pixels labelled k) -- a cluster holding >= 50% background
//     "holds the support".
// Prints the totals as a markdown table.
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"

namespace fs = std::filesystem;
using namespace gtbuild;

namespace {

struct Totals {
  std::int64_t object = 0;            // object k's reference pixels in a cluster
  std::int64_t found = 0;             // labelled k
  std::int64_t lost_support = 0;      // lost, in a cluster with >= 50% background
  std::int64_t lost_mixed = 0;        // lost, in a cluster with 10-50% background
  std::int64_t lost_object = 0;       // lost, in a cluster with < 10% background
  std::int64_t found_in_mixed = 0;    // labelled k in a cluster with >= 10% background
  std::int64_t background_taken = 0;  // background pixels labelled k
  std::int64_t frames = 0;
};

void analyse(const fs::path& ref_seq, const fs::path& out_seq, Totals& t) {
  for (const auto& e : fs::directory_iterator(out_seq / "clusters")) {
    const std::string stem = e.path().stem().string();
    const int k = std::stoi(stem) + 1;
    if (k < 2) continue;
    const fs::path rf = ref_seq / (stem + ".png"), lf = out_seq / "labels" / (stem + ".png");
    if (!fs::exists(rf) || !fs::exists(lf)) continue;
    const LabelImage ref = decode_label_png(read_file(rf), rf.string());
    const LabelImage lab = decode_label_png(read_file(lf), lf.string());
    const Image<std::int32_t> ids = decode_cluster_png(read_file(e.path()), e.path().string());
    std::map<std::int32_t, std::pair<std::int64_t, std::int64_t>> comp;  // id -> (ref >= 1, background)
    for (std::size_t i = 0; i < ref.size(); ++i) {
      if (ids[i] < 0 || ref[i] == 0) continue;
      auto& c = comp[ids[i]];
      ++c.first;
      if (ref[i] == kLabelBackground) ++c.second;
    }
    ++t.frames;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      if (ids[i] < 0) continue;
      if (ref[i] == kLabelBackground && lab[i] == k) ++t.background_taken;
      if (ref[i] != k) continue;
      const auto& c = comp[ids[i]];
      const double bg = c.first > 0 ? static_cast<double>(c.second) / static_cast<double>(c.first) : 0.0;
      ++t.object;
      if (lab[i] == k) {
        ++t.found;
        if (bg >= 0.1) ++t.found_in_mixed;
      } else if (bg >= 0.5) {
        ++t.lost_support;
      } else if (bg >= 0.1) {
        ++t.lost_mixed;
      } else {
        ++t.lost_object;
      }
    }
  }
}

void walk(const fs::path& ref, const fs::path& out, const fs::path& rel, Totals& t) {
  const fs::path o = out / rel;
  if (fs::is_directory(o / "clusters")) {
    analyse(ref / rel, o, t);
    return;
  }
  for (const auto& e : fs::directory_iterator(o))
    if (e.is_directory() && e.path().filename().string()[0] != '.') walk(ref, out, rel / e.path().filename(), t);
}

double share(std::int64_t a, std::int64_t b) { return b > 0 ? 100.0 * static_cast<double>(a) / b : 0.0; }

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: vote_analysis REFDIR OUTDIR (a build with Output.Clusters=true)\n");
    return 2;
  }
  try {
    Totals t;
    walk(argv[1], argv[2], fs::path(), t);
    const std::int64_t lost = t.object - t.found;
    std::printf(
        "| frames | object pixels (placed in the frame) | found | lost | lost in a cluster holding >= 50%% "
        "background | in one with 10-50%% | in one with < 10%% | found in a cluster with >= 10%% background | "
        "background pixels taken |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    std::printf("| %lld | %lld | %.2f%% | %.2f%% | %.2f%% | %.2f%% | %.2f%% | %.2f%% | %lld |\n",
                static_cast<long long>(t.frames), static_cast<long long>(t.object), share(t.found, t.object),
                share(lost, t.object), share(t.lost_support, t.object), share(t.lost_mixed, t.object),
                share(t.lost_object, t.object), share(t.found_in_mixed, t.object),
                static_cast<long long>(t.background_taken));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vote_analysis: %s\n", e.what());
    return 1;
  }
  return 0;
}
