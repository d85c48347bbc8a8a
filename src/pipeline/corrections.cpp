// The correction round trip (corrections.hpp, docs/review.md): the export of
// a CVAT task and the import of the annotator's corrections as mask edits.
#include "gtbuild/pipeline/corrections.hpp"

#include <stdlib.h>
#include <unistd.h>

#include <minizip/unzip.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "build_steps.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/config/json_checks.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/io/rle.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "gtbuild/pipeline/coco.hpp"
#include "overlay.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {

using json = nlohmann::ordered_json;

constexpr const char* kTaskFormat = "gtbuild task 1";
constexpr const char* kCocoFile = "annotations/instances_default.json";

/// The string field `key` of an object, "" when it has none (or another type).
std::string text_field(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_string()) return "";
  return j.at(key).get<std::string>();
}

std::string category_name(std::uint16_t label) { return "object " + std::to_string(label); }

/// The label of a category name "object <label>" (label >= 2), or 0.
std::uint16_t category_label(const std::string& name) {
  const std::string prefix = "object ";
  if (name.rfind(prefix, 0) != 0 || name.size() == prefix.size() || name.size() > prefix.size() + 5) return 0;
  std::uint32_t v = 0;
  for (std::size_t i = prefix.size(); i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9') return 0;
    v = v * 10 + static_cast<std::uint32_t>(name[i] - '0');
  }
  return v >= 2 && v <= 65535 ? static_cast<std::uint16_t>(v) : 0;
}

std::string hex_colour(const Rgb& c) {
  char s[8];
  std::snprintf(s, sizeof s, "#%02x%02x%02x", c.r, c.g, c.b);
  return s;
}

/// A frame chosen for export.
struct Chosen {
  const SequenceSource* sequence = nullptr;
  std::size_t index = 0;  ///< frame index (k - 1)
};

const SequenceSource& find_sequence(const Discovery& found, const std::string& id, const fs::path& dataset) {
  for (const SequenceSource& s : found.sequences)
    if (s.id == id) return s;
  for (const SequenceFailure& f : found.failures)
    if (f.id == id) throw InputError(f.id, "sequence cannot be read: " + f.message);
  throw ConfigError("sequence '" + id + "' is not in " + dataset.string());
}

std::size_t find_frame(const SequenceSource& s, const std::string& stem) {
  for (std::size_t i = 0; i < s.frames.size(); ++i)
    if (s.frames[i].stem == stem) return i;
  throw ConfigError("frame '" + stem + "' is not a frame of sequence " + s.id);
}

/// "<id>/<stem>" -> (id, stem), split at the last '/'.
std::pair<std::string, std::string> split_frame(const std::string& text) {
  const std::size_t slash = text.rfind('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == text.size())
    throw ConfigError("--frame " + text + ": expected <sequence id>/<stem>, e.g. indoor/seq01/0003");
  return {text.substr(0, slash), text.substr(slash + 1)};
}

std::vector<Chosen> choose_frames(const ExportOptions& o, const Discovery& found) {
  std::set<std::pair<std::string, std::size_t>> seen;
  std::vector<Chosen> out;
  auto add = [&](const SequenceSource& s, std::size_t index) {
    if (seen.emplace(s.id, index).second) out.push_back({&s, index});
  };
  if (o.all) {
    for (const SequenceSource& s : found.sequences)
      if (fs::exists(o.out / s.id / "stats.json"))
        for (std::size_t i = 0; i < s.frames.size(); ++i) add(s, i);
  }
  for (const std::string& id : o.sequences) {
    const SequenceSource& s = find_sequence(found, id, o.dataset);
    for (std::size_t i = 0; i < s.frames.size(); ++i) add(s, i);
  }
  for (const std::string& f : o.frames) {
    const auto [id, stem] = split_frame(f);
    const SequenceSource& s = find_sequence(found, id, o.dataset);
    add(s, find_frame(s, stem));
  }
  if (!o.all && o.sequences.empty() && o.frames.empty()) {
    // The review queue, in its order of rank.
    const fs::path file = o.out / "review.json";
    if (!fs::exists(file))
      throw ConfigError(file.string() + " does not exist: build first, or choose frames (--all, --sequence, --frame)");
    json review;
    try {
      review = parse_json<json>(read_text_file(file));
      for (const json& e : review.at("queue")) {
        const SequenceSource& s = find_sequence(found, e.at("sequence").get<std::string>(), o.dataset);
        add(s, find_frame(s, e.at("frame").get<std::string>()));
      }
    } catch (const json::exception& e) {
      throw InputError(file.string(), std::string("not a review queue: ") + e.what());
    }
  }
  if (out.empty())
    throw ConfigError(o.all || !o.sequences.empty() || !o.frames.empty()
                          ? "no frame to export: no sequence of " + o.dataset.string() + " is built in " +
                                o.out.string()
                          : "no frame to export: the review queue of " + o.out.string() +
                                " is empty (nothing to check); choose frames with --all, --sequence or --frame");
  // Sequence order, then frame order: the task reads like the recordings.
  std::sort(out.begin(), out.end(), [](const Chosen& a, const Chosen& b) {
    return a.sequence->id != b.sequence->id ? a.sequence->id < b.sequence->id : a.index < b.index;
  });
  return out;
}

/// The picture the annotator sees: the colour as labelled (the build's rgb/
/// copy, else the input's colour of the labels' size), else the overlay.
std::pair<fs::path, std::string> frame_picture(const ExportOptions& o, const SequenceSource& s, std::size_t index,
                                               const LabelImage& labels, std::vector<std::string>& warnings) {
  const std::string& stem = s.frames[index].stem;
  const fs::path copy = o.out / s.id / "rgb" / (stem + ".png");
  if (fs::exists(copy)) return {copy, ".png"};
  if (const auto& rgb = s.frames[index].rgb) {
    const ImageHeader h = read_image_header(read_file(*rgb), rgb->string());
    if (h.width == labels.width() && h.height == labels.height()) return {*rgb, h.format == "jpeg" ? ".jpg" : ".png"};
  }
  const fs::path overlay = o.out / s.id / "overlay" / (stem + ".png");
  if (fs::exists(overlay)) {
    warnings.push_back(s.id + "/" + stem + ": no colour image of the labels' size: the task shows its overlay");
    return {overlay, ".png"};
  }
  throw InputError((o.out / s.id).string(), "frame " + stem +
                                                " has no colour image of the labels' size and no overlay: build with "
                                                "Output.Overlay=true to export it");
}

std::string json_lines(const std::vector<std::string>& items) {
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ",\n" : "\n") + items[i];
  return out + (items.empty() ? "]" : "\n]");
}

