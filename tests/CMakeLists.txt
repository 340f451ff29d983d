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
    ZC_BINARY_DIR="${PROJECT_BINARY_DIR}" ZC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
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
add_subdirectory(master)
add_subdirectory(worker)
add_subdirectory(redist)

# Both install this build into scratch prefixes (`cmake --install`), one at a time.
add_test(NAME Deploy.InstalledUnitsRunAsShipped
  COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
add_test(NAME Deploy.SlurmJobRendersTheHeadOnTwoTasks
  COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/slurm_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(Deploy.InstalledUnitsRunAsShipped Deploy.SlurmJobRendersTheHeadOnTwoTasks
  PROPERTIES SKIP_RETURN_CODE 77 RESOURCE_LOCK zc_install TIMEOUT 600)

# The bench scripts, each run on a tiny input (or, where it needs root and fixed network
# namespaces, through its dry run and its refusals). Arguments: the source and build trees.
function(zc_add_script_test name script)
  add_test(NAME ${name} COMMAND ${PROJECT_SOURCE_DIR}/tests/bench/${script} ${ARGN})
endfunction()
set(src ${PROJECT_SOURCE_DIR})
set(build ${PROJECT_BINARY_DIR})
zc_add_script_test(Bench.FarmBenchMeasuresBothFarmsOnATinyFrame farm_bench_test.sh ${src} ${build})
zc_add_script_test(Bench.MasterLoadScriptFitsTheMastersCostPerMessage master_load_script_test.sh
  ${src} ${build})
zc_add_script_test(Bench.CpuValidateComparesTheSimulatorWithRealFarms cpu_validate_test.sh
  ${src} ${build})
zc_add_script_test(Bench.HeteroFarmChecksItsArgumentsAndRunsWithAQuota hetero_farm_test.sh
  ${src} ${build})
set_tests_properties(Bench.HeteroFarmChecksItsArgumentsAndRunsWithAQuota PROPERTIES
  SKIP_RETURN_CODE 77)
zc_add_script_test(Bench.NetnsFarmDryRunsAndRefusesBadArguments netns_farm_test.sh ${src})
zc_add_script_test(Bench.ExperimentsPlanNamesRunnableCommands experiments_test.sh ${src} ${build})
zc_add_script_test(Bench.PlotScalingWritesAPng plot_scaling_test.sh ${src})
zc_add_script_test(Bench.FarmSweepRunsAndSplitsTheTime farm_sweep_test.sh ${src} ${build})
zc_add_script_test(Bench.CellsFetchedEqualLocalDecode cells_test.sh ${build})
zc_add_script_test(Bench.SimulateReplaysSavedCosts simulate_test.sh ${build})
zc_add_script_test(Bench.MasterLoadMeasuresARealMaster master_load_test.sh ${build})
zc_add_script_test(Bench.StartupBenchComparesTwoBuildsOnATinyFrame startup_bench_test.sh ${src}
  ${build})
set_tests_properties(Bench.StartupBenchComparesTwoBuildsOnATinyFrame PROPERTIES SKIP_RETURN_CODE 77)
zc_add_script_test(Bench.SequenceBenchComparesAnOrbitWithSeparateCalls sequence_bench_test.sh
  ${src} ${build})
zc_add_script_test(Bench.SoakKeepsEveryFrameExactWhileWorkersDie soak_test.sh ${src} ${build})
zc_add_script_test(Bench.OrientationBenchMeasuresTheObliqueHead orientation_bench_test.sh ${src}
  ${build})
add_test(NAME Bench.NetToolsRelayDelaysAndKeepsBytes
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/bench/net_tools_test.py ${PROJECT_SOURCE_DIR}/bench/net_tools.py)
