binpick_add_test(test_core SOURCES test_camera.cpp test_depth_noise.cpp test_memory.cpp test_mesh.cpp test_parallel.cpp test_shard.cpp LIBS binpick::core)
# The renderer (core/render.hpp) against analytic oracles; the simulator only
# builds its test meshes (sim/mesh_builders.hpp).
binpick_add_test(test_core_render SOURCES test_render.cpp LIBS binpick::core binpick::sim)
