# binpick::eval — BOP pose metrics (VSD, MSSD, MSPD, ADD, ADI) and the BOP19
# average recall. pose_error.cpp and bop_eval.cpp are pure; bop_dataset.cpp
# is the thin layer that reads a BOP dataset root through binpick::io.
add_library(binpick_eval
  pose_error.cpp
  bop_eval.cpp
  bop_dataset.cpp)
add_library(binpick::eval ALIAS binpick_eval)
target_link_libraries(binpick_eval
  PUBLIC binpick::core binpick::io
  PRIVATE nanoflann::nanoflann binpick::warnings)
