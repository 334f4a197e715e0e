binpick_add_test(test_model
  SOURCES test_ppf.cpp test_sampling.cpp test_views.cpp test_symmetry.cpp test_grasps.cpp
          test_units.cpp test_train.cpp test_resting.cpp
  LIBS binpick::model binpick::io)
# Training on the simulator's built-in parts, whose symmetries are known
# analytically (sim/parts.hpp): the simulator provides the parts and their lists.
binpick_add_test(test_model_builtin SOURCES test_builtin_symmetries.cpp LIBS binpick::model binpick::sim)
