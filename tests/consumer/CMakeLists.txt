# install/find_package_test: installs this build into a fresh prefix, then configures, builds
# and runs the consumer project in project/ against it (run_consumer_test.cmake). The consumer is
# compiled by the same compiler and generator, with the same sanitizer options.
string(JOIN " " consumer_cxx_flags ${MARKERLESS_SANITIZE_COMPILE_OPTIONS})
add_test(NAME install/find_package_test
  COMMAND "${CMAKE_COMMAND}"
    "-DMARKERLESS_BUILD_DIR=${PROJECT_BINARY_DIR}"
    "-DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/project"
    "-DWORK_ROOT=${CMAKE_CURRENT_BINARY_DIR}"
    "-DCONSUMER_GENERATOR=${CMAKE_GENERATOR}"
    "-DCONSUMER_CXX_COMPILER=${CMAKE_CXX_COMPILER}"
    "-DCONSUMER_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}"
    "-DCONSUMER_BUILD_TYPE=${CMAKE_BUILD_TYPE}"
    "-DCONSUMER_CXX_FLAGS=${consumer_cxx_flags}"
    -P "${CMAKE_CURRENT_SOURCE_DIR}/run_consumer_test.cmake")
set_tests_properties(install/find_package_test PROPERTIES TIMEOUT 600)
