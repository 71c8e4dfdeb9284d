#include "markerless/util/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

#if defined(__SANITIZE_THREAD__)
#define MARKERLESS_PARALLEL_STD_THREAD 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define MARKERLESS_PARALLEL_STD_THREAD 1
#endif
#endif

#if !defined(MARKERLESS_PARALLEL_STD_THREAD)
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#endif

namespace markerless {

#if !defined(MARKERLESS_PARALLEL_STD_THREAD)

// oneTBB: one task arena per pool; WorkerIndex is the thread's slot in it.
struct WorkerPool::Impl {
  explicit Impl(int threads) : arena(threads) {}
  tbb::task_arena arena;
};

WorkerPool::WorkerPool(int threads)
    : num_threads_(threads > 0 ? threads : tbb::this_task_arena::max_concurrency()),
      impl_(std::make_unique<Impl>(num_threads_)) {}

WorkerPool::~WorkerPool() = default;

void WorkerPool::ForRange(int n, int grain, const std::function<void(int, int)>& body) {
  if (n <= 0) return;
  impl_->arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, n, std::max(1, grain)),
                      [&](const tbb::blocked_range<int>& r) { body(r.begin(), r.end()); });
  });
}

void WorkerPool::Isolated(const std::function<void()>& work) { tbb::this_task_arena::isolate(work); }

int WorkerPool::WorkerIndex() const {
  const int index = tbb::this_task_arena::current_thread_index();
  return index >= 0 && index < num_threads_ ? index : 0;
}

int HardwareThreads() { return tbb::this_task_arena::max_concurrency(); }

#else

// std::thread (ThreadSanitizer builds): each ForRange starts min(threads, chunks) - 1 threads
// that, with the caller, take chunks in order from an atomic counter, and joins them. A loop
// nested in a body runs on the calling thread alone (so worker indices stay unique).
namespace {
thread_local const WorkerPool* current_pool = nullptr;
thread_local int current_index = 0;
}  // namespace

struct WorkerPool::Impl {};

WorkerPool::WorkerPool(int threads)
    : num_threads_(threads > 0 ? threads : HardwareThreads()), impl_(std::make_unique<Impl>()) {}

WorkerPool::~WorkerPool() = default;

void WorkerPool::ForRange(int n, int grain, const std::function<void(int, int)>& body) {
  if (n <= 0) return;
  grain = std::max(1, grain);
  const int chunks = (n + grain - 1) / grain;
  if (current_pool != nullptr) {  // nested: serial on this thread
    for (int c = 0; c < chunks; ++c) body(c * grain, std::min(n, (c + 1) * grain));
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto work = [&](int index) {
    current_pool = this;
    current_index = index;
    for (int c = next++; c < chunks; c = next++) {
      try {
        body(c * grain, std::min(n, (c + 1) * grain));
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = chunks;
      }
    }
    current_pool = nullptr;
    current_index = 0;
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < std::min(num_threads_, chunks); ++t) threads.emplace_back(work, t);
  work(0);
  for (std::thread& thread : threads) thread.join();
  if (error) std::rethrow_exception(error);
}

void WorkerPool::Isolated(const std::function<void()>& work) { work(); }

int WorkerPool::WorkerIndex() const { return current_pool == this ? current_index : 0; }

int HardwareThreads() { return std::max(1u, std::thread::hardware_concurrency()); }

#endif

void WorkerPool::ForEach(int n, const std::function<void(int)>& body) {
  ForRange(n, 1, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) body(i);
  });
}

}  // namespace markerless
