zc_add_test_suite(zc_codec_tests zerobit_test.cpp zcv_file_test.cpp cell_cache_test.cpp
  lifting_test.cpp zcv_mutant_test.cpp)
target_link_libraries(zc_codec_tests PRIVATE zc::codec)
