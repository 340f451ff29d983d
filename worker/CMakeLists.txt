# The worker's parts; the volume cache, the outbox and the job scenes are testable without a
# master.
add_library(zc_worker worker.cpp hello.cpp volume_cache.cpp partitions.cpp job_scenes.cpp
  render_pool.cpp outbox.cpp)
add_library(zc::worker ALIAS zc_worker)
target_compile_definitions(zc_worker PRIVATE ZC_VERSION="${PROJECT_VERSION}")
target_link_libraries(zc_worker PUBLIC zc::net zc::farm zc::redist zc::render zc::codec zc::util PRIVATE zc::warnings)
add_executable(zerocast-worker main.cpp)
target_compile_definitions(zerocast-worker PRIVATE ZC_VERSION="${PROJECT_VERSION}")
target_link_libraries(zerocast-worker PRIVATE zc::worker CLI11::CLI11 zc::warnings)
