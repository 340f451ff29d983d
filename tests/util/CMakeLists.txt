zc_add_test_suite(zc_util_tests util_test.cpp)
target_link_libraries(zc_util_tests PRIVATE zc::util)
