#include "gtbuild/io/dataset.hpp"
#include "gtbuild/config/json_checks.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/bag.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/safe_paths.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMaxFrames = 65534;  // labels are 16-bit: k <= 65535

// Depth images: 16-bit PNG, or TIFF (32-bit float in metres, or 16-bit).
const std::initializer_list<const char*> kDepthExts = {".png", ".tif", ".tiff"};
constexpr const char* kDepthKinds = "PNG or TIFF depth";

bool has_ext(const fs::path& p, std::initializer_list<const char*> exts) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), ::tolower);
  for (const char* x : exts)
    if (e == x) return true;
  return false;
}

/// Well-formed UTF-8 (no overlong forms, surrogates or code points above U+10FFFF).
bool valid_utf8(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    const std::size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    if (n == 0 || i + n > s.size()) return false;
    std::uint32_t cp = n == 1 ? c : n == 2 ? (c & 0x1Fu) : n == 3 ? (c & 0x0Fu) : (c & 0x07u);
    for (std::size_t k = 1; k < n; ++k) {
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d >> 6) != 0x2) return false;
      cp = (cp << 6) | (d & 0x3Fu);
    }
    const std::uint32_t min[] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < min[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += n;
  }
  return true;
}

/// Sequence ids and frame stems go into the JSON outputs (and their names into
/// OUT): they must be UTF-8 to be written as they are.
void require_utf8_name(const std::string& name, const fs::path& file) {
  if (!valid_utf8(name))
    throw InputError(file.string(), "name is not valid UTF-8 (the outputs are JSON): rename it");
}

bool hidden(const fs::path& p) {
  const std::string n = p.filename().string();
  return !n.empty() && n[0] == '.';
}

/// Entries of a directory sorted by name (byte-wise). Errors -> InputError(dir).
std::vector<fs::directory_entry> list_dir(const fs::path& dir) {
  std::vector<fs::directory_entry> out;
  std::error_code ec;
  fs::directory_iterator it(dir, ec), end;
  if (ec) throw InputError(dir.string(), "cannot list directory: " + ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec) throw InputError(dir.string(), "cannot list directory: " + ec.message());
    if (!hidden(it->path())) out.push_back(*it);
  }
  if (ec) throw InputError(dir.string(), "cannot list directory: " + ec.message());
  std::sort(out.begin(), out.end(),
            [](const auto& a, const auto& b) { return a.path().filename().string() < b.path().filename().string(); });
  return out;
}

bool is_dir(const fs::directory_entry& e) {
  std::error_code ec;
  return e.is_directory(ec);
}
bool is_file(const fs::directory_entry& e) {
  std::error_code ec;
  return e.is_regular_file(ec);
}

/// stem -> file for the regular files of `dir` with one of `exts`; other
/// regular files are an error ("unexpected file").
std::map<std::string, fs::path> files_by_stem(const fs::path& dir, std::initializer_list<const char*> exts,
                                              const char* what, const char* kinds) {
  std::map<std::string, fs::path> out;
  for (const auto& e : list_dir(dir)) {
    const bool image_name = has_ext(e.path(), exts);
    if (is_dir(e) && !image_name) continue;
    if (!is_file(e)) {
      std::error_code ec;
      const fs::file_status st = fs::status(e.path(), ec);
      if (ec || !fs::exists(st))  // dangling, or a loop (ELOOP)
        throw InputError(e.path().string(), "broken symbolic link" + (ec ? " (" + ec.message() + ")" : std::string()));
      // A frame that cannot be read: a directory, FIFO, socket or device with an image's name.
      if (image_name)
        throw InputError(e.path().string(), fs::is_directory(st) ? "not a regular file (a directory)"
                                            : fs::is_fifo(st)    ? "not a regular file (a FIFO)"
                                                                 : "not a regular file");
      continue;  // other FIFOs, sockets: not ours
    }
    if (!image_name)
      throw InputError(e.path().string(),
                       std::string("unexpected file in ") + what + "/ (expected " + kinds + " images)");
    const std::string stem = e.path().stem().string();
    if (!out.emplace(stem, e.path()).second)
      throw InputError(e.path().string(), "two files for frame '" + stem + "' (" + out[stem].filename().string() +
                                              " and " + e.path().filename().string() + ")");
  }
  return out;
}

