# The farm's processes on loopback, one file per part they exercise (fixture: farm_processes.h).
zc_add_test_suite(zc_farm_tests frames_test.cpp dispatch_test.cpp jobs_test.cpp
  connections_test.cpp worker_cache_test.cpp redistribute_test.cpp logs_test.cpp progress_test.cpp
  live_test.cpp trust_test.cpp cell_port_test.cpp)
# util: forkpty, for the progress line on a pseudo-terminal.
target_link_libraries(zc_farm_tests PRIVATE zc::codec zc::image zc::net zc::redist
  OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json util)
target_compile_definitions(zc_farm_tests PRIVATE
  ZC_CLI_PATH="$<TARGET_FILE:zerocast>"
  ZC_MASTER_PATH="$<TARGET_FILE:zerocast-master>"
  ZC_WORKER_PATH="$<TARGET_FILE:zerocast-worker>")
add_dependencies(zc_farm_tests zerocast zerocast-master zerocast-worker)

zc_add_test_suite(zc_scheduler_tests scheduler_test.cpp)
target_link_libraries(zc_scheduler_tests PRIVATE zc::farm)

zc_add_test_suite(zc_job_spec_tests job_spec_test.cpp)
target_link_libraries(zc_job_spec_tests PRIVATE zc::farm)

# The page in headless Chromium over the DevTools protocol (skips without chromium or the
# head); its screenshot is kept in the build tree's Testing/artifacts.
add_test(NAME Live.PageInChromiumShowsTheFramesOfZerocastRender
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/farm/live_page_test.py ${PROJECT_BINARY_DIR}
    ${PROJECT_BINARY_DIR}/Testing/artifacts)
set_tests_properties(Live.PageInChromiumShowsTheFramesOfZerocastRender PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 300)
