# `cmake --install BUILD [--prefix P]` lays out a working tree (docs/deploy.md):
#   P/bin/zerocast, zerocast-master, zerocast-worker (and zerocast-bench when built)
#   P/lib/zerocast/libzc_image_oiio.so           found by the programs relative to bin/
#   P/lib/systemd/system/zerocast-{master,worker}.service
#   P/etc/zerocast/zerocast.conf.example          (/etc/zerocast for the prefix /usr)
#   P/share/doc/zerocast/README.md, docs/         P/share/zerocast/slurm/zerocast-farm.sbatch
set(ZC_INSTALL_DOCDIR "${CMAKE_INSTALL_DATADIR}/doc/zerocast" CACHE STRING
  "where `cmake --install` puts README.md and docs/ (relative to the prefix)")
set(ZC_INSTALL_SYSTEMDDIR "lib/systemd/system" CACHE STRING
  "where `cmake --install` puts the systemd units (relative to the prefix)")

install(TARGETS zerocast zerocast-master zerocast-worker RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET zerocast-bench)
  install(TARGETS zerocast-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(TARGETS zc_image_oiio LIBRARY DESTINATION ${ZC_INSTALL_MODULEDIR})
install(FILES README.md DESTINATION ${ZC_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${ZC_INSTALL_DOCDIR}/docs)
install(PROGRAMS deploy/slurm/zerocast-farm.sbatch DESTINATION ${CMAKE_INSTALL_DATADIR}/zerocast/slurm)

# The units and the example configuration name the installed paths, known only at install time
# (`--prefix` overrides the configured prefix): ZcInstallConfigured.cmake writes them then.
install(CODE "
  set(ZC_SOURCE_DIR \"${PROJECT_SOURCE_DIR}\")
  set(ZC_STAGING_DIR \"${PROJECT_BINARY_DIR}/install-configured\")
  set(ZC_BINDIR \"${CMAKE_INSTALL_BINDIR}\")
  set(ZC_SYSCONFDIR \"${CMAKE_INSTALL_SYSCONFDIR}\")
  set(ZC_DOCDIR \"${ZC_INSTALL_DOCDIR}\")
  set(ZC_SYSTEMDDIR \"${ZC_INSTALL_SYSTEMDDIR}\")
  include(\"${PROJECT_SOURCE_DIR}/cmake/ZcInstallConfigured.cmake\")
")
