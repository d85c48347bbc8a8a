// Whole-file reads and atomic writes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace gtbuild {

using Bytes = std::vector<std::uint8_t>;

/// The largest file read_file reads [bytes]: 1 GiB.
constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{1} << 30;

/// Read a whole regular file of at most kMaxInputFileBytes. Throws InputError
/// naming the file and the reason (the OS's, or the size).
Bytes read_file(const std::filesystem::path& path);
std::string read_text_file(const std::filesystem::path& path);

/// Write `data` to a temporary file beside `path`, then rename it over `path`:
/// readers never see a half-written file under the final name. Creates the
/// parent directory. Throws std::runtime_error naming the file.
void write_file_atomic(const std::filesystem::path& path, const void* data, std::size_t size);
inline void write_file_atomic(const std::filesystem::path& path, const Bytes& data) {
  write_file_atomic(path, data.data(), data.size());
}
inline void write_file_atomic(const std::filesystem::path& path, const std::string& data) {
  write_file_atomic(path, data.data(), data.size());
}

/// `path` relative to `base` with '/' separators ("." when equal).
std::string relative_id(const std::filesystem::path& path, const std::filesystem::path& base);

}  // namespace gtbuild
