markerless_add_library(util
  SOURCES error.cc random.cc progress.cc file_util.cc data_path.cc staged_directory.cc
  PUBLIC_LINK fmt::fmt)

# Helpers for tests and benchmarks (GoogleTest macros, temp dirs, the shared data folder).
if(MARKERLESS_BUILD_TESTS OR MARKERLESS_BUILD_BENCHMARKS)
  add_library(markerless_testing STATIC testing.cc)
  target_link_libraries(markerless_testing PUBLIC markerless_util GTest::gtest)
  # Replaces the global operator new/delete (and malloc where it can): link it only into the
  # test binaries that count allocations, never into a library (allocation_counter.h).
  markerless_add_library(allocation_counter SOURCES allocation_counter.cc)
endif()

markerless_add_test(util random_test SOURCES random_test.cc LINK markerless_util)
markerless_add_test(util file_util_test SOURCES file_util_test.cc LINK markerless_util)
markerless_add_test(util staged_directory_test SOURCES staged_directory_test.cc LINK markerless_util)
