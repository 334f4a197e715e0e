# Micro-benchmarks (Google Benchmark), one executable per component:
# bench/bench_<component>.cpp, linked against that component.
foreach(component core io sim model detect pick eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_${component}.cpp)
    add_executable(bench_${component} bench_${component}.cpp)
    target_link_libraries(bench_${component} PRIVATE binpick::${component} benchmark::benchmark binpick::warnings)
    foreach(dep sim model detect)
      if(TARGET binpick_${dep})
        target_link_libraries(bench_${component} PRIVATE binpick::${dep})
      endif()
    endforeach()
  endif()
endforeach()
