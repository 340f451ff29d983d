find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that use ../shared/data (present in development checkouts only) skip, saying so,
# when it is absent.
set(ZC_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data")
set(ZC_MRICRON_DIR "/usr/share/mricron/templates")

function(zc_add_test_suite name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main zc::warnings)
  target_compile_definitions(${name} PRIVATE
    ZC_SHARED_DATA_DIR="${ZC_SHARED_DATA_DIR}" ZC_MRICRON_DIR="${ZC_MRICRON_DIR}"
    ZC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(util)
add_subdirectory(image)
add_subdirectory(volume)
add_subdirectory(codec)
add_subdirectory(render)
add_subdirectory(cli)
add_subdirectory(net)
add_subdirectory(farm)
add_subdirectory(redist)

# Both install this build into scratch prefixes (`cmake --install`), one at a time.
add_test(NAME Deploy.InstalledUnitsRunAsShipped
  COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
add_test(NAME Deploy.SlurmJobRendersTheHeadOnTwoTasks
  COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/slurm_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(Deploy.InstalledUnitsRunAsShipped Deploy.SlurmJobRendersTheHeadOnTwoTasks
  PROPERTIES SKIP_RETURN_CODE 77 RESOURCE_LOCK zc_install TIMEOUT 600)
add_test(NAME Deploy.SlurmScriptSyntax COMMAND bash -n ${PROJECT_SOURCE_DIR}/deploy/slurm/zerocast-farm.sbatch)
add_test(NAME Bench.NetnsFarmScriptSyntax COMMAND bash -n ${PROJECT_SOURCE_DIR}/bench/netns_farm.sh)
add_test(NAME Bench.HeteroFarmScriptSyntax COMMAND bash -n ${PROJECT_SOURCE_DIR}/bench/hetero_farm.sh)
add_test(NAME Bench.ExperimentsScriptSyntax COMMAND bash -n ${PROJECT_SOURCE_DIR}/bench/experiments.sh)
add_test(NAME Bench.PlotScalingWritesAPng
  COMMAND ${PROJECT_SOURCE_DIR}/tests/bench/plot_scaling_test.sh ${PROJECT_SOURCE_DIR})
add_test(NAME Bench.FarmSweepRunsAndSplitsTheTime
  COMMAND ${PROJECT_SOURCE_DIR}/tests/bench/farm_sweep_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
add_test(NAME Bench.CpuValidateScriptSyntax COMMAND bash -n ${PROJECT_SOURCE_DIR}/bench/cpu_validate.sh)
add_test(NAME Bench.CellsFetchedEqualLocalDecode
  COMMAND ${PROJECT_SOURCE_DIR}/tests/bench/cells_test.sh ${PROJECT_BINARY_DIR})
add_test(NAME Bench.SimulateReplaysSavedCosts
  COMMAND ${PROJECT_SOURCE_DIR}/tests/bench/simulate_test.sh ${PROJECT_BINARY_DIR})
add_test(NAME Bench.MasterLoadMeasuresARealMaster
  COMMAND ${PROJECT_SOURCE_DIR}/tests/bench/master_load_test.sh ${PROJECT_BINARY_DIR})
add_test(NAME Bench.MasterLoadScriptSyntax COMMAND bash -n ${PROJECT_SOURCE_DIR}/bench/master_load.sh)
add_test(NAME Bench.StartupBenchScriptSyntax COMMAND bash -n ${PROJECT_SOURCE_DIR}/bench/startup_bench.sh)
add_test(NAME Bench.FarmBenchScriptSyntax COMMAND bash -n ${PROJECT_SOURCE_DIR}/bench/farm_bench.sh)
add_test(NAME Bench.OrientationBenchScriptSyntax COMMAND bash -n ${PROJECT_SOURCE_DIR}/bench/orientation_bench.sh)
add_test(NAME Bench.NetToolsRelayDelaysAndKeepsBytes
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/bench/net_tools_test.py ${PROJECT_SOURCE_DIR}/bench/net_tools.py)
