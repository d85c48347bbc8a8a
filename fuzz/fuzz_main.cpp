// libFuzzer entry point of one target (GTBUILD_FUZZ_TARGET, set per executable
// by fuzz/CMakeLists.txt). A FuzzBug or any other escaping exception aborts, so
// that libFuzzer keeps the input as a crash.
#include <tbb/global_control.h>
#include <opencv2/core.hpp>

#include <cstdio>
#include <cstdlib>
#include <memory>

#include "targets/fuzz_targets.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  cv::setNumThreads(0);
  // One worker: reproducible runs, and the fuzzer's own threads stay the only ones.
  static auto parallelism = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    gtbuild::fuzz::GTBUILD_FUZZ_TARGET(data, size);
  } catch (const gtbuild::fuzz::FuzzBug& e) {
    std::fprintf(stderr, "gtbuild fuzz target " GTBUILD_FUZZ_NAME ": broken promise: %s\n", e.what());
    std::abort();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gtbuild fuzz target " GTBUILD_FUZZ_NAME ": escaping exception: %s\n", e.what());
    std::abort();
  }
  return 0;
}
