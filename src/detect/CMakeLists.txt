# binpick::detect — PPF voting, clustering, verification, ICP, NMS (see detect.hpp).
add_library(binpick_detect
  scene.cpp
  vote.cpp
  cluster.cpp
  verify.cpp
  refine.cpp
  detect.cpp)
add_library(binpick::detect ALIAS binpick_detect)
target_link_libraries(binpick_detect PUBLIC binpick::core binpick::model PRIVATE nanoflann::nanoflann binpick::warnings)
