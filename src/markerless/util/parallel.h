// Parallel loops: a pool of worker threads that runs a loop body over chunks of an index range.
// Every parallel loop of the library goes through it, so oneTBB (libtbb-dev: work stealing,
// task arenas with a fixed thread count, well kept) stays behind this header.
//
// Under ThreadSanitizer (a build with -fsanitize=thread, scripts/tsan.sh) the same interface runs
// on std::thread instead: libtbb.so is not instrumented, so TSan cannot see its synchronisation
// and reports its internal task objects as races. std::thread's start and join are intercepted,
// so what TSan then reports is a race in the loop bodies: ours.
//
// Results never depend on the schedule: callers give every index its own output slot and its own
// random stream (random.h), so the output is identical for any thread count.
#pragma once

#include <functional>
#include <memory>
#include <vector>

namespace markerless {

class WorkerPool {
 public:
  // `threads` workers (0: one per hardware thread). The calling thread of ForRange is one of them.
  explicit WorkerPool(int threads = 0);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int NumThreads() const { return num_threads_; }

  // Calls body(begin, end) for disjoint chunks [begin, end) that cover [0, n), from up to
  // NumThreads() threads, and returns when all are done. `grain` bounds the chunking from below:
  // no chunk but the last holds fewer than ceil(grain / 2) indices (TBB splits a range only while
  // it is longer than the grain; how far it splits depends on the load). An exception thrown by a body is rethrown here (the remaining chunks may not run).
  void ForRange(int n, int grain, const std::function<void(int begin, int end)>& body);
  // ForRange with grain 1, calling body(i) once per index.
  void ForEach(int n, const std::function<void(int index)>& body);

  // Runs `work` so that a parallel loop nested inside it does not pick up chunks of an enclosing
  // loop of this pool on this thread (they could reuse this thread's PerWorker scratch).
  void Isolated(const std::function<void()>& work);

  // The index in [0, NumThreads()) of the calling thread while it runs a body of this pool's
  // ForRange; 0 outside.
  int WorkerIndex() const;

 private:
  struct Impl;
  int num_threads_ = 1;
  std::unique_ptr<Impl> impl_;
};

// The number of hardware threads the pool of `WorkerPool(0)` would use.
int HardwareThreads();

// One T per worker of a pool (scratch buffers of loop bodies), made on first use by `make`.
template <typename T>
class PerWorker {
 public:
  PerWorker(const WorkerPool& pool, std::function<T()> make = [] { return T(); })
      : pool_(pool), make_(std::move(make)), slots_(pool.NumThreads()) {}

  // The calling worker's T. Only that worker touches its slot, so no lock is needed. Each T is
  // its own allocation, so workers writing their scratch do not share cache lines.
  T& Local() {
    std::unique_ptr<T>& slot = slots_[pool_.WorkerIndex()];
    if (!slot) slot = std::make_unique<T>(make_());
    return *slot;
  }

 private:
  const WorkerPool& pool_;
  std::function<T()> make_;
  std::vector<std::unique_ptr<T>> slots_;
};

}  // namespace markerless
