#pragma once
// Error types shared by every ring. Algorithmic outcomes ("nothing found",
// "ICP did not converge") are result fields, never exceptions.
#include <stdexcept>
#include <string>

namespace binpick {

// Bad input data: a malformed file, NaN intrinsics, a model in the wrong unit.
// The message names the file (or field) and says what is wrong. CLI exit code 3.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  // "scene.png: expected a 16-bit ..." — `source` is usually a file path.
  InputError(const std::string& source, const std::string& what)
      : std::runtime_error(source.empty() ? what : source + ": " + what) {}
};

// Wrong use of an API or the CLI (unknown option value, missing argument). CLI exit code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace binpick
