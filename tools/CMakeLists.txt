# Each folder tools/NAME with a main.cc becomes the executable drivable-NAME; other .cc files in the folder
# are compiled into it. Tools link every project library.
# tools/simcore: the scene simulator and evaluation core shared by drivable-sim, drivable-eval and their tests.
file(GLOB_RECURSE _simcore_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/simcore/*.cc)
if(_simcore_srcs)
  drivable_library(drivable_simcore ${CMAKE_CURRENT_SOURCE_DIR}/simcore)
  target_link_libraries(drivable_simcore PUBLIC drivable_pipeline drivable_drivers drivable_config yaml-cpp
                        Eigen3::Eigen fmt::fmt Threads::Threads)
  set(_tool_extra drivable_simcore)
endif()

file(GLOB _tool_mains CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/main.cc)
foreach(main ${_tool_mains})
  get_filename_component(dir ${main} DIRECTORY)
  get_filename_component(name ${dir} NAME)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${dir}/*.cc)
  add_executable(drivable-${name} ${srcs})
  drivable_strict(drivable-${name})
  target_link_libraries(drivable-${name} PRIVATE ${_tool_extra} drivable_pipeline drivable_drivers drivable_config
                        CLI11::CLI11 spdlog::spdlog fmt::fmt PNG::PNG Threads::Threads)
  install(TARGETS drivable-${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
