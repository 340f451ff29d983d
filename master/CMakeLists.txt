add_subdirectory(http)

# The master's parts, each testable without sockets but for the router (master.cpp).
add_library(zc_master master.cpp peer_registry.cpp volume_library.cpp job_table.cpp
  frame_bands.cpp dispatcher.cpp listings.cpp io_threads.cpp)
add_library(zc::master ALIAS zc_master)
target_link_libraries(zc_master PUBLIC zc::master_http zc::net zc::farm zc::codec zc::util
  nlohmann_json::nlohmann_json PRIVATE zc::warnings)
add_executable(zerocast-master main.cpp)
target_compile_definitions(zerocast-master PRIVATE ZC_VERSION="${PROJECT_VERSION}")
target_link_libraries(zerocast-master PRIVATE zc::master CLI11::CLI11 zc::warnings)