std::optional<std::pair<CameraFile, std::string>> find_camera(const fs::path& dir, const fs::path& root) {
  fs::path d = dir;
  const fs::path stop = root.lexically_normal();
  for (int guard = 0; guard < 256; ++guard) {
    const fs::path f = d / "camera.json";
    std::error_code ec;
    if (fs::exists(f, ec)) return std::make_pair(parse_camera_file(read_text_file(f), f.string()), f.string());
    if (d.lexically_normal() == stop || !d.has_parent_path() || d.parent_path() == d) break;
    d = d.parent_path();
  }
  return std::nullopt;
}

class Walker {
 public:
  Walker(const fs::path& root, const DiscoveryOptions& options)
      : root_(root), camera_root_(is_bag_file(root) ? root.parent_path() : root), options_(options) {
    for (const auto& x : options.exclude) {
      struct stat st {};
      if (::stat(x.c_str(), &st) == 0) excluded_.insert({st.st_dev, st.st_ino});
      excluded_paths_.push_back(resolved(x));
    }
  }

  void walk(const fs::path& dir) {
    struct stat st {};
    if (::stat(dir.c_str(), &st) != 0) {
      result.warnings.push_back(dir.string() + ": cannot stat directory, skipped");
      return;
    }
    const std::pair<dev_t, ino_t> key{st.st_dev, st.st_ino};
    if (excluded_.count(key)) return;
    // A symbolic link into the output tree: its files are outputs, never recordings.
    if (!excluded_paths_.empty()) {
      const fs::path real = resolved(dir);
      for (const fs::path& x : excluded_paths_)
        if (lies_within(real, x)) {
          result.warnings.push_back(dir.string() + ": leads into the output directory " + x.string() +
                                    " (a symbolic link?), skipped");
          return;
        }
    }
    if (!visited_.insert(key).second) {
      result.warnings.push_back(dir.string() + ": directory already visited (symbolic link loop?), skipped");
      return;
    }
    std::vector<fs::directory_entry> entries;
    try {
      entries = list_dir(dir);
    } catch (const InputError& e) {
      result.failures.push_back({id_of(dir), e.what()});
      return;
    }
    bool has_depth = false, has_pcd = false;
    std::vector<fs::path> bags;
    for (const auto& e : entries) {
      if (e.path().filename() == "depth" && is_dir(e)) has_depth = true;
      if (is_file(e) && has_ext(e.path(), {".pcd"})) has_pcd = true;
      if (is_file(e) && has_ext(e.path(), {".bag"})) bags.push_back(e.path());
    }
    if (has_depth && !bags.empty())
      result.warnings.push_back(bags.front().string() + ": a ROS bag inside the PNG sequence " + dir.string() +
                                " is not read (move it out of the sequence to build it)");
    if (has_depth || has_pcd) {
      add_sequence(dir, has_depth ? SequenceForm::kPng : SequenceForm::kPcd);
      if (has_depth) return;
    }
    for (const fs::path& b : bags) add_sequence(b, SequenceForm::kBag);
    if (has_pcd) return;
    for (const auto& e : entries)
      if (is_dir(e)) walk(e.path());
  }

  /// The dataset path is a bag file itself.
  void walk_bag_root(const fs::path& file) { add_sequence(file, SequenceForm::kBag); }

  Discovery result;

 private:
  std::string id_of(const fs::path& dir) const {
    if (has_ext(dir, {".bag"}) && !fs::is_directory(dir)) {
      // A bag: its path without ".bag" (the root itself: its name).
      const std::string rel = relative_id(dir, root_);
      const fs::path p = rel == "." ? dir.filename() : fs::path(rel);
      return (p.parent_path() / p.stem()).generic_string();
    }
    const std::string rel = relative_id(dir, root_);
    if (rel == ".") {
      const fs::path name = fs::weakly_canonical(root_).filename();
      return name.empty() ? std::string("dataset") : name.string();
    }
    return rel;
  }

