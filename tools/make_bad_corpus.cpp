// make_bad_corpus: writes the committed corpus of bad datasets (tests/data/bad,
// docs/errors.md) and the seed corpus of the fuzz targets (fuzz/corpus).
// Deterministic: the same program writes byte-identical files, so the
// committed trees can be checked against a fresh run (test BadInput.CorpusIsReproducible).
//
//   make_bad_corpus --bad DIR     one directory per case: data/ (a dataset) + expected.json
//   make_bad_corpus --seeds DIR   DIR/<target>/<seed> for every fuzz target
//
// A case's expected.json says how to run it and what must come out:
//   args        gtbuild's arguments; @DATA = the case's data/ (copied to a scratch
//               directory first), @OUT = a fresh output directory, @CASE = the case directory
//   setup       what git cannot hold, made in the copy before the run:
//               {"op": "fifo" | "mkdir" | "symlink" | "remove", "path": ..., "target": ...},
//               {"op": "rename_latin1", "path": ..., "target": name whose code points < 256 become single bytes}
//   before      "build": build once successfully before the run, then apply out_setup to @OUT
//   exit        the exit status (docs/errors.md)
//   errors      [{"sequence", "file", "reason"}]: each an "gtbuild: error:" line naming
//               the sequence, the file (@DATA/... or @OUT/...) and containing the reason
//   warnings    [{"file", "reason"}]: "gtbuild: warning:" lines
//   built       sequences whose output must be complete
//   failed      sequences that must have no output at all
//   nothing_done  exit 2: the output directory must not even be created
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "gtbuild/core/image.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
using gtbuild::Bytes;
using gtbuild::DepthImage;
using gtbuild::LabelImage;
using gtbuild::RgbImage;

namespace {

constexpr int kW = 16, kH = 12;

// ------------------------------------------------------------------ bytes

void put(const fs::path& file, const Bytes& b) { gtbuild::write_file_atomic(file, b); }
void put(const fs::path& file, const std::string& s) { gtbuild::write_file_atomic(file, s); }

Bytes to_bytes(const std::string& s) { return Bytes(s.begin(), s.end()); }

std::uint32_t crc32(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return c ^ 0xFFFFFFFFu;
}

void be32(Bytes& b, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<std::uint8_t>(v >> s));
}

/// A PNG that is only a signature, an IHDR chunk (with its CRC) and IEND: the
/// header says width x height, there is no image data.
Bytes png_header_only(std::uint32_t width, std::uint32_t height, int bit_depth, int colour_type) {
  Bytes b = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  auto chunk = [&](const char* type, const Bytes& data) {
    be32(b, static_cast<std::uint32_t>(data.size()));
    Bytes t(type, type + 4);
    t.insert(t.end(), data.begin(), data.end());
    b.insert(b.end(), t.begin(), t.end());
    be32(b, crc32(t.data(), t.size()));
  };
  Bytes ihdr;
  be32(ihdr, width);
  be32(ihdr, height);
  ihdr.push_back(static_cast<std::uint8_t>(bit_depth));
  ihdr.push_back(static_cast<std::uint8_t>(colour_type));
  ihdr.push_back(0);
  ihdr.push_back(0);
  ihdr.push_back(0);
  chunk("IHDR", ihdr);
  chunk("IEND", {});
  return b;
}

Bytes imencode(const cv::Mat& m, const char* ext) {
  std::vector<uchar> buf;
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 1};
  if (!cv::imencode(ext, m, buf, params)) throw std::runtime_error(std::string("cannot encode ") + ext);
  return Bytes(buf.begin(), buf.end());
}

// ------------------------------------------------------------------ images

/// Frame i of the good sequence: a flat table at 1 m, object j (j < i) a box nearer.
DepthImage scene(int i, int w = kW, int h = kH) {
  DepthImage d(w, h, 1.0f);
  auto box = [&](int u0, int v0, int u1, int v1, float z) {
    for (int v = v0; v < std::min(v1, h); ++v)
      for (int u = u0; u < std::min(u1, w); ++u) d(u, v) = z;
  };
  if (i >= 1) box(2, 3, 7, 9, 0.90f);
  if (i >= 2) box(9, 2, 14, 7, 0.85f);
  if (i >= 3) box(5, 8, 12, 11, 0.88f);
  return d;
}

Bytes depth_png(const DepthImage& d) { return gtbuild::encode_depth_png(d, 0.001, 1); }

RgbImage colour(int w = kW, int h = kH) {
  RgbImage c(w, h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) c(u, v) = {static_cast<std::uint8_t>(16 * u), static_cast<std::uint8_t>(20 * v), 128};
  return c;
}

std::string stem(int i) {
  char s[16];
  std::snprintf(s, sizeof s, "%04d", i);
  return s;
}

/// A sequence that builds: `frames` depth PNGs (+ rgb/ when asked).
void good_sequence(const fs::path& dir, int frames = 3, bool rgb = false) {
  for (int i = 0; i < frames; ++i) {
    put(dir / "depth" / (stem(i) + ".png"), depth_png(scene(i)));
    if (rgb) put(dir / "rgb" / (stem(i) + ".png"), gtbuild::encode_rgb_png(colour(), 1));
  }
}

/// An organized ASCII PCD of a scene frame (metres, x y z).
std::string pcd_ascii(const DepthImage& d, int height_field) {
  std::string s =
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
      "COUNT 1 1 1\nWIDTH " +
      std::to_string(d.width() * d.height() / height_field) + "\nHEIGHT " + std::to_string(height_field) +
      "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(d.size()) + "\nDATA ascii\n";
  for (int v = 0; v < d.height(); ++v)
    for (int u = 0; u < d.width(); ++u) {
      const float z = d(u, v);
      char line[96];
      std::snprintf(line, sizeof line, "%.6f %.6f %.6f\n", (u - 7.5) * z / 525.0, (v - 5.5) * z / 525.0, z);
      s += line;
    }
  return s;
}

// ------------------------------------------------------------------ cases

struct Corpus {
  fs::path root;