/// A directory beside `target` for building it, removed unless committed.
struct StagedTree {
  fs::path dir;
  bool committed = false;
  explicit StagedTree(const fs::path& target) {
    fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
    std::error_code ec;
    if (!fs::is_directory(parent, ec)) throw ConfigError(parent.string() + ": not a directory");
    std::string templ = (parent / ("." + target.filename().string() + ".staging.XXXXXX")).string();
    if (!mkdtemp(templ.data())) throw OutputError(templ, "cannot create a staging directory");
    dir = templ;
  }
  ~StagedTree() {
    std::error_code ec;
    if (!committed) fs::remove_all(dir, ec);
  }
};

/// What a task holds, frame by frame: its COCO images and annotations, its
/// task.json entries, and the pictures and labels written into `dir`.
struct TaskContents {
  std::vector<std::string> images, annotations, task_images;
  std::uint16_t max_label = 1;
  std::set<std::string> sequences;
  std::int64_t annotation_id = 0;

  /// Frame `c` of the build in o.out: its files into `dir`, its entries.
  void add(const ExportOptions& o, const Chosen& c, const fs::path& dir, std::vector<std::string>& warnings) {
    const SequenceSource& s = *c.sequence;
    const std::string& stem = s.frames[c.index].stem;
    const fs::path labels_file = o.out / s.id / "labels" / (stem + ".png");
    if (!fs::exists(labels_file))
      throw InputError(labels_file.string(),
                       "no labels: sequence " + s.id + " is not built (or failed) in " + o.out.string());
    const Bytes labels_png = read_file(labels_file);
    const LabelImage labels = decode_label_png(labels_png, labels_file.string());
    const auto k = static_cast<std::uint16_t>(c.index + 1);
    max_label = std::max(max_label, k);
    const std::string name = task_image_name(s.id, stem);
    const auto [picture, ext] = frame_picture(o, s, c.index, labels, warnings);
    write_file_atomic(dir / "images" / (name + ext), read_file(picture), Sync::writeback);
    write_file_atomic(dir / "labels" / (name + ".png"), labels_png, Sync::writeback);
    write_file_atomic(dir / "shown" / (name + ".png"), labels_png, Sync::writeback);
    const std::int64_t image_id = static_cast<std::int64_t>(images.size()) + 1;
    images.push_back(
        json{{"id", image_id}, {"file_name", name + ext}, {"width", labels.width()}, {"height", labels.height()}}
            .dump());
    for (const ObjectMask& m : object_masks(labels)) {
      annotations.push_back(
          json{{"id", ++annotation_id},
               {"image_id", image_id},
               {"category_id", m.label - 1},
               {"segmentation", {{"size", {labels.height(), labels.width()}}, {"counts", rle_to_string(m.counts)}}},
               {"area", m.area},
               {"bbox", {m.bbox[0], m.bbox[1], m.bbox[2], m.bbox[3]}},
               {"iscrowd", 0},
               {"attributes", {{"occluded", false}}}}
              .dump());
    }
    task_images.push_back(json{
        {"name", name},
        {"image", "images/" + name + ext},
        {"labels", "labels/" + name + ".png"},
        {"shown", "shown/" + name + ".png"},
        {"sequence", s.id},
        {"frame", stem},
        {"index", k},
        {"width", labels.width()},
        {"height",
         labels.height()}}.dump());
    sequences.insert(s.id);
  }

