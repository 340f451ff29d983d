# The renderer core: pure computation (no Asio, protobuf or OpenImageIO).
include(CMakeLists_part_camera_tf.cmake)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HWY REQUIRED IMPORTED_TARGET libhwy)
add_library(zc_render ${ZC_RENDER_CAMERA_TF_SOURCES} volume_source.cpp scene.cpp visibility.cpp
  voxel_frame.cpp brick_cache.cpp march_context.cpp ray_march.cpp packet_kernel.cpp
  tile_worker.cpp render_thread.cpp frame_renderer.cpp)
add_library(zc::render ALIAS zc_render)
target_link_libraries(zc_render PUBLIC zc::codec zc::volume zc::util
  PRIVATE PkgConfig::HWY nlohmann_json::nlohmann_json zc::warnings)
