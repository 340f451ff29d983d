zc_add_test_suite(zc_net_tests
  address_test.cpp allocation_probe.cpp auth_test.cpp blocking_test.cpp framing_test.cpp
  handshake_test.cpp session_test.cpp)
target_link_libraries(zc_net_tests PRIVATE zc::net)