  /// The task's own files into `dir`: the COCO file, the label list, task.json, config.json.
  void write(const ExportOptions& o, const fs::path& dir, std::vector<std::string>& warnings) const {
    // Every label a frame of the task can have (2..k of its latest frame): the
    // annotator may also give pixels to an object the labels missed.
    json categories = json::array(), cvat_labels = json::array();
    for (std::uint32_t l = 2; l <= max_label; ++l) {
      const auto label = static_cast<std::uint16_t>(l);
      categories.push_back(json{{"id", l - 1}, {"name", category_name(label)}, {"supercategory", ""}});
      cvat_labels.push_back(json{{"name", category_name(label)},
                                 {"color", hex_colour(label_colour(label))},
                                 {"type", "any"},
                                 {"attributes", json::array()}});
    }
    const json info{{"description", "gtbuild review task: the automatic labels of " + std::to_string(images.size()) +
                                        " frames (label = object <label>)"},
                    {"version", provenance().version}};
    const std::string coco = "{\n\"licenses\": [],\n\"info\": " + info.dump() +
                             ",\n\"categories\": " + categories.dump() + ",\n\"images\": " + json_lines(images) +
                             ",\n\"annotations\": " + json_lines(annotations) + "\n}\n";
    write_file_atomic(dir / kCocoFile, coco, Sync::writeback);
    write_file_atomic(dir / "cvat_labels.json", cvat_labels.dump(1) + "\n", Sync::writeback);
    json head{{"format", kTaskFormat},
              {"dataset", fs::absolute(o.dataset).lexically_normal().string()},
              {"out", fs::absolute(o.out).lexically_normal().string()},
              {"coco", kCocoFile}};
    write_file_atomic(dir / "task.json",
                      "{\n\"format\": " + json(kTaskFormat).dump() + ",\n\"dataset\": " + head["dataset"].dump() +
                          ",\n\"out\": " + head["out"].dump() + ",\n\"coco\": " + head["coco"].dump() +
                          ",\n\"images\": " + json_lines(task_images) + "\n}\n",
                      Sync::writeback);
    // The build's configuration, for the import's labelling.
    const fs::path stats = o.out / "dataset_stats.json";
    if (fs::exists(stats)) {
      try {
        const json doc = parse_json<json>(read_text_file(stats));
        write_file_atomic(dir / "config.json", doc.at("config").dump(2) + "\n", Sync::writeback);
      } catch (const json::exception& e) {
        throw InputError(stats.string(), std::string("no build configuration in it: ") + e.what());
      }
    } else {
      warnings.push_back(stats.string() + " is missing: the task records no configuration (give the import --config)");
    }
  }
};

}  // namespace

std::string task_image_name(const std::string& sequence, const std::string& stem) {
  std::string name = sequence;
  std::replace(name.begin(), name.end(), '/', '~');
  return name + "~" + stem;
}

ExportResult export_task(const ExportOptions& o) {
  std::error_code ec;
  if (!fs::is_directory(o.out, ec)) throw ConfigError("--out " + o.out.string() + ": not a directory");
  if (fs::exists(fs::symlink_status(o.to, ec)))
    throw ConfigError("--to " + o.to.string() +
                      " exists: a task is written to a new directory (an annotator's work "
                      "in an older one is never overwritten)");
  DiscoveryOptions d;
  d.exclude.push_back(o.out);
  const Discovery found = discover_dataset(o.dataset, d);
  const std::vector<Chosen> chosen = choose_frames(o, found);
  ExportResult r;
  StagedTree staged(o.to);
  for (const char* sub : {"images", "labels", "shown", "annotations"}) fs::create_directories(staged.dir / sub);

  TaskContents task;
  for (const Chosen& c : chosen) task.add(o, c, staged.dir, r.warnings);
  task.write(o, staged.dir, r.warnings);
  sync_tree(staged.dir);
  std::error_code rename_ec;
  fs::rename(staged.dir, o.to, rename_ec);
  if (rename_ec) throw OutputError(o.to.string(), "cannot put the task in place: " + rename_ec.message());
  staged.committed = true;
  sync_dir(o.to.parent_path().empty() ? fs::path(".") : o.to.parent_path());
  r.images = task.images.size();
  r.annotations = task.annotations.size();
  r.sequences = task.sequences.size();
  return r;
}

