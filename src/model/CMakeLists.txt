# binpick::model — training (the offline phase); the .bpm model file is io/model_file.hpp.
add_library(binpick_model
  sampling.cpp
  views.cpp
  ppf_table.cpp
  symmetry.cpp
  grasps.cpp
  units.cpp
  resting.cpp
  train.cpp)
add_library(binpick::model ALIAS binpick_model)
target_link_libraries(binpick_model
  PUBLIC binpick::core nlohmann_json::nlohmann_json
  PRIVATE nanoflann::nanoflann LinearMath binpick::warnings)
# Bullet's convex hull (resting.cpp): third-party headers, included as system headers.
target_include_directories(binpick_model SYSTEM PRIVATE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIRS})
target_compile_definitions(binpick_model PRIVATE ${BULLET_DEFINITIONS})
