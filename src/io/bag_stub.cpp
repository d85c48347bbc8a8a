// ROS bag input when gtbuild is built without it (GTBUILD_ROSBAG=OFF): every
// bag is a failed sequence that says how to get the support.
#include "gtbuild/bag.hpp"
#include "gtbuild/errors.hpp"

namespace gtbuild {

namespace {
[[noreturn]] void unsupported(const std::filesystem::path& file) {
  throw InputError(file.string(),
                   "a ROS bag, and this gtbuild was built without ROS bag support (configure with "
                   "-DGTBUILD_ROSBAG=ON after scripts/install-deps.sh; docs/input.md)");
}
}  // namespace

bool bag_support() { return false; }

void scan_bag(const std::filesystem::path& file, const BagConfig&, SequenceSource&) { unsupported(file); }

BagFrame read_bag_frame(const SequenceSource& sequence, std::size_t) { unsupported(sequence.dir); }

}  // namespace gtbuild
