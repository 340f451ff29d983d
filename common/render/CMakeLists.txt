# The renderer core: pure computation (no Asio, protobuf or OpenImageIO).
include(CMakeLists_part_camera_tf.cmake)
add_library(zc_render ${ZC_RENDER_CAMERA_TF_SOURCES} volume_source.cpp ray_caster.cpp frame_renderer.cpp)
add_library(zc::render ALIAS zc_render)
target_link_libraries(zc_render PUBLIC zc::codec zc::volume zc::util
  PRIVATE nlohmann_json::nlohmann_json zc::warnings)
