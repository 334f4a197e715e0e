# binpick::sim — parts library, Bullet bin physics, virtual depth camera,
# sensor noise and the BOP dataset writer.
add_library(binpick_sim
  mesh_builders.cpp
  parts.cpp
  physics.cpp
  camera_presets.cpp
  scene_render.cpp
  noise.cpp
  material.cpp
  simulate.cpp
  cad_mismatch.cpp
  dataset.cpp)
add_library(binpick::sim ALIAS binpick_sim)
target_link_libraries(binpick_sim
  PUBLIC binpick::core
  PRIVATE binpick::io BulletDynamics BulletCollision LinearMath binpick::warnings)
# Bullet's headers are third-party: include them as system headers so their
# warnings do not trip -Werror.
target_include_directories(binpick_sim SYSTEM PRIVATE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIRS})
target_compile_definitions(binpick_sim PRIVATE ${BULLET_DEFINITIONS})
