# One place for the strict warning set: every project target calls drivable_strict(target).
function(drivable_strict target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align -Wimplicit-fallthrough)
  # GCC 12 reports -Wrestrict inside libstdc++'s std::string operator+ at -O2 and above (GCC bug 105329), a
  # false positive that no project code can avoid.
  target_compile_options(${target} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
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
