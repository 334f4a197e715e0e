#include <gtest/gtest.h>

#include <numeric>
#include <stdexcept>

#include "core/parallel.hpp"

using namespace binpick;

TEST(ParallelFor, VisitsEveryIndexOnceForAnyThreadCount) {
  for (int threads : {1, 2, 3, 8}) {
    std::vector<int> hits(10007, 0);
    ParallelFor(hits.size(), threads, [&](std::size_t i) { hits[i] += 1; }, 13);
    EXPECT_EQ(std::accumulate(hits.begin(), hits.end(), 0), 10007) << threads;
    EXPECT_TRUE(std::all_of(hits.begin(), hits.end(), [](int h) { return h == 1; }));
  }
}

TEST(ParallelFor, ChunkReductionIsThreadCountIndependent) {
  auto run = [](int threads) {
    std::vector<float> partial((100000 + 255) / 256, 0.f);
    ParallelForChunks(100000, 256, threads, [&](std::size_t c, std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) partial[c] += 1.0f / float(i + 1);
    });
    float sum = 0;
    for (float p : partial) sum += p;
    return sum;
  };
  EXPECT_EQ(run(1), run(2));
  EXPECT_EQ(run(1), run(5));
}

TEST(ParallelFor, RethrowsWorkerExceptions) {
  EXPECT_THROW(ParallelFor(1000, 2, [](std::size_t i) { if (i == 777) throw std::runtime_error("x"); }),
               std::runtime_error);
}
