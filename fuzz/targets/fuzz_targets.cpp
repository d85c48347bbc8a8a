// The fuzz targets (see fuzz_targets.hpp and docs/fuzzing.md).
#include "fuzz_targets.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "app/cli_common.hpp"
#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/core/edits.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/edits_io.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/frame_loader.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/io/pcd_io.hpp"
#include "gtbuild/pipeline/coco.hpp"
#include "gtbuild/pipeline/corrections.hpp"
#include "gtbuild/pipeline/evaluate.hpp"
#include "gtbuild/pipeline/manifest.hpp"
#include "gtbuild/pipeline/sweep.hpp"
#include "pipeline/merge.hpp"
#include "pipeline/stats_json.hpp"

namespace gtbuild::fuzz {
namespace fs = std::filesystem;

namespace {

std::string text_of(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

[[noreturn]] void bug(const std::string& what) { throw FuzzBug(what); }

void require(bool ok, const std::string& what) {
  if (!ok) bug(what);
}

/// An InputError must name the file it was given and say why.
void check_input_error(const InputError& e, const std::string& file) {
  require(e.file() == file, "InputError names '" + e.file() + "', expected '" + file + "': " + e.what());
  require(!e.reason().empty(), "InputError without a reason for " + file);
}

/// A scratch directory for the targets whose parser reads a path; removed at exit.
/// (Test code: one per process is what a fuzzer run needs.)
/// A temporary directory for the files a target writes, removed at exit.
struct ScratchDir {
  fs::path path;
  ScratchDir() {
    std::string tmpl = (fs::temp_directory_path() / "gtbuild-fuzz-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) bug("mkdtemp failed");
    path = tmpl;
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
};

// (An atexit handler registered while the path was being initialised ran after
// the path was destroyed: a use after free at exit that valgrind found.)
const fs::path& scratch() {
  static const ScratchDir dir;
  return dir.path;
}

void write_bytes(const fs::path& file, const std::uint8_t* data, std::size_t size) {
  fs::create_directories(file.parent_path());
  write_file_atomic(file, data, size, Sync::writeback);  // scratch files: no fsync per input
}

// ------------------------------------------------------------------ edits

constexpr int kEditWidth = 32, kEditHeight = 24;

/// Apply validated edits to a small synthetic sequence the way the build does:
/// S_k = S_{k-1} edited, object k a vertical band, clusters 8x8 blocks.
void apply_like_a_build(const EditFile& file, const std::vector<std::string>& stems) {
  const EditPlan plan = plan_edits(file.edits, stems);
  Mask valid(kEditWidth, kEditHeight, 1);
  ClusterMap clusters;
  clusters.ids = Image<std::int32_t>(kEditWidth, kEditHeight, ClusterMap::kNoCluster);
  for (int v = 0; v < kEditHeight; ++v) {
    valid(0, v) = 0;  // one undefined column: edits must leave it at 0
    for (int u = 1; u < kEditWidth; ++u) clusters.ids(u, v) = u / 8 + 4 * (v / 8);
  }
  clusters.count = 4 * ((kEditHeight + 7) / 8);
  LabelImage previous;
  std::vector<std::int64_t> pixels_ever(stems.size() + 1, 0);
  for (std::size_t i = 0; i < stems.size(); ++i) {
    const auto k = static_cast<std::uint16_t>(i + 1);
    LabelImage labels = i == 0 ? LabelImage(kEditWidth, kEditHeight, 1) : previous;
    for (int v = 0; v < kEditHeight; ++v)
      for (int u = 0; u < kEditWidth; ++u) {
        if (k >= 2 && u >= 4 * k && u < 4 * k + 4) labels(u, v) = k;
        if (!valid(u, v)) labels(u, v) = 0;
      }
    const EditFrame frame{k, stems[i], &valid, &clusters, i == 0 ? nullptr : &previous, 8};
    try {
      apply_edits(labels, frame, plan.per_frame[i]);
    } catch (const EditError&) {
      return;  // a label that does not exist: the build fails the sequence, as it should
    }
    for (int v = 0; v < kEditHeight; ++v)
      for (int u = 0; u < kEditWidth; ++u) {
        require(labels(u, v) <= k,
                "an edit left label " + std::to_string(labels(u, v)) + " in frame k = " + std::to_string(k));
        require(valid(u, v) || labels(u, v) == 0, "an edit labelled an invalid pixel");
        ++pixels_ever[labels(u, v)];
      }
    previous = labels;
  }
  try {
    apply_object_edits(plan.sequence_wide, pixels_ever);
  } catch (const EditError&) {
  }
}

// ------------------------------------------------------------------ eval

/// The files of a small evaluation: a reference tree and a labels tree.
struct EvalTree {
  fs::path ref, out;
  std::vector<std::pair<fs::path, Bytes>> files;  ///< the valid content of each fuzzable file
};

const EvalTree& eval_tree() {
  static const EvalTree tree = [] {
    EvalTree t;
    t.ref = scratch() / "eval" / "ref";
    t.out = scratch() / "eval" / "out";
    const int w = 16, h = 12;
    LabelImage r0(w, h, 1), r1(w, h, 1);
    for (int v = 2; v < 8; ++v)
      for (int u = 3; u < 9; ++u) r1(u, v) = 2;
    DepthImage d(w, h, 1.0f);
    Image<std::int32_t> ids(w, h, 0);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) ids(u, v) = u / 4;
    const std::string stats = R"({"config": {"GT.MaxDist": 2.0}})";
    const std::string objects = R"({"objects": [{"label": 2, "kind": "box"}]})";
    t.files = {
        {t.ref / "seq" / "0000.png", encode_label_png(r0, 1)},
        {t.ref / "seq" / "0001.png", encode_label_png(r1, 1)},
        {t.ref / "seq" / "depth" / "0000.png", encode_depth_png(d, 0.001, 1)},
        {t.ref / "seq" / "depth" / "0001.png", encode_depth_png(d, 0.001, 1)},
        {t.ref / "seq" / "objects.json", Bytes(objects.begin(), objects.end())},
        {t.out / "seq" / "labels" / "0000.png", encode_label_png(r0, 1)},
        {t.out / "seq" / "labels" / "0001.png", encode_label_png(r1, 1)},
        {t.out / "seq" / "clusters" / "0001.png", encode_cluster_png(ids, 1)},
        {t.out / "dataset_stats.json", Bytes(stats.begin(), stats.end())},
    };
    for (const auto& [file, bytes] : t.files) write_bytes(file, bytes.data(), bytes.size());
    return t;
  }();
  return tree;
}

}  // namespace

// ------------------------------------------------------------------ targets

void fuzz_edits(const std::uint8_t* data, std::size_t size) {
  const std::string file = "edits.json";
  const std::vector<std::string> stems = {"0000", "0001", "0002", "0003", "0004"};
  std::vector<EditProblem> problems;
  EditFile edits;
  try {
    edits = parse_edit_file(text_of(data, size), file, problems);
    validate_edit_frames(edits, stems, problems);
    validate_edit_pixels(edits, kEditWidth, kEditHeight, problems);
  } catch (const std::exception& e) {
    bug(std::string("edit validation threw instead of reporting a problem: ") + e.what());
  }
  for (const EditProblem& p : problems) {
    require(p.file == file, "problem names file '" + p.file + "'");
    require(!p.reason.empty(), "problem without a reason: " + p.describe());
    require(p.message().rfind(file + ": ", 0) == 0, "message does not start with the file: " + p.message());
  }
  std::size_t last = 0;
  for (std::size_t i = 0; i < edits.edits.size(); ++i) {
    require(i == 0 || edits.edits[i].index > last, "edits out of file order");
    last = edits.edits[i].index;
  }
  if (!problems.empty()) {
    require(!problems_text(problems).empty(), "problems_text empty");
    return;  // the build stops here: the sequence fails before anything is written
  }
  try {
    apply_like_a_build(edits, stems);
  } catch (const FuzzBug&) {
    throw;
  } catch (const std::exception& e) {
    bug(std::string("applying validated edits threw: ") + e.what());
  }
}

void fuzz_config_json(const std::uint8_t* data, std::size_t size) {
  const Config defaults;
  Config c;
  try {
    apply_config_json(c, text_of(data, size), "config.json");
  } catch (const ConfigError& e) {
    require(std::string(e.what()).rfind("config.json: ", 0) == 0, std::string("message without the file: ") + e.what());
    require(config_to_json(c) == config_to_json(defaults), "a rejected configuration changed the config");
    return;
  } catch (const std::exception& e) {
    bug(std::string("apply_config_json threw ") + e.what());
  }
  try {
    validate_config(c);
  } catch (const ConfigError& e) {
    require(std::string(e.what()).find("config item '") != std::string::npos, e.what());
    return;
  } catch (const std::exception& e) {
    bug(std::string("validate_config threw ") + e.what());
  }
  // The written configuration reads back to the same configuration.
  const std::string written = config_to_json(c);
  Config again;
  try {
    apply_config_json(again, written, "written");
    validate_config(again);
  } catch (const std::exception& e) {
    bug(std::string("the written configuration does not read back: ") + e.what() + "\n" + written);
  }
  require(config_to_json(again) == written, "configuration round trip differs:\n" + written);
}

void fuzz_config_set(const std::uint8_t* data, std::size_t size) {
  // One --set ITEM=VALUE per line, applied in order like repeated --set options.
  const std::string text = text_of(data, size);
  Config c;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string assignment = text.substr(start, end - start);
    start = end + 1;
    if (assignment.find('\0') != std::string::npos) continue;  // not expressible as a command-line argument
    const std::string before = config_to_json(c);
    const auto eq = assignment.find('=');
    try {
      apply_config_assignment(c, assignment);
    } catch (const ConfigError& e) {
      const std::string msg = e.what();
      const bool names_it = eq == std::string::npos || eq == 0
                                ? msg.rfind("--set '", 0) == 0
                                : msg.find("'" + assignment.substr(0, eq) + "'") != std::string::npos;
      require(names_it, "--set error does not name the item: " + msg);
      require(config_to_json(c) == before, "a rejected --set changed the config");
      continue;
    } catch (const std::exception& e) {
      bug(std::string("apply_config_assignment threw ") + e.what());
    }
    // The value reads back: get_config_item gives JSON that sets the same value.
    const std::string item = assignment.substr(0, eq);
    const std::string value = get_config_item(c, item);
    Config again = c;
    try {
      apply_config_json(again, "{\"" + item + "\": " + value + "}", "readback");
    } catch (const std::exception& e) {
      bug("value of " + item + " does not read back: " + value + ": " + e.what());
    }
    require(get_config_item(again, item) == value, "value of " + item + " changes on read back: " + value);
  }
}

void fuzz_camera_json(const std::uint8_t* data, std::size_t size) {
  CameraIntrinsics c;
  try {
    c = parse_camera_json(text_of(data, size), "camera.json");
  } catch (const InputError& e) {
    check_input_error(e, "camera.json");
    return;
  } catch (const std::exception& e) {
    bug(std::string("parse_camera_json threw ") + e.what());
  }
  for (double v : {c.fx, c.fy, c.cx, c.cy, c.depth_scale}) require(std::isfinite(v), "camera value not finite");
  require(c.fx > 0 && c.fy > 0 && c.depth_scale > 0, "camera focal length or scale not positive");
}

void fuzz_image(const std::uint8_t* data, std::size_t size) {
  const Bytes bytes(data, data + size);
  const std::string file = "frame.png";
  std::optional<ImageHeader> header;
  try {
    header = read_image_header(bytes, file);
  } catch (const InputError& e) {
    check_input_error(e, file);
  }
  auto check = [&](const char* what, auto decode) {
    try {
      const auto img = decode();
      require(header.has_value(), std::string(what) + " decoded an image whose header was rejected");
      require(img.width() == header->width && img.height() == header->height,
              std::string(what) + ": size differs from the header");
      require(img.width() > 0 && img.height() > 0 && img.width() <= kMaxImageSide && img.height() <= kMaxImageSide,
              std::string(what) + ": size out of the limits");
    } catch (const InputError& e) {
      check_input_error(e, file);
    } catch (const FuzzBug&) {
      throw;
    } catch (const std::exception& e) {
      bug(std::string(what) + " threw " + e.what());
    }
  };
  check("decode_depth_png", [&] { return decode_depth_png(bytes, 0.001, file); });
  check("decode_depth_tiff", [&] { return decode_depth_tiff(bytes, 0.001, file); });
  check("decode_depth", [&] { return decode_depth(bytes, 0.001, file); });
  check("decode_rgb", [&] { return decode_rgb(bytes, file); });
  check("decode_label_png", [&] { return decode_label_png(bytes, file); });
  check("decode_cluster_png", [&] { return decode_cluster_png(bytes, file); });
}

void fuzz_pcd(const std::uint8_t* data, std::size_t size) {
  const fs::path file = scratch() / "frame.pcd";
  write_bytes(file, data, size);
  try {
    const PcdFrame f = read_organized_pcd(file);
    require(f.depth.width() > 0 && f.depth.height() > 1 && f.depth.width() <= kMaxImageSide &&
                f.depth.height() <= kMaxImageSide,
            "PCD frame size out of the limits");
    require(f.rgb.empty() || f.rgb.same_size(f.depth), "PCD colour size differs from its depth");
    for (std::size_t i = 0; i < f.depth.size(); ++i)
      require(std::isfinite(f.depth[i]) && f.depth[i] >= 0.0f, "PCD depth not finite or negative");
    if (f.fitted) f.fitted->validate();
  } catch (const InputError& e) {
    check_input_error(e, file.string());
  } catch (const FuzzBug&) {
    throw;
  } catch (const std::exception& e) {
    bug(std::string("read_organized_pcd threw ") + e.what());
  }
}

void fuzz_stats_json(const std::uint8_t* data, std::size_t size) {
  SequenceResult r;
  try {
    r = parse_sequence_stats(text_of(data, size), "stats.json");
  } catch (const InputError& e) {
    check_input_error(e, "stats.json");
    return;
  } catch (const std::exception& e) {
    bug(std::string("parse_sequence_stats threw ") + e.what());
  }
  for (const FrameRecord& f : r.frames)
    require(f.label_pixels.size() >= 2 && f.label_pixels.size() <= static_cast<std::size_t>(f.index) + 1 &&
                (f.label_pixels.size() == 2 || f.label_pixels.back() != 0),
            "label histogram size");
  // What a build aggregates from it must not fail either.
  try {
    (void)sequence_stats_json(r, Config{});
    BuildResult b;
    b.sequences.push_back(r);
    (void)frames_csv(b);
    BuildOptions o;
    (void)dataset_stats_json(b, o);
  } catch (const std::exception& e) {
    bug(std::string("statistics of a parsed stats.json threw ") + e.what());
  }
}

void fuzz_manifest(const std::uint8_t* data, std::size_t size) {
  const fs::path file = scratch() / "manifest.json";
  write_bytes(file, data, size);
  Manifest m;
  try {
    m = load_manifest(file);
  } catch (const InputError& e) {
    check_input_error(e, file.string());
    return;
  } catch (const std::exception& e) {
    bug(std::string("load_manifest threw ") + e.what());
  }
  // What a build writes back reads back to the same manifest.
  const std::string written = manifest_json(m);
  const fs::path again = scratch() / "manifest-again.json";
  write_file_atomic(again, written, Sync::writeback);
  try {
    require(manifest_json(load_manifest(again)) == written, "manifest round trip differs");
  } catch (const InputError& e) {
    bug(std::string("a written manifest does not read back: ") + e.what());
  }
}

void fuzz_shard(const std::uint8_t* data, std::size_t size) {
  // Line 1: the --shard text; then NAME=VALUE lines for the environment of --shard auto.
  static const char* const kVars[] = {"JOB_COMPLETION_INDEX", "GTBUILD_SHARDS", "SLURM_ARRAY_TASK_ID",
                                      "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_COUNT"};
  for (const char* v : kVars) ::unsetenv(v);
  const std::string text = text_of(data, size);
  if (text.find('\0') != std::string::npos) return;  // not expressible in argv or the environment
  std::size_t nl = text.find('\n');
  const std::string shard = text.substr(0, nl);
  while (nl != std::string::npos) {
    const std::size_t start = nl + 1;
    nl = text.find('\n', start);
    const std::string line = text.substr(start, nl == std::string::npos ? std::string::npos : nl - start);
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    for (const char* v : kVars)
      if (line.compare(0, eq, v) == 0 && std::strlen(v) == eq) ::setenv(v, line.c_str() + eq + 1, 1);
  }
  std::optional<Shard> s;
  try {
    s = cli::parse_shard(shard);
  } catch (const ConfigError& e) {
    require(std::string(e.what()).rfind("--shard ", 0) == 0, std::string("shard error: ") + e.what());
    return;
  } catch (const std::exception& e) {
    bug(std::string("parse_shard threw ") + e.what());
  }
  require(s.has_value() == !shard.empty(), "parse_shard: no shard for a non-empty text");
  if (!s) return;
  require(s->count >= 1 && s->index >= 0 && s->index < s->count, "shard out of range");
  if (shard != "auto") {
    // The numbers are the ones written, not a wrapped-around int.
    const auto slash = shard.find('/');
    errno = 0;
    const long i = std::strtol(shard.substr(0, slash).c_str(), nullptr, 10);
    const long n = std::strtol(shard.substr(slash + 1).c_str(), nullptr, 10);
    require(i == s->index && n == s->count,
            "--shard " + shard + " read as " + std::to_string(s->index) + "/" + std::to_string(s->count));
  }
}

void fuzz_eval(const std::uint8_t* data, std::size_t size) {
  // The first byte chooses which file of the evaluation gets the rest.
  if (size == 0) return;
  const EvalTree& t = eval_tree();
  const auto& [file, valid] = t.files[data[0] % t.files.size()];
  write_bytes(file, data + 1, size - 1);
  try {
    EvalOptions o;
    o.reference = t.ref;
    o.labels = t.out;
    const EvalResult r = run_eval(o);
    for (const SequenceFailure& f : r.failures) require(!f.message.empty(), "eval failure without a message");
    (void)eval_json(r, 10);
    (void)eval_table(r, 10);
  } catch (const InputError& e) {
    require(!e.reason().empty(), std::string("eval InputError without reason: ") + e.what());
  } catch (const ConfigError& e) {
    require(std::string(e.what()).find(".json") != std::string::npos, std::string("eval ConfigError: ") + e.what());
  } catch (const FuzzBug&) {
    write_bytes(file, valid.data(), valid.size());
    throw;
  } catch (const std::exception& e) {
    write_bytes(file, valid.data(), valid.size());
    bug(std::string("run_eval threw ") + e.what());
  }
  write_bytes(file, valid.data(), valid.size());
}

void fuzz_frame(const std::uint8_t* data, std::size_t size) {
  // Byte 0 = the layout of the frame: bits 0-1 its depth (0 depth/, 1 filtered/,
  // 2 a raw/ burst of 1 + bits 4-5 images, 3 the PCD form), bit 2 a colour
  // image, bit 3 that image a JPEG. The files follow, separated by
  // kFrameFileSeparator, in the order depth (or each raw image), colour; a
  // file the input does not reach is empty.
  if (size == 0) return;
  const int layout = data[0] & 3, burst = 1 + ((data[0] >> 4) & 3);
  const bool colour = (data[0] & 4) != 0 && layout != 3, jpeg = (data[0] & 8) != 0;
  const std::string rest = text_of(data + 1, size - 1), sep = kFrameFileSeparator;
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const std::size_t at = rest.find(sep, start);
    parts.push_back(rest.substr(start, at == std::string::npos ? std::string::npos : at - start));
    if (at == std::string::npos) break;
    start = at + sep.size();
  }
  std::size_t next = 0;
  auto put = [&](const fs::path& file) {
    const std::string b = next < parts.size() ? parts[next] : std::string();
    ++next;
    write_bytes(file, reinterpret_cast<const std::uint8_t*>(b.data()), b.size());
    return file;
  };
  const fs::path dir = scratch() / "frame";
  std::error_code ec;
  fs::remove_all(dir, ec);
  SequenceSource s;
  s.dir = dir;
  s.id = "seq";
  FrameFiles f;
  f.stem = "0000";
  if (layout == 3) {
    s.form = SequenceForm::kPcd;
    f.depth = put(dir / "0000.pcd");
  } else {
    f.depth = dir / "depth" / "0000.png";
    if (layout == 0) put(f.depth);
    if (layout == 1) f.filtered = put(dir / "filtered" / "0000.png");
    if (layout == 2)
      for (int i = 0; i < burst; ++i) f.raw.push_back(put(dir / "raw" / "0000" / (std::to_string(i) + ".png")));
    if (colour) f.rgb = put(dir / "rgb" / (jpeg ? "0000.jpg" : "0000.png"));
  }
  s.frames.push_back(f);
  std::vector<fs::path> files = f.raw;
  if (layout != 2) files.push_back(f.filtered ? *f.filtered : f.depth);
  if (f.rgb) files.push_back(*f.rgb);
  try {
    const Frame frame = load_frame(s, 0, FilterConfig{});
    const char* sources[] = {"depth", "filtered", "raw", "pcd"};
    require(frame.depth_source == sources[layout], "depth source " + frame.depth_source);
    require(frame.depth.width() > 0 && frame.depth.height() > 0 && frame.depth.width() <= kMaxImageSide &&
                frame.depth.height() <= kMaxImageSide,
            "frame size out of the limits");
    require(colour || layout == 3 || frame.rgb.empty(), "a colour image without a colour file");
    require(!colour || !frame.rgb.empty(), "the colour image was lost");
    require(frame.rgb.empty() || frame.rgb.same_size(frame.depth), "colour size differs from the depth's");
    for (std::size_t i = 0; i < frame.depth.size(); ++i)
      require(std::isfinite(frame.depth[i]) && frame.depth[i] >= 0.0f, "depth not finite or negative");
  } catch (const InputError& e) {
    require(std::find(files.begin(), files.end(), fs::path(e.file())) != files.end(),
            "InputError names '" + e.file() + "', not a file of the frame: " + e.what());
    require(!e.reason().empty(), "InputError without a reason");
  } catch (const FuzzBug&) {
    throw;
  } catch (const std::exception& e) {
    bug(std::string("load_frame threw ") + e.what());
  }
}

void fuzz_coco(const std::uint8_t* data, std::size_t size) {
  // A sequence's coco.json as the corpus annotations (build and merge) read it back.
  const fs::path out = scratch() / "coco" / "out", file = out / "seq" / "coco.json";
  write_bytes(file, data, size);
  BuildResult r;
  SequenceResult s;
  s.id = "seq";
  s.ok = true;
  r.sequences.push_back(s);
  BuildOptions o;
  o.dataset = scratch() / "coco" / "data";
  o.out = out;
  std::string written;
  try {
    written = corpus_coco_json(r, o);
  } catch (const InputError& e) {
    check_input_error(e, file.string());
    return;
  } catch (const std::exception& e) {
    bug(std::string("corpus_coco_json threw ") + e.what());
  }
  try {
    const nlohmann::json j = nlohmann::json::parse(written);
    require(j.at("images").is_array() && j.at("annotations").is_array() && j.at("categories").is_array(),
            "corpus coco.json lacks images, annotations or categories");
  } catch (const nlohmann::json::exception& e) {
    bug(std::string("corpus coco.json is not JSON: ") + e.what());
  }
}

void fuzz_shard_stats(const std::uint8_t* data, std::size_t size) {
  // Shard 0's dataset_stats.json, from which gtbuild merge takes the build's options.
  const fs::path file = scratch() / "shard-stats" / "dataset_stats.json";
  write_bytes(file, data, size);
  try {
    const BuildOptions o = shard_build_options(file, scratch() / "shard-stats");
    validate_config(o.config);
  } catch (const InputError& e) {
    check_input_error(e, file.string());
  } catch (const ConfigError& e) {
    require(std::string(e.what()).find(file.string()) != std::string::npos ||
                std::string(e.what()).find("config item '") != std::string::npos,
            std::string("ConfigError names neither the file nor the item: ") + e.what());
  } catch (const std::exception& e) {
    bug(std::string("shard_build_options threw ") + e.what());
  }
}

// ------------------------------------------------------------------ masks

void fuzz_masks(const std::uint8_t* data, std::size_t size) {
  // A mask file beside an edit file (edits_io.hpp): every mask it accepts
  // covers its image exactly and is named by its content.
  const std::string file = "edits.masks";
  std::vector<EditProblem> problems;
  std::map<std::string, StoredMask> masks;
  try {
    masks = parse_mask_file(text_of(data, size), file, problems);
  } catch (const std::exception& e) {
    bug(std::string("parse_mask_file threw instead of reporting a problem: ") + e.what());
  }
  for (const EditProblem& p : problems) {
    require(p.file == file, "problem names file '" + p.file + "'");
    require(!p.reason.empty(), "problem without a reason: " + p.describe());
  }
  for (const auto& [key, m] : masks) {
    require(mask_key(m.width, m.height, m.counts) == key, "a mask accepted under another name: " + key);
    const Mask mask = mask_from_runs(m.counts, m.width, m.height);  // throws (a bug) unless the runs cover it
    const std::vector<std::uint32_t> runs = mask_runs(mask);
    require(mask_from_runs(runs, m.width, m.height).size() == mask.size(), "mask_runs of an accepted mask");
  }
  // Written back, the accepted masks read the same.
  std::vector<EditProblem> again;
  const std::map<std::string, StoredMask> back = parse_mask_file(mask_file_text(masks), file, again);
  require(again.empty() && back.size() == masks.size(), "mask_file_text of accepted masks does not read back");
}

void fuzz_annotator_coco(const std::uint8_t* data, std::size_t size) {
  // An annotator's COCO export of a task of two 8x6 frames (k = 2 and 3),
  // read back by `gtbuild edits import` (corrections.hpp).
  const std::string file = "instances_default.json";
  std::vector<TaskImage> images = {{"s~0001", "s", "0001", 2, 8, 6, {}}, {"s~0002", "s", "0002", 3, 8, 6, {}}};
  std::map<std::string, const TaskImage*> task;
  for (const TaskImage& t : images) task[t.name] = &t;
  std::map<std::string, LabelImage> shown;
  LabelImage a(8, 6, 1), b(8, 6, 1);
  a(2, 2) = 2;
  b(2, 2) = 2;
  b(5, 3) = 3;
  b(0, 0) = 0;
  shown["s~0001"] = a;
  shown["s~0002"] = b;
  std::map<std::string, LabelImage> out;
  try {
    out = parse_annotator_coco(text_of(data, size), file, task, shown);
  } catch (const InputError& e) {
    check_input_error(e, file);
    return;
  } catch (const std::exception& e) {
    bug(std::string("parse_annotator_coco threw ") + e.what());
  }
  for (const auto& [name, labels] : out) {
    const auto t = task.find(name);
    require(t != task.end(), "a correction of no image of the task: " + name);
    require(labels.same_size(8, 6), "a correction of another size: " + name);
    for (std::size_t i = 0; i < labels.size(); ++i)
      require(labels[i] <= t->second->index, "a corrected label above the frame's k in " + name);
  }
}

void fuzz_sweep_grid(const std::uint8_t* data, std::size_t size) {
  // One --grid ITEM=V1,V2,... per line; the axes that parse are expanded over
  // the defaults like `gtbuild sweep` does.
  const std::string text = text_of(data, size);
  std::vector<GridAxis> axes;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string arg = text.substr(start, end - start);
    start = end + 1;
    if (arg.find('\0') != std::string::npos) continue;  // not expressible as a command-line argument
    try {
      GridAxis axis = parse_grid_axis(arg);
      require(!axis.item.empty() && !axis.values.empty(), "parse_grid_axis returned an empty axis for: " + arg);
      for (const std::string& v : axis.values) {
        require(!v.empty() && v.front() != ' ' && v.back() != ' ', "grid value not trimmed: '" + v + "'");
        Config c;
        set_config_item(c, axis.item, v);  // a value the parser accepted is one the item takes
      }
      axes.push_back(std::move(axis));
    } catch (const ConfigError& e) {
      const std::string msg = e.what();
      require(!msg.empty() && (msg.rfind("--grid '", 0) == 0 || msg.find(": ") != std::string::npos),
              "grid error names neither the argument nor the item: " + msg);
    } catch (const FuzzBug&) {
      throw;
    } catch (const std::exception& e) {
      bug(std::string("parse_grid_axis threw ") + e.what());
    }
  }
  if (axes.empty()) return;
  std::size_t product = 1;
  for (const GridAxis& a : axes) product = std::min<std::size_t>(product * a.values.size(), 1u << 20);
  if (product > 256) return;  // expansion is linear in the points; keep each input fast
  try {
    const std::vector<SweepPoint> points = expand_grid(Config{}, axes, true);
    require(points.size() == product, "expand_grid gave " + std::to_string(points.size()) +
                                          " points for a product of " + std::to_string(product));
    std::set<std::string> names;
    for (const SweepPoint& p : points) {
      require(names.insert(p.name).second, "two sweep points named " + p.name);
      require(p.values.size() == axes.size(), "a sweep point without a value per axis");
      validate_config(p.config);
    }
  } catch (const ConfigError& e) {
    require(std::string(e.what()).size() > 0, "empty expand_grid error");
  } catch (const FuzzBug&) {
    throw;
  } catch (const std::exception& e) {
    bug(std::string("expand_grid threw ") + e.what());
  }
}

