# Runs inside `cmake --install` (see ZcInstall.cmake): writes the systemd units and the example
# configuration with the paths of this install, CMAKE_INSTALL_PREFIX being the --prefix given.

# A directory as the installed files must name it: relative ones under the prefix, and the
# configuration directory by GNUInstallDirs' rules (/etc for the prefixes / and /usr,
# /etc/opt/X for /opt/X).
function(zc_installed_dir out dir)
  if(IS_ABSOLUTE "${dir}")
    set(${out} "${dir}" PARENT_SCOPE)
  else()
    string(REGEX REPLACE "/+$" "" prefix "${CMAKE_INSTALL_PREFIX}")
    set(${out} "${prefix}/${dir}" PARENT_SCOPE)
  endif()
endfunction()

zc_installed_dir(ZC_BINDIR "${ZC_BINDIR}")
zc_installed_dir(ZC_DOCDIR "${ZC_DOCDIR}")
zc_installed_dir(unit_dir "${ZC_SYSTEMDDIR}")
string(REGEX REPLACE "/+$" "" _prefix "${CMAKE_INSTALL_PREFIX}")
if(NOT IS_ABSOLUTE "${ZC_SYSCONFDIR}" AND ZC_SYSCONFDIR STREQUAL "etc" AND
   (_prefix STREQUAL "" OR _prefix STREQUAL "/usr"))
  set(ZC_CONFDIR "/etc/zerocast")
elseif(NOT IS_ABSOLUTE "${ZC_SYSCONFDIR}" AND ZC_SYSCONFDIR STREQUAL "etc" AND
       _prefix MATCHES "^/opt/(.+)$")
  set(ZC_CONFDIR "/etc/opt/${CMAKE_MATCH_1}/zerocast")
else()
  zc_installed_dir(ZC_CONFDIR "${ZC_SYSCONFDIR}")
  set(ZC_CONFDIR "${ZC_CONFDIR}/zerocast")
endif()

# One staging directory per destination: installs of one build into several prefixes may run
# at once (the tests do).
string(MD5 _destination "$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}")
set(ZC_STAGING_DIR "${ZC_STAGING_DIR}/${_destination}")

foreach(unit zerocast-master.service zerocast-worker.service)
  configure_file("${ZC_SOURCE_DIR}/deploy/systemd/${unit}.in" "${ZC_STAGING_DIR}/${unit}" @ONLY)
  file(INSTALL "${ZC_STAGING_DIR}/${unit}" DESTINATION "${unit_dir}"
    FILE_PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
endforeach()
configure_file("${ZC_SOURCE_DIR}/deploy/zerocast.conf.example.in"
  "${ZC_STAGING_DIR}/zerocast.conf.example" @ONLY)
file(INSTALL "${ZC_STAGING_DIR}/zerocast.conf.example" DESTINATION "${ZC_CONFDIR}"
  FILE_PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
