#include "gtbuild/io/edits_io.hpp"
#include "gtbuild/config/json_checks.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <map>
#include <set>

#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/io/pcd_io.hpp"
#include "gtbuild/io/rle.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {

using json = nlohmann::json;

std::string pixel_text(const PixelPos& p) { return "[" + std::to_string(p.u) + ", " + std::to_string(p.v) + "]"; }

/// The fields each op accepts besides "op" and "comment" (and "frame", for all
/// but set_class). Built on each call: no static state in the library.
std::map<std::string, std::vector<std::string>> op_fields() {
  return {
      {"reassign", {"cluster_at", "label", "label_at"}},
      {"filter_components", {"min_size"}},
      {"fill_polygon", {"points", "label"}},
      {"erase", {"cluster_at", "points", "to"}},
      {"merge", {"from", "into"}},
      {"set_class", {"label", "class"}},
      {"mask", {"label", "mask", "base"}},
  };
}

std::string op_list() {
  std::string s;
  for (const char* op : {"reassign", "filter_components", "fill_polygon", "erase", "merge", "set_class", "mask"})
    s += (s.empty() ? "" : ", ") + std::string(op);
  return s;
}

/// Reads the fields of one edit object, recording problems; `ok` stays true
/// while none was found.
class EditReader {
 public:
  EditReader(const json& j, const std::string& file, std::size_t index, std::vector<EditProblem>& problems)
      : j_(j), file_(file), index_(index), problems_(problems) {}

  bool ok() const { return ok_; }
  bool has(const char* field) const { return j_.contains(field); }

  void problem(const std::string& field, const std::string& reason) {
    problems_.push_back({file_, index_, field, reason});
    ok_ = false;
  }

  std::optional<std::string> string(const char* field, bool required) {
    if (!has(field)) {
      if (required) problem(field, "missing");
      return std::nullopt;
    }
    const json& v = j_.at(field);
    if (!v.is_string() || v.get<std::string>().empty()) {
      problem(field, "must be a non-empty string, got " + v.dump());
      return std::nullopt;
    }
    return v.get<std::string>();
  }

