# A program outside the Markerless build that uses the installed package, as a user's project
# would: find_package(Markerless) with the install prefix in CMAKE_PREFIX_PATH. Built and run by
# the CTest test install/find_package_test (../run_consumer_test.cmake).
cmake_minimum_required(VERSION 3.25)
project(MarkerlessConsumer LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Markerless 0.1 REQUIRED)

# Every installed header compiles on its own (no header needs a file that was not installed).
file(GLOB_RECURSE headers RELATIVE "${Markerless_INCLUDE_DIR}"
  "${Markerless_INCLUDE_DIR}/markerless/*.h")
set(includes "")
foreach(header IN LISTS headers)
  string(APPEND includes "#include \"${header}\"\n")
endforeach()
file(CONFIGURE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/all_headers.cc" CONTENT "${includes}")

add_executable(consumer main.cc "${CMAKE_CURRENT_BINARY_DIR}/all_headers.cc")
target_link_libraries(consumer PRIVATE Markerless::markerless)
