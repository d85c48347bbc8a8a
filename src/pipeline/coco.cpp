#include "gtbuild/pipeline/coco.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/config/json_checks.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/pipeline/build.hpp"

namespace gtbuild {
namespace {

using json = nlohmann::ordered_json;

/// Run bookkeeping of one label during the column-major scan.
struct RunState {
  ObjectMask mask;
  std::int64_t end = 0;    ///< position after its last run of 1s
  std::int64_t start = 0;  ///< position where its current run of 1s began
  int umin = 0, umax = -1, vmin = 0, vmax = -1;
};

}  // namespace

std::vector<ObjectMask> object_masks(const LabelImage& labels) {
  const int w = labels.width(), h = labels.height();
  if (labels.empty()) return {};
  std::uint16_t max_label = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) max_label = std::max(max_label, labels[i]);
  if (max_label < 2) return {};

  // Column-major order = the rows of the transposed image.
  const cv::Mat src(h, w, CV_16UC1, const_cast<std::uint16_t*>(labels.data()));
  cv::Mat t;
  cv::transpose(src, t);  // w rows of h
  const std::int64_t n = static_cast<std::int64_t>(w) * h;

  std::vector<std::int32_t> slot(static_cast<std::size_t>(max_label) + 1, -1);
  std::vector<RunState> runs;
  auto state = [&](std::uint16_t l) -> RunState& {
    if (slot[l] < 0) {
      slot[l] = static_cast<std::int32_t>(runs.size());
      runs.emplace_back();
      runs.back().mask.label = l;
    }
    return runs[static_cast<std::size_t>(slot[l])];
  };
  auto open = [&](std::uint16_t l, std::int64_t p) {
    RunState& s = state(l);
    s.mask.counts.push_back(static_cast<std::uint32_t>(p - s.end));
    s.start = p;
  };
  auto close = [&](std::uint16_t l, std::int64_t p) {
    RunState& s = runs[static_cast<std::size_t>(slot[l])];
    s.mask.counts.push_back(static_cast<std::uint32_t>(p - s.start));
    s.mask.area += p - s.start;
    s.end = p;
    const int u0 = static_cast<int>(s.start / h), u1 = static_cast<int>((p - 1) / h);
    int v0 = static_cast<int>(s.start % h), v1 = static_cast<int>((p - 1) % h);
    if (u1 != u0) v0 = 0, v1 = h - 1;  // a run over a column end covers the bottom and the top row
    if (s.umax < 0) {
      s.umin = u0, s.umax = u1, s.vmin = v0, s.vmax = v1;
    } else {
      s.umin = std::min(s.umin, u0), s.umax = std::max(s.umax, u1);
      s.vmin = std::min(s.vmin, v0), s.vmax = std::max(s.vmax, v1);
    }
  };

  std::uint16_t prev = 0;
  std::int64_t p = 0;
  for (int u = 0; u < w; ++u) {
    const std::uint16_t* col = t.ptr<std::uint16_t>(u);
    for (int v = 0; v < h; ++v, ++p) {
      const std::uint16_t x = col[v] >= 2 ? col[v] : 0;
      if (x == prev) continue;
      if (prev != 0) close(prev, p);
      if (x != 0) open(x, p);
      prev = x;
    }
  }
  if (prev != 0) close(prev, n);

  std::vector<ObjectMask> out;
  out.reserve(runs.size());
  for (std::uint32_t l = 2; l <= max_label; ++l) {
    if (slot[l] < 0) continue;
    RunState& s = runs[static_cast<std::size_t>(slot[l])];
    if (s.end < n) s.mask.counts.push_back(static_cast<std::uint32_t>(n - s.end));
    s.mask.bbox = {s.umin, s.vmin, s.umax - s.umin + 1, s.vmax - s.vmin + 1};
    out.push_back(std::move(s.mask));
  }
  return out;
}

