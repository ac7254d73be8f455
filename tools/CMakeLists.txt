# Each folder tools/NAME with a main.cc becomes the executable drivable-NAME; other .cc files in the folder
# are compiled into it. Tools link every project library.
file(GLOB _tool_mains CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/main.cc)
foreach(main ${_tool_mains})
  get_filename_component(dir ${main} DIRECTORY)
  get_filename_component(name ${dir} NAME)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${dir}/*.cc)
  add_executable(drivable-${name} ${srcs})
  drivable_strict(drivable-${name})
  target_link_libraries(drivable-${name} PRIVATE drivable_pipeline drivable_drivers drivable_config
                        CLI11::CLI11 spdlog::spdlog fmt::fmt PNG::PNG Threads::Threads)
  install(TARGETS drivable-${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
