#include "gtbuild/coco.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <map>
#include <set>

#include "gtbuild/build.hpp"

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

std::string rle_to_string(const std::vector<std::uint32_t>& counts) {
  std::string s;
  s.reserve(counts.size() * 2);
  for (std::size_t i = 0; i < counts.size(); ++i) {
    std::int64_t x = counts[i];
    if (i > 2) x -= static_cast<std::int64_t>(counts[i - 2]);
    bool more = true;
    while (more) {
      int c = static_cast<int>(x & 0x1f);
      x >>= 5;  // arithmetic: the sign is carried by bit 0x10 of the last group
      more = (c & 0x10) ? x != -1 : x != 0;
      if (more) c |= 0x20;
      s.push_back(static_cast<char>(c + 48));
    }
  }
  return s;
}

std::string coco_json(const BuildResult& result, const BuildOptions& options) {
  // Categories: the class names of the set_class edits, sorted; "object" for the rest.
  std::set<std::string> names;
  bool unnamed = false;
  for (const SequenceResult& s : result.sequences) {
    if (!s.ok) continue;
    for (const FrameRecord& f : s.frames)
      for (const ObjectMask& m : f.masks) {
        const auto c = s.edits.classes.find(m.label);
        if (c == s.edits.classes.end())
          unnamed = true;
        else
          names.insert(c->second);
      }
    for (const auto& [label, name] : s.edits.classes) names.insert(name);
  }
  if (unnamed || names.empty()) names.insert("object");
  std::map<std::string, int> category_id;
  json categories = json::array();
  for (const std::string& n : names) {
    const int id = static_cast<int>(category_id.size()) + 1;
    category_id[n] = id;
    categories.push_back(json{{"id", id}, {"name", n}, {"supercategory", "object"}});
  }

  std::vector<std::string> images, annotations;
  std::int64_t image_id = 0, annotation_id = 0;
  for (const SequenceResult& s : result.sequences) {
    if (!s.ok) continue;
    for (const FrameRecord& f : s.frames) {
      ++image_id;
      const std::string prefix = s.id == "." ? "" : s.id + "/";
      json im;
      im["id"] = image_id;
      if (!f.rgb_file.empty()) {
        im["file_name"] = relative_id(f.rgb_file, options.dataset);
        im["file_root"] = "dataset";
      } else if (options.config.output.overlay) {
        im["file_name"] = prefix + "overlay/" + f.stem + ".png";
        im["file_root"] = "output";
      } else {
        im["file_name"] = prefix + "labels/" + f.stem + ".png";
        im["file_root"] = "output";
      }
      im["width"] = s.width;
      im["height"] = s.height;
      im["sequence"] = s.id;
      im["frame"] = f.stem;
      im["frame_index"] = f.index;
      im["labels_file"] = prefix + "labels/" + f.stem + ".png";
      images.push_back(im.dump());
      for (const ObjectMask& m : f.masks) {
        const auto c = s.edits.classes.find(m.label);
        json a;
        a["id"] = ++annotation_id;
        a["image_id"] = image_id;
        a["category_id"] = category_id.at(c == s.edits.classes.end() ? std::string("object") : c->second);
        a["segmentation"] = json{{"size", {s.height, s.width}}, {"counts", rle_to_string(m.counts)}};
        a["area"] = m.area;
        a["bbox"] = {m.bbox[0], m.bbox[1], m.bbox[2], m.bbox[3]};
        a["iscrowd"] = 0;
        a["object_label"] = m.label;
        annotations.push_back(a.dump());
      }
    }
  }

  const Provenance p = provenance();
  json info{{"description", "gtbuild ground truth (differential depth, ARP3D.TR4 Algorithm 1)"},
            {"version", p.version},
            {"image_roots", json{{"dataset", "the dataset directory given to gtbuild build"},
                                 {"output", "the output directory of gtbuild build (this file's directory)"}}}};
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

}  // namespace gtbuild
