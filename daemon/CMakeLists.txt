drivable_library(drivable_daemon ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(drivable_daemon PUBLIC drivable_pipeline drivable_drivers drivable_config
                      spdlog::spdlog fmt::fmt PkgConfig::SYSTEMD CLI11::CLI11 Threads::Threads)
add_executable(drivabled drivabled_main.cc)
drivable_strict(drivabled)
target_link_libraries(drivabled PRIVATE drivable_daemon)
install(TARGETS drivabled RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
