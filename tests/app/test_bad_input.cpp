// The committed corpus of bad datasets (tests/data/bad, written by
// tools/make_bad_corpus.cpp; docs/errors.md): every case is run through the
// real gtbuild binary and checked against its expected.json: the exit status,
// an error line that names the sequence, the file and the reason, the other
// sequences built completely, the failed ones not written at all, no
// half-written file anywhere in the output, the input tree untouched, and for
// exit status 2 not even an output directory.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <set>

#include "test_support.hpp"

namespace gtbuild::test {
namespace {

using json = nlohmann::json;

const fs::path kBadRoot = fs::path(GTBUILD_SOURCE_DIR) / "tests" / "data" / "bad";

std::vector<std::string> case_names() {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(kBadRoot, ec))
    if (e.is_directory()) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// Run gtbuild with `args`; a run that takes over a minute is killed (a hang is a failure).
RunResult run_args(const std::vector<std::string>& args) {
  std::string cmd = "timeout -k 5 60 " + quote(GTBUILD_BINARY);
  for (const auto& a : args) cmd += " " + quote(a);
  return test::run_command(cmd + " 2>&1");
}

std::string substitute(std::string s, const fs::path& data, const fs::path& out, const fs::path& case_dir) {
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"@DATA", data.string()},
                                   {"@OUT", out.string()},
                                   {"@CASE", case_dir.string()}}) {
    for (std::size_t p = s.find(key); p != std::string::npos; p = s.find(key, p + value.size()))
      s.replace(p, key.size(), value);
  }
  return s;
}

/// Everything below `dir` without following symbolic links: path -> type and content.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> out;
  std::error_code ec;
  if (!fs::exists(dir, ec)) return out;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path& p = it->path();
    const std::string rel = p.lexically_relative(dir).generic_string();
    const fs::file_status st = it->symlink_status();
    if (fs::is_symlink(st))
      out[rel] = "link " + fs::read_symlink(p).string();
    else if (fs::is_regular_file(st))
      out[rel] = "file " + slurp(p);
    else if (fs::is_directory(st))
      out[rel] = "dir";
    else
      out[rel] = "special";
  }
  return out;
}

std::vector<std::string> lines_starting(const std::string& text, const std::string& prefix) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(prefix, 0) == 0) out.push_back(line);
  return out;
}

