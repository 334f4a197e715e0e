# binpick::pick — pick planning: occlusion, grasps, collisions, bin, ranking,
# the layered search (seed 000 Algorithm 1). No I/O: the gripper, bin and
# result JSON are io/pick_json.hpp.
add_library(binpick_pick
  gripper.cpp
  bin.cpp
  bin_openings.cpp
  sweep.cpp
  scene.cpp
  occlusion.cpp
  grasps.cpp
  collision.cpp
  rank.cpp
  plan.cpp
  layered.cpp
  layered_detect.cpp)
add_library(binpick::pick ALIAS binpick_pick)
target_link_libraries(binpick_pick PUBLIC binpick::core nlohmann_json::nlohmann_json PRIVATE binpick::warnings)
target_link_libraries(binpick_pick PUBLIC binpick::model binpick::detect)
