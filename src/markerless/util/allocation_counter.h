// Heap-allocation counting for tests ("hot paths allocate nothing").
//
// Linking the static library markerless_allocation_counter REPLACES the program's global
// operator new/delete (every form: plain, array, aligned, sized) and, where CountsMalloc() is
// true, also interposes malloc/calloc/realloc, which catches Eigen's aligned_malloc (it calls
// std::malloc). Link it only into test binaries that want it; never into a library.
// Each allocation is counted once (operator new does not count again through malloc).
#pragma once

namespace markerless::testing {

// Allocations so far in the whole program, all threads: operator new calls, plus
// malloc/calloc/realloc calls when CountsMalloc(). Thread-safe (a relaxed atomic).
long AllocationCount();

// True when malloc/calloc/realloc are counted too: glibc, no ASan/TSan (sanitizers own malloc).
// operator new is counted in every build.
bool CountsMalloc();

// Counts the allocations made after its construction.
//   const AllocationCountScope scope;  HotPath();  EXPECT_EQ(scope.count(), 0);
class AllocationCountScope {
 public:
  AllocationCountScope();
  // AllocationCount() now minus AllocationCount() at construction.
  long count() const;

 private:
  long start_;
};

}  // namespace markerless::testing