  void add_sequence(const fs::path& dir, SequenceForm form) {
    SequenceSource s;
    s.dir = dir;
    s.id = id_of(dir);
    s.form = form;
    try {
      require_utf8_name(s.id, dir);
      // camera.json: in the sequence (a bag: beside it), then in each parent up to the root.
      if (auto cam = find_camera(form == SequenceForm::kBag ? dir.parent_path() : dir, camera_root_)) {
        s.camera = cam->first.depth;
        s.colour_camera = cam->first.colour;
        s.camera_file = cam->second;
        s.camera_origin = CameraOrigin::kFile;
        s.camera_source = cam->second;
      } else {
        s.camera_origin = CameraOrigin::kDefault;
        s.camera_source = "default (Kinect v1)";
      }
      if (form == SequenceForm::kPng)
        collect_png(s);
      else if (form == SequenceForm::kPcd)
        collect_pcd(s);
      else
        scan_bag(dir, options_.bag, s);  // may replace the camera by the bag's
      for (const FrameFiles& f : s.frames) require_utf8_name(f.stem, f.depth);
      if (s.frames.size() > kMaxFrames)
        throw InputError(dir.string(), std::to_string(s.frames.size()) + " frames: at most " +
                                           std::to_string(kMaxFrames) + " fit the 16-bit label encoding");
      s.edits = find_edits(s);
      result.sequences.push_back(std::move(s));
    } catch (const InputError& e) {
      result.failures.push_back({s.id, e.what()});
    }
  }

  std::optional<fs::path> find_edits(const SequenceSource& s) const {
    std::error_code ec;
    if (options_.edits_root) {
      const fs::path a = *options_.edits_root / (s.id + ".json");
      const fs::path b = *options_.edits_root / s.id / "edits.json";
      const bool ea = fs::exists(a, ec), eb = fs::exists(b, ec);
      if (ea && eb)
        throw InputError(a.string(), "two edit files for sequence '" + s.id + "' (also " + b.string() + ")");
      if (ea) return a;
      if (eb) return b;
      return std::nullopt;
    }
    // A bag's edit file is beside it: rec.bag -> rec.edits.json.
    const fs::path f = s.form == SequenceForm::kBag ? s.dir.parent_path() / (s.dir.stem().string() + ".edits.json")
                                                    : s.dir / "edits.json";
    if (fs::exists(f, ec)) return f;
    return std::nullopt;
  }

