# binpick::model — training (the offline phase) and the .bpm model file.
add_library(binpick_model
  sampling.cpp
  views.cpp
  ppf_table.cpp
  symmetry.cpp
  grasps.cpp
  units.cpp
  model_file.cpp
  train.cpp)
add_library(binpick::model ALIAS binpick_model)
target_link_libraries(binpick_model
  PUBLIC binpick::core binpick::io nlohmann_json::nlohmann_json
  PRIVATE nanoflann::nanoflann binpick::warnings)
