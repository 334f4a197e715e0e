# libFuzzer targets. Configure with clang and
#   -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer"
# (see the Makefile's `fuzz` rule) so the libraries are instrumented too; the
# executables link the fuzzer runtime themselves.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "BINPICK_BUILD_FUZZ needs clang (libFuzzer); configure with CXX=clang++")
endif()

set(BINPICK_FUZZ_TARGETS fuzz_ply fuzz_stl fuzz_obj fuzz_pcd fuzz_bop_json fuzz_model fuzz_pick_json)
foreach(target ${BINPICK_FUZZ_TARGETS})
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE binpick::io binpick::warnings)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer,address -fno-omit-frame-pointer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address)
endforeach()
add_custom_target(fuzz_all DEPENDS ${BINPICK_FUZZ_TARGETS})
