# The unit is generated twice: for installation (paths under CMAKE_INSTALL_PREFIX) and for the tests
# (ExecStart = the binary in this build tree), so `systemd-analyze verify` can check a unit whose command exists.
set(DRIVABLE_CONFIG_PATH ${CMAKE_INSTALL_FULL_SYSCONFDIR}/drivable/drivabled.yaml)
set(DRIVABLED_PATH ${CMAKE_INSTALL_FULL_BINDIR}/drivabled)
configure_file(drivabled.service.in ${CMAKE_CURRENT_BINARY_DIR}/install/drivabled.service @ONLY)
set(DRIVABLED_PATH ${PROJECT_BINARY_DIR}/daemon/drivabled)
set(DRIVABLE_CONFIG_PATH ${PROJECT_SOURCE_DIR}/config/drivabled.yaml)
configure_file(drivabled.service.in ${CMAKE_CURRENT_BINARY_DIR}/test/drivabled.service @ONLY)

install(FILES ${CMAKE_CURRENT_BINARY_DIR}/install/drivabled.service DESTINATION lib/systemd/system)
install(FILES drivable.sysusers.conf DESTINATION lib/sysusers.d RENAME drivable.conf)