  /// An integer in [lo, hi].
  std::optional<std::int64_t> integer(const char* field, std::int64_t lo, std::int64_t hi, bool required) {
    if (!has(field)) {
      if (required) problem(field, "missing");
      return std::nullopt;
    }
    const json& v = j_.at(field);
    if (!v.is_number_integer()) {
      problem(field, "must be an integer, got " + v.dump());
      return std::nullopt;
    }
    const double x = v.get<double>();  // no wrap-around of huge values
    if (x < static_cast<double>(lo) || x > static_cast<double>(hi)) {
      problem(field, v.dump() + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return std::nullopt;
    }
    return v.get<std::int64_t>();
  }

  std::optional<std::uint16_t> label(const char* field, std::int64_t lo, bool required) {
    const auto l = integer(field, lo, 65535, required);
    if (!l) return std::nullopt;
    return static_cast<std::uint16_t>(*l);
  }

  std::optional<PixelPos> pixel(const json& v, const std::string& field) {
    if (!v.is_array() || v.size() != 2 || !v[0].is_number_integer() || !v[1].is_number_integer()) {
      problem(field, "must be a pixel [u, v] (column, row) of two integers, got " + v.dump());
      return std::nullopt;
    }
    const double u = v[0].get<double>(), w = v[1].get<double>();
    if (u < 0 || w < 0 || u > kMaxImageSide || w > kMaxImageSide) {
      problem(field, "pixel " + v.dump() + " is outside the image");
      return std::nullopt;
    }
    return PixelPos{static_cast<int>(u), static_cast<int>(w)};
  }

  std::optional<PixelPos> pixel(const char* field, bool required) {
    if (!has(field)) {
      if (required) problem(field, "missing");
      return std::nullopt;
    }
    return pixel(j_.at(field), field);
  }

  std::vector<PixelPos> polygon(const char* field, bool required) {
    std::vector<PixelPos> out;
    if (!has(field)) {
      if (required) problem(field, "missing");
      return out;
    }
    const json& v = j_.at(field);
    if (!v.is_array()) {
      problem(field, "must be an array of pixels [[u, v], ...], got " + v.dump());
      return out;
    }
    if (v.size() < 3) problem(field, "a polygon needs at least 3 points, got " + std::to_string(v.size()));
    for (std::size_t i = 0; i < v.size(); ++i)
      if (auto p = pixel(v[i], std::string(field) + "[" + std::to_string(i) + "]")) out.push_back(*p);
    return out;
  }

 private:
  const json& j_;
  const std::string& file_;
  std::size_t index_;
  std::vector<EditProblem>& problems_;
  bool ok_ = true;
};

std::optional<Edit> read_edit(const json& j, const std::string& file, std::size_t index,
                              std::vector<EditProblem>& problems) {
  EditReader r(j, file, index, problems);
  if (!j.is_object()) {
    r.problem("", "an edit must be a JSON object, got " + j.dump());
    return std::nullopt;
  }
  const auto op = r.string("op", true);
  if (!op) return std::nullopt;
  const auto all_fields = op_fields();
  const auto known = all_fields.find(*op);
  if (known == all_fields.end()) {
    r.problem("op", "unknown op '" + *op + "' (known: " + op_list() + ")");
    return std::nullopt;
  }
  const bool sequence_wide = *op == "set_class";
  for (const auto& [key, value] : j.items()) {
    (void)value;
    if (key == "op" || key == "comment" || (key == "frame" && !sequence_wide)) continue;
    if (std::find(known->second.begin(), known->second.end(), key) != known->second.end()) continue;
    if (key == "frame")
      r.problem(key, "set_class takes no frame: the class belongs to the object in every frame");
    else
      r.problem(key, "unknown field for op " + *op);
  }
  if (r.has("comment") && !j.at("comment").is_string()) r.problem("comment", "must be a string");

  Edit e;
  e.index = index;
  if (!sequence_wide) {
    if (auto f = r.string("frame", true)) e.frame = *f;
  }
  if (*op == "reassign") {
    Reassign a;
    if (auto p = r.pixel("cluster_at", true)) a.cluster_at = *p;
    if (r.has("label") && r.has("label_at"))
      r.problem("label_at", "give either label or label_at, not both");
    else if (!r.has("label") && !r.has("label_at"))
      r.problem("label", "missing: give label (a number) or label_at (a pixel whose label the cluster takes)");
    a.label = r.label("label", 0, false);
    a.label_at = r.pixel("label_at", false);
    e.op = a;
  } else if (*op == "filter_components") {
    FilterComponents a;
    if (auto n = r.integer("min_size", 1, kMaxImagePixels, true)) a.min_size = *n;
    e.op = a;
  } else if (*op == "fill_polygon") {
    FillPolygon a;
    a.points = r.polygon("points", true);
    if (auto l = r.label("label", 0, true)) a.label = *l;
    e.op = a;
  } else if (*op == "erase") {
    Erase a;
    if (r.has("cluster_at") && r.has("points"))
      r.problem("points", "give either cluster_at or points, not both");
    else if (!r.has("cluster_at") && !r.has("points"))
      r.problem("cluster_at", "missing: give cluster_at (a pixel of the cluster) or points (a polygon)");
    a.cluster_at = r.pixel("cluster_at", false);
    a.points = r.polygon("points", false);
    if (auto to = r.string("to", false)) {
      if (*to == "none")
        a.to = EraseTo::kNone;
      else if (*to == "background")
        a.to = EraseTo::kBackground;
      else
        r.problem("to", "must be \"none\" (label 0) or \"background\" (label 1), got \"" + *to + "\"");
    }
    e.op = a;
  } else if (*op == "merge") {
    Merge a;
    if (auto l = r.label("from", 2, true)) a.from = *l;
    if (auto l = r.label("into", 2, true)) a.into = *l;
    if (a.from != 0 && a.from == a.into) r.problem("into", "merges label " + std::to_string(a.from) + " into itself");
    e.op = a;
  } else if (*op == "mask") {
    MaskEdit a;
    if (auto l = r.label("label", 0, true)) a.label = *l;
    if (auto k = r.string("mask", true)) a.key = *k;
    if (auto b = r.string("base", true)) a.base = *b;
    e.op = a;  // its runs come from the mask file (read_edit_file)
  } else {
    SetClass a;
    if (auto l = r.label("label", 2, true)) a.label = *l;
    if (auto c = r.string("class", true)) a.class_name = *c;
    e.op = a;
  }
  if (!r.ok()) return std::nullopt;
  return e;
}

/// Pixels of an edit with their field names.
std::vector<std::pair<std::string, PixelPos>> edit_pixels(const Edit& e) {
  std::vector<std::pair<std::string, PixelPos>> out;
  auto polygon = [&](const std::vector<PixelPos>& pts) {
    for (std::size_t i = 0; i < pts.size(); ++i) out.emplace_back("points[" + std::to_string(i) + "]", pts[i]);
  };
  if (const auto* a = std::get_if<Reassign>(&e.op)) {
    out.emplace_back("cluster_at", a->cluster_at);
    if (a->label_at) out.emplace_back("label_at", *a->label_at);
  } else if (const auto* b = std::get_if<FillPolygon>(&e.op)) {
    polygon(b->points);
  } else if (const auto* c = std::get_if<Erase>(&e.op)) {
    if (c->cluster_at) out.emplace_back("cluster_at", *c->cluster_at);
    polygon(c->points);
  }
  return out;
}

/// Labels of an edit that must not exceed its frame's k.
std::vector<std::pair<std::string, std::uint16_t>> frame_labels(const Edit& e) {
  std::vector<std::pair<std::string, std::uint16_t>> out;
  if (const auto* a = std::get_if<Reassign>(&e.op)) {
    if (a->label) out.emplace_back("label", *a->label);
  } else if (const auto* b = std::get_if<FillPolygon>(&e.op)) {
    out.emplace_back("label", b->label);
  } else if (const auto* c = std::get_if<Merge>(&e.op)) {
    out.emplace_back("from", c->from);
    out.emplace_back("into", c->into);
  } else if (const auto* d = std::get_if<MaskEdit>(&e.op)) {
    out.emplace_back("label", d->label);
  }
  return out;
}

/// The runs of every mask edit from the edit file's mask file; a mask edit
/// whose mask cannot be had is a problem and leaves the file.
void resolve_masks(EditFile& f, const fs::path& path, std::vector<EditProblem>& problems) {
  if (std::none_of(f.edits.begin(), f.edits.end(),
                   [](const Edit& e) { return std::holds_alternative<MaskEdit>(e.op); }))
    return;
  const fs::path mask_path = mask_file_of(path);
  std::map<std::string, StoredMask> masks;
  std::string unreadable;
  try {
    const std::size_t before = problems.size();
    masks = parse_mask_file(read_text_file(mask_path), mask_path.string(), problems);
    if (problems.size() != before) unreadable = "its mask file " + mask_path.string() + " has problems (above)";
  } catch (const InputError& e) {
    unreadable = "its mask file cannot be read: " + std::string(e.what());
  }
  std::vector<Edit> kept;
  for (Edit& e : f.edits) {
    if (auto* m = std::get_if<MaskEdit>(&e.op)) {
      const auto it = masks.find(m->key);
      if (it == masks.end()) {
        problems.push_back({f.file, e.index, "mask",
                            !unreadable.empty() ? unreadable : "mask " + m->key + " is not in " + mask_path.string()});
        continue;
      }
      m->width = it->second.width;
      m->height = it->second.height;
      m->counts = it->second.counts;
    }
    kept.push_back(std::move(e));
  }
  f.edits = std::move(kept);
}

}  // namespace