  static void collect_png(SequenceSource& s) {
    const fs::path depth_dir = s.dir / "depth";
    const auto depth = files_by_stem(depth_dir, kDepthExts, "depth", kDepthKinds);
    if (depth.empty()) throw InputError(depth_dir.string(), "no depth frames (depth/<stem>.png or .tif)");
    std::error_code ec;
    std::map<std::string, fs::path> filtered, rgb;
    std::map<std::string, std::vector<fs::path>> raw;
    const bool has_filtered = fs::is_directory(s.dir / "filtered", ec);
    // raw/ must cover every frame also beside filtered/ (which is then used): an
    // incomplete raw/ is a damaged recording either way (SPEC §1, README).
    const bool has_raw = fs::is_directory(s.dir / "raw", ec);
    const bool has_rgb = fs::is_directory(s.dir / "rgb", ec);
    if (has_filtered) filtered = files_by_stem(s.dir / "filtered", kDepthExts, "filtered", kDepthKinds);
    if (has_rgb) rgb = files_by_stem(s.dir / "rgb", {".png", ".jpg", ".jpeg"}, "rgb", "PNG or JPEG");
    if (has_raw) {
      for (const auto& e : list_dir(s.dir / "raw")) {
        if (!is_dir(e))
          throw InputError(e.path().string(), "unexpected file in raw/ (expected raw/<stem>/<n>.png or .tif)");
        auto burst = files_by_stem(e.path(), kDepthExts, ("raw/" + e.path().filename().string()).c_str(), kDepthKinds);
        std::vector<fs::path> files;
        for (auto& [stem, p] : burst) files.push_back(p);
        if (files.empty()) throw InputError(e.path().string(), "empty burst: no raw frames");
        raw.emplace(e.path().filename().string(), std::move(files));
      }
    }
    auto extra = [&](const auto& m, const fs::path& dir, const char* ext) {
      for (const auto& kv : m)
        if (!depth.count(kv.first))
          throw InputError((dir / (kv.first + ext)).string(), "has no depth frame depth/" + kv.first + ".*");
    };
    extra(filtered, s.dir / "filtered", ".png");
    extra(raw, s.dir / "raw", "/");
    for (const auto& kv : rgb)
      if (!depth.count(kv.first)) throw InputError(kv.second.string(), "has no depth frame depth/" + kv.first + ".*");
    for (const auto& [stem, path] : depth) {
      FrameFiles f;
      f.stem = stem;
      f.depth = path;
      if (has_filtered) {
        auto it = filtered.find(stem);
        if (it == filtered.end())
          throw InputError((s.dir / "filtered" / (stem + ".png")).string(), "missing (filtered/ lacks this frame)");
        f.filtered = it->second;
      }
      if (has_raw) {
        auto it = raw.find(stem);
        if (it == raw.end()) throw InputError((s.dir / "raw" / stem).string(), "missing burst (raw/ lacks this frame)");
        if (!has_filtered) f.raw = it->second;
      }
      if (has_rgb) {
        auto it = rgb.find(stem);
        if (it == rgb.end())
          throw InputError((s.dir / "rgb" / (stem + ".png")).string(), "missing (rgb/ lacks this frame)");
        f.rgb = it->second;
      }
      s.frames.push_back(std::move(f));
    }
  }

  static void collect_pcd(SequenceSource& s) {
    for (const auto& e : list_dir(s.dir)) {
      if (!is_file(e) || !has_ext(e.path(), {".pcd"})) continue;
      FrameFiles f;
      f.stem = e.path().stem().string();
      f.depth = e.path();
      s.frames.push_back(std::move(f));
    }
  }

  fs::path root_;
  fs::path camera_root_;  ///< camera.json is looked up to here (a bag root: its directory)
  const DiscoveryOptions& options_;
  std::set<std::pair<dev_t, ino_t>> visited_;
  std::set<std::pair<dev_t, ino_t>> excluded_;
  std::vector<fs::path> excluded_paths_;  ///< resolved
};

}  // namespace

namespace {

/// A JSON number field of `j`, or nothing when absent. Throws InputError(file) naming `path`.
std::optional<double> number_field(const nlohmann::json& j, const char* name, const std::string& path,
                                   const std::string& file) {
  if (!j.contains(name)) return std::nullopt;
  const auto& v = j[name];
  if (!v.is_number()) throw InputError(file, "field '" + path + name + "' must be a number");
  return v.get<double>();
}

/// A size field: a positive integer number of pixels.
std::optional<int> pixels_field(const nlohmann::json& j, const char* name, const std::string& path,
                                const std::string& file) {
  const std::optional<double> v = number_field(j, name, path, file);
  if (!v) return std::nullopt;
  if (!(*v >= 1.0 && *v <= 1e6) || std::floor(*v) != *v)
    throw InputError(file, "field '" + path + name + "' must be a positive whole number of pixels");
  return static_cast<int>(*v);
}

/// Fields of an object that are not among `known`: a misspelt key must not be ignored.
void reject_unknown(const nlohmann::json& j, std::initializer_list<const char*> known, const std::string& path,
                    const std::string& file) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool ok = false;
    for (const char* k : known) ok = ok || it.key() == k;
    if (!ok) {
      std::string list;
      for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      throw InputError(file, "unknown field '" + path + it.key() + "' (expected " + list + ")");
    }
  }
}

