binpick_add_test(test_eval SOURCES test_pose_error.cpp test_bop_eval.cpp test_bop_dataset.cpp LIBS binpick::eval)
