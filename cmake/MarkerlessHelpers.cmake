# markerless_add_library(NAME SOURCES ... [PUBLIC_LINK ...] [PRIVATE_LINK ...])
#   A static library markerless_<NAME>; headers are included as "markerless/<module>/<file>.h".
function(markerless_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LINK;PRIVATE_LINK" ${ARGN})
  add_library(markerless_${name} STATIC ${ARG_SOURCES})
  target_include_directories(markerless_${name} PUBLIC "${PROJECT_SOURCE_DIR}/src")
  target_link_libraries(markerless_${name} PUBLIC ${ARG_PUBLIC_LINK} PRIVATE ${ARG_PRIVATE_LINK})
  set_target_properties(markerless_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# markerless_add_test(MODULE NAME SOURCES ... [LINK ...])
#   One test binary per file, registered in CTest as <MODULE>/<NAME> (e.g. body/skinning_test).
function(markerless_add_test module name)
  if(NOT MARKERLESS_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  set(target ${module}_${name})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_LINK} markerless_testing GTest::gtest GTest::gmock GTest::gtest_main)
  add_test(NAME ${module}/${name} COMMAND ${target})
  set_tests_properties(${module}/${name} PROPERTIES
    ENVIRONMENT "MARKERLESS_DEFAULT_DATA_DIR=${MARKERLESS_DEFAULT_DATA_DIR}" TIMEOUT 600)
endfunction()

# markerless_add_benchmark(MODULE NAME SOURCES ... [LINK ...]): a Google Benchmark program.
function(markerless_add_benchmark module name)
  if(NOT MARKERLESS_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  set(target ${module}_${name})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_LINK} markerless_testing benchmark::benchmark)
  target_compile_definitions(${target} PRIVATE
    MARKERLESS_DEFAULT_DATA_DIR="${MARKERLESS_DEFAULT_DATA_DIR}")
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/benchmarks")
endfunction()
