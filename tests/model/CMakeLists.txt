binpick_add_test(test_model
  SOURCES test_ppf.cpp test_sampling.cpp test_views.cpp test_symmetry.cpp test_grasps.cpp test_model_file.cpp
          test_units.cpp test_train.cpp test_resting.cpp
  LIBS binpick::model)