/// UTF-8 text whose code points are all below 256 -> one byte per code point (Latin-1).
std::string latin1(const std::string& utf8) {
  std::string out;
  for (std::size_t i = 0; i < utf8.size(); ++i) {
    const auto c = static_cast<unsigned char>(utf8[i]);
    if (c >= 0xC2 && c <= 0xC3 && i + 1 < utf8.size()) {
      out += static_cast<char>(((c & 0x03) << 6) | (static_cast<unsigned char>(utf8[++i]) & 0x3F));
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

/// Expected strings name Latin-1 files in UTF-8 (expected.json is JSON): the bytes on disk.
std::string on_disk(std::string s, const json& setup) {
  for (const json& step : setup)
    if (step.at("op") == "rename_latin1") {
      const std::string from = step.at("target"), to = latin1(from);
      for (std::size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size()))
        s.replace(p, from.size(), to);
    }
  return s;
}

void apply_setup(const json& steps, const fs::path& base) {
  for (const json& s : steps) {
    const std::string op = s.at("op");
    const fs::path p = base / s.at("path").get<std::string>();
    if (op == "fifo") {
      ASSERT_EQ(::mkfifo(p.c_str(), 0644), 0) << p;
    } else if (op == "mkdir") {
      fs::create_directories(p);
    } else if (op == "symlink") {
      fs::create_symlink(s.at("target").get<std::string>(), p);
    } else if (op == "remove") {
      ASSERT_TRUE(fs::remove(p)) << p;
    } else if (op == "rename_latin1") {
      fs::rename(p, base / latin1(s.at("target").get<std::string>()));
    } else if (op == "write") {
      write_text(p, s.at("text").get<std::string>());
    } else {
      FAIL() << "unknown setup op " << op;
    }
  }
}

/// Frames of a sequence of the input: depth/*.png, or *.pcd for the PCD form.
std::size_t input_frames(const fs::path& seq) {
  std::size_t n = 0;
  const bool png = fs::is_directory(seq / "depth");
  for (const auto& e : fs::directory_iterator(png ? seq / "depth" : seq))
    n += e.path().extension() == (png ? ".png" : ".pcd");
  return n;
}

class BadInput : public ::testing::TestWithParam<std::string> {};

TEST_P(BadInput, ClearErrorAndNothingHalfWritten) {
  const fs::path case_dir = kBadRoot / GetParam();
  const json expected = json::parse(slurp(case_dir / "expected.json"));
  TempDir tmp;
  const fs::path data = tmp / "data", out = tmp / "out";
  fs::copy(case_dir / "data", data, fs::copy_options::recursive);
  apply_setup(expected.value("setup", json::array()), data);
  if (HasFatalFailure()) return;

  std::vector<std::string> args;
  for (const auto& a : expected.at("args")) args.push_back(substitute(a.get<std::string>(), data, out, case_dir));
  // Hand-made toy scenes of a few pixels: the report's rules with per-pixel clusters.
  if (!args.empty() && args[0] == "build" && std::find(args.begin(), args.end(), "--config") == args.end())
    args.insert(args.begin() + 1, {"--config", test::handmade_config_file()});
  if (expected.value("before", "") == "build") {
    const RunResult first = run_args(args);  // same configuration: the second run finds it up to date
    ASSERT_EQ(first.status, 0) << first.output;
    apply_setup(expected.value("out_setup", json::array()), out);
  }
  const auto input_before = snapshot(data);
  const RunResult r = run_args(args);
  SCOPED_TRACE("gtbuild " + testing::PrintToString(args) + "\n" + r.output);

  EXPECT_EQ(r.status, expected.at("exit").get<int>());
  // Every error line is an expected one, and each expected one is there.
  const auto errors = lines_starting(r.output, "gtbuild: error: ");
  const json expected_errors = expected.value("errors", json::array());
  EXPECT_EQ(errors.size(), expected_errors.size());
  for (const json& e : expected_errors) {
    const json& setup = expected.value("setup", json::array());
    const std::string seq = on_disk(e.at("sequence"), setup),
                      file = on_disk(substitute(e.at("file"), data, out, case_dir), setup), reason = e.at("reason");
    const std::string head = "gtbuild: error: " + (seq.empty() ? "" : seq + ": ");
    const bool found = std::any_of(errors.begin(), errors.end(), [&](const std::string& l) {
      return l.rfind(head, 0) == 0 && l.find(file) != std::string::npos && l.find(reason) != std::string::npos;
    });
    EXPECT_TRUE(found) << "no error line for " << seq << " naming " << file << " with '" << reason << "'";
  }
  for (const json& w : expected.value("warnings", json::array())) {
    const std::string file = substitute(w.at("file"), data, out, case_dir), reason = w.at("reason");
    const auto warnings = lines_starting(r.output, "gtbuild: warning: ");
    EXPECT_TRUE(std::any_of(
        warnings.begin(), warnings.end(),
        [&](const std::string& l) { return l.find(file) != std::string::npos && l.find(reason) != std::string::npos; }))
        << "no warning naming " << file << " with '" << reason << "'";
  }

  // The recordings are read-only for gtbuild.
  EXPECT_EQ(snapshot(data) == input_before, true) << "the input tree changed";

  if (expected.value("nothing_done", false)) {
    EXPECT_FALSE(fs::exists(out)) << "exit 2 must do nothing, but " << out << " was created";
    EXPECT_FALSE(fs::exists(data / "labels"));
    return;
  }
  // Nothing half-written: no temporary, staging or old directory is left.
  for (const auto& [path, what] : snapshot(out)) {
    const std::string name = fs::path(path).filename().string();
    EXPECT_FALSE(name.rfind(".tmp.", 0) == 0 || name.find(".staging.") != std::string::npos ||
                 name.find(".old.") != std::string::npos)
        << "left behind: " << path;
  }
  if (!fs::exists(out / "dataset_stats.json")) {
    EXPECT_TRUE(expected.value("built", json::array()).empty());
    return;
  }
  const json stats = json::parse(slurp(out / "dataset_stats.json"));
  std::map<std::string, json> rows;
  for (const json& row : stats.at("per_sequence")) rows[row.at("sequence")] = row;
  for (const json& id : expected.value("built", json::array())) {
    const std::string s = id;
    ASSERT_TRUE(rows.count(s)) << s << " missing from dataset_stats.json";
    EXPECT_EQ(rows[s].at("status"), "complete") << s;
    EXPECT_TRUE(fs::is_regular_file(out / s / "stats.json")) << s;
    const std::size_t frames = input_frames(data / s);
    std::size_t labels = 0;
    for (const auto& e : fs::directory_iterator(out / s / "labels")) labels += e.path().extension() == ".png";
    EXPECT_EQ(labels, frames) << s << ": every frame labelled";
    EXPECT_EQ(read_labels(out / s / "labels" / "0000.png").size() > 0, true);
  }
  for (const json& id : expected.value("failed", json::array())) {
    const std::string s = id;
    EXPECT_FALSE(fs::exists(out / s)) << s << " failed but has output";
    ASSERT_TRUE(rows.count(s)) << s << " missing from dataset_stats.json";
    EXPECT_EQ(rows[s].at("status"), "failed") << s;
    bool reason_found = false;
    for (const json& e : expected_errors)
      if (e.at("sequence") == s)
        reason_found |=
            rows[s].at("reason").get<std::string>().find(e.at("reason").get<std::string>()) != std::string::npos;
    EXPECT_TRUE(reason_found) << s << ": dataset_stats.json reason " << rows[s].at("reason");
  }
  std::set<std::string> failed_sequences;
  for (const json& e : expected_errors)
    if (!e.at("sequence").get<std::string>().empty()) failed_sequences.insert(e.at("sequence"));
  EXPECT_EQ(stats.at("sequences").at("failed").get<std::size_t>(), failed_sequences.size());
}

std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string n = info.param;
  std::replace(n.begin(), n.end(), '-', '_');
  return n;
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadInput, ::testing::ValuesIn(case_names()), test_name);

/// Regular files of a tree with their content.
std::map<std::string, std::string> files_of(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& [path, what] : snapshot(dir))
    if (what.rfind("file ", 0) == 0) out[path] = what;
  return out;
}

TEST(BadInputCorpus, CommittedTreeIsWhatTheGeneratorWrites) {
  TempDir tmp;
  const std::string cmd = quote(GTBUILD_MAKE_BAD_CORPUS) + " --bad " + quote((tmp / "bad").string()) + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const auto fresh = files_of(tmp / "bad"), committed = files_of(kBadRoot);
  for (const auto& [path, content] : fresh) {
    auto it = committed.find(path);
    if (it == committed.end())
      ADD_FAILURE() << "not committed: tests/data/bad/" << path << " (run scripts/make-bad-corpus.sh)";
    else
      EXPECT_TRUE(it->second == content) << "differs from the generator: tests/data/bad/" << path;
  }
  for (const auto& [path, content] : committed)
    EXPECT_TRUE(fresh.count(path)) << "not written by the generator: tests/data/bad/" << path;
  EXPECT_GE(case_names().size(), 10u);
}

}  // namespace
}  // namespace gtbuild::test