  /// Start case `name`: returns its data/ directory; `e` is its expected.json.
  fs::path data(const std::string& name) const { return root / name / "data"; }
  void expect(const std::string& name, json e) const {
    if (!e.contains("args")) e["args"] = {"build", "@DATA", "--out", "@OUT", "--set", "GT.minConnectedComponentSize=4"};
    // Fixed key order in the file: what, args, setup, before, out_setup, exit, errors, warnings, built, failed.
    json out;
    for (const char* k : {"what", "args", "setup", "before", "out_setup", "exit", "errors", "warnings", "built",
                          "failed", "nothing_done"})
      if (e.contains(k)) out[k] = e[k];
    put(root / name / "expected.json", out.dump(2) + "\n");
  }
};

json err(const std::string& sequence, const std::string& file, const std::string& reason) {
  return json{{"sequence", sequence}, {"file", file}, {"reason", reason}};
}

void truncated_png(const Corpus& c) {
  const fs::path d = c.data("truncated-png");
  good_sequence(d / "good");
  good_sequence(d / "truncated-data");
  good_sequence(d / "truncated-header");
  const Bytes full = depth_png(scene(1));
  put(d / "truncated-data" / "depth" / "0001.png", Bytes(full.begin(), full.begin() + full.size() / 2));
  put(d / "truncated-header" / "depth" / "0001.png", Bytes(full.begin(), full.begin() + 20));
  c.expect("truncated-png",
           {{"what", "a depth PNG cut in the middle of its image data, and one cut inside its header"},
            {"exit", 1},
            {"errors",
             {err("truncated-data", "@DATA/truncated-data/depth/0001.png", "corrupt or truncated png"),
              err("truncated-header", "@DATA/truncated-header/depth/0001.png", "truncated PNG (20 bytes)")}},
            {"built", {"good"}},
            {"failed", {"truncated-data", "truncated-header"}}});
}

void wrong_format(const Corpus& c) {
  const fs::path d = c.data("wrong-format");
  good_sequence(d / "good");
  const char* seqs[] = {"depth-8bit",         "depth-3-channels", "depth-jpeg",
                        "depth-not-an-image", "depth-empty",      "rgb-16bit"};
  for (const char* s : seqs) good_sequence(d / s);
  cv::Mat grey8(kH, kW, CV_8UC1, cv::Scalar(100));
  cv::Mat rgb16(kH, kW, CV_16UC3, cv::Scalar(1000, 1000, 1000));
  put(d / "depth-8bit" / "depth" / "0001.png", imencode(grey8, ".png"));
  put(d / "depth-3-channels" / "depth" / "0001.png", imencode(rgb16, ".png"));
  put(d / "depth-jpeg" / "depth" / "0001.png", gtbuild::encode_rgb_jpeg(colour(), 90));
  put(d / "depth-not-an-image" / "depth" / "0001.png", std::string("depth in millimetres, one per line\n"));
  put(d / "depth-empty" / "depth" / "0001.png", std::string());
  good_sequence(d / "rgb-16bit", 3, true);
  put(d / "rgb-16bit" / "rgb" / "0002.png", imencode(rgb16, ".png"));
  c.expect(
      "wrong-format",
      {{"what", "depth PNGs of the wrong bit depth, channel count or format; a 16-bit colour image"},
       {"exit", 1},
       {"errors",
        {err("depth-8bit", "@DATA/depth-8bit/depth/0001.png", "depth must be 16-bit, got 8-bit"),
         err("depth-3-channels", "@DATA/depth-3-channels/depth/0001.png",
             "depth must have one channel, got 3 channels"),
         err("depth-jpeg", "@DATA/depth-jpeg/depth/0001.png", "depth must be a PNG, got jpeg"),
         err("depth-not-an-image", "@DATA/depth-not-an-image/depth/0001.png", "not a PNG, JPEG or TIFF file"),
         err("depth-empty", "@DATA/depth-empty/depth/0001.png", "empty file"),
         err("rgb-16bit", "@DATA/rgb-16bit/rgb/0002.png", "colour image must be 8-bit, got 16-bit")}},
       {"built", {"good"}},
       {"failed", {"depth-8bit", "depth-3-channels", "depth-jpeg", "depth-not-an-image", "depth-empty", "rgb-16bit"}}});
}

void header_size(const Corpus& c) {
  const fs::path d = c.data("header-size");
  good_sequence(d / "good");
  good_sequence(d / "zero");
  good_sequence(d / "huge");
  good_sequence(d / "huge-rgb", 3, true);
  put(d / "zero" / "depth" / "0001.png", png_header_only(0, 0, 16, 0));
  put(d / "huge" / "depth" / "0001.png", png_header_only(100000, 100000, 16, 0));
  put(d / "huge-rgb" / "rgb" / "0001.png", png_header_only(100000, 100000, 8, 2));
  c.expect(
      "header-size",
      {{"what", "PNG headers of 0x0 and 100000x100000 pixels: refused before any allocation (kMaxImageSide)"},
       {"exit", 1},
       {"errors",
        {err("zero", "@DATA/zero/depth/0001.png", "image has no pixels (0x0)"),
         err("huge", "@DATA/huge/depth/0001.png", "image of 100000x100000 pixels exceeds the limit of 16384 per side"),
         err("huge-rgb", "@DATA/huge-rgb/rgb/0001.png",
             "image of 100000x100000 pixels exceeds the limit of 16384 per side")}},
       {"built", {"good"}},
       {"failed", {"zero", "huge", "huge-rgb"}}});
}

void frame_sizes(const Corpus& c) {
  const fs::path d = c.data("frame-sizes");
  good_sequence(d / "good");
  good_sequence(d / "depth-size");
  put(d / "depth-size" / "depth" / "0002.png", depth_png(scene(2, kW + 4, kH)));
  good_sequence(d / "rgb-size", 3, true);
  put(d / "rgb-size" / "rgb" / "0001.png", gtbuild::encode_rgb_png(colour(kW / 2, kH / 2), 1));
  // A raw burst whose samples differ in size.
  const fs::path raw = d / "raw-size";
  good_sequence(raw);
  for (int i = 0; i < 3; ++i)
    for (int n = 0; n < 3; ++n)
      put(raw / "raw" / stem(i) / (stem(n) + ".png"), depth_png(scene(i, (i == 1 && n == 2) ? kW - 2 : kW, kH)));
  c.expect("frame-sizes",
           {{"what", "frames of different sizes: a depth frame, a colour image, a sample of a raw burst"},
            {"exit", 1},
            {"errors",
             {err("depth-size", "@DATA/depth-size/depth/0002.png", "size 20x12 differs from frame 0001's 16x12"),
              err("rgb-size", "@DATA/rgb-size/rgb/0001.png", "size 8x6 differs from the depth's 16x12"),
              err("raw-size", "@DATA/raw-size/raw/0001/0002.png",
                  "raw frame size differs from 0000.png of the same burst")}},
            {"built", {"good"}},
            {"failed", {"depth-size", "rgb-size", "raw-size"}}});
}

