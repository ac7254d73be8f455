# Tests mirror the source folders: test/<folder>/**/*_test.cc is one GoogleTest executable per file, linked to
# the library of that folder. *_bench.cc are Google Benchmark executables (run briefly by ctest as smoke tests,
# label "bench"; real figures come from running them by hand). test/fuzz/*_fuzz.cc are libFuzzer targets.
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

set(DRIVABLE_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "The shared/ folder with real captures and papers")

set(_libs_config drivable_config)
set(_libs_drivers drivable_drivers drivable_config)
set(_libs_pipeline drivable_pipeline drivable_drivers drivable_config)
set(_libs_daemon drivable_daemon)
set(_libs_tools drivable_pipeline drivable_drivers drivable_config PNG::PNG)
if(TARGET drivable_simcore)
  list(PREPEND _libs_tools drivable_simcore)
endif()
set(_libs_systemd)

add_library(drivable_test_support STATIC support/test_paths.cc support/process.cc support/notify_socket.cc)
drivable_strict(drivable_test_support)
target_compile_definitions(drivable_test_support PRIVATE
  DRIVABLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DRIVABLE_SHARED_DIR="${DRIVABLE_SHARED_DIR}"
  DRIVABLE_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(drivable_test_support PUBLIC GTest::gtest)

# With clang, every test executable reuses one precompiled header of GoogleTest, GoogleMock and the standard
# headers most tests include: parsing them was a third of a sanitizer build's test compile time. (With g++ at -O3
# a precompiled header made a test compile slower, so it is clang only.)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  # An executable (with no tests), so that its header is built position-independent as the tests are.
  add_executable(drivable_test_pch support/test_pch.cc)
  drivable_strict(drivable_test_pch)
  target_link_libraries(drivable_test_pch PRIVATE GTest::gtest GTest::gmock GTest::gtest_main)
  target_precompile_headers(drivable_test_pch PRIVATE
    <gtest/gtest.h> <gmock/gmock.h> <algorithm> <array> <cmath> <cstdint> <filesystem> <span> <string> <vector>)
endif()

foreach(folder config drivers pipeline daemon tools systemd)
  file(GLOB_RECURSE _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cc)
  foreach(src ${_tests})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    drivable_strict(${name})
    target_link_libraries(${name} PRIVATE ${_libs_${folder}} drivable_test_support GTest::gtest GTest::gmock GTest::gtest_main)
    if(TARGET drivable_test_pch)
      target_precompile_headers(${name} REUSE_FROM drivable_test_pch)
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${folder})
    if(folder STREQUAL "tools" OR folder STREQUAL "daemon" OR folder STREQUAL "systemd")
      # These run the built executables.
      foreach(exe drivabled drivable-dump drivable-listen drivable-sim drivable-eval)
        if(TARGET ${exe})
          add_dependencies(${name} ${exe})
        endif()
      endforeach()
    endif()
  endforeach()
  if(NOT DRIVABLE_BUILD_BENCHMARKS)
    continue()
  endif()
  file(GLOB_RECURSE _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_bench.cc)
  foreach(src ${_benches})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    drivable_strict(${name})
    target_link_libraries(${name} PRIVATE ${_libs_${folder}} drivable_test_support benchmark::benchmark benchmark::benchmark_main)
    add_test(NAME ${name} COMMAND ${name} --benchmark_min_time=0.01)
    set_tests_properties(${name} PROPERTIES LABELS bench)
  endforeach()
endforeach()

# Fuzz targets: with DRIVABLE_FUZZ (clang) they are libFuzzer binaries run for a short time by ctest;
# otherwise they are built with a driver that replays their corpus, so every build exercises them.
file(GLOB _fuzzers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/*_fuzz.cc)
set(DRIVABLE_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs under ctest")
foreach(src ${_fuzzers})
  get_filename_component(name ${src} NAME_WE)
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${name})
  if(DRIVABLE_FUZZ)
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz-work/${name})
    add_test(NAME ${name} COMMAND ${name} -max_total_time=${DRIVABLE_FUZZ_SECONDS} -timeout=5
             ${CMAKE_CURRENT_BINARY_DIR}/fuzz-work/${name} ${corpus})
  else()
    add_executable(${name} ${src} fuzz/corpus_replay_main.cc)
    add_test(NAME ${name} COMMAND ${name} ${corpus})
  endif()
  drivable_strict(${name})
  target_link_libraries(${name} PRIVATE drivable_pipeline drivable_drivers drivable_config)
  set_tests_properties(${name} PROPERTIES LABELS fuzz)
endforeach()
