binpick_add_test(test_sim SOURCES test_parts.cpp test_physics.cpp test_scene.cpp test_material.cpp LIBS binpick::sim)
binpick_add_test(test_sim_dataset SOURCES test_dataset.cpp test_cad_mismatch.cpp LIBS binpick::sim binpick::io)
binpick_add_test(test_sim_symmetries SOURCES test_sim_symmetries.cpp LIBS binpick::sim binpick::io binpick::model)
