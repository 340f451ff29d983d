# The volume grid and the readers/writers of input formats (DESIGN §2). GDCM stays private.
add_library(zc_volume
  volume.cpp
  io.cpp
  byte_stream.cpp
  samples.cpp
  raw_io.cpp
  nrrd_io.cpp
  nifti_io.cpp
  metaimage_io.cpp
  orientation.cpp
  slice_stack.cpp
  dicom_series.cpp)
add_library(zc::volume ALIAS zc_volume)
target_link_libraries(zc_volume
  PUBLIC zc::util zc::image
  PRIVATE gdcmMSFF zc_nifti ZLIB::ZLIB nlohmann_json::nlohmann_json zc::warnings)