// ---------------------------------------------------------------- import

LabelImage corrected_from_masks(const LabelImage& shown, const std::vector<std::pair<std::uint16_t, Mask>>& masks) {
  LabelImage c = shown;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c[i] >= 2) c[i] = kLabelBackground;
  std::vector<std::size_t> order(masks.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return masks[a].first < masks[b].first; });
  for (std::size_t j : order) {
    const auto& [label, m] = masks[j];
    require_same_size(c, m, "corrected_from_masks");
    for (std::size_t i = 0; i < c.size(); ++i)
      if (m[i]) c[i] = label;
  }
  return c;
}

namespace {

std::vector<TaskImage> read_task(const fs::path& dir) {
  const fs::path file = dir / "task.json";
  std::vector<TaskImage> out;
  try {
    const json doc = parse_json<json>(read_text_file(file));
    if (text_field(doc, "format") != kTaskFormat)
      throw InputError(file.string(), std::string("not a gtbuild task (\"format\": \"") + kTaskFormat + "\")");
    for (const json& im : doc.at("images")) {
      TaskImage t;
      t.name = im.at("name").get<std::string>();
      t.sequence = im.at("sequence").get<std::string>();
      t.frame = im.at("frame").get<std::string>();
      t.index = im.at("index").get<std::uint16_t>();
      t.width = im.at("width").get<int>();
      t.height = im.at("height").get<int>();
      t.shown = dir / im.at("shown").get<std::string>();
      out.push_back(std::move(t));
    }
  } catch (const json::exception& e) {
    throw InputError(file.string(), std::string("not a gtbuild task: ") + e.what());
  }
  return out;
}

/// The image name of a COCO file_name or PNG file: its file name without directories and extension.
std::string stem_of(const std::string& file_name) { return fs::path(file_name).stem().string(); }

/// The runs of an annotation's segmentation (RLE, compressed or not, or polygons).
Mask annotation_mask(const json& seg, const TaskImage& t, const std::string& where, const std::string& file) {
  const int w = t.width, h = t.height;
  if (seg.is_object()) {
    if (!seg.contains("size") || !seg.contains("counts") || seg.at("size") != json::array({h, w}))
      throw InputError(file, where + ".segmentation: an RLE mask of size [" + std::to_string(h) + ", " +
                                 std::to_string(w) + "] (the image's [height, width]) was expected, got " +
                                 (seg.contains("size") ? seg.at("size").dump() : std::string("no size")));
    std::vector<std::uint32_t> counts;
    const json& c = seg.at("counts");
    try {
      if (c.is_string()) {
        counts = rle_from_string(c.get<std::string>());
      } else if (c.is_array()) {
        for (const json& x : c) {
          if (!x.is_number_unsigned() || x.get<std::uint64_t>() > 0xFFFFFFFFULL)
            throw std::invalid_argument("RLE counts: " + x.dump() + " is not a run length");
          counts.push_back(x.get<std::uint32_t>());
        }
      } else {
        throw std::invalid_argument("RLE counts must be a string or an array of run lengths");
      }
      return mask_from_runs(counts, w, h);
    } catch (const std::invalid_argument& e) {
      throw InputError(file, where + ".segmentation: " + e.what());
    }
  }
  if (seg.is_array() && !seg.empty()) {
    // Polygons (CVAT's polygon shapes): vertices in COCO's continuous pixel
    // coordinates (pixel u covers [u, u+1), its centre at u + 1/2). A pixel
    // is in when its centre is inside the outline by the even-odd rule (a
    // rectangle from x = 5 to x = 10 covers columns 5..9); the parts of one
    // annotation are united.
    Mask m(w, h, 0);
    for (std::size_t p = 0; p < seg.size(); ++p) {
      const json& poly = seg[p];
      if (!poly.is_array() || poly.size() < 6 || poly.size() % 2 != 0)
        throw InputError(file, where + ".segmentation[" + std::to_string(p) +
                                   "]: a polygon [x1, y1, x2, y2, ...] of at least 3 points was expected");
      std::vector<std::pair<double, double>> pts;
      double x0 = w, x1 = 0, y0 = h, y1 = 0;
      for (std::size_t i = 0; i < poly.size(); i += 2) {
        if (!poly[i].is_number() || !poly[i + 1].is_number())
          throw InputError(file, where + ".segmentation[" + std::to_string(p) + "]: coordinates must be numbers");
        const double x = poly[i].get<double>(), y = poly[i + 1].get<double>();
        if (!(x >= 0 && y >= 0 && x <= w && y <= h))
          throw InputError(file, where + ".segmentation[" + std::to_string(p) + "]: point (" + poly[i].dump() + ", " +
                                     poly[i + 1].dump() + ") is outside the " + std::to_string(w) + "x" +
                                     std::to_string(h) + " image");
        pts.emplace_back(x, y);
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
      const int u_end = std::min(w, static_cast<int>(std::ceil(x1))),
                v_end = std::min(h, static_cast<int>(std::ceil(y1)));
      for (int v = static_cast<int>(y0); v < v_end; ++v) {
        const double cy = v + 0.5;
        for (int u = static_cast<int>(x0); u < u_end; ++u) {
          const double cx = u + 0.5;
          bool inside = false;
          for (std::size_t i = 0, j = pts.size() - 1; i < pts.size(); j = i++) {
            const auto [xi, yi] = pts[i];
            const auto [xj, yj] = pts[j];
            if ((yi > cy) != (yj > cy) && cx < (xj - xi) * (cy - yi) / (yj - yi) + xi) inside = !inside;
          }
          if (inside) m(u, v) = 1;
        }
      }
    }
    return m;
  }
  throw InputError(file, where + ": no mask (a box only?): draw the object as a mask or a polygon");
}

}  // namespace

std::map<std::string, LabelImage> parse_annotator_coco(const std::string& text, const std::string& f,
                                                       const std::map<std::string, const TaskImage*>& task,
                                                       const std::map<std::string, LabelImage>& shown) {
  json doc;
  try {
    doc = parse_json<json>(text);
  } catch (const json::exception& e) {
    throw InputError(f, std::string("invalid JSON: ") + e.what());
  }
  if (!doc.is_object() || !doc.contains("images") || !doc.contains("annotations") || !doc.contains("categories") ||
      !doc.at("images").is_array() || !doc.at("annotations").is_array() || !doc.at("categories").is_array())
    throw InputError(f,
                     "not COCO instance annotations ({\"images\": [...], \"annotations\": [...], \"categories\": "
                     "[...]})");
  std::map<std::int64_t, std::string> category;  // id -> name
  try {
    for (const json& c : doc.at("categories"))
      category[c.at("id").get<std::int64_t>()] = c.at("name").get<std::string>();
  } catch (const json::exception& e) {
    throw InputError(f, std::string("categories: ") + e.what());
  }
  std::map<std::int64_t, const TaskImage*> image_of;
  std::map<std::string, std::vector<std::pair<std::uint16_t, Mask>>> masks;
  const json& images = doc.at("images");
  for (std::size_t i = 0; i < images.size(); ++i) {
    const std::string where = "images[" + std::to_string(i) + "]";
    try {
      const std::string name = stem_of(images[i].at("file_name").get<std::string>());
      const auto t = task.find(name);
      if (t == task.end())
        throw InputError(f, where + ": file_name " + images[i].at("file_name").dump() + " is not an image of the task");
      if (images[i].at("width").get<int>() != t->second->width ||
          images[i].at("height").get<int>() != t->second->height)
        throw InputError(f, where + ": the image is " + images[i].at("width").dump() + "x" +
                                images[i].at("height").dump() + ", the task's " + std::to_string(t->second->width) +
                                "x" + std::to_string(t->second->height));
      if (!image_of.emplace(images[i].at("id").get<std::int64_t>(), t->second).second)
        throw InputError(f, where + ": image id " + images[i].at("id").dump() + " twice");
      masks[name];  // an image without annotations: all its objects removed
    } catch (const json::exception& e) {
      throw InputError(f, where + ": " + e.what());
    }
  }
  const json& anns = doc.at("annotations");
  for (std::size_t i = 0; i < anns.size(); ++i) {
    const json& a = anns[i];
    std::string where = "annotations[" + std::to_string(i) + "]";
    try {
      if (a.contains("id")) where += " (id " + a.at("id").dump() + ")";
      const auto im = image_of.find(a.at("image_id").get<std::int64_t>());
      if (im == image_of.end()) throw InputError(f, where + ": image_id " + a.at("image_id").dump() + " is no image");
      const TaskImage& t = *im->second;
      const auto c = category.find(a.at("category_id").get<std::int64_t>());
      if (c == category.end())
        throw InputError(f, where + ": category_id " + a.at("category_id").dump() + " is no category");
      const std::uint16_t label = category_label(c->second);
      if (label == 0)
        throw InputError(f,
                         where + ": category '" + c->second +
                             "' is not a label of the task (object 2, object 3, ...: the labels of cvat_labels.json)");
      if (label > t.index)
        throw InputError(f, where + ": object " + std::to_string(label) + " does not exist in frame " + t.frame +
                                " of " + t.sequence + " (k = " + std::to_string(t.index) + ": objects 2.." +
                                std::to_string(t.index) + ")");
      masks[t.name].emplace_back(label, annotation_mask(a.at("segmentation"), t, where, f));
    } catch (const json::exception& e) {
      throw InputError(f, where + ": " + e.what());
    }
  }
  std::map<std::string, LabelImage> out;
  for (auto& [name, m] : masks) out.emplace(name, corrected_from_masks(shown.at(name), m));
  return out;
}

namespace {

/// The corrections of a COCO file (CVAT's "COCO 1.0" export), by task image name.
std::map<std::string, LabelImage> read_coco_corrections(const fs::path& file,
                                                        const std::map<std::string, const TaskImage*>& task,
                                                        const std::map<std::string, LabelImage>& shown) {
  return parse_annotator_coco(read_text_file(file), file.string(), task, shown);
}

/// The corrections of label PNGs (`files`), by task image name.
std::map<std::string, LabelImage> read_png_corrections(const std::vector<fs::path>& files,
                                                       const std::map<std::string, const TaskImage*>& task) {
  std::map<std::string, LabelImage> out;
  for (const fs::path& file : files) {
    const auto t = task.find(file.stem().string());
    if (t == task.end()) throw InputError(file.string(), "not an image of the task (no such name in task.json)");
    LabelImage labels = decode_label_png(read_file(file), file.string());
    if (!labels.same_size(t->second->width, t->second->height))
      throw InputError(file.string(), "the labels are " + std::to_string(labels.width()) + "x" +
                                          std::to_string(labels.height()) + ", the frame " +
                                          std::to_string(t->second->width) + "x" + std::to_string(t->second->height));
    for (int v = 0; v < labels.height(); ++v)
      for (int u = 0; u < labels.width(); ++u)
        if (labels(u, v) > t->second->index)
          throw InputError(file.string(), "pixel [" + std::to_string(u) + ", " + std::to_string(v) + "] has label " +
                                              std::to_string(labels(u, v)) + ", which does not exist in frame " +
                                              t->second->frame + " (k = " + std::to_string(t->second->index) +
                                              ": labels 0.." + std::to_string(t->second->index) + ")");
    out.emplace(t->first, std::move(labels));
  }
  return out;
}

/// The largest annotation file read from a zip archive [bytes] (a zip bomb stops there).
constexpr std::uint64_t kMaxZippedJson = std::uint64_t{1} << 30;

/// The one annotations/instances_*.json of a zip archive (CVAT's download of a
/// COCO 1.0 export): its text and its name for messages ("<zip>:<entry>").
std::pair<std::string, std::string> coco_in_zip(const fs::path& zip) {
  const std::string z = zip.string();
  unzFile file = unzOpen64(z.c_str());
  if (!file) throw InputError(z, "not a zip archive (or it cannot be read)");
  struct Close {
    unzFile f;
    ~Close() { unzClose(f); }
  } close{file};
  std::vector<std::string> found;
  for (int rc = unzGoToFirstFile(file); rc != UNZ_END_OF_LIST_OF_FILE; rc = unzGoToNextFile(file)) {
    if (rc != UNZ_OK) throw InputError(z, "damaged zip archive (its directory cannot be read)");
    unz_file_info64 info;
    char name[4096];
    if (unzGetCurrentFileInfo64(file, &info, name, sizeof name, nullptr, 0, nullptr, 0) != UNZ_OK)
      throw InputError(z, "damaged zip archive (an entry cannot be read)");
    const std::string n(name);
    const std::string dir = "annotations/instances_";
    if (n.rfind(dir, 0) == 0 && n.size() > dir.size() + 5 && n.compare(n.size() - 5, 5, ".json") == 0 &&
        n.find('/', dir.size()) == std::string::npos)
      found.push_back(n);
  }
  if (found.size() != 1)
    throw InputError(z, "holds " + std::to_string(found.size()) +
                            " annotations/instances_*.json files (CVAT's COCO 1.0 export holds one)");
  const std::string where = z + ":" + found[0];
  if (unzLocateFile(file, found[0].c_str(), 1) != UNZ_OK || unzOpenCurrentFile(file) != UNZ_OK)
    throw InputError(where, "cannot be read from the archive");
  std::string text;
  char buffer[1 << 16];
  int n = 0;
  while ((n = unzReadCurrentFile(file, buffer, sizeof buffer)) > 0) {
    text.append(buffer, static_cast<std::size_t>(n));
    if (text.size() > kMaxZippedJson) {
      unzCloseCurrentFile(file);
      throw InputError(where, "larger than 1 GiB uncompressed: not an annotation file");
    }
  }
  const int closed = unzCloseCurrentFile(file);
  if (n < 0 || closed != UNZ_OK)
    throw InputError(
        where, "damaged in the archive (" + std::string(closed == UNZ_CRCERROR ? "CRC mismatch" : "read error") + ")");
  return {text, where};
}

/// What --from names: a COCO file, a zip of one, or the label PNGs of a directory.
std::map<std::string, LabelImage> read_corrections(const fs::path& from,
                                                   const std::map<std::string, const TaskImage*>& task,
                                                   const std::map<std::string, LabelImage>& shown) {
  std::error_code ec;
  if (fs::is_regular_file(from, ec)) {
    if (from.extension() == ".png") return read_png_corrections({from}, task);
    if (from.extension() == ".zip") {
      const auto [text, where] = coco_in_zip(from);
      return parse_annotator_coco(text, where, task, shown);
    }
    return read_coco_corrections(from, task, shown);
  }
  if (!fs::is_directory(from, ec)) throw ConfigError("--from " + from.string() + ": no such file or directory");
  // A COCO export unpacked (annotations/instances_*.json), else label PNGs.
  std::vector<fs::path> coco, pngs;
  if (fs::is_directory(from / "annotations", ec))
    for (const auto& e : fs::directory_iterator(from / "annotations"))
      if (e.path().extension() == ".json" && e.path().filename().string().rfind("instances_", 0) == 0)
        coco.push_back(e.path());
  if (coco.size() > 1)
    throw ConfigError("--from " + from.string() + ": " + std::to_string(coco.size()) +
                      " annotations/instances_*.json files: name one of them");
  if (coco.size() == 1) return read_coco_corrections(coco.front(), task, shown);
  for (const auto& e : fs::directory_iterator(from))
    if (e.is_regular_file() && e.path().extension() == ".png") pngs.push_back(e.path());
  std::sort(pngs.begin(), pngs.end());
  if (pngs.empty())
    throw ConfigError("--from " + from.string() +
                      ": neither annotations/instances_*.json (a COCO export) nor label PNGs in it");
  return read_png_corrections(pngs, task);
}

/// The edit file of a sequence, existing or to be made.
fs::path edit_file_of(const SequenceSource& s, const ImportOptions& o) {
  if (s.edits) return *s.edits;
  if (o.edits_root) return *o.edits_root / (s.id + ".json");
  return s.dir / "edits.json";
}

/// The new text of an edit file and of its mask file: `old` (its text, empty
/// when there is none) without the mask edits of the corrected frames, and
/// the new mask edits after them.
std::pair<std::string, std::string> edit_files_text(const std::string& old_text, const std::string& old_masks_text,
                                                    const std::string& file, const SequenceImport& import) {
  json doc = old_text.empty() ? json{{"edits", json::array()}} : parse_json<json>(old_text);
  std::map<std::string, StoredMask> old_masks;
  if (!old_masks_text.empty()) {
    std::vector<EditProblem> problems;
    old_masks = parse_mask_file(old_masks_text, mask_file_of(file).string(), problems);
    if (!problems.empty()) throw InputError(mask_file_of(file).string(), problems_text(problems));
  }
  std::vector<std::string> edits;
  std::map<std::string, StoredMask> masks;
  for (const json& e : doc.at("edits")) {
    if (text_field(e, "op") == "mask") {
      if (import.frames.count(text_field(e, "frame"))) continue;  // replaced
      const auto m = old_masks.find(text_field(e, "mask"));
      if (m != old_masks.end()) masks.insert(*m);
    }
    edits.push_back(e.dump());
  }
  for (const SequenceImport::Made& m : import.made) {
    edits.push_back(json{{"frame", m.frame},
                         {"op", "mask"},
                         {"label", m.edit.label},
                         {"mask", m.edit.key},
                         {"base", m.edit.base},
                         {"comment", "gtbuild edits import: " + std::to_string(m.pixels) + " pixels"}}
                        .dump());
    masks[m.edit.key] = StoredMask{m.edit.width, m.edit.height, m.edit.counts};
  }
  std::string text = "{\n";
  for (const auto& [key, value] : doc.items())
    if (key != "edits") text += json(key).dump() + ": " + value.dump() + ",\n";
  text += "\"edits\": " + json_lines(edits) + "\n}\n";
  const bool any_mask = !masks.empty() || !old_masks_text.empty();
  return {text, any_mask ? mask_file_text(masks) : std::string()};
}

std::string read_if_exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec) ? read_text_file(p) : std::string();
}

