# cmake -P script of the CTest test install/find_package_test (CMakeLists.txt passes the -D
# variables): `cmake --install` into <WORK_ROOT>/run-<random>/prefix, configure and build
# project/ there with CMAKE_PREFIX_PATH = that prefix, run the consumer. The run folder is
# removed afterwards, also when a step fails.
foreach(variable MARKERLESS_BUILD_DIR CONSUMER_SOURCE_DIR WORK_ROOT CONSUMER_GENERATOR
                 CONSUMER_CXX_COMPILER)
  if(NOT DEFINED ${variable} OR "${${variable}}" STREQUAL "")
    message(FATAL_ERROR "run_consumer_test.cmake: ${variable} is not set")
  endif()
endforeach()

string(RANDOM LENGTH 10 suffix)
set(run_dir "${WORK_ROOT}/run-${suffix}")
file(REMOVE_RECURSE "${run_dir}")
file(MAKE_DIRECTORY "${run_dir}")
set(prefix "${run_dir}/prefix")

# Runs one step; on failure removes the run folder and fails with the step's output.
function(run_step name)
  string(TIMESTAMP start "%s")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE result OUTPUT_VARIABLE output
    ERROR_VARIABLE output)
  string(TIMESTAMP end "%s")
  math(EXPR seconds "${end} - ${start}")
  if(NOT result EQUAL 0)
    file(REMOVE_RECURSE "${run_dir}")
    message(FATAL_ERROR "${name} failed (${result}) after ${seconds} s:\n${output}")
  endif()
  message(STATUS "${name}: ok (${seconds} s)")
  set(step_output "${output}" PARENT_SCOPE)
endfunction()

run_step("install" "${CMAKE_COMMAND}" --install "${MARKERLESS_BUILD_DIR}" --prefix "${prefix}")
set(configure_args -S "${CONSUMER_SOURCE_DIR}" -B "${run_dir}/build" -G "${CONSUMER_GENERATOR}"
  "-DCMAKE_CXX_COMPILER=${CONSUMER_CXX_COMPILER}" "-DCMAKE_PREFIX_PATH=${prefix}"
  "-DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF" "-DCMAKE_CXX_FLAGS=${CONSUMER_CXX_FLAGS}")
if(CONSUMER_BUILD_TYPE)
  list(APPEND configure_args "-DCMAKE_BUILD_TYPE=${CONSUMER_BUILD_TYPE}")
endif()
if(CONSUMER_CXX_COMPILER_LAUNCHER)
  list(APPEND configure_args "-DCMAKE_CXX_COMPILER_LAUNCHER=${CONSUMER_CXX_COMPILER_LAUNCHER}")
endif()
run_step("configure consumer" "${CMAKE_COMMAND}" ${configure_args})
run_step("build consumer" "${CMAKE_COMMAND}" --build "${run_dir}/build" --parallel 2)
run_step("run consumer" "${run_dir}/build/consumer")
message(STATUS "consumer output:\n${step_output}")
file(REMOVE_RECURSE "${run_dir}")