void missing_frames(const Corpus& c) {
  const fs::path d = c.data("missing-frames");
  good_sequence(d / "good");
  // filtered/ without one of the frames of depth/.
  good_sequence(d / "filtered-missing");
  for (int i : {0, 2}) put(d / "filtered-missing" / "filtered" / (stem(i) + ".png"), depth_png(scene(i)));
  // filtered/ with a frame that depth/ lacks: the depth frame is missing.
  good_sequence(d / "depth-missing");
  for (int i = 0; i < 4; ++i) put(d / "depth-missing" / "filtered" / (stem(i) + ".png"), depth_png(scene(i)));
  // raw/ without the burst of one frame.
  good_sequence(d / "raw-missing");
  for (int i : {0, 1})
    for (int n = 0; n < 2; ++n) put(d / "raw-missing" / "raw" / stem(i) / (stem(n) + ".png"), depth_png(scene(i)));
  // rgb/ without one frame.
  good_sequence(d / "rgb-missing", 3, true);
  fs::remove(d / "rgb-missing" / "rgb" / "0001.png");
  // depth/ holds no frame at all (an empty directory: made by setup, git keeps no empty directories).
  c.expect(
      "missing-frames",
      {{"what", "a frame missing from filtered/, raw/ or rgb/, a filtered frame without depth, an empty depth/"},
       {"setup", {{{"op", "mkdir"}, {"path", "empty-depth/depth"}}}},
       {"exit", 1},
       {"errors",
        {err("filtered-missing", "@DATA/filtered-missing/filtered/0001.png", "missing (filtered/ lacks this frame)"),
         err("depth-missing", "@DATA/depth-missing/filtered/0003.png", "has no depth frame depth/0003.*"),
         err("raw-missing", "@DATA/raw-missing/raw/0002", "missing burst (raw/ lacks this frame)"),
         err("rgb-missing", "@DATA/rgb-missing/rgb/0001.png", "missing (rgb/ lacks this frame)"),
         err("empty-depth", "@DATA/empty-depth/depth", "no depth frames (depth/<stem>.png or .tif)")}},
       {"built", {"good"}},
       {"failed", {"filtered-missing", "depth-missing", "raw-missing", "rgb-missing", "empty-depth"}}});
}

void rgb_without_depth(const Corpus& c) {
  const fs::path d = c.data("rgb-without-depth");
  good_sequence(d / "good", 3, true);
  good_sequence(d / "bad", 3, true);
  put(d / "bad" / "rgb" / "0003.png", gtbuild::encode_rgb_png(colour(), 1));
  c.expect("rgb-without-depth",
           {{"what", "a colour image whose frame has no depth image"},
            {"exit", 1},
            {"errors", {err("bad", "@DATA/bad/rgb/0003.png", "has no depth frame depth/0003.*")}},
            {"built", {"good"}},
            {"failed", {"bad"}}});
}

void symlink_loop(const Corpus& c) {
  {
    const fs::path d = c.data("symlink-loop-dir");
    good_sequence(d / "good");
    good_sequence(d / "group" / "seq");
    c.expect(
        "symlink-loop-dir",
        {{"what", "a directory symbolic link back to its parent: walked once, the loop is a warning"},
         {"setup", {{{"op", "symlink"}, {"path", "group/loop"}, {"target", ".."}}}},
         {"exit", 0},
         {"warnings",
          {{{"file", "@DATA/group/loop"}, {"reason", "directory already visited (symbolic link loop?), skipped"}}}},
         {"built", {"good", "group/seq"}}});
  }
  {
    const fs::path d = c.data("symlink-loop-frame");
    good_sequence(d / "good");
    good_sequence(d / "bad");
    c.expect("symlink-loop-frame",
             {{"what", "a depth frame that is a symbolic link to itself"},
              {"setup",
               {{{"op", "remove"}, {"path", "bad/depth/0002.png"}},
                {{"op", "symlink"}, {"path", "bad/depth/0002.png"}, {"target", "0002.png"}}}},
              {"exit", 1},
              {"errors", {err("bad", "@DATA/bad/depth/0002.png", "Too many levels of symbolic links")}},
              {"built", {"good"}},
              {"failed", {"bad"}}});
  }
}

void unreadable(const Corpus& c) {
  // Tests run as root: chmod 000 would not stop a read. These are unreadable for everyone.
  const fs::path d = c.data("unreadable");
  good_sequence(d / "good");
  for (const char* s : {"fifo-frame", "dir-frame", "dangling-frame", "fifo-camera", "dir-camera", "fifo-edits"})
    good_sequence(d / s);
  c.expect(
      "unreadable",
      {{"what",
        "files that cannot be read even by root: a FIFO (would block a reader forever), a directory and a dangling "
        "symbolic link where a frame, camera.json or edits.json is expected"},
       {"setup",
        {{{"op", "remove"}, {"path", "fifo-frame/depth/0001.png"}},
         {{"op", "fifo"}, {"path", "fifo-frame/depth/0001.png"}},
         {{"op", "remove"}, {"path", "dir-frame/depth/0001.png"}},
         {{"op", "mkdir"}, {"path", "dir-frame/depth/0001.png"}},
         {{"op", "remove"}, {"path", "dangling-frame/depth/0001.png"}},
         {{"op", "symlink"}, {"path", "dangling-frame/depth/0001.png"}, {"target", "/nonexistent/0001.png"}},
         {{"op", "fifo"}, {"path", "fifo-camera/camera.json"}},
         {{"op", "mkdir"}, {"path", "dir-camera/camera.json"}},
         {{"op", "fifo"}, {"path", "fifo-edits/edits.json"}}}},
       {"exit", 1},
       {"errors",
        {err("fifo-frame", "@DATA/fifo-frame/depth/0001.png", "not a regular file (a FIFO)"),
         err("dir-frame", "@DATA/dir-frame/depth/0001.png", "not a regular file (a directory)"),
         err("dangling-frame", "@DATA/dangling-frame/depth/0001.png", "broken symbolic link"),
         err("fifo-camera", "@DATA/fifo-camera/camera.json", "not a regular file (a FIFO)"),
         err("dir-camera", "@DATA/dir-camera/camera.json", "not a regular file (a directory)"),
         err("fifo-edits", "@DATA/fifo-edits/edits.json", "not a regular file (a FIFO)")}},
       {"built", {"good"}},
       {"failed", {"fifo-frame", "dir-frame", "dangling-frame", "fifo-camera", "dir-camera", "fifo-edits"}}});
}

