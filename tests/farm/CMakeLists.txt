zc_add_test_suite(zc_farm_tests farm_test.cpp)
target_link_libraries(zc_farm_tests PRIVATE zc::codec zc::image OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json)
target_compile_definitions(zc_farm_tests PRIVATE
  ZC_CLI_PATH="$<TARGET_FILE:zerocast>"
  ZC_MASTER_PATH="$<TARGET_FILE:zerocast-master>"
  ZC_WORKER_PATH="$<TARGET_FILE:zerocast-worker>")
add_dependencies(zc_farm_tests zerocast zerocast-master zerocast-worker)

zc_add_test_suite(zc_scheduler_tests scheduler_test.cpp)
target_link_libraries(zc_scheduler_tests PRIVATE zc::farm)

zc_add_test_suite(zc_job_spec_tests job_spec_test.cpp)
target_link_libraries(zc_job_spec_tests PRIVATE zc::farm)
