zc_add_test_suite(zc_worker_tests volume_cache_test.cpp partitions_test.cpp outbox_test.cpp
  tile_trip_test.cpp)
target_link_libraries(zc_worker_tests PRIVATE zc::worker zc::master zc::codec)
