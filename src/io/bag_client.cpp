// ROS bag input as the rest of gtbuild sees it (gtbuild/io/bag.hpp): the calls go
// to the bag module (gtbuild-bag.so, bag.cpp; bag_module.hpp says why it is a
// module), opened when the first bag is scanned. Without the module (a build
// with GTBUILD_ROSBAG=OFF, or an installation without it) every bag is a
// failed sequence that says so.
#include <stdexcept>

#include "bag_module.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/core/module.hpp"
#include "gtbuild/io/bag.hpp"

namespace gtbuild {

namespace {

/// The module, or nullptr when it is not installed. Throws std::runtime_error
/// when it is there but does not load or is of another build.
const BagModule* bag_module() {
  void* entry = find_module_symbol(kBagModuleFile, kBagModuleSymbol);
  if (!entry) return nullptr;
  const BagModule* m = reinterpret_cast<BagModuleEntry>(entry)();
  if (!m || m->abi != bag_module_abi())
    throw std::runtime_error(std::string("the bag module ") + kBagModuleFile +
                             " is of another build of gtbuild (its types differ): install both from one build");
  return m;
}

/// The module for reading `file`; every way of not having it is an InputError
/// of that bag (its sequence fails, the others are built).
const BagModule& required_module(const std::filesystem::path& file) {
  const BagModule* m = nullptr;
  try {
    m = bag_module();
  } catch (const std::runtime_error& e) {
    throw InputError(file.string(), std::string("a ROS bag, and ") + e.what());
  }
  if (!m)
    throw InputError(file.string(), std::string("a ROS bag, and this gtbuild has no ROS bag support: the module ") +
                                        kBagModuleFile + " is not installed (looked for " +
                                        module_search_text(kBagModuleFile) +
                                        "; build with -DGTBUILD_ROSBAG=ON after scripts/install-deps.sh, as "
                                        "scripts/build.sh does; docs/input.md)");
  return *m;
}

void rethrow(BagCallStatus status, const BagCallError& error) {
  if (status == BagCallStatus::kInputError) throw InputError(error.file, error.reason);
  if (status != BagCallStatus::kOk) throw std::runtime_error("the bag module failed: " + error.reason);
}

}  // namespace

bool bag_support() {
  try {
    return bag_module() != nullptr;
  } catch (const std::runtime_error&) {
    return false;  // there, but unusable: scan_bag says why
  }
}

void scan_bag(const std::filesystem::path& file, const BagConfig& config, SequenceSource& sequence) {
  BagCallError error;
  rethrow(required_module(file).scan(file, config, sequence, error), error);
}

BagFrame read_bag_frame(const SequenceSource& sequence, std::size_t index, const InputConfig& input) {
  BagCallError error;
  BagFrame frame;
  rethrow(required_module(sequence.dir).read(sequence, index, input, frame, error), error);
  return frame;
}

}  // namespace gtbuild