void camera(const Corpus& c) {
  const fs::path d = c.data("camera");
  good_sequence(d / "good");
  put(d / "good" / "camera.json", std::string(R"({"fx": 525, "fy": 525, "cx": 7.5, "cy": 5.5})") + "\n");
  struct Bad {
    const char* seq;
    const char* text;
    const char* reason;
  };
  const Bad bad[] = {
      {"fx-zero", R"({"fx": 0, "fy": 525, "cx": 7.5, "cy": 5.5})", "fx must be a positive finite number, got 0"},
      {"fx-nan", R"({"fx": NaN, "fy": 525, "cx": 7.5, "cy": 5.5})", "invalid JSON at line 1, column 8"},
      {"fx-huge", R"({"fx": 1e999, "fy": 525, "cx": 7.5, "cy": 5.5})",
       "invalid JSON: [json.exception.out_of_range.406] number overflow parsing '1e999'"},
      {"fy-missing", R"({"fx": 525, "cx": 7.5, "cy": 5.5})", "missing field 'fy'"},
      {"cx-string", R"({"fx": 525, "fy": 525, "cx": "7.5", "cy": 5.5})", "field 'cx' must be a number"},
      {"scale-negative", R"({"fx": 525, "fy": 525, "cx": 7.5, "cy": 5.5, "depth_scale": -0.001})",
       "depth_scale must be a positive finite number"},
      {"not-an-object", R"([525, 525, 7.5, 5.5])", "camera.json must be a JSON object"},
  };
  json errors = json::array(), failed = json::array();
  for (const Bad& b : bad) {
    good_sequence(d / b.seq);
    put(d / b.seq / "camera.json", std::string(b.text) + "\n");
    errors.push_back(err(b.seq, std::string("@DATA/") + b.seq + "/camera.json", b.reason));
    failed.push_back(b.seq);
  }
  // A bad camera.json of a group fails every sequence below it, and only those.
  good_sequence(d / "group" / "a");
  good_sequence(d / "group" / "b");
  put(d / "group" / "camera.json", std::string(R"({"fx": 0, "fy": 525, "cx": 7.5, "cy": 5.5})") + "\n");
  for (const char* s : {"group/a", "group/b"}) {
    errors.push_back(err(s, "@DATA/group/camera.json", "fx must be a positive finite number, got 0"));
    failed.push_back(s);
  }
  c.expect("camera", {{"what",
                       "camera.json with fx = 0, NaN (not JSON), 1e999 (beyond a double), a missing or mistyped "
                       "field, a negative depth scale; a bad camera.json of a whole group"},
                      {"exit", 1},
                      {"errors", errors},
                      {"built", {"good"}},
                      {"failed", failed}});
}

