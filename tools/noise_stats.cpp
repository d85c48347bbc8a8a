// noise_stats: the frame-difference statistics of static scenes, per depth
// band, that calibrate gtbuild's noise model (include/gtbuild/core/noise.hpp,
// docs/noise.md). It reproduces the table of
// shared/data/kinect-static-pairs/README.md:
//
//   noise_stats [--bands 0.6,0.8,1.0,1.2,1.5] [--step 2.85e-3] PAIR...
//   noise_stats --synth N [--seed S] [--noise kinect|gaussian] [--filtered]
//   noise_stats --labels OUT PAIR...     what a build OUT of the pairs labelled the marked pixels with
//
// A PAIR is a directory with depth/0000.png and depth/0001.png (16-bit, the
// depth_scale of PAIR/camera.json, default 0.001 m) and background.png (8-bit,
// 255 = a pixel of the static background in both frames; without it only the
// undefined pixels near depth edges are counted). The pairs are pooled.
// Also printed: the least-squares fit σ(d) = σ_0 + s·q(z) (the Noise.SigmaFloor
// and Noise.SigmaSteps items) and, per pair, σ over all bands, and the share of
// undefined pixels near depth edges (radius 2 px, 5 cm) of every frame.
// --synth N: the same statistics of N static pairs of the synthetic sensor
// (table scenes of `gtbuild synth`; --filtered: of its burst means).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/core/components.hpp"
#include "gtbuild/core/noise.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/synth/synth.hpp"

namespace fs = std::filesystem;
using namespace gtbuild;

namespace {

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr,
               "noise_stats: %s\nusage: noise_stats [--bands Z0,Z1,...] [--step C_Q] PAIR...\n"
               "  PAIR: a directory with depth/0000.png, depth/0001.png and background.png\n",
               why.c_str());
  std::exit(2);
}

std::vector<double> parse_list(const std::string& s) {
  std::vector<double> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0') usage("--bands: '" + item + "' is not a number");
    out.push_back(v);
  }
  return out;
}

Mask read_mask(const fs::path& file) {
  const Bytes bytes = read_file(file);
  const cv::Mat m = cv::imdecode(
      cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<std::uint8_t*>(bytes.data())), cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw InputError(file.string(), "not a readable 8-bit image");
  Mask out(m.cols, m.rows, 0);
  for (int v = 0; v < m.rows; ++v)
    for (int u = 0; u < m.cols; ++u) out(u, v) = m.at<std::uint8_t>(v, u) == 255 ? 1 : 0;
  return out;
}

struct Pair {
  std::string name;
  DepthImage first, second;
  Mask background;
};

Pair read_pair(const fs::path& dir) {
  double scale = 0.001;
  if (fs::exists(dir / "camera.json"))
    scale = parse_camera_json(read_text_file(dir / "camera.json"), (dir / "camera.json").string()).depth_scale;
  Pair p;
  p.name = (dir.filename().empty() ? dir.parent_path() : dir).filename().string();
  const fs::path f0 = dir / "depth" / "0000.png", f1 = dir / "depth" / "0001.png";
  p.first = decode_depth_png(read_file(f0), scale, f0.string());
  p.second = decode_depth_png(read_file(f1), scale, f1.string());
  // Without background.png (e.g. kinect-moved/png): no pixel is marked, only
  // the undefined pixels near depth edges are counted.
  p.background = fs::exists(dir / "background.png") ? read_mask(dir / "background.png")
                                                    : Mask(p.first.width(), p.first.height(), 0);
  if (!p.first.same_size(p.second) || !p.first.same_size(p.background))
    throw InputError(dir.string(), "the two frames and background.png differ in size");
  return p;
}

/// How outliers (|d| > 1.5 steps) clump: the share of them whose right
/// neighbour (marked, defined in both frames) is one too, and the largest
/// 8-connected component of outliers.
struct Clumping {
  double neighbour_share = 0.0;
  std::int64_t largest = 0;
};

Clumping clumping(const Pair& p, double c_q) {
  const int w = p.first.width(), h = p.first.height();
  Mask out(w, h, 0), usable(w, h, 0);
  for (std::size_t i = 0; i < p.first.size(); ++i) {
    const float z = p.first[i], z1 = p.second[i];
    if (!p.background[i] || !(z > 0.0f) || !(z1 > 0.0f)) continue;
    usable[i] = 1;
    out[i] = std::abs(static_cast<double>(z1) - z) > 1.5 * c_q * z * z;
  }
  std::int64_t pairs = 0, both = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u + 1 < w; ++u)
      if (out(u, v) && usable(u + 1, v)) ++pairs, both += out(u + 1, v);
  Clumping c;
  c.neighbour_share = pairs > 0 ? static_cast<double>(both) / static_cast<double>(pairs) : 0.0;
  const Components cc = connected_components(out, 8);
  for (std::int64_t s : cc.sizes) c.largest = std::max(c.largest, s);
  return c;
}

