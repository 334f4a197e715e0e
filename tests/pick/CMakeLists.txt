binpick_add_test(test_pick
  SOURCES test_pick_plan.cpp test_pick_geometry.cpp test_pick_bin.cpp test_pick_layered.cpp
  LIBS binpick::pick binpick::io)
if(TARGET binpick_sim AND TARGET binpick_detect AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_pick_sim.cpp)
  binpick_add_test(test_pick_sim SOURCES test_pick_sim.cpp LIBS binpick::pick binpick::sim binpick::detect binpick::model binpick::eval)
endif()
