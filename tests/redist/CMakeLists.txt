zc_add_test_suite(zc_redist_tests redist_test.cpp)
target_link_libraries(zc_redist_tests PRIVATE zc::redist zc::codec zc::render)
