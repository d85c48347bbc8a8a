#include "gtbuild/io/safe_paths.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "gtbuild/config/errors.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

std::string relative_name_problem(const std::string& name) {
  if (name.empty()) return "is empty";
  if (name.front() == '/') return "is an absolute path";
  for (const char c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return "holds a control character";
  std::size_t start = 0;
  while (true) {
    const std::size_t slash = name.find('/', start);
    const std::string part = name.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (part.empty()) return "has an empty component (a '/' too many)";
    if (part == "..") return "has a '..' component (it would leave the output directory)";
    if (part == ".") return "has a '.' component";
    if (part.front() == '.') return "has a hidden component '" + part + "' (gtbuild's own temporary and lock names)";
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return "";
}

std::string own_name_of(const std::string& id) {
  const std::string first = id.substr(0, id.find('/'));
  for (const char* n : kBuildOwnNames)
    if (first == n) return first;
  return "";
}

fs::path path_below(const fs::path& root, const std::string& name) {
  const std::string problem = relative_name_problem(name);
  if (!problem.empty()) throw std::invalid_argument("'" + name + "' " + problem);
  fs::path p = root;
  std::size_t start = 0;
  for (std::size_t slash = name.find('/'); slash != std::string::npos; slash = name.find('/', start)) {
    p /= name.substr(start, slash - start);
    start = slash + 1;
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0) {
      if (errno == ENOENT) break;  // created on the way: a real directory
      throw std::invalid_argument(p.string() + ": cannot stat: " + std::strerror(errno));
    }
    if (S_ISLNK(st.st_mode))
      throw std::invalid_argument(p.string() +
                                  ": a symbolic link in the output directory (gtbuild writes only below "
                                  "directories of its own: replace the link by a directory)");
    if (!S_ISDIR(st.st_mode)) throw std::invalid_argument(p.string() + ": not a directory");
  }
  return root / name;
}

fs::path resolved(const fs::path& p) {
  std::error_code ec;
  fs::path a = fs::absolute(p, ec);
  if (ec) a = p;
  fs::path r = fs::weakly_canonical(a, ec);
  return ec ? a.lexically_normal() : r;
}

bool lies_within(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin(), o = outer.begin();
  for (; o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;  // a trailing '/'
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

void require_apart(const fs::path& out, const std::string& out_option, const fs::path& input,
                   const std::string& input_what) {
  const fs::path o = resolved(out), in = resolved(input);
  if (lies_within(o, in))
    throw ConfigError(out_option + " " + out.string() + ": the output directory is inside " + input_what + " " +
                      input.string() + " (write it elsewhere: the recordings stay read-only)");
  if (lies_within(in, o))
    throw ConfigError(out_option + " " + out.string() + ": " + input_what + " " + input.string() +
                      " is inside the output directory (gtbuild replaces and removes directories there: keep "
                      "the inputs outside it)");
}

namespace {

/// ".<name>.staging.<digits>" / ".<name>.old.<digits>": the kind and <name>; kind "" otherwise.
std::pair<std::string, std::string> leftover_kind(const std::string& entry) {
  if (entry.size() < 2 || entry[0] != '.') return {};
  std::size_t end = entry.size();
  while (end > 0 && entry[end - 1] >= '0' && entry[end - 1] <= '9') --end;
  if (end == entry.size() || end == 0 || entry[end - 1] != '.') return {};
  const std::string head = entry.substr(1, end - 2);  // "<name>.staging" or "<name>.old"
  for (const char* kind : {"staging", "old"}) {
    const std::string suffix = std::string(".") + kind;
    if (head.size() > suffix.size() && head.compare(head.size() - suffix.size(), suffix.size(), suffix) == 0)
      return {kind, head.substr(0, head.size() - suffix.size())};
  }
  return {};
}

bool exists_nofollow(const fs::path& p) {
  std::error_code ec;
  return fs::symlink_status(p, ec).type() != fs::file_type::not_found && !ec;
}

void clean_dir(const fs::path& dir, bool recurse, int depth, LeftoverReport& report) {
  std::error_code ec;
  std::vector<fs::directory_entry> entries;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) entries.push_back(*it);
  if (ec) return;  // nothing of ours can be listed there
  std::vector<fs::path> subdirs;
  for (const auto& e : entries) {
    const std::string n = e.path().filename().string();
    const bool is_link = e.is_symlink(ec);
    if (n.rfind(".tmp.", 0) == 0 && !is_link && e.is_regular_file(ec)) {
      if (fs::remove(e.path(), ec)) report.removed.push_back(e.path().string());
      continue;
    }
    const auto [kind, name] = leftover_kind(n);
    if (!kind.empty() && relative_name_problem(name).empty() && !is_link && e.is_directory(ec)) {
      const fs::path target = dir / name;
      if (kind == "old" && !exists_nofollow(target)) {
        // A two-rename commit killed between its renames: the previous output is complete.
        fs::rename(e.path(), target, ec);
        if (!ec) report.restored.push_back(target.string());
        continue;
      }
      fs::remove_all(e.path(), ec);
      report.removed.push_back(e.path().string());
      continue;
    }
    if (recurse && depth < 64 && !n.empty() && n[0] != '.' && n != "report" && n != "logs" && !is_link &&
        e.is_directory(ec))
      subdirs.push_back(e.path());
  }
  for (const fs::path& d : subdirs) {
    // A complete output is replaced as a whole; another output directory has its own writer.
    if (exists_nofollow(d / "stats.json") || exists_nofollow(d / ".gtbuild.lock")) continue;
    clean_dir(d, recurse, depth + 1, report);
  }
}

}  // namespace

LeftoverReport recover_leftovers(const std::vector<fs::path>& dirs, bool recurse) {
  LeftoverReport report;
  for (const fs::path& d : dirs) clean_dir(d, recurse, 0, report);
  return report;
}

void recover_output_dir(const fs::path& dir, LeftoverReport* report) {
  std::error_code ec;
  const fs::path parent = dir.parent_path();
  const std::string name = dir.filename().string();
  if (!fs::is_directory(parent, ec)) return;
  std::vector<fs::directory_entry> entries;
  for (fs::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) entries.push_back(*it);
  for (const auto& e : entries) {
    const auto [kind, of] = leftover_kind(e.path().filename().string());
    if (kind.empty() || of != name || e.is_symlink(ec)) continue;
    if (kind == "old" && !exists_nofollow(dir)) {
      fs::rename(e.path(), dir, ec);  // killed between the two renames of a commit without renameat2
      if (!ec && report) report->restored.push_back(dir.string());
    } else {
      fs::remove_all(e.path(), ec);
      if (report) report->removed.push_back(e.path().string());
    }
  }
}

}  // namespace gtbuild
