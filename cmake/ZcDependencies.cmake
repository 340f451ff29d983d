# Every third-party package comes from Debian's archive (deploy/setup.sh installs them).
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(nlohmann_json 3 REQUIRED)
# Debian builds spdlog against its libfmt (SPDLOG_FMT_EXTERNAL): link the target, never the
# header-only form, or the two fmt copies clash.
find_package(spdlog REQUIRED CONFIG)
find_package(CLI11 QUIET CONFIG)
if(NOT CLI11_FOUND)
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
  set_target_properties(CLI11::CLI11 PROPERTIES INTERFACE_INCLUDE_DIRECTORIES ${CLI11_INCLUDE_DIR})
endif()

find_package(OpenImageIO REQUIRED CONFIG)
# Debian's OIIO config names OpenCV's include directory, which need not exist.
get_target_property(_oiio_inc OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
if(_oiio_inc)
  list(FILTER _oiio_inc EXCLUDE REGEX "opencv")
  set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_inc}")
endif()

find_package(GDCM REQUIRED CONFIG)

# nifti_clib (Debian libnifti2-dev): NIfTI-1/-2 and Analyze headers and orientation matrices.
# Found by hand: its CMake package names tool executables that a -dev install lacks.
find_path(NIFTI_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI2_LIBRARY nifti2 REQUIRED)
find_library(ZNZ_LIBRARY znz REQUIRED)
add_library(zc_nifti INTERFACE)
target_include_directories(zc_nifti SYSTEM INTERFACE ${NIFTI_INCLUDE_DIR})
target_link_libraries(zc_nifti INTERFACE ${NIFTI2_LIBRARY} ${ZNZ_LIBRARY} ZLIB::ZLIB)
