# The only library that links OpenImageIO (DESIGN §2).
add_library(zc_image image_io.cpp)
add_library(zc::image ALIAS zc_image)
target_link_libraries(zc_image PUBLIC zc::util
  PRIVATE OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json zc::warnings)
