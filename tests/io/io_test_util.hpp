#pragma once
// Helpers shared by the io tests: the message of an expected InputError, the
// malformed-file corpus, and a scratch folder per test.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <iterator>
#include <string>

#include "core/error.hpp"

namespace binpick::io::testutil {

// The message of the InputError thrown by f, or "" when none is thrown.
template <typename F>
std::string InputErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// A file of the malformed-input corpus in tests/data/malformed/.
inline std::string Malformed(const std::string& name) { return std::string(BINPICK_TEST_DATA_DIR) + "/malformed/" + name; }

// An empty folder named after the running test (and the process, since ctest
// runs tests in parallel), removed with everything in it by the destructor.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path = std::filesystem::temp_directory_path() /
           ("binpick_io_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string operator/(const std::string& name) const { return (path / name).string(); }
  std::string str() const { return path.string(); }
  std::size_t Entries() const {
    return static_cast<std::size_t>(
        std::distance(std::filesystem::directory_iterator(path), std::filesystem::directory_iterator()));
  }
};

}  // namespace binpick::io::testutil
