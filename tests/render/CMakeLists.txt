include(${PROJECT_SOURCE_DIR}/common/render/CMakeLists_part_camera_tf.cmake)
zc_add_test_suite(zc_render_tests ${ZC_RENDER_CAMERA_TF_TESTS} ray_caster_test.cpp frame_renderer_test.cpp visibility_test.cpp
  brick_cache_test.cpp voxel_frame_test.cpp ray_march_test.cpp packet_kernel_test.cpp
  render_thread_test.cpp golden_image_test.cpp patient_space_test.cpp)
target_link_libraries(zc_render_tests PRIVATE zc::render nlohmann_json::nlohmann_json)
target_compile_definitions(zc_render_tests PRIVATE
  ZC_RENDER_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