/// The marked pixels whose difference is significant under the default noise
/// model (|d| > max(τ_GT 10 mm, k·σ(z))), and the largest 8-connected component
/// of them, nearer and farther apart.
struct Significant {
  std::int64_t nearer = 0, farther = 0, largest_nearer = 0, largest_farther = 0;
};

Significant significant(const Pair& p) {
  const NoiseModel noise(NoiseConfig{}, 0.010, 0.0);
  const int w = p.first.width(), h = p.first.height();
  Mask nearer(w, h, 0), farther(w, h, 0);
  Significant s;
  for (std::size_t i = 0; i < p.first.size(); ++i) {
    const float z = p.first[i], z1 = p.second[i];
    if (!p.background[i] || !(z > 0.0f) || !(z1 > 0.0f)) continue;
    const double d = static_cast<double>(z1) - z, t = noise.significant(z, z1);
    if (d > t) farther[i] = 1, ++s.farther;
    if (-d > t) nearer[i] = 1, ++s.nearer;
  }
  for (std::int64_t n : connected_components(nearer, 8).sizes) s.largest_nearer = std::max(s.largest_nearer, n);
  for (std::int64_t n : connected_components(farther, 8).sizes) s.largest_farther = std::max(s.largest_farther, n);
  return s;
}

void print_table(const std::vector<NoiseBand>& bands) {
  std::printf(
      "| z | pixels | σ(d) | p99 abs(d) | p99.9 abs(d) | d exactly 0 | abs(d) > 1.5 disparity steps | > 3 steps |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const NoiseBand& b : bands) {
    std::printf("| %.1f–%.1f m | %lld | %.2f mm | %.0f mm | %.0f mm | %.1f%% | %.2f%% | %.2f%% |\n", b.z_min, b.z_max,
                static_cast<long long>(b.pixels), b.sigma * 1e3, b.p99 * 1e3, b.p999 * 1e3, 100.0 * b.exact_share,
                100.0 * b.beyond_1_5_steps, 100.0 * b.beyond_3_steps);
  }
}

/// N static pairs of the synthetic sensor (synth::static_pair): table scenes of
/// `gtbuild synth` (seed `seed`, noise `profile`, 3 objects).
std::vector<Pair> synthetic_pairs(int n, std::uint64_t seed, synth::NoiseProfile profile, bool filtered) {
  synth::SynthConfig c;
  c.seed = seed;
  c.sequences = n;
  c.objects_min = c.objects_max = 3;
  c.sensor = synth::sensor_model(profile);
  std::vector<Pair> out;
  for (synth::SequencePlan plan : synth::plan_corpus(c)) {
    plan.type = synth::SceneType::kTable;
    synth::StaticPair sp = synth::static_pair(c, plan, filtered);
    out.push_back(
        {"synth-" + std::to_string(plan.index), std::move(sp.first), std::move(sp.second), std::move(sp.background)});
  }
  return out;
}

/// The marked pixels of every pair in frame 0001 of a build: kept 1, to 0, to an object.
void report_labels(const std::vector<Pair>& pairs, const fs::path& out) {
  std::printf("| pair | marked pixels | kept as background | to 0 | to an object |\n|---|---:|---:|---:|---:|\n");
  for (const Pair& p : pairs) {
    const fs::path file = out / p.name / "labels" / "0001.png";
    const LabelImage s = decode_label_png(read_file(file), file.string());
    std::int64_t marked = 0, kept = 0, none = 0, object = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (!p.background[i]) continue;
      ++marked;
      if (s[i] == kLabelBackground)
        ++kept;
      else if (s[i] == kLabelNone)
        ++none;
      else
        ++object;
    }
    const double m = static_cast<double>(std::max<std::int64_t>(1, marked));
    std::printf("| %s | %lld | %.3f%% | %.3f%% | %.3f%% |\n", p.name.c_str(), static_cast<long long>(marked),
                100.0 * kept / m, 100.0 * none / m, 100.0 * object / m);
  }
}

