zc_add_test_suite(zc_image_tests image_io_test.cpp)
target_link_libraries(zc_image_tests PRIVATE zc::image GTest::gmock)
