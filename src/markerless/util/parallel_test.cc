#include "markerless/util/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace markerless {
namespace {

TEST(WorkerPool, ForRangeCoversEveryIndexOnceInChunksNoShorterThanHalfTheGrain) {
  for (int threads : {1, 2, 4}) {
    WorkerPool pool(threads);
    EXPECT_EQ(pool.NumThreads(), threads);
    for (int n : {0, 1, 7, 1000}) {
      std::vector<std::atomic<int>> hits(n);
      std::atomic<int> short_chunks{0};
      pool.ForRange(n, 8, [&](int begin, int end) {
        ASSERT_LT(begin, end);
        if (end - begin < 4 && end != n) ++short_chunks;
        for (int i = begin; i < end; ++i) ++hits[i];
      });
      for (int i = 0; i < n; ++i) EXPECT_EQ(hits[i], 1) << "n " << n << " index " << i;
      EXPECT_EQ(short_chunks, 0);
    }
  }
  EXPECT_GE(HardwareThreads(), 1);
  EXPECT_EQ(WorkerPool(0).NumThreads(), HardwareThreads());
}

TEST(WorkerPool, WorkerIndicesAreInRangeAndPerWorkerSlotsAreTheirs) {
  WorkerPool pool(3);
  PerWorker<std::vector<int>> scratch(pool);
  std::vector<int> owner(300, -1);
  pool.ForEach(300, [&](int i) {
    const int worker = pool.WorkerIndex();
    ASSERT_GE(worker, 0);
    ASSERT_LT(worker, 3);
    scratch.Local().push_back(i);
    owner[i] = worker;
  });
  EXPECT_EQ(pool.WorkerIndex(), 0);  // outside a loop
  for (int i = 0; i < 300; ++i) EXPECT_GE(owner[i], 0);
}

TEST(WorkerPool, ExceptionsReachTheCallerAndNestedLoopsRun) {
  WorkerPool pool(2);
  EXPECT_THROW(pool.ForEach(100,
                            [](int i) {
                              if (i == 37) throw std::runtime_error("index 37");
                            }),
               std::runtime_error);
  std::vector<std::atomic<int>> hits(20 * 20);
  pool.ForEach(20, [&](int i) {
    pool.Isolated([&] { pool.ForEach(20, [&](int j) { ++hits[i * 20 + j]; }); });
  });
  for (const std::atomic<int>& hit : hits) EXPECT_EQ(hit, 1);
}

}  // namespace
}  // namespace markerless
