add_library(zc_codec lifting.cpp compressed_volume.cpp predicted_decode.cpp haar_inverse.cpp
  decode.cpp encoder.cpp encoder_blocks.cpp
  prediction_grid.cpp encode_for_quality.cpp zcv_file.cpp cell_cache.cpp)
# lifting.cpp's 32-byte vector types pass only between its own inline functions (cloned per
# target), so GCC's note that their ABI differs without AVX does not apply.
set_source_files_properties(lifting.cpp PROPERTIES COMPILE_OPTIONS -Wno-psabi)
add_library(zc::codec ALIAS zc_codec)
target_link_libraries(zc_codec PUBLIC zc::volume zc::util PRIVATE zc::warnings)
