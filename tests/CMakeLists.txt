include(GoogleTest)

# binpick_add_test(NAME SOURCES a.cpp b.cpp LIBS binpick::io ...)
# Test executables see BINPICK_TEST_DATA_DIR (tests/data, the malformed-file
# corpus), BINPICK_SHARED_DATA_DIR (../shared/data) and BINPICK_CLI_PATH (the
# built CLI). A test that needs shared data or the CLI checks for it with
# tests/shared_data.hpp: when it is missing the test fails under CI=true and
# is skipped elsewhere.
function(binpick_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main binpick::warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    BINPICK_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    BINPICK_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    BINPICK_CLI_PATH="$<TARGET_FILE:binpick>"
    BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

foreach(component core io sim model detect pick eval cli golden)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
  endif()
endforeach()
