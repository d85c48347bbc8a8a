// Helpers of the test suite: temporary directories, hand-made depth images and
// sequences on disk, running the real gtbuild binary.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "gtbuild/config/config_io.hpp"
#include "gtbuild/core/config.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"

namespace gtbuild::test {
namespace fs = std::filesystem;

/// A fresh directory, removed with its contents at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "gtbuild-test-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& p) const { return path_ / p; }

 private:
  fs::path path_;
};

inline DepthImage flat(int w, int h, float z) { return DepthImage(w, h, z); }

/// configs/arp3d-tr4.json: the report's values and rules (the reference behaviour).
inline Config report_config() {
  Config c;
  apply_config_file(c, std::string(GTBUILD_SOURCE_DIR) + "/configs/arp3d-tr4.json");
  return c;
}
inline LabelConfig report_rules() { return report_config().label; }

/// tests/data/handmade.json: the configuration of the hand-made scenes (the
/// report's rules with per-pixel clusters; toy objects of a few pixels).
inline std::string handmade_config_file() { return std::string(GTBUILD_SOURCE_DIR) + "/tests/data/handmade.json"; }
inline Config handmade_config() {
  Config c;
  apply_config_file(c, handmade_config_file());
  return c;
}
/// The same as command-line options.
inline std::string handmade() { return " --config '" + handmade_config_file() + "'"; }

/// Set the depth of the rectangle [u0, u1) x [v0, v1).
inline void paint(DepthImage& d, int u0, int v0, int u1, int v1, float z) {
  for (int v = v0; v < v1; ++v)
    for (int u = u0; u < u1; ++u) d(u, v) = z;
}

inline void write_depth(const fs::path& file, const DepthImage& d, double scale = 0.001) {
  write_file_atomic(file, encode_depth_png(d, scale, 1), Sync::writeback);  // test data: no fsync
}

inline void write_rgb(const fs::path& file, const RgbImage& rgb) {
  write_file_atomic(file, encode_rgb_png(rgb, 1), Sync::writeback);
}

/// Write a PNG sequence: seq/depth/0000.png, 0001.png, ...
inline void write_sequence(const fs::path& seq, const std::vector<DepthImage>& frames) {
  for (std::size_t i = 0; i < frames.size(); ++i) {
    char stem[32];
    std::snprintf(stem, sizeof stem, "%04zu", i);
    write_depth(seq / "depth" / (std::string(stem) + ".png"), frames[i]);
  }
}

inline LabelImage read_labels(const fs::path& file) { return decode_label_png(read_file(file), file.string()); }

inline std::string slurp(const fs::path& file) { return read_text_file(file); }

inline void write_text(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
}

struct RunResult {
  int status = -1;
  std::string output;  ///< stdout and stderr together
};

/// Run a shell command line; its stdout (add 2>&1 for stderr too) and exit status.
inline RunResult run_command(const std::string& cmd) {
  RunResult r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

/// Run the gtbuild binary with extra environment assignments ("A=1 B=2").
inline RunResult run_gtbuild_env(const std::string& env, const std::string& args) {
  return run_command("env " + env + " '" + std::string(GTBUILD_BINARY) + "' " + args + " 2>&1");
}

/// `p` quoted for the shell command lines of run_gtbuild.
inline std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

/// Run the gtbuild binary of this build with `args` (a shell word list).
inline RunResult run_gtbuild(const std::string& args) { return run_gtbuild_env("", args); }

/// Count pixels of `labels` equal to `value`.
/// A label image as rows of digits ('0' + label): readable when a test fails.
inline std::vector<std::string> label_rows(const LabelImage& l) {
  std::vector<std::string> rows;
  for (int v = 0; v < l.height(); ++v) {
    std::string r;
    for (int u = 0; u < l.width(); ++u) r += static_cast<char>('0' + l(u, v));
    rows.push_back(r);
  }
  return rows;
}

inline std::int64_t count(const LabelImage& labels, std::uint16_t value) {
  std::int64_t n = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) n += labels[i] == value;
  return n;
}

}  // namespace gtbuild::test
