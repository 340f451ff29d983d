# The subcommands as a library (their parts are tested on their own), and a thin main().
add_library(zc_client volume_flags.cpp compress.cpp inspect.cpp decompress.cpp render.cpp
  render_flags.cpp sequence.cpp farm_render.cpp farm_connection.cpp farm_commands.cpp
  farm_listings.cpp)
add_library(zc::client ALIAS zc_client)
target_compile_definitions(zc_client PRIVATE ZC_VERSION="${PROJECT_VERSION}")
target_link_libraries(zc_client PUBLIC zc::farm zc::net zc::render zc::image zc::codec zc::volume
  zc::util CLI11::CLI11 nlohmann_json::nlohmann_json PRIVATE zc::warnings)
add_executable(zerocast main.cpp)
target_compile_definitions(zerocast PRIVATE ZC_VERSION="${PROJECT_VERSION}")
target_link_libraries(zerocast PRIVATE zc::client zc::warnings)
