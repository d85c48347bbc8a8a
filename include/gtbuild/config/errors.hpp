// Error types that cross the library boundary. Every message names the thing
// at fault (file, item, edit) and the reason.
#pragma once

#include <stdexcept>
#include <string>

namespace gtbuild {

/// A configuration item or command-line value is wrong: the run must not start (exit 2).
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One input file of a sequence is unusable: that sequence fails, the others go on (exit 1).
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, const std::string& reason)
      : std::runtime_error(file + ": " + reason), file_(file), reason_(reason) {}
  const std::string& file() const { return file_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_;
  std::string reason_;
};

/// An output cannot be written for a reason of the machine, not of the input
/// (disk full, I/O error, a read-only or vanished output directory): the run
/// stops without replacing anything that is complete (exit 3).
class OutputError : public std::runtime_error {
 public:
  OutputError(const std::string& file, const std::string& reason) : std::runtime_error(file + ": " + reason) {}
};

}  // namespace gtbuild
