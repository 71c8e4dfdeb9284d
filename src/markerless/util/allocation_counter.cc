#include "markerless/util/allocation_counter.h"

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

// GCC warns about free() on memory from the (replaced) operator new, which is what it is here.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define MARKERLESS_UNDER_SANITIZER 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define MARKERLESS_UNDER_SANITIZER 1
#endif

#if !defined(MARKERLESS_UNDER_SANITIZER) && defined(__GLIBC__)
#define MARKERLESS_COUNT_MALLOC 1
#endif

namespace {

std::atomic<long> g_allocations{0};

void CountOne() { g_allocations.fetch_add(1, std::memory_order_relaxed); }

}  // namespace

#ifdef MARKERLESS_COUNT_MALLOC
// glibc's own entry points: the interposed malloc family forwards to them, and operator new
// uses them directly so that it is not counted a second time through malloc.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);

void* malloc(std::size_t size) {
  CountOne();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  CountOne();
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) {
  CountOne();
  return __libc_realloc(p, size);
}
}  // extern "C"
#endif

namespace {

void* RawMalloc(std::size_t size) {
#ifdef MARKERLESS_COUNT_MALLOC
  return __libc_malloc(size);
#else
  return std::malloc(size);
#endif
}

}  // namespace

void* operator new(std::size_t size) {
  CountOne();
  if (void* p = RawMalloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  CountOne();
  // aligned_alloc wants size a multiple of alignment (it does not go through malloc).
  const std::size_t alignment = static_cast<std::size_t>(align);
  const std::size_t rounded = (size == 0 ? 1 : size + alignment - 1) / alignment * alignment;
  if (void* p = std::aligned_alloc(alignment, rounded)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace markerless::testing {

// Defined in this file, beside the replacements: a test calling it always links them in.
long AllocationCount() { return g_allocations.load(std::memory_order_relaxed); }

bool CountsMalloc() {
#ifdef MARKERLESS_COUNT_MALLOC
  return true;
#else
  return false;
#endif
}

AllocationCountScope::AllocationCountScope() : start_(AllocationCount()) {}

long AllocationCountScope::count() const { return AllocationCount() - start_; }

}  // namespace markerless::testing
