markerless_add_library(util
  SOURCES error.cc random.cc progress.cc file_util.cc base64.cc data_path.cc staged_directory.cc parallel.cc
  PUBLIC_LINK fmt::fmt
  PRIVATE_LINK TBB::tbb Threads::Threads)
# Its MARKERLESS_PARALLEL_STD_THREAD switch stays in its own translation unit in unity builds.
set_source_files_properties(parallel.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# The random draws are bit-exact only if every floating-point operation is rounded as written:
# GCC contracts a * b + c into an FMA by default even with -std=c++20 (random.h).
set_source_files_properties(random.cc PROPERTIES
  COMPILE_OPTIONS "$<$<OR:$<CXX_COMPILER_ID:GNU>,$<CXX_COMPILER_ID:Clang>,$<CXX_COMPILER_ID:AppleClang>>:-ffp-contract=off>")

# Helpers for tests and benchmarks (GoogleTest macros, temp dirs, the shared data folder).
if(MARKERLESS_BUILD_TESTS OR MARKERLESS_BUILD_BENCHMARKS)
  add_library(markerless_testing STATIC testing.cc)
  target_link_libraries(markerless_testing PUBLIC markerless_util GTest::gtest)
  # Replaces the global operator new/delete (and malloc where it can): link it only into the
  # test binaries that count allocations, never into a library (allocation_counter.h).
  markerless_add_library(allocation_counter SOURCES allocation_counter.cc TESTING)
endif()

markerless_add_test(util random_test SOURCES random_test.cc LINK markerless_util)
markerless_add_test(util file_util_test SOURCES file_util_test.cc LINK markerless_util)
markerless_add_test(util base64_test SOURCES base64_test.cc LINK markerless_util)
markerless_add_test(util parallel_test SOURCES parallel_test.cc LINK markerless_util)
markerless_add_test(util staged_directory_test SOURCES staged_directory_test.cc LINK markerless_util)
markerless_add_benchmark(util random_benchmark SOURCES random_benchmark.cc LINK markerless_util)
