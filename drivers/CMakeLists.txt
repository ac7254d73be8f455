# One static library per packet family plus the shared part; drivable_drivers is the whole folder.
drivable_library(drivable_drivers_common ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(drivable_drivers_common PUBLIC Eigen3::Eigen Boost::headers PkgConfig::PCAP yaml-cpp fmt::fmt Threads::Threads)

foreach(family velodyne robosense leishen registry)
  file(GLOB_RECURSE _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${family}/*.cc)
  if(_srcs)
    drivable_library(drivable_drivers_${family} ${CMAKE_CURRENT_SOURCE_DIR}/${family})
    target_link_libraries(drivable_drivers_${family} PUBLIC drivable_drivers_common)
    list(APPEND _families drivable_drivers_${family})
  endif()
endforeach()

# drivers/registry maps a model identifier to its family's decoder and encoder, so it links every family.
if(TARGET drivable_drivers_registry)
  foreach(f velodyne robosense leishen)
    if(TARGET drivable_drivers_${f})
      target_link_libraries(drivable_drivers_registry PUBLIC drivable_drivers_${f})
    endif()
  endforeach()
endif()

add_library(drivable_drivers INTERFACE)
target_link_libraries(drivable_drivers INTERFACE drivable_drivers_common ${_families})