void edits(const Corpus& c) {
  const fs::path d = c.data("edits");
  good_sequence(d / "good");
  put(d / "good" / "edits.json",
      std::string(
          R"({"edits": [{"frame": "0002", "op": "fill_polygon", "points": [[0, 0], [3, 0], [3, 3]], "label": 1}]})") +
          "\n");
  struct Bad {
    const char* seq;
    const char* text;
    const char* reason;
  };
  // Frames 0000 0001 0002 (k = 1, 2, 3), 16x12 pixels.
  const Bad bad[] = {
      {"syntax", R"({"edits": [{"frame": "0001", "op": "reassign",)",
       "invalid JSON at line 2, column 1: syntax error while parsing object key"},
      {"not-an-object", R"([{"frame": "0001", "op": "filter_components", "min_size": 4}])",
       "an edit file must be a JSON object"},
      {"no-edits", R"({"comment": "nothing yet"})", "edits: missing"},
      {"edits-not-array", R"({"edits": {"frame": "0001"}})", "edits: must be an array of edits"},
      {"edit-not-object", R"({"edits": ["reassign"]})", "edits[0]: an edit must be a JSON object"},
      {"unknown-op", R"({"edits": [{"frame": "0001", "op": "paint", "label": 2}]})", "edits[0].op: unknown op 'paint'"},
      {"unknown-field",
       R"({"edits": [{"frame": "0001", "op": "reassign", "cluster_at": [3, 4], "label": 1, "colour": "red"}]})",
       "edits[0].colour: unknown field for op reassign"},
      {"missing-field", R"({"edits": [{"frame": "0001", "op": "fill_polygon", "points": [[0, 0], [3, 0], [3, 3]]}]})",
       "edits[0].label: missing"},
      {"wrong-type", R"({"edits": [{"frame": "0001", "op": "filter_components", "min_size": "big"}]})",
       "edits[0].min_size: must be an integer"},
      {"pixel-outside", R"({"edits": [{"frame": "0001", "op": "reassign", "cluster_at": [100, 5], "label": 1}]})",
       "edits[0].cluster_at: pixel [100, 5] is outside the 16x12 image"},
      {"unknown-frame", R"({"edits": [{"frame": "0099", "op": "filter_components", "min_size": 4}]})",
       "edits[0].frame: frame '0099' is not a frame of the sequence"},
      {"label-above-k",
       R"({"edits": [{"frame": "0001", "op": "fill_polygon", "points": [[0, 0], [3, 0], [3, 3]], "label": 7}]})",
       "edits[0].label: label 7 does not exist in frame 0001"},
      {"both-labels",
       R"({"edits": [{"frame": "0001", "op": "reassign", "cluster_at": [3, 4], "label": 1, "label_at": [5, 5]}]})",
       "edits[0].label_at: give either label or label_at, not both"},
      {"short-polygon",
       R"({"edits": [{"frame": "0001", "op": "fill_polygon", "points": [[0, 0], [3, 0]], "label": 1}]})",
       "edits[0].points: a polygon needs at least 3 points, got 2"},
      {"filter-first-frame", R"({"edits": [{"frame": "0000", "op": "filter_components", "min_size": 4}]})",
       "edits[0].frame: frame 0000 is the first frame"},
      {"merge-itself", R"({"edits": [{"frame": "0002", "op": "merge", "from": 2, "into": 2}]})",
       "edits[0].into: merges label 2 into itself"},
      {"class-twice",
       R"({"edits": [{"op": "set_class", "label": 2, "class": "cup"}, {"op": "set_class", "label": 2, "class": "mug"}]})",
       "edits[1].label: object 2 already has a class, set by edits[0]"},
      {"huge-number", R"({"edits": [{"frame": "0001", "op": "filter_components", "min_size": 1e400}]})",
       "invalid JSON: [json.exception.out_of_range.406] number overflow parsing '1e400'"},
  };
  json errors = json::array(), failed = json::array();
  for (const Bad& b : bad) {
    good_sequence(d / b.seq);
    put(d / b.seq / "edits.json", std::string(b.text) + "\n");
    errors.push_back(err(b.seq, std::string("@DATA/") + b.seq + "/edits.json", b.reason));
    failed.push_back(b.seq);
  }
  // Only the build can tell: object 2 was never placed (nothing changed), so it does not exist in frame 0002.
  const fs::path absent = d / "label-absent";
  for (int i = 0; i < 3; ++i) put(absent / "depth" / (stem(i) + ".png"), depth_png(scene(0)));
  put(absent / "edits.json",
      std::string(R"({"edits": [{"frame": "0002", "op": "reassign", "cluster_at": [3, 4], "label": 2}]})") + "\n");
  errors.push_back(
      err("label-absent", "@DATA/label-absent/edits.json", "edits[0].label: label 2 does not exist in frame 0002"));
  failed.push_back("label-absent");
  c.expect("edits", {{"what", "edit files with each kind of mistake (SPEC §4, docs/edits.md)"},
                     {"exit", 1},
                     {"errors", errors},
                     {"built", {"good"}},
                     {"failed", failed}});
}

void pcd(const Corpus& c) {
  const fs::path d = c.data("pcd");
  good_sequence(d / "good");
  for (int i = 0; i < 2; ++i) put(d / "pcd-good" / (stem(i) + ".pcd"), pcd_ascii(scene(i), kH));
  put(d / "pcd-unorganized" / "0000.pcd", pcd_ascii(scene(0), 1));
  put(d / "pcd-unorganized" / "0001.pcd", pcd_ascii(scene(1), 1));
  const std::string whole = pcd_ascii(scene(1), kH);
  put(d / "pcd-truncated" / "0000.pcd", pcd_ascii(scene(0), kH));
  put(d / "pcd-truncated" / "0001.pcd", whole.substr(0, whole.size() / 2));
  put(d / "pcd-garbage" / "0000.pcd", pcd_ascii(scene(0), kH));
  put(d / "pcd-garbage" / "0001.pcd", std::string("VERSION 0.7\nFIELDS x y z\nWIDTH many\n"));
  c.expect("pcd", {{"what", "the organized-PCD input form: an unorganized cloud, a truncated one, a bad header"},
                   {"exit", 1},
                   {"errors",
                    {err("pcd-unorganized", "@DATA/pcd-unorganized/0000.pcd", "PCD cloud is not organized (height 1)"),
                     err("pcd-truncated", "@DATA/pcd-truncated/0001.pcd", "cannot read PCD data"),
                     err("pcd-garbage", "@DATA/pcd-garbage/0001.pcd", "not a readable PCD file (bad header)")}},
                   {"built", {"good", "pcd-good"}},
                   {"failed", {"pcd-unorganized", "pcd-truncated", "pcd-garbage"}}});
}

void paths(const Corpus& c) {
  {
    good_sequence(c.data("dataset-missing") / "good");
    c.expect("dataset-missing", {{"what", "a dataset path that does not exist"},
                                 {"args", {"build", "@DATA/no-such-dataset", "--out", "@OUT"}},
                                 {"exit", 2},
                                 {"errors", {err("", "@DATA/no-such-dataset", "dataset directory does not exist")}},
                                 {"nothing_done", true}});
  }
  {
    good_sequence(c.data("dataset-is-a-file") / "good");
    c.expect("dataset-is-a-file",
             {{"what", "a dataset path that is a file"},
              {"args", {"build", "@DATA/good/depth/0000.png", "--out", "@OUT"}},
              {"exit", 2},
              {"errors", {err("", "@DATA/good/depth/0000.png", "dataset path is not a directory")}},
              {"nothing_done", true}});
  }
  {
    good_sequence(c.data("out-inside-input") / "good");
    c.expect("out-inside-input", {{"what", "an output directory inside the dataset (the recordings stay read-only)"},
                                  {"args", {"build", "@DATA", "--out", "@DATA/labels"}},
                                  {"exit", 2},
                                  {"errors", {err("", "@DATA/labels", "the output directory is inside the dataset")}},
                                  {"nothing_done", true}});
  }
  {
    put(c.data("no-sequences") / "README.txt", std::string("recordings go here\n"));
    c.expect("no-sequences", {{"what", "a dataset without any sequence"},
                              {"exit", 1},
                              {"errors", {err(".", "@DATA", "no sequences found")}}});
  }
}

