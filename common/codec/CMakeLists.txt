add_library(zc_codec lifting.cpp compressed_volume.cpp decode.cpp encoder.cpp zcv_file.cpp cell_cache.cpp)
add_library(zc::codec ALIAS zc_codec)
target_link_libraries(zc_codec PUBLIC zc::volume zc::util PRIVATE zc::warnings)
