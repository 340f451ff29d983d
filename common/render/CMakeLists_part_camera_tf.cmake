# Camera, transfer function and presets: sources and tests for common/render/CMakeLists.txt and
# tests/render/CMakeLists.txt to include. The sources need zc::util and
# nlohmann_json::nlohmann_json (transfer_function.cpp parses TF files).
set(ZC_RENDER_CAMERA_TF_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/camera.cpp
  ${CMAKE_CURRENT_LIST_DIR}/world_frame.cpp
  ${CMAKE_CURRENT_LIST_DIR}/transfer_function.cpp
  ${CMAKE_CURRENT_LIST_DIR}/presets.cpp)
set(ZC_RENDER_CAMERA_TF_TESTS
  ${CMAKE_CURRENT_LIST_DIR}/../../tests/render/camera_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../../tests/render/transfer_function_test.cpp)