/// The task's images by name, and the labels it showed.
struct TaskView {
  std::map<std::string, const TaskImage*> by_name;
  std::map<std::string, LabelImage> shown;
};

TaskView view_of(const std::vector<TaskImage>& images) {
  TaskView v;
  for (const TaskImage& t : images) {
    v.by_name.emplace(t.name, &t);
    LabelImage s = decode_label_png(read_file(t.shown), t.shown.string());
    if (!s.same_size(t.width, t.height))
      throw InputError(t.shown.string(), "not the labels the task showed (size " + std::to_string(s.width()) + "x" +
                                             std::to_string(s.height()) + ")");
    v.shown.emplace(t.name, std::move(s));
  }
  return v;
}

/// The annotator's corrections (--from), by sequence.
std::map<std::string, SequenceImport> corrections_by_sequence(const ImportOptions& o, const TaskView& task) {
  std::map<std::string, SequenceImport> out;
  for (auto& [name, labels] : read_corrections(o.from, task.by_name, task.shown)) {
    const TaskImage& t = *task.by_name.at(name);
    CorrectedFrame c;
    c.shown = task.shown.at(name);
    c.corrected = std::move(labels);
    c.source = o.from.string() + " (" + name + ")";
    out[t.sequence].frames.emplace(t.frame, std::move(c));
  }
  return out;
}

