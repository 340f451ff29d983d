# Images through OpenImageIO (DESIGN §2). OpenImageIO is linked only by the zc_image_oiio
# module, which zc_image loads on first use (dlopen): a render that writes its image at the
# end does not carry OpenImageIO's ~260 shared libraries (~110 MB resident) while it renders.
add_library(zc_image_oiio MODULE oiio_backend.cpp)
target_link_libraries(zc_image_oiio
  PRIVATE zc::util OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json zc::warnings)
target_include_directories(zc_image_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../..)

add_library(zc_image image_io.cpp)
add_library(zc::image ALIAS zc_image)
target_link_libraries(zc_image PUBLIC zc::util PRIVATE ${CMAKE_DL_LIBS} zc::warnings)
target_compile_definitions(zc_image PRIVATE ZC_IMAGE_PLUGIN_PATH="$<TARGET_FILE:zc_image_oiio>")
add_dependencies(zc_image zc_image_oiio)