void command_line(const Corpus& c) {
  {
    good_sequence(c.data("config-invalid") / "good");
    put(c.root / "config-invalid" / "config.json", std::string("{\"GT.MaxDist\": 2.0,}\n"));
    c.expect("config-invalid", {{"what", "a configuration file that is not valid JSON"},
                                {"args", {"build", "@DATA", "--out", "@OUT", "--config", "@CASE/config.json"}},
                                {"exit", 2},
                                {"errors", {err("", "@CASE/config.json", "invalid JSON at line 1, column 20")}},
                                {"nothing_done", true}});
  }
  {
    good_sequence(c.data("set-out-of-range") / "good");
    c.expect("set-out-of-range", {{"what", "--set with a value out of range"},
                                  {"args", {"build", "@DATA", "--out", "@OUT", "--set", "GT.MaxDist=-1"}},
                                  {"exit", 2},
                                  {"errors", {err("", "'GT.MaxDist'", "-1 is out of range (0, 100]")}},
                                  {"nothing_done", true}});
  }
  {
    good_sequence(c.data("shard-overflow") / "good");
    c.expect("shard-overflow", {{"what", "--shard numbers beyond the int range (read as 1/2 by a wrapping cast)"},
                                {"args", {"build", "@DATA", "--out", "@OUT", "--shard", "4294967297/4294967298"}},
                                {"exit", 2},
                                {"errors", {err("", "--shard 4294967297/4294967298", "I is out of range")}},
                                {"nothing_done", true}});
  }
}

void incremental_state(const Corpus& c) {
  {
    good_sequence(c.data("corrupt-manifest") / "good");
    c.expect("corrupt-manifest",
             {{"what", "the manifest of a previous build is corrupt (cut short)"},
              {"before", "build"},
              {"out_setup", {{{"op", "write"}, {"path", "manifest.json"}, {"text", "{\"format\": 1, \"prog"}}}},
              {"exit", 2},
              {"errors", {err("", "@OUT/manifest.json", "corrupt manifest")}}});
  }
  {
    good_sequence(c.data("corrupt-stats") / "good");
    good_sequence(c.data("corrupt-stats") / "other");
    c.expect("corrupt-stats",
             {{"what", "the stats.json of an up-to-date sequence is corrupt: the sequence is built again"},
              {"before", "build"},
              {"out_setup", {{{"op", "write"}, {"path", "good/stats.json"}, {"text", "{\"sequence\": \"good\""}}}},
              {"exit", 0},
              {"warnings", {{{"file", "@OUT/good/stats.json"}, {"reason", "unreadable statistics"}}}},
              {"built", {"good", "other"}}});
  }
}

void not_utf8(const Corpus& c) {
  const fs::path d = c.data("not-utf8");
  good_sequence(d / "good");
  good_sequence(d / "latin1");  // renamed to "caf\xe9" (Latin-1) by setup: JSON cannot name it
  good_sequence(d / "camera-bytes");
  put(d / "camera-bytes" / "camera.json", std::string("{\"fx\xff\": 525}\n"));  // the parser's message quotes the byte
  c.expect("not-utf8",
           {{"what",
             "a sequence directory whose name is not UTF-8 (Latin-1 'caf\u00e9'), a camera.json with a byte "
             "that is not UTF-8: clear errors, and the JSON outputs are still written"},
            {"setup", {{{"op", "rename_latin1"}, {"path", "latin1"}, {"target", "caf\u00e9"}}}},
            {"exit", 1},
            {"errors",
             {err("camera-bytes", "@DATA/camera-bytes/camera.json", "invalid JSON at line 1, column 5"),
              err("caf\u00e9", "@DATA/caf\u00e9", "name is not valid UTF-8 (the outputs are JSON): rename it")}},
            {"built", {"good"}},
            {"failed", {"camera-bytes"}}});
}

void write_bad_corpus(const fs::path& root) {
  const Corpus c{root};
  truncated_png(c);
  wrong_format(c);
  header_size(c);
  frame_sizes(c);
  missing_frames(c);
  rgb_without_depth(c);
  symlink_loop(c);
  unreadable(c);
  camera(c);
  edits(c);
  pcd(c);
  paths(c);
  command_line(c);
  incremental_state(c);
  not_utf8(c);
}

// ------------------------------------------------------------------ fuzz seeds