using Replays = std::vector<std::pair<const SequenceSource*, SequenceImport*>>;

/// Each sequence labelled as its build does, with its corrections (into a
/// temporary directory): SequenceImport::made filled. Throws when one fails.
void replay(const Replays& todo, const ImportOptions& o) {
  std::string tmp_name = (fs::temp_directory_path() / "gtbuild-import.XXXXXX").string();
  if (!mkdtemp(tmp_name.data())) throw OutputError(tmp_name, "cannot create a temporary directory");
  struct Remove {
    fs::path dir;
    ~Remove() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } remove{tmp_name};
  std::string failures;
  for (std::size_t i = 0; i < todo.size(); ++i) {
    const SequenceResult built =
        build_sequence_importing(*todo[i].first, o.config, fs::path(tmp_name) / std::to_string(i), todo[i].second);
    if (!built.ok) failures += (failures.empty() ? "" : "; ") + built.error;
  }
  if (!failures.empty())
    throw InputError(o.from.string(), "the corrections cannot be replayed (nothing was written): " + failures);
}

/// Every sequence's edit file and mask file: the new texts first, then the
/// writes (nothing is written if one cannot be made).
ImportResult write_edit_files(const Replays& todo, const ImportOptions& o) {
  ImportResult r;
  StagedFiles staged;
  for (const auto& [source, import] : todo) {
    const fs::path file = edit_file_of(*source, o);
    const std::string old_text = read_if_exists(file), old_masks = read_if_exists(mask_file_of(file));
    const auto [text, masks] = edit_files_text(old_text, old_masks, file.string(), *import);
    ImportedSequence out;
    out.id = source->id;
    out.edits_file = file.string();
    out.frames = import->frames.size();
    out.masks = import->made.size();
    for (const auto& m : import->made) out.pixels += m.pixels;
    out.invalid_pixels = import->invalid_pixels;
    const bool no_file_needed = old_text.empty() && import->made.empty();
    out.changed = !no_file_needed && (text != old_text || masks != old_masks);
    if (out.changed) {
      fs::create_directories(file.parent_path());
      if (!masks.empty()) staged.add(mask_file_of(file), masks);
      staged.add(file, text);
    }
    r.sequences.push_back(std::move(out));
  }
  staged.commit();
  return r;
}

}  // namespace

ImportResult import_corrections(const ImportOptions& o) {
  const std::vector<TaskImage> images = read_task(o.task);
  std::map<std::string, SequenceImport> by_sequence = corrections_by_sequence(o, view_of(images));
  DiscoveryOptions d;
  d.edits_root = o.edits_root;
  const Discovery found = discover_dataset(o.dataset, d);
  Replays todo;
  for (auto& [id, import] : by_sequence) {
    const SequenceSource& s = find_sequence(found, id, o.dataset);
    for (const auto& [stem, c] : import.frames) (void)find_frame(s, stem);
    todo.emplace_back(&s, &import);
  }
  replay(todo, o);
  return write_edit_files(todo, o);
}

}  // namespace gtbuild
