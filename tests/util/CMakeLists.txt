zc_add_test_suite(zc_util_tests util_test.cpp human_units_test.cpp text_table_test.cpp
  progress_test.cpp log_test.cpp)
target_link_libraries(zc_util_tests PRIVATE zc::util)
