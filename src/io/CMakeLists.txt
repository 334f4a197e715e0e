add_library(binpick_io
  atomic_file.cpp
  ply.cpp
  stl.cpp
  obj.cpp
  pcd.cpp
  mesh_io.cpp
  image_io.cpp
  bop.cpp
  merge.cpp
  model_file.cpp
  pick_json.cpp)
add_library(binpick::io ALIAS binpick_io)
target_link_libraries(binpick_io
  PUBLIC binpick::core binpick::model binpick::pick nlohmann_json::nlohmann_json
  PRIVATE ${OpenCV_LIBS} binpick::warnings)
target_include_directories(binpick_io SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
