# binpick::detect — PPF voting, clustering, verification, ICP, NMS (see detect.hpp).
add_library(binpick_detect
  scene.cpp
  planes.cpp
  scene_view.cpp
  search.cpp
  conflicts.cpp
  vote.cpp
  vote_chunk.cpp
  cluster.cpp
  verify.cpp
  refine.cpp
  disambiguate.cpp
  plate.cpp
  plate_footprint.cpp
  plate_coarse.cpp
  plate_fit.cpp
  support_height.cpp
  detect.cpp)
add_library(binpick::detect ALIAS binpick_detect)
target_link_libraries(binpick_detect PUBLIC binpick::core binpick::model PRIVATE nanoflann::nanoflann binpick::warnings)
# The pair-feature loop of the voting (vote_chunk.cpp) vectorises only when the
# compiler may evaluate both sides of a select and skip errno for sqrt; no
# binpick code reads floating-point exception flags or errno. No contraction
# into fused multiply-adds: the AVX2 clones of the voting loops (vote_chunk.cpp)
# then give the same bits as the baseline code.
target_compile_options(binpick_detect PRIVATE -fno-trapping-math -fno-math-errno -ffp-contract=off)