std::string EditProblem::describe() const {
  std::string where = field;
  if (index) where = "edits[" + std::to_string(*index) + "]" + (field.empty() ? "" : "." + field);
  return (where.empty() ? "" : where + ": ") + reason;
}

std::string EditProblem::message() const { return file + ": " + describe(); }

EditFile parse_edit_file(const std::string& text, const std::string& file, std::vector<EditProblem>& problems) {
  EditFile out;
  out.file = file;
  json doc;
  try {
    doc = parse_json<json>(text);
  } catch (const json::parse_error& e) {
    // nlohmann's text repeats the position: keep only its reason.
    std::string why = e.what();
    const std::size_t at = why.find("column ");
    const std::size_t colon = at == std::string::npos ? at : why.find(": ", at);
    if (colon != std::string::npos) why = why.substr(colon + 2);
    problems.push_back(
        {file, std::nullopt, "", "invalid JSON at " + text_location(text, e.byte > 0 ? e.byte - 1 : 0) + ": " + why});
    return out;
  } catch (const json::exception& e) {  // a number too large for a double (1e999): out_of_range.406
    problems.push_back({file, std::nullopt, "", std::string("invalid JSON: ") + e.what()});
    return out;
  }
  if (!doc.is_object()) {
    problems.push_back({file, std::nullopt, "", "an edit file must be a JSON object {\"edits\": [...]}"});
    return out;
  }
  for (const auto& [key, value] : doc.items()) {
    if (key == "edits") continue;
    if (key == "comment" && value.is_string()) continue;
    problems.push_back({file, std::nullopt, key, key == "comment" ? "must be a string" : "unknown field"});
  }
  if (!doc.contains("edits")) {
    problems.push_back({file, std::nullopt, "edits", "missing (an edit file is {\"edits\": [...]})"});
    return out;
  }
  const json& edits = doc.at("edits");
  if (!edits.is_array()) {
    problems.push_back({file, std::nullopt, "edits", "must be an array of edits"});
    return out;
  }
  for (std::size_t i = 0; i < edits.size(); ++i)
    if (auto e = read_edit(edits[i], file, i, problems)) out.edits.push_back(std::move(*e));
  return out;
}