ObjectMask region_rle(std::uint16_t label, const RegionMask& r, int width, int height) {
  ObjectMask m;
  m.label = label;
  const std::int64_t n = static_cast<std::int64_t>(width) * height;
  if (r.empty()) {
    m.counts.push_back(static_cast<std::uint32_t>(n));
    return m;
  }
  // Column-major over the whole image; only the box's columns hold ones.
  std::int64_t end = 0;  // position after the last run of 1s
  int umin = width, umax = -1, vmin = height, vmax = -1;
  for (int u = 0; u < r.width; ++u) {
    const int x = r.u0 + u;
    if (x < 0 || x >= width) continue;
    std::int64_t start = -1;
    auto close = [&](std::int64_t p, int last_row) {
      m.counts.push_back(static_cast<std::uint32_t>(start - end));
      m.counts.push_back(static_cast<std::uint32_t>(p - start));
      m.area += p - start;
      end = p;
      umin = std::min(umin, x), umax = std::max(umax, x);
      vmin = std::min(vmin, static_cast<int>(start % height)), vmax = std::max(vmax, last_row);
      start = -1;
    };
    for (int v = 0; v < r.height; ++v) {
      const int y = r.v0 + v;
      if (y < 0 || y >= height) continue;
      const bool set = r.bits[static_cast<std::size_t>(v) * r.width + u] != 0;
      const std::int64_t p = static_cast<std::int64_t>(x) * height + y;
      if (set && start < 0) start = p;
      if (!set && start >= 0) close(p, y - 1);
    }
    if (start >= 0)
      close(static_cast<std::int64_t>(x) * height + std::min(height, r.v0 + r.height),
            std::min(height, r.v0 + r.height) - 1);
  }
  // Runs never span two columns here (each column's run is closed at its end),
  // so consecutive runs that touch are merged: COCO's RLE alternates strictly.
  std::vector<std::uint32_t> merged;
  for (std::size_t i = 0; i < m.counts.size(); i += 2) {
    if (i > 0 && m.counts[i] == 0) {
      merged.back() += m.counts[i + 1];
      continue;
    }
    merged.push_back(m.counts[i]);
    merged.push_back(m.counts[i + 1]);
  }
  if (end < n) merged.push_back(static_cast<std::uint32_t>(n - end));
  m.counts = std::move(merged);
  m.bbox = {umin, vmin, umax - umin + 1, vmax - vmin + 1};
  return m;
}

namespace {

/// One element per line: readable diffs between nightly builds, compact enough.
std::string document(const json& info, const std::vector<std::string>& images,
                     const std::vector<std::string>& annotations, const json& categories) {
  std::string out = "{\n\"info\": " + info.dump() + ",\n\"licenses\": [],\n\"images\": [";
  auto list = [&out](const std::vector<std::string>& items) {
    for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ",\n" : "\n") + items[i];
    out += items.empty() ? "]" : "\n]";
  };
  list(images);
  out += ",\n\"annotations\": [";
  list(annotations);
  out += ",\n\"categories\": " + categories.dump() + "\n}\n";
  return out;
}

json info_json(const std::string& scope) {
  return json{{"description", "gtbuild ground truth (differential depth, ARP3D.TR4 Algorithm 1): " + scope},
              {"version", provenance().version},
              {"file_roots", json{{"dataset", "the dataset directory given to gtbuild build"},
                                  {"sequence", "the sequence's directory in the dataset"},
                                  {"output", "the directory of this file"}}}};
}

json categories_json(const std::set<std::string>& names, std::map<std::string, int>& ids) {
  json categories = json::array();
  for (const std::string& n : names) {
    const int id = static_cast<int>(ids.size()) + 1;
    ids[n] = id;
    categories.push_back(json{{"id", id}, {"name", n}, {"supercategory", "object"}});
  }
  return categories;
}

}  // namespace

std::string sequence_coco_json(const SequenceResult& s, const std::vector<CocoFrame>& frames,
                               const OutputConfig& output) {
  const std::string kObject = "object";
  auto class_of = [&](std::uint16_t label) -> const std::string& {
    const auto c = s.edits.classes.find(label);
    return c == s.edits.classes.end() ? kObject : c->second;
  };
  std::set<std::string> names;
  for (const CocoFrame& f : frames)
    for (const ObjectMask& m : f.masks) names.insert(class_of(m.label));
  for (const auto& [label, name] : s.edits.classes) names.insert(name);
  if (names.empty()) names.insert(kObject);
  std::map<std::string, int> category_id;
  const json categories = categories_json(names, category_id);

  std::vector<std::string> images, annotations;
  std::int64_t image_id = 0, annotation_id = 0;
  for (const CocoFrame& f : frames) {
    ++image_id;
    json im;
    im["id"] = image_id;
    if (!f.rgb_file.empty()) {
      im["file_name"] = f.rgb_file;
      im["file_root"] = f.rgb_root;
    } else {
      im["file_name"] = (output.overlay ? "overlay/" : "labels/") + f.stem + ".png";
      im["file_root"] = "output";
    }
    im["width"] = s.width;
    im["height"] = s.height;
    im["sequence"] = s.id;
    im["frame"] = f.stem;
    im["frame_index"] = f.index;
    im["labels_file"] = "labels/" + f.stem + ".png";
    im["depth_file_name"] = f.depth_file;
    im["depth_file_root"] = f.depth_root;
    im["depth_scale"] = f.depth_scale;
    im["intrinsics"] = json{{"fx", s.camera.fx}, {"fy", s.camera.fy}, {"cx", s.camera.cx}, {"cy", s.camera.cy}};
    images.push_back(im.dump());
    std::size_t next_amodal = 0;
    for (const ObjectMask& m : f.masks) {
      json a;
      a["id"] = ++annotation_id;
      a["image_id"] = image_id;
      a["category_id"] = category_id.at(class_of(m.label));
      a["segmentation"] = json{{"size", {s.height, s.width}}, {"counts", rle_to_string(m.counts)}};
      a["area"] = m.area;
      a["bbox"] = {m.bbox[0], m.bbox[1], m.bbox[2], m.bbox[3]};
      a["iscrowd"] = 0;
      a["object_label"] = m.label;
      while (next_amodal < f.amodal.size() && f.amodal[next_amodal].label < m.label) ++next_amodal;
      if (next_amodal < f.amodal.size() && f.amodal[next_amodal].label == m.label) {
        const AmodalAnnotation& am = f.amodal[next_amodal];
        a["amodal_segmentation"] = json{{"size", {s.height, s.width}}, {"counts", rle_to_string(am.mask.counts)}};
        a["amodal_area"] = am.mask.area;
        a["amodal_bbox"] = {am.mask.bbox[0], am.mask.bbox[1], am.mask.bbox[2], am.mask.bbox[3]};
        a["occlusion_rate"] = am.occlusion_rate;
      }
      annotations.push_back(a.dump());
    }
  }
  return document(info_json("sequence " + s.id), images, annotations, categories);
}

