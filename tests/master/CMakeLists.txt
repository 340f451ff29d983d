zc_add_test_suite(zc_master_tests volume_library_test.cpp peer_registry_test.cpp
  job_table_test.cpp log_limit_test.cpp dispatcher_test.cpp frame_bands_test.cpp listings_test.cpp
  io_threads_test.cpp)
target_link_libraries(zc_master_tests PRIVATE zc::master zc::codec)

zc_add_test_suite(zc_master_http_tests http/login_gate_test.cpp http/metrics_test.cpp
  http/camera_request_test.cpp)
target_link_libraries(zc_master_http_tests PRIVATE zc::master_http)
