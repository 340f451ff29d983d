zc_add_test_suite(zc_image_tests image_io_test.cpp metrics_test.cpp)
target_link_libraries(zc_image_tests PRIVATE zc::image GTest::gmock ${CMAKE_DL_LIBS})
target_compile_definitions(zc_image_tests PRIVATE ZC_IMAGE_MODULE_PATH="$<TARGET_FILE:zc_image_oiio>")
