# One place for the strict warning set: every project target calls drivable_strict(target).
function(drivable_strict target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align -Wimplicit-fallthrough)
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
endfunction()

# A library made of every .cc under DIR (except *_main.cc), strict warnings on.
function(drivable_library name dir)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${dir}/*.cc)
  list(FILTER srcs EXCLUDE REGEX "_main\\.cc$")
  if(NOT srcs)
    # A folder with headers only so far: an empty translation unit keeps it a normal library.
    set(srcs ${CMAKE_CURRENT_BINARY_DIR}/${name}_headers_only.cc)
    file(WRITE ${srcs} "// ${name} has headers only\n")
  endif()
  add_library(${name} STATIC ${srcs})
  drivable_strict(${name})
endfunction()
