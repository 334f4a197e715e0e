# binpick::eval — BOP pose metrics (VSD, MSSD, MSPD, ADD, ADI) and the BOP19
# average recall. pose_error.cpp and bop_eval.cpp are pure; bop_dataset.cpp
# is the thin layer that reads a BOP dataset root through binpick::io.
add_library(binpick_eval
  pose_error.cpp
  bop_eval.cpp
  bop_dataset.cpp
  bin_clearing.cpp
  pick_metrics.cpp)
add_library(binpick::eval ALIAS binpick_eval)
target_link_libraries(binpick_eval
  PUBLIC binpick::core
  PRIVATE binpick::io nanoflann::nanoflann binpick::warnings)
# Bin clearing (bin_clearing.cpp) runs the simulator, training, detection and
# pick planning; pick metrics read the picks JSON of binpick::pick.
target_link_libraries(binpick_eval PUBLIC binpick::sim binpick::pick binpick::model binpick::detect)
# The visual report (report.cpp, plot.cpp: pure rendering, Write does the I/O;
# bop_report.cpp: the BOP report and its photo loader). Drawn with OpenCV.
target_sources(binpick_eval PRIVATE report.cpp plot.cpp bop_report.cpp)
target_link_libraries(binpick_eval PRIVATE opencv_core opencv_imgproc)
target_include_directories(binpick_eval SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
