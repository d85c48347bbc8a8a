#include "gtbuild/pipeline/manifest.hpp"

#include "gtbuild/config/json_checks.hpp"
#include "gtbuild/io/edits_io.hpp"

#include <sys/stat.h>
#include <xxhash.h>

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <vector>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/safe_paths.hpp"

namespace gtbuild {
namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {
std::string hex(const XXH128_hash_t& h) {
  char buf[33];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(h.high64),
                static_cast<unsigned long long>(h.low64));
  return buf;
}
}  // namespace

std::string content_hash(const void* data, std::size_t size) { return hex(XXH3_128bits(data, size)); }

namespace {

/// XXH3-128 of a file's content, read in pieces: a recording (a ROS bag) may
/// be larger than read_file takes. Same digest as content_hash of the bytes.
std::string hash_file(const fs::path& file) {
  struct State {
    XXH3_state_t* s = XXH3_createState();
    ~State() { XXH3_freeState(s); }
  } state;
  if (!state.s) throw std::bad_alloc();
  XXH3_128bits_reset(state.s);
  read_file_in_pieces(file, [&](const std::uint8_t* data, std::size_t n) { XXH3_128bits_update(state.s, data, n); });
  return hex(XXH3_128bits_digest(state.s));
}

InputFile stamp(const fs::path& file, const fs::path& root, const std::map<std::string, const InputFile*>& old,
                bool rehash) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) throw InputError(file.string(), "cannot stat");
  InputFile f;
  f.path = relative_id(file, root);
  f.size = static_cast<std::uint64_t>(st.st_size);
  f.mtime_ns = static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec;
  const auto it = old.find(f.path);
  if (!rehash && it != old.end() && it->second->size == f.size && it->second->mtime_ns == f.mtime_ns &&
      !it->second->hash.empty()) {
    f.hash = it->second->hash;
  } else {
    f.hash = hash_file(file);
  }
  return f;
}

}  // namespace

SequenceEntry describe_sequence(const SequenceSource& s, const fs::path& root, const std::string& key_prefix,
                                const SequenceEntry* previous, bool rehash) {
  std::map<std::string, const InputFile*> old;
  if (previous)
    for (const InputFile& f : previous->inputs) old[f.path] = &f;
  std::vector<fs::path> files;
  for (const FrameFiles& f : s.frames) {
    files.push_back(f.depth);
    if (f.filtered) files.push_back(*f.filtered);
    for (const auto& r : f.raw) files.push_back(r);
    if (f.rgb) files.push_back(*f.rgb);
  }
  if (!s.camera_file.empty()) files.push_back(s.camera_file);
  if (s.edits) {
    files.push_back(*s.edits);
    // Its mask edits' pixels (edits_io.hpp): a mask file that appears, changes
    // or goes changes the key (a sequence whose mask file was lost fails again).
    std::error_code ec;
    const fs::path masks = mask_file_of(*s.edits);
    if (fs::is_regular_file(masks, ec)) files.push_back(masks);
  }
  // Every acquisition of a bag is in the same file: stamped once.
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
  SequenceEntry e;
  e.frames = s.frames.size();
  for (const auto& p : files) e.inputs.push_back(stamp(p, root, old, rehash));
  std::sort(e.inputs.begin(), e.inputs.end(), [](const auto& a, const auto& b) { return a.path < b.path; });
  // The key also says which file plays which part (a frame's depth vs its rgb):
  // the paths are part of it.
  std::string k = key_prefix + "\nsequence " + s.id + "\n";
  for (const InputFile& f : e.inputs) k += f.path + " " + f.hash + "\n";
  e.key = content_hash(k);
  return e;
}

std::vector<std::string> list_outputs(const fs::path& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file(ec)) out.push_back(relative_id(it->path(), dir));
  std::sort(out.begin(), out.end());
  return out;
}

std::string manifest_json(const Manifest& m) {
  json j;
  j["format"] = 1;
  j["program"] = m.program;
  j["config_hash"] = m.config_hash;
  j["shard"] = m.shard;
  j["found"] = m.found;
  if (!m.dataset_hash.empty()) j["dataset_hash"] = m.dataset_hash;
  json seqs = json::object();
  for (const auto& [id, e] : m.sequences) {
    json inputs = json::array();
    for (const InputFile& f : e.inputs)
      inputs.push_back(json{{"path", f.path}, {"size", f.size}, {"mtime_ns", f.mtime_ns}, {"hash", f.hash}});
    seqs[id] = json{{"key", e.key}, {"frames", e.frames}, {"inputs", std::move(inputs)}, {"outputs", e.outputs}};
  }
  j["sequences"] = std::move(seqs);  // moved, not copied: the tree grows with the corpus
  json failures = json::array();
  for (const auto& f : m.failures) failures.push_back(json{{"sequence", f.id}, {"reason", f.message}});
  j["failures"] = std::move(failures);
  j["warnings"] = m.warnings;
  return j.dump(1, ' ', false, json::error_handler_t::replace) + "\n";  // messages may quote invalid UTF-8
}

Manifest load_manifest(const fs::path& file) {
  Manifest m;
  std::error_code ec;
  if (!fs::exists(file, ec)) return m;
  const std::string text = read_text_file(file);
  try {
    const json j = parse_checked_json<json>(text);
    if (j.at("format").get<int>() != 1) throw InputError(file.string(), "unknown manifest format");
    m.program = j.at("program").get<std::string>();
    m.config_hash = j.at("config_hash").get<std::string>();
    m.shard = j.at("shard").get<std::string>();
    m.found = j.at("found").get<std::size_t>();
    if (j.contains("dataset_hash")) m.dataset_hash = j.at("dataset_hash").get<std::string>();
    // The names in a manifest become paths gtbuild removes: checked like any input.
    const auto bad = [&](const std::string& what, const std::string& name, const std::string& why) {
      return InputError(file.string(), "corrupt manifest (delete it to build every sequence again): " + what + " '" +
                                           name + "' " + why);
    };
    for (const auto& [id, e] : j.at("sequences").items()) {
      if (const std::string why = relative_name_problem(id); !why.empty()) throw bad("sequence", id, why);
      if (const std::string own = own_name_of(id); !own.empty())
        throw bad("sequence", id, "is named like gtbuild's own '" + own + "' in the output directory");
      SequenceEntry s;
      s.key = e.at("key").get<std::string>();
      s.frames = e.at("frames").get<std::size_t>();
      for (const auto& f : e.at("inputs"))
        s.inputs.push_back({f.at("path").get<std::string>(), f.at("size").get<std::uint64_t>(),
                            f.at("mtime_ns").get<std::int64_t>(), f.at("hash").get<std::string>()});
      s.outputs = e.at("outputs").get<std::vector<std::string>>();
      for (const std::string& f : s.outputs)
        if (const std::string why = relative_name_problem(f); !why.empty()) throw bad("output of " + id, f, why);
      m.sequences.emplace(id, std::move(s));
    }
    for (const auto& f : j.at("failures"))
      m.failures.push_back({f.at("sequence").get<std::string>(), f.at("reason").get<std::string>()});
    m.warnings = j.at("warnings").get<std::vector<std::string>>();
  } catch (const json::exception& e) {
    throw InputError(file.string(),
                     std::string("corrupt manifest (delete it to build every sequence again): ") + e.what());
  }
  return m;
}

}  // namespace gtbuild
