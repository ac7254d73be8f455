drivable_library(drivable_config ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(drivable_config PUBLIC yaml-cpp fmt::fmt)
install(FILES drivabled.yaml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/drivable)