EditFile read_edit_file(const fs::path& path, std::vector<EditProblem>& problems) {
  std::string text;
  try {
    text = read_text_file(path);
  } catch (const InputError& e) {
    problems.push_back({path.string(), std::nullopt, "", e.reason()});
    EditFile out;
    out.file = path.string();
    return out;
  }
  EditFile f = parse_edit_file(text, path.string(), problems);
  resolve_masks(f, path, problems);
  return f;
}

fs::path mask_file_of(const fs::path& edit_file) {
  fs::path p = edit_file;
  return p.replace_extension(".masks");
}

std::map<std::string, StoredMask> parse_mask_file(const std::string& text, const std::string& file,
                                                  std::vector<EditProblem>& problems) {
  std::map<std::string, StoredMask> out;
  auto problem = [&](const std::string& field, const std::string& reason) {
    problems.push_back({file, std::nullopt, field, reason});
  };
  json doc;
  try {
    doc = parse_json<json>(text);
  } catch (const json::parse_error& e) {
    problem("", "invalid JSON at " + text_location(text, e.byte > 0 ? e.byte - 1 : 0));
    return out;
  } catch (const json::exception& e) {
    problem("", std::string("invalid JSON: ") + e.what());
    return out;
  }
  const bool format = doc.is_object() && doc.contains("format") && doc.at("format").is_string() &&
                      doc.at("format").get<std::string>() == kMaskFileFormat;
  if (!format || !doc.contains("masks") || !doc.at("masks").is_object()) {
    problem("", std::string("not a mask file ({\"format\": \"") + kMaskFileFormat + "\", \"masks\": {...}})");
    return out;
  }
  for (const auto& [key, m] : doc.at("masks").items()) {
    const std::string field = "masks." + key;
    if (!m.is_object() || !m.contains("size") || !m.contains("counts") || !m.at("size").is_array() ||
        m.at("size").size() != 2 || !m.at("size")[0].is_number_unsigned() || !m.at("size")[1].is_number_unsigned() ||
        !m.at("counts").is_string()) {
      problem(field, "must be {\"size\": [height, width], \"counts\": \"<COCO RLE>\"}");
      continue;
    }
    const std::uint64_t h = m.at("size")[0].get<std::uint64_t>(), w = m.at("size")[1].get<std::uint64_t>();
    if (h == 0 || w == 0 || h > kMaxImageSide || w > kMaxImageSide) {
      problem(field, "size " + m.at("size").dump() + " is not an image size");
      continue;
    }
    StoredMask s;
    s.width = static_cast<int>(w);
    s.height = static_cast<int>(h);
    try {
      s.counts = rle_from_string(m.at("counts").get<std::string>());
    } catch (const std::invalid_argument& e) {
      problem(field + ".counts", e.what());
      continue;
    }
    std::uint64_t total = 0;
    for (std::uint32_t c : s.counts) total += c;
    if (total != w * h) {
      problem(field + ".counts", "the runs cover " + std::to_string(total) + " pixels, the " + std::to_string(w) + "x" +
                                     std::to_string(h) + " image has " + std::to_string(w * h) + " (damaged?)");
      continue;
    }
    if (mask_key(s.width, s.height, s.counts) != key) {
      problem(field, "the mask does not match its name (its content hash is " + mask_key(s.width, s.height, s.counts) +
                         "): the file is damaged or was edited");
      continue;
    }
    out.emplace(key, std::move(s));
  }
  return out;
}

