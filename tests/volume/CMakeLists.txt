zc_add_test_suite(zc_volume_tests
  volume_test.cpp
  raw_io_test.cpp
  nrrd_io_test.cpp
  nifti_io_test.cpp
  slice_stack_test.cpp
  dicom_series_test.cpp
  io_test.cpp
  metaimage_io_test.cpp
  orientation_test.cpp
  extreme_spacing_test.cpp)
target_link_libraries(zc_volume_tests PRIVATE zc::volume zc::image ZLIB::ZLIB GTest::gmock)