/// "distortion": {"k1":…, "k2":…, "p1":…, "p2":…, "k3":…} (absent coefficients
/// are 0) or [k1, k2, p1, p2(, k3)] in OpenCV's and ROS's order.
Distortion parse_distortion(const nlohmann::json& v, const std::string& path, const std::string& file) {
  Distortion d;
  double* fields[] = {&d.k1, &d.k2, &d.p1, &d.p2, &d.k3};
  if (v.is_array()) {
    if (v.size() != 4 && v.size() != 5)
      throw InputError(file, "field '" + path + "' must list 4 or 5 coefficients [k1, k2, p1, p2, k3], got " +
                                 std::to_string(v.size()));
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number()) throw InputError(file, "field '" + path + "' must list numbers");
      *fields[i] = v[i].get<double>();
    }
    return d;
  }
  if (!v.is_object())
    throw InputError(file, "field '" + path + "' must be an object {\"k1\": …} or an array [k1, k2, p1, p2, k3]");
  reject_unknown(v, {"k1", "k2", "p1", "p2", "k3"}, path + ".", file);
  const char* names[] = {"k1", "k2", "p1", "p2", "k3"};
  for (int i = 0; i < 5; ++i)
    if (const auto x = number_field(v, names[i], path + ".", file)) *fields[i] = *x;
  return d;
}

/// fx, fy, cx, cy (required), width, height, distortion of one camera object.
void parse_lens(const nlohmann::json& j, const std::string& path, const std::string& file, CameraIntrinsics& c) {
  double* req[] = {&c.fx, &c.fy, &c.cx, &c.cy};
  const char* names[] = {"fx", "fy", "cx", "cy"};
  for (int i = 0; i < 4; ++i) {
    const auto x = number_field(j, names[i], path, file);
    if (!x) throw InputError(file, "missing field '" + path + names[i] + "'");
    *req[i] = *x;
  }
  if (const auto x = pixels_field(j, "width", path, file)) c.width = *x;
  if (const auto x = pixels_field(j, "height", path, file)) c.height = *x;
  if (j.contains("distortion")) c.distortion = parse_distortion(j["distortion"], path + "distortion", file);
}

/// "depth_to_colour": {"rotation": [[r00, r01, r02], [r10, …], [r20, …]], "translation": [tx, ty, tz]}.
void parse_extrinsics(const nlohmann::json& j, const std::string& file, ColourCamera& c) {
  const std::string path = "depth_to_colour";
  if (!j.is_object()) throw InputError(file, "field '" + path + "' must be an object {\"rotation\", \"translation\"}");
  reject_unknown(j, {"rotation", "translation"}, path + ".", file);
  if (!j.contains("rotation") || !j.contains("translation"))
    throw InputError(file, "field '" + path + "' needs both 'rotation' (3x3, rows) and 'translation' (3, metres)");
  const auto& r = j["rotation"];
  if (!r.is_array() || r.size() != 3)
    throw InputError(file, "field '" + path + ".rotation' must be 3 rows of 3 numbers");
  for (int row = 0; row < 3; ++row) {
    if (!r[row].is_array() || r[row].size() != 3)
      throw InputError(file, "field '" + path + ".rotation' must be 3 rows of 3 numbers");
    for (int col = 0; col < 3; ++col) {
      if (!r[row][col].is_number()) throw InputError(file, "field '" + path + ".rotation' must be 3 rows of 3 numbers");
      c.rotation(row, col) = r[row][col].get<double>();
    }
  }
  const auto& t = j["translation"];
  if (!t.is_array() || t.size() != 3) throw InputError(file, "field '" + path + ".translation' must be 3 numbers [m]");
  for (int i = 0; i < 3; ++i) {
    if (!t[i].is_number()) throw InputError(file, "field '" + path + ".translation' must be 3 numbers [m]");
    c.translation(i) = t[i].get<double>();
  }
}

}  // namespace

