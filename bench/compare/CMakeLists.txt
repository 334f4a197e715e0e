# binpick_compare: the end-to-end side-by-side comparison (see README.md).
# Builds with BINPICK_BUILD_BENCH; the OpenCV ppf_match_3d peer only with
# BINPICK_WITH_OPENCV_CONTRIB (Debian: libopencv-contrib-dev).
add_executable(binpick_compare main.cpp suite.cpp binpick_method.cpp opencv_method.cpp plot.cpp)
target_include_directories(binpick_compare PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(binpick_compare PRIVATE
  binpick::detect binpick::pick binpick::eval binpick::sim binpick::model binpick::io binpick::core
  opencv_core opencv_imgproc opencv_imgcodecs CLI11::CLI11 nlohmann_json::nlohmann_json binpick::warnings)
if(BINPICK_WITH_OPENCV_CONTRIB)
  find_package(OpenCV REQUIRED COMPONENTS core surface_matching)
  target_link_libraries(binpick_compare PRIVATE opencv_surface_matching)
  target_compile_definitions(binpick_compare PRIVATE BINPICK_HAVE_OPENCV_PPF=1)
endif()