std::string mask_file_text(const std::map<std::string, StoredMask>& masks) {
  std::string out = std::string("{\"format\": \"") + kMaskFileFormat + "\",\n\"masks\": {";
  bool first = true;
  for (const auto& [key, m] : masks) {
    out += first ? "\n" : ",\n";
    first = false;
    out += json(key).dump() + ": " + json{{"size", {m.height, m.width}}, {"counts", rle_to_string(m.counts)}}.dump();
  }
  out += masks.empty() ? "}\n}\n" : "\n}\n}\n";
  return out;
}

void validate_edit_frames(const EditFile& f, const std::vector<std::string>& stems,
                          std::vector<EditProblem>& problems) {
  std::map<std::string, std::size_t> k_of;
  for (std::size_t i = 0; i < stems.size(); ++i) k_of.emplace(stems[i], i + 1);
  const std::string range = stems.empty() ? std::string("none") : stems.front() + " .. " + stems.back();
  std::map<std::uint16_t, std::size_t> class_of;  // object label -> edit index of its set_class
  for (const Edit& e : f.edits) {
    if (const auto* c = std::get_if<SetClass>(&e.op)) {
      if (c->label > stems.size())
        problems.push_back({f.file, e.index, "label",
                            "label " + std::to_string(c->label) + " is no object of this sequence (objects are 2.." +
                                std::to_string(stems.size()) + ")"});
      const auto [it, fresh] = class_of.emplace(c->label, e.index);
      if (!fresh)
        problems.push_back({f.file, e.index, "label",
                            "object " + std::to_string(c->label) + " already has a class, set by edits[" +
                                std::to_string(it->second) + "]"});
      continue;
    }
    const auto it = k_of.find(e.frame);
    if (it == k_of.end()) {
      problems.push_back({f.file, e.index, "frame",
                          "frame '" + e.frame + "' is not a frame of the sequence (" + std::to_string(stems.size()) +
                              " frames: " + range + ")"});
      continue;
    }
    const std::size_t k = it->second;
    if (k == 1 && std::holds_alternative<FilterComponents>(e.op))
      problems.push_back(
          {f.file, e.index, "frame",
           "frame " + e.frame + " is the first frame (the empty scene): it has no new object to filter"});
    for (const auto& [field, label] : frame_labels(e))
      if (label > k)
        problems.push_back({f.file, e.index, field,
                            "label " + std::to_string(label) + " does not exist in frame " + e.frame +
                                " (k = " + std::to_string(k) + ": labels 0.." + std::to_string(k) + ")"});
  }
}

