# Images (DESIGN §2). 8-bit PNG output goes through libpng (png_file.cpp); everything else
# through OpenImageIO, linked only by the zc_image_oiio module, which zc_image loads on first
# use (dlopen): a render that writes a PNG at its end never maps OpenImageIO's libraries, and
# one that writes EXR or TIFF does not carry them while it renders.
add_library(zc_image_oiio MODULE oiio_backend.cpp)
target_link_libraries(zc_image_oiio
  PRIVATE zc::util OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json zc::warnings)
target_include_directories(zc_image_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../..)

# Where an installed executable finds the module: ZC_INSTALL_MODULEDIR relative to the
# installed bin directory (both relative to the prefix, so any --prefix keeps it right).
if(IS_ABSOLUTE "${ZC_INSTALL_MODULEDIR}")
  set(_zc_module_from_bindir "${ZC_INSTALL_MODULEDIR}")
elseif(IS_ABSOLUTE "${CMAKE_INSTALL_BINDIR}")
  set(_zc_module_from_bindir "${CMAKE_INSTALL_PREFIX}/${ZC_INSTALL_MODULEDIR}")
else()
  file(RELATIVE_PATH _zc_module_from_bindir "/prefix/${CMAKE_INSTALL_BINDIR}"
    "/prefix/${ZC_INSTALL_MODULEDIR}")
endif()

find_package(PNG REQUIRED)
add_library(zc_image image_io.cpp png_file.cpp metrics.cpp)
add_library(zc::image ALIAS zc_image)
target_link_libraries(zc_image PUBLIC zc::util PRIVATE PNG::PNG ${CMAKE_DL_LIBS} zc::warnings)
target_compile_definitions(zc_image PRIVATE ZC_IMAGE_PLUGIN_PATH="$<TARGET_FILE:zc_image_oiio>"
  ZC_IMAGE_PLUGIN_FROM_BINDIR="${_zc_module_from_bindir}/$<TARGET_FILE_NAME:zc_image_oiio>")
add_dependencies(zc_image zc_image_oiio)