void write_seeds(const fs::path& root) {
  auto seed = [&](const std::string& target, const std::string& name, const Bytes& b) { put(root / target / name, b); };
  auto text = [&](const std::string& target, const std::string& name, const std::string& s) {
    seed(target, name, to_bytes(s));
  };
  // edits: the examples of docs/edits.md in frames 0000..0004 of a 32x24 image, and one mistake of each kind.
  text("edits", "all-ops.json", R"({
  "comment": "every op",
  "edits": [
    {"frame": "0002", "op": "reassign", "cluster_at": [12, 10], "label_at": [9, 5]},
    {"frame": "0002", "op": "reassign", "cluster_at": [20, 4], "label": 1, "comment": "shadow"},
    {"frame": "0003", "op": "filter_components", "min_size": 4},
    {"frame": "0003", "op": "fill_polygon", "points": [[1, 1], [20, 1], [20, 20]], "label": 4},
    {"frame": "0004", "op": "erase", "cluster_at": [30, 20]},
    {"frame": "0004", "op": "erase", "points": [[0, 10], [8, 10], [8, 23], [0, 23]], "to": "background"},
    {"frame": "0004", "op": "merge", "from": 3, "into": 2},
    {"op": "set_class", "label": 2, "class": "mug"}
  ]
})");
  text("edits", "label-at.json",
       R"({"edits": [{"frame": "0001", "op": "reassign", "cluster_at": [1, 1], "label_at": [9, 0]}]})");
  text(
      "edits", "bad-fields.json",
      R"({"edits": [{"frame": "0009", "op": "fill_polygon", "points": [[0, 0], [99999, 0]], "label": 70000, "x": 1}, 3, {"op": "paint"}]})");
  text("edits", "empty.json", R"({"edits": []})");
  // config: the shipped configurations and nested / commented forms.
  text("config_json", "flat.json", R"({"GT.DifferenceThreshold": 0.01, "GT.PercThreshold": 0.8, "GT.MaxDist": 2.0,
 "GT.minConnectedComponentSize": 1000, "Cluster.Method": "vccs", "VCCS.SeedResolution": 0.05, "Output.Overlay": true})");
  text("config_json", "nested.json", R"({"_comment": "nested", "GT": {"MaxDist": 1.4, "Connectivity": 4},
 "Motion": {"Action": "warn", "MaxDisturbedShare": 0.1}, "Filter": {"MinValidFraction": 0.5}})");
  text("config_json", "bad.json", R"({"GT.MaxDist": -1, "gt.maxdist": 2, "VCCS.SeedResolution": 0.001})");
  // --set: one assignment per line.
  text("config_set", "valid.txt",
       "GT.DifferenceThreshold=0.02\nCluster.Method=vccs\nOutput.Overlay=false\nGT.Connectivity=4\n"
       "Output.PngCompression=9\nMotion.Action=ignore\nVCCS.VoxelResolution=0.01");
  text("config_set", "invalid.txt", "GT.MaxDist=-1\n=3\nGT.maxdist=2\nGT.Connectivity=5\nOutput.Overlay=yes\nnoequals");
  // camera.json
  text("camera_json", "full.json", R"({"fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5, "depth_scale": 0.001})");
  text("camera_json", "fx-zero.json", R"({"fx": 0, "fy": 525, "cx": 1, "cy": 1})");
  text("camera_json", "huge.json", R"({"fx": 1e999, "fy": -1e-320, "cx": 1, "cy": 1})");
  // image: every PNG colour type and depth we read, a JPEG, crafted headers.
  seed("image", "depth16.png", depth_png(scene(2)));
  seed("image", "depth32f.tif", gtbuild::encode_depth_tiff(scene(2)));
  seed("image", "label16.png", gtbuild::encode_label_png(LabelImage(kW, kH, 3), 1));
  seed("image", "grey8.png", imencode(cv::Mat(kH, kW, CV_8UC1, cv::Scalar(7)), ".png"));
  seed("image", "rgb8.png", gtbuild::encode_rgb_png(colour(), 1));
  seed("image", "rgba8.png", imencode(cv::Mat(kH, kW, CV_8UC4, cv::Scalar(1, 2, 3, 4)), ".png"));
  seed("image", "rgb16.png", imencode(cv::Mat(kH, kW, CV_16UC3, cv::Scalar(1, 2, 3)), ".png"));
  seed("image", "colour.jpg", gtbuild::encode_rgb_jpeg(colour(), 80));
  seed("image", "grey.jpg", imencode(cv::Mat(kH, kW, CV_8UC1, cv::Scalar(9)), ".jpg"));
  seed("image", "huge-header.png", png_header_only(100000, 100000, 16, 0));
  seed("image", "palette-header.png", png_header_only(4, 4, 8, 3));
  // pcd: ASCII organized; binary via the same layout.
  text("pcd", "organized.pcd", pcd_ascii(scene(1, 8, 6), 6));
  text("pcd", "unorganized.pcd", pcd_ascii(scene(1, 8, 6), 1));
  {
    std::string rgb =
        "VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 4\nHEIGHT 2\n"
        "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 8\nDATA binary\n";
    for (int i = 0; i < 8; ++i) {
      const float p[3] = {0.01f * i, 0.02f, 1.0f};
      const std::uint32_t c = 0x00FF8040u + static_cast<std::uint32_t>(i);
      rgb.append(reinterpret_cast<const char*>(p), sizeof p);
      rgb.append(reinterpret_cast<const char*>(&c), sizeof c);
    }
    text("pcd", "binary-rgb.pcd", rgb);
  }
  // stats.json / manifest.json: what a build of one tiny sequence writes (hand-written here, same shape).
  text("stats_json", "stats.json", R"J({
 "sequence": "seq", "frames": 2, "width": 16, "height": 12,
 "camera": {"fx": 525.0, "fy": 525.0, "cx": 7.5, "cy": 5.5, "depth_scale": 0.001, "source": "default (Kinect v1)"},
 "objects": [{"label": 2, "placed_in": "0001", "pixels_placed": 30, "pixels_last_frame": 30, "class": "cup", "merged_into": null}],
 "totals": {"changed": 30, "disturbed": 0, "newly_defined": 0, "cc_removed_pixels": 0},
 "edits": {"file": "edits.json", "edits": 1, "applied": 1, "stale": 0, "pixels_changed": 3,
   "per_edit": [{"index": 0, "op": "fill_polygon", "frame": "0001", "pixels_changed": 3, "stale": false}]},
 "warnings": ["frame 0001: camera moved"],
 "frame_stats": [
  {"stem": "0000", "index": 1, "depth_source": "depth", "defined": 192, "valid": 192, "comparable": 0, "changed": 0,
   "disturbed": 0, "newly_defined": 0, "clusters": 0, "candidate_clusters": 0, "voting_clusters": 0, "voted_pixels": 0,
   "voted_unchanged_pixels": 0, "rejected_changed_pixels": 0, "cc_kept_components": 0, "cc_removed_components": 0,
   "cc_removed_pixels": 0, "object_pixels": 0, "disturbed_share": 0.0, "unexplained_share": 0.0, "edits_applied": 0,
   "edits_stale": 0, "edit_pixels_changed": 0, "labelled_pixels": 192, "objects_visible": 0,
   "pixels_per_label": {"1": 192}},
  {"stem": "0001", "index": 2, "depth_source": "raw", "defined": 192, "valid": 192, "comparable": 192, "changed": 30,
   "disturbed": 0, "newly_defined": 0, "clusters": 192, "candidate_clusters": 30, "voting_clusters": 30,
   "voted_pixels": 30, "voted_unchanged_pixels": 0, "rejected_changed_pixels": 0, "cc_kept_components": 1,
   "cc_removed_components": 0, "cc_removed_pixels": 0, "object_pixels": 30, "disturbed_share": 0.0,
   "unexplained_share": 0.0, "filter_outliers": 2, "edits_applied": 1, "edits_stale": 0, "edit_pixels_changed": 3,
   "labelled_pixels": 192, "objects_visible": 1, "pixels_per_label": {"1": 162, "2": 30}}
 ]
})J");
  text("manifest", "manifest.json", R"J({
 "format": 1, "program": "0.1.0 abc", "config_hash": "0123", "shard": "", "found": 2,
 "sequences": {"a/seq": {"key": "k1", "frames": 2,
   "inputs": [{"path": "a/seq/depth/0000.png", "size": 100, "mtime_ns": 1700000000000000000, "hash": "h0"}],
   "outputs": ["labels/0000.png", "stats.json"]}},
 "failures": [{"sequence": "b", "reason": "b/depth/0001.png: truncated PNG (20 bytes)"}],
 "warnings": ["x: directory already visited (symbolic link loop?), skipped"]
})J");
  text("manifest", "empty.json", R"({"format": 1, "program": "", "config_hash": "", "shard": "0/2", "found": 0,
 "sequences": {}, "failures": [], "warnings": []})");
  // shard: the text, then the environment of --shard auto.
  text("shard", "plain.txt", "3/8");
  text("shard", "k8s.txt", "auto\nJOB_COMPLETION_INDEX=2\nGTBUILD_SHARDS=4");
  text("shard", "slurm.txt", "auto\nSLURM_ARRAY_TASK_ID=12\nSLURM_ARRAY_TASK_MIN=10\nSLURM_ARRAY_TASK_COUNT=5");
  text("shard", "bad.txt", "8/3");
  // eval: first byte = which file of the evaluation tree (fuzz_targets.cpp, eval_tree) gets the rest.
  auto eval_seed = [&](const std::string& name, std::uint8_t which, const Bytes& b) {
    Bytes s = {which};
    s.insert(s.end(), b.begin(), b.end());
    seed("eval", name, s);
  };
  LabelImage r1(16, 12, 1);
  for (int v = 2; v < 8; ++v)
    for (int u = 3; u < 9; ++u) r1(u, v) = 2;
  eval_seed("ref-label.bin", 1, gtbuild::encode_label_png(r1, 1));
  eval_seed("ref-depth.bin", 3, depth_png(DepthImage(16, 12, 1.5f)));
  eval_seed("objects.bin", 4, to_bytes(R"({"objects": [{"label": 2, "kind": "box"}, {"label": 3, "kind": "cup"}]})"));
  eval_seed("labels.bin", 6, gtbuild::encode_label_png(r1, 1));
  eval_seed("clusters.bin", 7, gtbuild::encode_rgb_png(colour(), 1));
  eval_seed("stats.bin", 8, to_bytes(R"({"config": {"GT.MaxDist": 1.2}})"));
  // frame: layout byte (fuzz_targets.cpp, fuzz_frame), then the files separated by "--next-file--".
  auto frame_seed = [&](const std::string& name, std::uint8_t layout, const std::vector<Bytes>& files) {
    Bytes s = {layout};
    const std::string sep = "--next-file--";
    for (std::size_t i = 0; i < files.size(); ++i) {
      if (i) s.insert(s.end(), sep.begin(), sep.end());
      s.insert(s.end(), files[i].begin(), files[i].end());
    }
    seed("frame", name, s);
  };
  const Bytes d1 = depth_png(scene(1)), d2 = depth_png(scene(2));
  frame_seed("depth.bin", 0x00, {d1});
  frame_seed("depth-rgb.bin", 0x04, {d1, gtbuild::encode_rgb_png(colour(), 1)});
  frame_seed("filtered-jpeg.bin", 0x0D, {d2, gtbuild::encode_rgb_jpeg(colour(), 80)});
  frame_seed("raw-burst.bin", 0x22, {d1, d2, d1});
  frame_seed("raw-sizes.bin", 0x12, {d1, depth_png(scene(1, kW / 2, kH))});
  frame_seed("rgb-size.bin", 0x04, {d1, gtbuild::encode_rgb_png(colour(kW, kH / 2), 1)});
  frame_seed("pcd.bin", 0x03, {to_bytes(pcd_ascii(scene(1, 8, 6), 6))});
  // coco: a sequence's coco.json (the shape of sequence_coco_json), and an inconsistent one.
  text("coco", "coco.json", R"J({
"info": {"description": "gtbuild ground truth: sequence seq", "version": "0.1.0"},
"licenses": [],
"images": [
{"id":1,"file_name":"rgb/0000.png","file_root":"sequence","width":16,"height":12,"sequence":"seq","frame":"0000","frame_index":1,"labels_file":"labels/0000.png"},
{"id":2,"file_name":"overlay/0001.png","file_root":"output","width":16,"height":12,"sequence":"seq","frame":"0001","frame_index":2,"labels_file":"labels/0001.png"}
],
"annotations": [
{"id":1,"image_id":2,"category_id":1,"segmentation":{"size":[12,16],"counts":"b04;3O1N2"},"area":30,"bbox":[3,2,6,5],"iscrowd":0,"object_label":2}
],
"categories": [{"id":1,"name":"cup","supercategory":"object"},{"id":2,"name":"object","supercategory":"object"}]
}
)J");
  text("coco", "dangling.json", R"({"images": [{"id": 1, "file_name": "labels/0000.png", "file_root": "output",
 "labels_file": "labels/0000.png"}], "annotations": [{"id": 1, "image_id": 7, "category_id": 3}],
 "categories": [{"id": 1, "name": "object"}]})");
  // shard_stats: shard 0's dataset_stats.json (the parts merge reads).
  text("shard_stats", "dataset_stats.json", R"J({
 "run": {"dataset": "/recordings/2026-12-12", "out": "/labels", "threads": 2},
 "config": {"GT.DifferenceThreshold": 0.01, "GT.MaxDist": 2.0, "Cluster.Method": "vccs", "Output.Overlay": true},
 "sequences": 2, "failures": []
})J");
  text("shard_stats", "bad-config.json", R"({"run": {"dataset": 3}, "config": {"GT.MaxDist": "far"}})");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 || (std::string(argv[1]) != "--bad" && std::string(argv[1]) != "--seeds")) {
    std::fprintf(stderr, "usage: make_bad_corpus --bad DIR | --seeds DIR\n");
    return 2;
  }
  const fs::path dir = argv[2];
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_empty(dir, ec)) {
    std::fprintf(stderr, "make_bad_corpus: %s exists and is not empty\n", argv[2]);
    return 2;
  }
  try {
    if (std::string(argv[1]) == "--bad")
      write_bad_corpus(dir);
    else
      write_seeds(dir);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_bad_corpus: %s\n", e.what());
    return 1;
  }
  return 0;
}