std::vector<TargetInfo> all_targets() {
  return {
      {"edits", fuzz_edits, "parse_edit_file, validate_edit_frames/pixels, then apply_edits (src/io/edits_io.cpp)"},
      {"config_json", fuzz_config_json, "apply_config_json + validate_config (src/config/config_io.cpp)"},
      {"config_set", fuzz_config_set, "--set ITEM=VALUE: apply_config_assignment (src/config/config_io.cpp)"},
      {"camera_json", fuzz_camera_json, "parse_camera_json (src/io/dataset.cpp)"},
      {"image", fuzz_image, "read_image_header, decode_depth_png/rgb/label_png/cluster_png (src/io/image_io.cpp)"},
      {"pcd", fuzz_pcd, "read_organized_pcd, gtbuild's PCD reader (src/io/pcd_read.cpp)"},
      {"stats_json", fuzz_stats_json, "parse_sequence_stats (src/pipeline/stats_json.cpp)"},
      {"manifest", fuzz_manifest, "load_manifest (src/pipeline/manifest.cpp)"},
      {"shard", fuzz_shard, "--shard I/N|auto: parse_shard (src/app/cmd_build.cpp)"},
      {"eval", fuzz_eval, "run_eval on a reference + labels tree (src/pipeline/evaluate.cpp)"},
      {"frame", fuzz_frame, "load_frame: depth/, filtered/, a raw/ burst or a PCD, with rgb (src/io/frame_loader.cpp)"},
      {"coco", fuzz_coco, "a sequence's coco.json read back by corpus_coco_json (src/pipeline/coco.cpp)"},
      {"sweep_grid", fuzz_sweep_grid,
       "--grid ITEM=V1,V2,...: parse_grid_axis, then expand_grid (src/pipeline/sweep.cpp)"},
      {"shard_stats", fuzz_shard_stats, "shard 0's dataset_stats.json read by merge: shard_build_options (merge.cpp)"},
      {"annotator_coco", fuzz_annotator_coco,
       "an annotator's COCO export read by gtbuild edits import: parse_annotator_coco (src/pipeline/corrections.cpp)"},
      {"masks", fuzz_masks,
       "an edit file's mask file: parse_mask_file, rle_from_string (src/io/edits_io.cpp, rle.cpp)"},
  };
}

}  // namespace gtbuild::fuzz