CameraFile parse_camera_file(const std::string& text, const std::string& file) {
  nlohmann::json j;
  try {
    j = parse_json(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(file, "invalid JSON at " + text_location(text, e.byte > 0 ? e.byte - 1 : 0));
  } catch (const nlohmann::json::exception& e) {  // a number too large for a double (1e999): out_of_range.406
    throw InputError(file, std::string("invalid JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(file, "camera.json must be a JSON object");
  CameraFile out;
  CameraIntrinsics& c = out.depth;
  parse_lens(j, "", file, c);
  if (const auto x = number_field(j, "depth_scale", "", file)) c.depth_scale = *x;
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(file, e.what());
  }
  const bool has_colour = j.contains("colour"), has_extrinsics = j.contains("depth_to_colour");
  if (has_colour != has_extrinsics)
    throw InputError(file, has_colour ? "'colour' needs 'depth_to_colour' (the extrinsics) to register the colour"
                                      : "'depth_to_colour' needs 'colour' (the colour camera's intrinsics)");
  if (has_colour) {
    const auto& jc = j["colour"];
    if (!jc.is_object()) throw InputError(file, "field 'colour' must be an object {\"fx\", \"fy\", …}");
    reject_unknown(jc, {"fx", "fy", "cx", "cy", "width", "height", "distortion"}, "colour.", file);
    ColourCamera cc;
    parse_lens(jc, "colour.", file, cc.intrinsics);
    parse_extrinsics(j["depth_to_colour"], file, cc);
    try {
      cc.validate();
    } catch (const std::invalid_argument& e) {
      throw InputError(file, e.what());
    }
    out.colour = cc;
  }
  return out;
}

CameraIntrinsics parse_camera_json(const std::string& text, const std::string& file) {
  return parse_camera_file(text, file).depth;
}

std::string default_camera_warning(const SequenceSource& s) {
  const CameraIntrinsics d = CameraIntrinsics::kinect_v1();
  char values[160];
  std::snprintf(values, sizeof values, "fx = %g, fy = %g, cx = %g, cy = %g px, depth_scale = %g m", d.fx, d.fy, d.cx,
                d.cy, d.depth_scale);
  return std::string("no camera.json") + (s.form == SequenceForm::kBag ? " and no camera_info topic in the bag" : "") +
         ": the Kinect v1 default intrinsics are used (" + values +
         "); the point clouds, meshes, object areas and shapes depend on them - give the camera in a camera.json "
         "in the sequence's directory or a parent (docs/input.md)";
}

bool is_bag_file(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec) && has_ext(path, {".bag"});
}

Discovery discover_dataset(const fs::path& root, const DiscoveryOptions& options) {
  std::error_code ec;
  if (!fs::exists(root, ec)) throw InputError(root.string(), "dataset directory does not exist");
  const bool bag_root = is_bag_file(root);
  if (!bag_root && !fs::is_directory(root, ec))
    throw InputError(root.string(), "dataset path is not a directory (nor a ROS .bag file)");
  Walker w(root, options);
  if (bag_root)
    w.walk_bag_root(root);
  else
    w.walk(root);
  auto by_id = [](const auto& a, const auto& b) { return a.id < b.id; };
  std::stable_sort(w.result.sequences.begin(), w.result.sequences.end(), by_id);
  // A bag rec.bag beside a sequence directory rec/ would share its output path.
  std::vector<SequenceSource> unique;
  for (SequenceSource& s : w.result.sequences) {
    if (!unique.empty() && unique.back().id == s.id) {
      const SequenceSource& bag = s.form == SequenceForm::kBag ? s : unique.back();
      w.result.failures.push_back(
          {s.id, bag.dir.string() + ": the sequence id '" + s.id + "' (its output path) is also that of " +
                     (s.form == SequenceForm::kBag ? unique.back() : s).dir.string() + ": rename one of them"});
      if (unique.back().form == SequenceForm::kBag) unique.back() = std::move(s);
      continue;
    }
    unique.push_back(std::move(s));
  }
  w.result.sequences = std::move(unique);
  std::sort(w.result.failures.begin(), w.result.failures.end(), by_id);
  return std::move(w.result);
}

}  // namespace gtbuild
