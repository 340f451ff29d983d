# libFuzzer targets (docs/testing.md), built with -DZC_FUZZ=ON by clang: `fuzz_<name>` runs the
# parser of one kind of input from a peer or a file. Seeds: fuzz/corpus/<name>/ (remade by
# fuzz/make_corpus.sh); bench/fuzz.sh runs them all for a given time.
function(zc_add_fuzz_target name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endfunction()

zc_add_fuzz_target(frame zc::net)
zc_add_fuzz_target(zcv zc::codec)
zc_add_fuzz_target(nifti zc::volume)
zc_add_fuzz_target(nrrd zc::volume)
zc_add_fuzz_target(metaimage zc::volume)
zc_add_fuzz_target(raw_sidecar zc::volume)
# Only the transfer function's sources (common/render/CMakeLists_part_camera_tf.cmake), not the
# whole renderer.
include(${PROJECT_SOURCE_DIR}/common/render/CMakeLists_part_camera_tf.cmake)
zc_add_fuzz_target(transfer_function zc::volume zc::util nlohmann_json::nlohmann_json)
target_sources(fuzz_transfer_function PRIVATE ${ZC_RENDER_CAMERA_TF_SOURCES})