void report(const std::vector<Pair>& pairs, const std::vector<double>& edges, double step) {
  NoiseStatistics all(edges, step);
  std::vector<std::string> per_pair, per_pair_significant;
  std::int64_t near = 0, undefined = 0;
  for (const Pair& p : pairs) {
    all.add(p.first, p.second, p.background);
    NoiseStatistics one({edges.front(), edges.back()}, step), banded(edges, step);
    one.add(p.first, p.second, p.background);
    banded.add(p.first, p.second, p.background);
    const NoiseBand b = one.bands().front();
    double outliers = 0.0;  // > 1.5 steps, each band at its own step
    for (const NoiseBand& x : banded.bands()) outliers += x.beyond_1_5_steps * static_cast<double>(x.pixels);
    outliers /= std::max<double>(1.0, static_cast<double>(b.pixels));
    std::int64_t n = 0, u = 0;
    for (const DepthImage* f : {&p.first, &p.second}) {
      const auto [fn, fu] = edge_dropouts(*f, 2, 0.05);
      n += fn, u += fu;
    }
    near += n, undefined += u;
    const Clumping c = clumping(p, step);
    const Significant sig = significant(p);
    char sline[256];
    std::snprintf(sline, sizeof sline, "| %s | %lld | %lld (largest %lld px) | %lld (largest %lld px) |",
                  p.name.c_str(), static_cast<long long>(b.pixels), static_cast<long long>(sig.nearer),
                  static_cast<long long>(sig.largest_nearer), static_cast<long long>(sig.farther),
                  static_cast<long long>(sig.largest_farther));
    per_pair_significant.push_back(sline);
    char line[320];
    std::snprintf(line, sizeof line, "| %s | %lld | %.2f mm | %.0f mm | %.1f%% | %.2f%% | %.1f%% | %.1f%% | %lld px |",
                  p.name.c_str(), static_cast<long long>(b.pixels), b.sigma * 1e3, b.p999 * 1e3, 100.0 * b.exact_share,
                  100.0 * outliers, n > 0 ? 100.0 * static_cast<double>(u) / static_cast<double>(n) : 0.0,
                  100.0 * c.neighbour_share, static_cast<long long>(c.largest));
    per_pair.push_back(line);
  }
  std::printf(
      "Frame differences d = frame 1 − frame 0 on the marked pixels of %zu pair(s), by depth z of frame 0\n"
      "(one disparity step q(z) = %.3g·z² m, counted at the band's middle depth):\n\n",
      pairs.size(), step);
  print_table(all.bands());
  const auto [s0, s] = all.fit_sigma();
  std::printf("\nFit σ(d) ≈ σ_0 + s·q(z): σ_0 = %.2e m, s = %.3f steps (Noise.SigmaFloor, Noise.SigmaSteps)\n", s0, s);
  std::printf(
      "\n| pair | pixels %.1f–%.1f m | σ(d) | p99.9 abs(d) | d exactly 0 | outliers (> 1.5 steps) | "
      "undefined near depth edges | outlier's right neighbour an outlier | largest outlier component |\n",
      edges.front(), edges.back());
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const std::string& l : per_pair) std::printf("%s\n", l.c_str());
  const NoiseConfig def;
  std::printf(
      "\nSignificant differences under the default noise model (|d| > max(10 mm, %.0f·σ(z)), "
      "σ(z) = %.2g + %.3g·z² m):\n\n| pair | marked pixels | nearer | farther |\n|---|---:|---:|---:|\n",
      def.significant_sigmas, def.sigma_floor, def.sigma_steps * def.disparity_step);
  for (const std::string& l : per_pair_significant) std::printf("%s\n", l.c_str());
  std::printf(
      "\nUndefined near depth edges (both frames of every pair; 5x5 window spanning > 5 cm): %.1f%% of %lld px\n",
      near > 0 ? 100.0 * static_cast<double>(undefined) / static_cast<double>(near) : 0.0,
      static_cast<long long>(near));
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> edges{0.6, 0.8, 1.0, 1.2, 1.5};
  double step = NoiseConfig{}.disparity_step;
  std::vector<fs::path> dirs;
  int synthetic = 0;
  std::uint64_t seed = 1;
  std::string noise = "kinect";
  bool filtered = false;
  std::string labels;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--bands" && i + 1 < argc) {
      edges = parse_list(argv[++i]);
    } else if (a == "--step" && i + 1 < argc) {
      step = std::strtod(argv[++i], nullptr);
    } else if (a == "--synth" && i + 1 < argc) {
      synthetic = std::atoi(argv[++i]);
      if (synthetic < 1) usage("--synth needs a number of pairs >= 1");
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--noise" && i + 1 < argc) {
      noise = argv[++i];
    } else if (a == "--labels" && i + 1 < argc) {
      labels = argv[++i];
    } else if (a == "--filtered") {
      filtered = true;
    } else if (a == "-h" || a == "--help") {
      usage("help");
    } else if (!a.empty() && a[0] == '-') {
      usage("unknown option " + a);
    } else {
      dirs.emplace_back(a);
    }
  }
  if (dirs.empty() && synthetic == 0) usage("no PAIR given");
  try {
    std::vector<Pair> pairs;
    for (const fs::path& d : dirs) pairs.push_back(read_pair(d));
    if (synthetic > 0) {
      const std::vector<Pair> s = synthetic_pairs(synthetic, seed, synth::parse_noise_profile(noise), filtered);
      pairs.insert(pairs.end(), s.begin(), s.end());
    }
    if (!labels.empty())
      report_labels(pairs, labels);
    else
      report(pairs, edges, step);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "noise_stats: %s\n", e.what());
    return 1;
  }
  return 0;
}
