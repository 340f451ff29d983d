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
target_compile_definitions(zc_image PRIVATE ZC_IMAGE_PLUGIN_PATH="$<TARGET_FILE:zc_image_oiio>"
  ZC_IMAGE_PLUGIN_FROM_BINDIR="${_zc_module_from_bindir}/$<TARGET_FILE_NAME:zc_image_oiio>")
add_dependencies(zc_image zc_image_oiio)
