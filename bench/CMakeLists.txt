# Micro-benchmarks (Google Benchmark), one executable per component:
# bench/bench_<component>.cpp, linked against that component.
foreach(component core io sim model detect pick eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_${component}.cpp)
    add_executable(bench_${component} bench_${component}.cpp)
    target_link_libraries(bench_${component} PRIVATE binpick::${component} benchmark::benchmark binpick::warnings)
    foreach(dep sim model detect eval io)
      if(TARGET binpick_${dep})
        target_link_libraries(bench_${component} PRIVATE binpick::${dep})
      endif()
    endforeach()
  endif()
endforeach()
# The end-to-end comparison (its OpenCV peer behind BINPICK_WITH_OPENCV_CONTRIB).
add_subdirectory(compare)
# Training against OpenCV's PPF3DDetector::trainModel (the model issue's measured comparison).
if(BINPICK_WITH_OPENCV_CONTRIB)
  find_package(OpenCV REQUIRED COMPONENTS core surface_matching)
  add_executable(bench_train_vs_opencv train_vs_opencv.cpp)
  target_link_libraries(bench_train_vs_opencv PRIVATE binpick::model binpick::sim binpick::io ${OpenCV_LIBS} binpick::warnings)
  target_include_directories(bench_train_vs_opencv SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()
# Stage-by-stage recall of detection on simulated bins (a development tool).
add_executable(detect_stages detect_stages.cpp)
target_link_libraries(detect_stages PRIVATE binpick::detect binpick::model binpick::sim binpick::eval binpick::io binpick::warnings)
