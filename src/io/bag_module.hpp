// The interface between gtbuild_io's bag input (bag_client.cpp) and the bag
// module (gtbuild-bag.so, bag.cpp): Debian's rosbag_storage pulls in Boost,
// console_bridge, class_loader and the Python runtime (about 25 shared
// libraries), which every process would load and relocate at start-up if the
// binary linked it (docs/performance.md, "Start-up"); the module is opened
// only when a dataset has a .bag (gtbuild/core/module.hpp).
//
// Both sides are built from the same tree: the functions take gtbuild's C++
// types, and `abi` (the sizes of every type that crosses) refuses a module of
// another build whose types differ. No exception leaves the module: an
// InputError comes back as its file and reason, anything else as a message.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include "gtbuild/io/bag.hpp"

namespace gtbuild {

/// How a module call ended.
enum class BagCallStatus : int {
  kOk = 0,
  kInputError = 1,  ///< `file` and `reason` of an InputError
  kFailed = 2,      ///< `reason`: any other exception's message
};

/// What a call of the module reports besides its result.
struct BagCallError {
  std::string file;
  std::string reason;
};

/// The sizes of the types that cross the interface, as one number.
constexpr std::size_t bag_module_abi() {
  return sizeof(SequenceSource) * 1000003u + sizeof(FrameFiles) * 10007u + sizeof(BagConfig) * 1009u +
         sizeof(BagStreams) * 101u + sizeof(BagFrame) * 11u + sizeof(InputConfig) * 7u + sizeof(CameraIntrinsics) +
         sizeof(ColourCamera) * 3u + sizeof(BagCallError) * 5u;
}

struct BagModule {
  std::size_t abi;  ///< bag_module_abi() of the module's build
  BagCallStatus (*scan)(const std::filesystem::path& file, const BagConfig& config, SequenceSource& sequence,
                        BagCallError& error);
  BagCallStatus (*read)(const SequenceSource& sequence, std::size_t index, const InputConfig& input, BagFrame& frame,
                        BagCallError& error);
};

/// The module's file, and its symbol: a function `const BagModule* ()`.
constexpr const char* kBagModuleFile = "gtbuild-bag.so";
constexpr const char* kBagModuleSymbol = "gtbuild_bag_module_v1";
using BagModuleEntry = const BagModule* (*)();

}  // namespace gtbuild

/// The module's entry (bag.cpp), looked up by name (kBagModuleSymbol).
extern "C" const gtbuild::BagModule* gtbuild_bag_module_v1();
