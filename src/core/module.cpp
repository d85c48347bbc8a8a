#include "gtbuild/core/module.hpp"

#include <dlfcn.h>

#include <filesystem>
#include <stdexcept>
#include <vector>

namespace gtbuild {
namespace fs = std::filesystem;

namespace {

std::vector<fs::path> module_candidates(const char* file) {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  return {exe.parent_path() / "lib" / "gtbuild" / file, exe.parent_path().parent_path() / "lib" / "gtbuild" / file};
}

}  // namespace

std::string module_search_text(const char* file) {
  std::string where;
  for (const fs::path& p : module_candidates(file)) where += (where.empty() ? "" : ", ") + p.string();
  return where.empty() ? std::string("beside the executable (its path is unknown)") : where;
}

void* find_module_symbol(const char* file, const char* symbol) {
  for (const fs::path& path : module_candidates(file)) {
    std::error_code ec;
    if (!fs::exists(path, ec)) continue;
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
    if (!handle) throw std::runtime_error(path.string() + ": cannot load the module: " + dlerror());
    void* f = dlsym(handle, symbol);
    // The reference dlopen took is dropped; RTLD_NODELETE keeps the code mapped.
    dlclose(handle);
    if (!f) throw std::runtime_error(path.string() + ": not a module of this gtbuild (no " + symbol + ")");
    return f;
  }
  return nullptr;
}

}  // namespace gtbuild