std::string coco_scope(const std::filesystem::path& file) {
  // document(): "{", then the info object on the second line.
  std::ifstream in(file, std::ios::binary);
  std::string first, second;
  if (!std::getline(in, first) || first != "{" || !std::getline(in, second)) return "";
  const std::string key = "\"info\": ";
  if (second.rfind(key, 0) != 0 || second.empty() || second.back() != ',') return "";
  try {
    const json info = json::parse(second.substr(key.size(), second.size() - key.size() - 1));
    const std::string d = info.at("description").get<std::string>();
    const std::string prefix = info_json("").at("description").get<std::string>();
    return d.rfind(prefix, 0) == 0 ? d.substr(prefix.size()) : "";
  } catch (const json::exception&) {
    return "";
  }
}

std::string corpus_coco_json(const BuildResult& result, const BuildOptions& options) {
  namespace fs = std::filesystem;
  // rgb paths are relative to each sequence's input directory: below the
  // dataset root at the sequence's id, unless the root is the sequence itself.
  std::error_code ec;
  const bool root_is_sequence = fs::is_directory(options.dataset / "depth", ec);
  // Two passes over the sequences' files, so that only one parsed document is
  // held at a time (a corpus of 100,000 sequences would hold them all): the
  // category names first, then the images and annotations.
  auto file_of = [&](const SequenceResult& s) { return (options.out / s.id / "coco.json").string(); };
  auto read_part = [&](const SequenceResult& s) { return parse_checked_json<json>(read_text_file(file_of(s))); };
  std::set<std::string> names;
  for (const SequenceResult& s : result.sequences) {
    if (!s.ok) continue;
    try {
      const json doc = read_part(s);
      for (const json& c : doc.at("categories")) names.insert(c.at("name").get<std::string>());
    } catch (const json::exception& e) {
      throw InputError(file_of(s), std::string("unreadable COCO annotations: ") + e.what());
    }
  }
  if (names.empty()) names.insert("object");
  std::map<std::string, int> category_id;
  const json categories = categories_json(names, category_id);

  std::vector<std::string> images, annotations;
  std::int64_t image_id = 0, annotation_id = 0;
  for (const SequenceResult& s : result.sequences) {
    if (!s.ok) continue;
    json doc;
    try {
      doc = read_part(s);
    } catch (const json::exception& e) {
      throw InputError(file_of(s), std::string("unreadable COCO annotations: ") + e.what());
    }
    const std::string out_prefix = s.id + "/";
    const std::string data_prefix = root_is_sequence ? "" : s.id + "/";
    std::map<std::int64_t, std::int64_t> image_ids;
    std::map<std::int64_t, int> categories_of;
    try {
      for (const json& c : doc.at("categories"))
        categories_of[c.at("id").get<std::int64_t>()] = category_id.at(c.at("name").get<std::string>());
      for (json& im : doc.at("images")) {
        image_ids[im.at("id").get<std::int64_t>()] = ++image_id;
        im["id"] = image_id;
        const bool in_dataset = im.at("file_root") == "sequence";
        im["file_name"] = (in_dataset ? data_prefix : out_prefix) + im.at("file_name").get<std::string>();
        im["file_root"] = in_dataset ? "dataset" : "output";
        im["labels_file"] = out_prefix + im.at("labels_file").get<std::string>();
        const bool depth_in_dataset = im.at("depth_file_root") == "sequence";
        im["depth_file_name"] =
            (depth_in_dataset ? data_prefix : out_prefix) + im.at("depth_file_name").get<std::string>();
        im["depth_file_root"] = depth_in_dataset ? "dataset" : "output";
        images.push_back(im.dump());
      }
      for (json& a : doc.at("annotations")) {
        a["id"] = ++annotation_id;
        a["image_id"] = image_ids.at(a.at("image_id").get<std::int64_t>());
        a["category_id"] = categories_of.at(a.at("category_id").get<std::int64_t>());
        annotations.push_back(a.dump());
      }
    } catch (const std::exception& e) {
      throw InputError(file_of(s), std::string("inconsistent COCO annotations: ") + e.what());
    }
  }
  return document(info_json("corpus"), images, annotations, categories);
}

}  // namespace gtbuild
