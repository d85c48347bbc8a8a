// The fuzz targets of gtbuild (docs/fuzzing.md): one function per parser that
// reads outside input. Each takes arbitrary bytes, runs the parser the way the
// program does, and checks what the parser promises: it either returns a
// well-formed value or throws the documented error type (InputError /
// ConfigError) with a message that names the file or item. Anything else
// (another exception, an invariant broken, a crash or sanitizer report) is a
// bug: the function throws FuzzBug, which the libFuzzer driver turns into an
// abort and the regression test (tests/app/test_fuzz_regressions.cpp) into a
// failure.
//
// Used by two programs: the libFuzzer harnesses (fuzz/fuzz_main.cpp, one
// executable per target, clang only) and the normal test suite, which replays
// the committed seed corpus and every regression input through the same
// functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace gtbuild::fuzz {

/// A broken promise of a parser: what the fuzzer looks for.
class FuzzBug : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

using Target = void (*)(const std::uint8_t* data, std::size_t size);

struct TargetInfo {
  const char* name;  ///< fuzz/corpus/<name>/, fuzz/regressions/<name>/, executable fuzz_<name>
  Target run;
  const char* what;  ///< the parser it drives
};

void fuzz_edits(const std::uint8_t* data, std::size_t size);
void fuzz_config_json(const std::uint8_t* data, std::size_t size);
void fuzz_config_set(const std::uint8_t* data, std::size_t size);
void fuzz_camera_json(const std::uint8_t* data, std::size_t size);
void fuzz_image(const std::uint8_t* data, std::size_t size);
void fuzz_pcd(const std::uint8_t* data, std::size_t size);
void fuzz_stats_json(const std::uint8_t* data, std::size_t size);
void fuzz_manifest(const std::uint8_t* data, std::size_t size);
void fuzz_shard(const std::uint8_t* data, std::size_t size);
void fuzz_eval(const std::uint8_t* data, std::size_t size);
void fuzz_frame(const std::uint8_t* data, std::size_t size);
void fuzz_coco(const std::uint8_t* data, std::size_t size);
void fuzz_shard_stats(const std::uint8_t* data, std::size_t size);
void fuzz_sweep_grid(const std::uint8_t* data, std::size_t size);
void fuzz_masks(const std::uint8_t* data, std::size_t size);
void fuzz_annotator_coco(const std::uint8_t* data, std::size_t size);

/// fuzz_frame: the files of one frame follow the layout byte, separated by this.
inline constexpr const char* kFrameFileSeparator = "--next-file--";

/// Every target, in a fixed order.
std::vector<TargetInfo> all_targets();

}  // namespace gtbuild::fuzz
