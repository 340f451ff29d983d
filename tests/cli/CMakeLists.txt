zc_add_test_suite(zc_cli_tests cli_test.cpp render_flags_test.cpp sequence_test.cpp sequence_cli_test.cpp
  farm_listings_test.cpp)
target_link_libraries(zc_cli_tests PRIVATE zc::client zc::volume zc::image
  nlohmann_json::nlohmann_json)
target_compile_definitions(zc_cli_tests PRIVATE ZC_CLI_PATH="$<TARGET_FILE:zerocast>"
  ZC_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
add_dependencies(zc_cli_tests zerocast)
