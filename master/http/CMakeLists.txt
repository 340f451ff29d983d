# The master's web interface (docs/live.md): its own library, fed by the master through
# MasterAccess and LiveObserver (live_events.h), never reaching into the master's tables.
find_package(Boost 1.74 REQUIRED COMPONENTS system)
find_package(OpenSSL REQUIRED)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS page.html)
file(READ page.html ZC_PAGE_HTML)
configure_file(page.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/page.cpp @ONLY)
add_library(zc_master_http http_server.cpp live_socket.cpp login_gate.cpp metrics.cpp
  camera_request.cpp ${CMAKE_CURRENT_BINARY_DIR}/page.cpp)
add_library(zc::master_http ALIAS zc_master_http)
target_link_libraries(zc_master_http PUBLIC zc::net zc::farm zc::proto nlohmann_json::nlohmann_json
  PRIVATE zc::warnings OpenSSL::Crypto)
