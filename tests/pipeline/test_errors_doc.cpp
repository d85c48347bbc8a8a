// docs/errors.md lists every error a user can get: this test reads the source
// and checks that the text of every reason written at a throw site — the
// string literals of the reason argument of InputError, OutputError, ConfigError,
// LockedError, EditError, the configuration's fail(), the edit files'
// problem() / EditProblem — appears in docs/errors.md. A new message without
// its documentation fails here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstring>

#include "test_support.hpp"

namespace gtbuild::test {
namespace {

const fs::path kRoot = fs::path(GTBUILD_SOURCE_DIR);

/// The text between the parenthesis (or brace) at `open` and its match, or "" when unbalanced.
std::string enclosed(const std::string& s, std::size_t open) {
  const char o = s[open], c = o == '(' ? ')' : '}';
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = open; i < s.size(); ++i) {
    const char ch = s[i];
    if (in_string) {
      if (ch == '\\')
        ++i;
      else if (ch == '"')
        in_string = false;
      continue;
    }
    if (ch == '"') {
      in_string = true;
    } else if (ch == '(' || ch == '{' || ch == '[') {
      ++depth;
    } else if (ch == ')' || ch == '}' || ch == ']') {
      if (--depth == 0) return ch == c ? s.substr(open + 1, i - open - 1) : std::string();
    }
  }
  return {};
}

/// Top-level comma-separated arguments of an argument list.
std::vector<std::string> arguments(const std::string& args) {
  std::vector<std::string> out(1);
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const char ch = args[i];
    if (in_string) {
      out.back() += ch;
      if (ch == '\\' && i + 1 < args.size())
        out.back() += args[++i];
      else if (ch == '"')
        in_string = false;
      continue;
    }
    if (ch == '"') in_string = true;
    if (ch == '(' || ch == '{' || ch == '[') ++depth;
    if (ch == ')' || ch == '}' || ch == ']') --depth;
    if (ch == ',' && depth == 0)
      out.emplace_back();
    else
      out.back() += ch;
  }
  return out;
}

/// The string literals of an expression, unescaped.
std::vector<std::string> literals(const std::string& expr) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < expr.size(); ++i) {
    if (expr[i] != '"') continue;
    std::string lit;
    for (++i; i < expr.size() && expr[i] != '"'; ++i) {
      if (expr[i] == '\\' && i + 1 < expr.size()) {
        ++i;
        lit += expr[i] == 'n' ? '\n' : expr[i];
      } else {
        lit += expr[i];
      }
    }
    out.push_back(lit);
  }
  return out;
}

std::string trimmed(std::string s) {
  auto junk = [](char c) { return std::isspace(static_cast<unsigned char>(c)) || std::strchr(":;,()", c) != nullptr; };
  while (!s.empty() && junk(s.front())) s.erase(s.begin());
  while (!s.empty() && junk(s.back())) s.pop_back();
  return s;
}

struct Site {
  std::string file;
  std::string text;  ///< a piece of the reason, as written
};

/// Each call `name(` (or `name({`) in `code`: the literals of argument `arg` (-1: the last) of 8 characters or more.
void collect(const std::string& file, const std::string& code, const std::string& name, int arg,
             std::vector<Site>& out) {
  for (std::size_t p = code.find(name); p != std::string::npos; p = code.find(name, p + 1)) {
    if (p > 0 && (std::isalnum(static_cast<unsigned char>(code[p - 1])) || code[p - 1] == '_')) continue;
    std::size_t open = p + name.size();
    if (code[open] != '(') continue;
    if (code.compare(open, 2, "({") == 0) ++open;  // push_back({file, index, field, reason})
    const std::vector<std::string> args = arguments(enclosed(code, open));
    if (args.empty()) continue;
    const std::string& a = arg < 0 ? args.back() : arg < static_cast<int>(args.size()) ? args[arg] : std::string();
    for (const std::string& lit : literals(a)) {
      const std::string t = trimmed(lit);
      if (t.size() >= 8) out.push_back({file, t});
    }
  }
}

std::vector<Site> throw_sites() {
  std::vector<Site> out;
  for (const auto& e : fs::recursive_directory_iterator(kRoot / "src")) {
    const std::string ext = e.path().extension().string();
    if (!e.is_regular_file() || (ext != ".cpp" && ext != ".hpp")) continue;
    std::string code;
    for (const std::string& line : [&] {
           std::vector<std::string> lines;
           std::string s = slurp(e.path()), l;
           for (char c : s) {
             if (c == '\n') {
               lines.push_back(l);
               l.clear();
             } else {
               l += c;
             }
           }
           lines.push_back(l);
           return lines;
         }()) {
      const auto first = line.find_first_not_of(" \t");
      if (first != std::string::npos && line.compare(first, 2, "//") == 0) continue;  // comments
      code += line + "\n";
    }
    const std::string file = fs::relative(e.path(), kRoot).string();
    collect(file, code, "InputError", 1, out);
    collect(file, code, "OutputError", 1, out);  // exit status 3: disk full, I/O errors
    collect(file, code, "ConfigError", 0, out);
    collect(file, code, "LockedError", 0, out);
    collect(file, code, "EditError", 2, out);
    collect(file, code, "fail", -1, out);                  // config items, synth options
    collect(file, code, "problem", -1, out);               // edit fields
    collect(file, code, "problems.push_back", -1, out);    // edit files
    if (e.path().filename() == "camera.cpp")
      collect(file, code, "invalid_argument", 0, out);  // CameraIntrinsics::validate, rethrown as InputError
  }
  return out;
}

TEST(ErrorsDoc, EveryReasonInTheSourceIsDocumented) {
  const std::string doc = slurp(kRoot / "docs" / "errors.md");
  const std::vector<Site> sites = throw_sites();
  // The scan finds the throw sites at all (a broken scan must not pass silently).
  EXPECT_GE(sites.size(), 150u);
  const auto has = [&](const std::string& t) {
    return std::any_of(sites.begin(), sites.end(), [&](const Site& s) { return s.text == t; });
  };
  EXPECT_TRUE(has("dataset directory does not exist"));
  EXPECT_TRUE(has("a polygon needs at least 3 points, got"));
  EXPECT_TRUE(has("unknown item (gtbuild config --list shows all items"));
  for (const Site& s : sites)
    EXPECT_NE(doc.find(s.text), std::string::npos) << s.file << ": '" << s.text << "' is not in docs/errors.md";
}

TEST(ErrorsDoc, EveryExitStatusIsDocumented) {
  const std::string doc = slurp(kRoot / "docs" / "errors.md");
  const std::string codes = slurp(kRoot / "src" / "app" / "cli_common.hpp");
  for (const char* name : {"kExitOk = ", "kExitFailures = ", "kExitUsage = ", "kExitInternal = ", "kExitLocked = "}) {
    const auto p = codes.find(name);
    ASSERT_NE(p, std::string::npos) << name;
    const std::string value = codes.substr(p + std::strlen(name), 1);
    EXPECT_NE(doc.find("\n| " + value + " |"), std::string::npos) << name << value << " has no row in the exit table";
  }
}

}  // namespace
}  // namespace gtbuild::test
