# binpick::pick — pick planning: occlusion, grasps, collisions, bin, ranking,
# the layered search (seed 000 Algorithm 1). pick_json.cpp is the only file
# that reads or writes anything (gripper / bin / result JSON).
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
  layered_detect.cpp
  pick_json.cpp)
add_library(binpick::pick ALIAS binpick_pick)
target_link_libraries(binpick_pick PUBLIC binpick::core nlohmann_json::nlohmann_json PRIVATE binpick::io binpick::warnings)
target_link_libraries(binpick_pick PUBLIC binpick::model binpick::detect)
