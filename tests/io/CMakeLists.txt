binpick_add_test(test_io_mesh SOURCES test_ply.cpp test_stl_obj.cpp test_pcd.cpp test_atomic.cpp LIBS binpick::io)
binpick_add_test(test_io_bop SOURCES test_image_io.cpp test_bop.cpp test_shared_data.cpp LIBS binpick::io)
# The .bpm model file (io/model_file.hpp): round trips and corrupt files.
binpick_add_test(test_io_model SOURCES test_model_file.cpp LIBS binpick::io binpick::model)
# The gripper, bin and pick-result JSON (io/pick_json.hpp).
binpick_add_test(test_io_pick_json SOURCES test_pick_json.cpp LIBS binpick::io binpick::pick)
