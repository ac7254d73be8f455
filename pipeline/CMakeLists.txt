# pipeline/runtime: frame pool, rings, stage threads, latency histograms.
# pipeline/stages: the perception stages, plain functions over preallocated buffers.
# pipeline/output: the drivable-grid stream (encoder, datagrams) and the receiver library users link.
foreach(part output stages runtime)
  file(GLOB_RECURSE _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/*.cc)
  if(_srcs)
    drivable_library(drivable_pipeline_${part} ${CMAKE_CURRENT_SOURCE_DIR}/${part})
    target_link_libraries(drivable_pipeline_${part} PUBLIC drivable_drivers drivable_config Eigen3::Eigen Boost::headers fmt::fmt Threads::Threads)
    list(APPEND _parts drivable_pipeline_${part})
  endif()
endforeach()
if(TARGET drivable_pipeline_runtime)
  foreach(dep drivable_pipeline_stages drivable_pipeline_output)
    if(TARGET ${dep})
      target_link_libraries(drivable_pipeline_runtime PUBLIC ${dep})
    endif()
  endforeach()
endif()

add_library(drivable_pipeline INTERFACE)
target_link_libraries(drivable_pipeline INTERFACE ${_parts})
