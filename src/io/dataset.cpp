#include "gtbuild/dataset.hpp"
#include "gtbuild/json_checks.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "gtbuild/config_io.hpp"
#include "gtbuild/errors.hpp"
#include "gtbuild/files.hpp"
#include "gtbuild/safe_paths.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMaxFrames = 65534;  // labels are 16-bit: k <= 65535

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
                                              const char* what) {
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
      throw InputError(e.path().string(), std::string("unexpected file in ") + what + "/ (expected " +
                                              (exts.size() > 1 ? "PNG or JPEG" : "PNG") + " images)");
    const std::string stem = e.path().stem().string();
    if (!out.emplace(stem, e.path()).second)
      throw InputError(e.path().string(), "two files for frame '" + stem + "' (" + out[stem].filename().string() +
                                              " and " + e.path().filename().string() + ")");
  }
  return out;
}

std::optional<std::pair<CameraIntrinsics, std::string>> find_camera(const fs::path& dir, const fs::path& root) {
  fs::path d = dir;
  const fs::path stop = root.lexically_normal();
  for (int guard = 0; guard < 256; ++guard) {
    const fs::path f = d / "camera.json";
    std::error_code ec;
    if (fs::exists(f, ec)) return std::make_pair(parse_camera_json(read_text_file(f), f.string()), f.string());
    if (d.lexically_normal() == stop || !d.has_parent_path() || d.parent_path() == d) break;
    d = d.parent_path();
  }
  return std::nullopt;
}

class Walker {
 public:
  Walker(const fs::path& root, const DiscoveryOptions& options) : root_(root), options_(options) {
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
    for (const auto& e : entries) {
      if (e.path().filename() == "depth" && is_dir(e)) has_depth = true;
      if (is_file(e) && has_ext(e.path(), {".pcd"})) has_pcd = true;
    }
    if (has_depth || has_pcd) {
      add_sequence(dir, has_depth ? SequenceForm::kPng : SequenceForm::kPcd);
      return;
    }
    for (const auto& e : entries)
      if (is_dir(e)) walk(e.path());
  }

  Discovery result;

 private:
  std::string id_of(const fs::path& dir) const {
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
      if (form == SequenceForm::kPng)
        collect_png(s);
      else
        collect_pcd(s);
      require_utf8_name(s.id, dir);
      for (const FrameFiles& f : s.frames) require_utf8_name(f.stem, f.depth);
      if (s.frames.size() > kMaxFrames)
        throw InputError(dir.string(), std::to_string(s.frames.size()) + " frames: at most " +
                                           std::to_string(kMaxFrames) + " fit the 16-bit label encoding");
      if (auto cam = find_camera(dir, root_)) {
        s.camera = cam->first;
        s.camera_file = cam->second;
      }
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
    const fs::path f = s.dir / "edits.json";
    if (fs::exists(f, ec)) return f;
    return std::nullopt;
  }

  static void collect_png(SequenceSource& s) {
    const fs::path depth_dir = s.dir / "depth";
    const auto depth = files_by_stem(depth_dir, {".png"}, "depth");
    if (depth.empty()) throw InputError(depth_dir.string(), "no depth frames (depth/<stem>.png)");
    std::error_code ec;
    std::map<std::string, fs::path> filtered, rgb;
    std::map<std::string, std::vector<fs::path>> raw;
    const bool has_filtered = fs::is_directory(s.dir / "filtered", ec);
    // raw/ must cover every frame also beside filtered/ (which is then used): an
    // incomplete raw/ is a damaged recording either way (SPEC §1, README).
    const bool has_raw = fs::is_directory(s.dir / "raw", ec);
    const bool has_rgb = fs::is_directory(s.dir / "rgb", ec);
    if (has_filtered) filtered = files_by_stem(s.dir / "filtered", {".png"}, "filtered");
    if (has_rgb) rgb = files_by_stem(s.dir / "rgb", {".png", ".jpg", ".jpeg"}, "rgb");
    if (has_raw) {
      for (const auto& e : list_dir(s.dir / "raw")) {
        if (!is_dir(e)) throw InputError(e.path().string(), "unexpected file in raw/ (expected raw/<stem>/<n>.png)");
        auto burst = files_by_stem(e.path(), {".png"}, ("raw/" + e.path().filename().string()).c_str());
        std::vector<fs::path> files;
        for (auto& [stem, p] : burst) files.push_back(p);
        if (files.empty()) throw InputError(e.path().string(), "empty burst: no raw frames");
        raw.emplace(e.path().filename().string(), std::move(files));
      }
    }
    auto extra = [&](const auto& m, const fs::path& dir, const char* ext) {
      for (const auto& kv : m)
        if (!depth.count(kv.first))
          throw InputError((dir / (kv.first + ext)).string(), "has no depth frame depth/" + kv.first + ".png");
    };
    extra(filtered, s.dir / "filtered", ".png");
    extra(raw, s.dir / "raw", "/");
    for (const auto& kv : rgb)
      if (!depth.count(kv.first))
        throw InputError(kv.second.string(), "has no depth frame depth/" + kv.first + ".png");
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
  const DiscoveryOptions& options_;
  std::set<std::pair<dev_t, ino_t>> visited_;
  std::set<std::pair<dev_t, ino_t>> excluded_;
  std::vector<fs::path> excluded_paths_;  ///< resolved
};

}  // namespace

CameraIntrinsics parse_camera_json(const std::string& text, const std::string& file) {
  nlohmann::json j;
  try {
    j = parse_json(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(file, "invalid JSON at " + text_location(text, e.byte > 0 ? e.byte - 1 : 0));
  } catch (const nlohmann::json::exception& e) {  // a number too large for a double (1e999): out_of_range.406
    throw InputError(file, std::string("invalid JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(file, "camera.json must be a JSON object");
  CameraIntrinsics c;
  auto field = [&](const char* name, double& out, bool required) {
    if (!j.contains(name)) {
      if (required) throw InputError(file, std::string("missing field '") + name + "'");
      return;
    }
    const auto& v = j[name];
    if (!v.is_number()) throw InputError(file, std::string("field '") + name + "' must be a number");
    out = v.get<double>();
  };
  field("fx", c.fx, true);
  field("fy", c.fy, true);
  field("cx", c.cx, true);
  field("cy", c.cy, true);
  field("depth_scale", c.depth_scale, false);
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(file, e.what());
  }
  return c;
}

Discovery discover_dataset(const fs::path& root, const DiscoveryOptions& options) {
  std::error_code ec;
  if (!fs::exists(root, ec)) throw InputError(root.string(), "dataset directory does not exist");
  if (!fs::is_directory(root, ec)) throw InputError(root.string(), "dataset path is not a directory");
  Walker w(root, options);
  w.walk(root);
  auto by_id = [](const auto& a, const auto& b) { return a.id < b.id; };
  std::sort(w.result.sequences.begin(), w.result.sequences.end(), by_id);
  std::sort(w.result.failures.begin(), w.result.failures.end(), by_id);
  return std::move(w.result);
}

}  // namespace gtbuild
