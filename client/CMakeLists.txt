add_executable(zerocast main.cpp volume_flags.cpp compress.cpp inspect.cpp decompress.cpp render.cpp farm_connection.cpp farm_commands.cpp)
target_compile_definitions(zerocast PRIVATE ZC_VERSION="${PROJECT_VERSION}")
target_link_libraries(zerocast PRIVATE zc::farm zc::net zc::render zc::image zc::codec zc::volume zc::util CLI11::CLI11
  nlohmann_json::nlohmann_json zc::warnings)
