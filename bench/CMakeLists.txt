find_package(zfp REQUIRED CONFIG)
add_executable(zerocast-bench main.cpp codec_bench.cpp make_ct.cpp render_bench.cpp views_bench.cpp farm_sim.cpp farm_sim_costs.cpp
  cell_transfer.cpp master_load.cpp)
target_compile_definitions(zerocast-bench PRIVATE ZC_VERSION="${PROJECT_VERSION}")
target_link_libraries(zerocast-bench PRIVATE zc::render zc::codec zc::volume zc::image zc::util zc::farm
  zc::redist zc::net zfp::zfp CLI11::CLI11 nlohmann_json::nlohmann_json zc::warnings)

# Kernel micro-benchmarks (Google Benchmark).
find_package(benchmark REQUIRED)
add_executable(zerocast-microbench micro_codec.cpp)
target_link_libraries(zerocast-microbench PRIVATE zc::codec benchmark::benchmark zc::warnings)

# Opening a cached volume on a worker: private copy against mapping (docs/farm.md).
add_executable(zerocast-cache-load-bench cache_load_bench.cpp)
target_link_libraries(zerocast-cache-load-bench PRIVATE zc::worker benchmark::benchmark zc::warnings)
