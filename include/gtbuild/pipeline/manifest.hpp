// What each sequence's output in OUT was made from: content hashes of its
// input files and edit file, the effective configuration, the program version.
// A rebuild skips a sequence whose entry still matches (incremental builds).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "gtbuild/io/dataset.hpp"

namespace gtbuild {

/// One input file of a sequence. The hash is trusted again without reading
/// the file while its size and modification time are unchanged.
struct InputFile {
  std::string path;          ///< relative to the dataset root
  std::uint64_t size = 0;    ///< bytes
  std::int64_t mtime_ns = 0; ///< modification time [ns since the epoch]
  std::string hash;          ///< XXH3-128 of the content, hex
};

struct SequenceEntry {
  std::string key;                   ///< hash of program, configuration and every input hash
  std::vector<InputFile> inputs;     ///< sorted by path
  std::vector<std::string> outputs;  ///< files of OUT/<id>/, relative, sorted
  std::size_t frames = 0;
};

struct Manifest {
  std::string program;       ///< version and commit of the gtbuild that wrote it
  std::string config_hash;   ///< of the effective configuration
  std::string shard;         ///< "" for a whole build, "I/N" for a shard
  std::size_t found = 0;     ///< sequences of this build's share (complete + failed)
  /// A shard's: hash of every sequence id of the dataset with its frame count
  /// (the input of the share), so that merge sees whether all shards divided
  /// the same dataset. Empty for a whole build.
  std::string dataset_hash;
  std::map<std::string, SequenceEntry> sequences;  ///< by sequence id: outputs complete in OUT
  std::vector<SequenceFailure> failures;           ///< sequences that failed in that run
  std::vector<std::string> warnings;               ///< discovery warnings of that run
};

/// XXH3-128 of a byte string, as 32 hex digits.
std::string content_hash(const void* data, std::size_t size);
inline std::string content_hash(const std::string& s) { return content_hash(s.data(), s.size()); }

/// Read a manifest; a missing file gives an empty manifest. A corrupt one
/// throws InputError naming the file.
Manifest load_manifest(const std::filesystem::path& file);
std::string manifest_json(const Manifest& manifest);

/// Describe `sequence`'s inputs (every file it reads, its camera.json and edit
/// file), hashing only files whose size or mtime differ from `previous`.
/// `key_prefix` holds what else the output depends on (program, configuration).
/// Throws InputError when a file cannot be read.
SequenceEntry describe_sequence(const SequenceSource& sequence, const std::filesystem::path& dataset_root,
                                const std::string& key_prefix, const SequenceEntry* previous, bool rehash);

/// Files below `dir`, relative and sorted ("labels/0000.png", ...).
std::vector<std::string> list_outputs(const std::filesystem::path& dir);

}  // namespace gtbuild
