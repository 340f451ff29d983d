add_library(zc_util check.cpp parallel.cpp hash.cpp progress.cpp file.cpp strings.cpp memory.cpp log.cpp
  human_units.cpp text_table.cpp)
add_library(zc::util ALIAS zc_util)
target_include_directories(zc_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
target_link_libraries(zc_util PUBLIC Threads::Threads spdlog::spdlog PRIVATE zc::warnings ZLIB::ZLIB OpenSSL::Crypto)
# Also linked into the image module (a shared object).
set_target_properties(zc_util PROPERTIES POSITION_INDEPENDENT_CODE ON)
