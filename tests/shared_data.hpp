// What a test needs from outside the test tree: the real scans in ../shared/data
// (BINPICK_SHARED_DATA_DIR) and the built CLI (BINPICK_CLI_PATH). One rule for
// when it is missing: under CI (the environment variable CI is "true") the test
// fails, naming the missing path, so that a CI run cannot pass by skipping;
// elsewhere it is skipped, naming the path too.
//
//   REQUIRE_SHARED_DATA("lmo/test_targets_bop19.json");  // a file or folder under ../shared/data
//   REQUIRE_CLI();                                        // the binpick executable
//
// Each is a statement for a TEST body (or a function returning void): on a
// missing path it returns from it, as GTEST_SKIP and FAIL do.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace binpick::test {

// True when the environment variable CI is exactly "true".
inline bool InCi() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

// `relative` under ../shared/data (BINPICK_SHARED_DATA_DIR).
inline std::filesystem::path SharedDataPath(const std::string& relative) {
  return std::filesystem::path(BINPICK_SHARED_DATA_DIR) / relative;
}

}  // namespace binpick::test

// Fails (CI=true) or skips the test when `required` (a file or folder) does not exist.
#define REQUIRE_PATH(required)                                                                          \
  do {                                                                                                  \
    const std::filesystem::path binpick_required_path_ = (required);                                    \
    if (!std::filesystem::exists(binpick_required_path_)) {                                             \
      if (::binpick::test::InCi())                                                                      \
        GTEST_FAIL() << "missing " << binpick_required_path_.string() << " (CI=true: not skipped)";     \
      else                                                                                              \
        GTEST_SKIP() << "missing " << binpick_required_path_.string() << " (under CI=true this fails)"; \
    }                                                                                                   \
  } while (false)

#define REQUIRE_SHARED_DATA(relative) REQUIRE_PATH(::binpick::test::SharedDataPath(relative))
#define REQUIRE_CLI() REQUIRE_PATH(BINPICK_CLI_PATH)