void validate_edit_pixels(const EditFile& f, int width, int height, std::vector<EditProblem>& problems) {
  for (const Edit& e : f.edits)
    if (const auto* m = std::get_if<MaskEdit>(&e.op); m && (m->width != width || m->height != height))
      problems.push_back({f.file, e.index, "mask",
                          "mask " + m->key + " is " + std::to_string(m->width) + "x" + std::to_string(m->height) +
                              ", the frames are " + std::to_string(width) + "x" + std::to_string(height)});
  for (const Edit& e : f.edits)
    for (const auto& [field, p] : edit_pixels(e))
      if (p.u < 0 || p.v < 0 || p.u >= width || p.v >= height)
        problems.push_back({f.file, e.index, field,
                            "pixel " + pixel_text(p) + " is outside the " + std::to_string(width) + "x" +
                                std::to_string(height) + " image (u < " + std::to_string(width) + ", v < " +
                                std::to_string(height) + ")"});
}

std::string problems_text(const std::vector<EditProblem>& problems) {
  std::string s;
  for (const EditProblem& p : problems) s += (s.empty() ? "" : "; ") + p.describe();
  return s;
}

EditFile load_sequence_edits(const SequenceSource& sequence) {
  EditFile f;
  const std::vector<EditProblem> problems = check_sequence_edits(sequence, &f);
  if (!problems.empty()) throw InputError(f.file, problems_text(problems));
  return f;
}

std::pair<int, int> first_frame_size(const SequenceSource& sequence) {
  if (sequence.frames.empty()) throw InputError(sequence.dir.string(), "no frames");
  const FrameFiles& f = sequence.frames.front();
  if (sequence.form == SequenceForm::kPcd) {
    const PcdFrame pcd = read_organized_pcd(f.depth);
    return {pcd.depth.width(), pcd.depth.height()};
  }
  const fs::path file = f.filtered ? *f.filtered : !f.raw.empty() ? f.raw.front() : f.depth;
  const ImageHeader h = read_image_header(read_file(file), file.string());
  return {h.width, h.height};
}

std::vector<EditProblem> check_sequence_edits(const SequenceSource& sequence, EditFile* edits) {
  std::vector<EditProblem> problems;
  if (!sequence.edits) {
    if (edits) *edits = EditFile{};
    return problems;
  }
  EditFile f = read_edit_file(*sequence.edits, problems);
  std::vector<std::string> stems;
  for (const FrameFiles& frame : sequence.frames) stems.push_back(frame.stem);
  validate_edit_frames(f, stems, problems);
  try {
    const auto [width, height] = first_frame_size(sequence);
    validate_edit_pixels(f, width, height, problems);
  } catch (const InputError& e) {
    problems.push_back({f.file, std::nullopt, "",
                        "pixels not checked: cannot read the size of the first frame: " + std::string(e.what())});
  }
  if (edits) *edits = std::move(f);
  return problems;
}

std::vector<fs::path> orphan_edit_files(const fs::path& edits_root, const std::vector<SequenceSource>& sequences) {
  std::set<fs::path> used;
  for (const SequenceSource& s : sequences)
    if (s.edits) used.insert(s.edits->lexically_normal());
  std::vector<fs::path> out;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(edits_root, fs::directory_options::skip_permission_denied, ec), end;
       !ec && it != end; it.increment(ec)) {
    const fs::path& p = it->path();
    const std::string name = p.filename().string();
    if (!name.empty() && name[0] == '.') {
      if (it->is_directory(ec)) it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file(ec) || p.extension() != ".json") continue;
    if (!used.count(p.lexically_normal())) out.push_back(p);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace gtbuild
