# Redistribution, the baseline the paper argues against (issue 5 §1): a volume's decoded cells
# partitioned over the workers, each part served to the others over TCP. Not the renderer
# core: it adds a VolumeSource whose cells come from peers.
add_library(zc_redist partition.cpp cell_peer.cpp partitioned_source.cpp)
add_library(zc::redist ALIAS zc_redist)
target_link_libraries(zc_redist PUBLIC zc::render zc::codec zc::net zc::proto zc::util
  PRIVATE zc::warnings)
