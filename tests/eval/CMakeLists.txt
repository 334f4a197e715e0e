binpick_add_test(test_eval SOURCES test_pose_error.cpp test_bop_eval.cpp test_bop_dataset.cpp LIBS binpick::eval)
# Bin clearing in simulation and pick metrics on BOP data (issue 7).
binpick_add_test(test_eval_picks SOURCES test_bin_clearing.cpp test_pick_metrics.cpp LIBS binpick::eval)
binpick_add_test(test_report SOURCES test_report.cpp LIBS binpick::eval)
