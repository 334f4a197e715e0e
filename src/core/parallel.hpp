#pragma once
// Explicit, deterministic data parallelism. No global thread state: every
// caller passes its thread count. ParallelFor splits [0, n) into fixed
// contiguous chunks that depend only on n and `chunk`, never on the thread
// count, so any per-chunk reduction merged in chunk order gives identical
// results for 1 or N threads.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace binpick {

// 0 or negative means "all hardware threads". Always returns >= 1.
int ResolveThreadCount(int requested);

// Calls body(chunk_index, begin, end) for every chunk of [0, n) of size `chunk`
// (the last may be shorter), on up to `threads` threads. Exceptions thrown by
// `body` are rethrown (the first one) after all threads have joined.
template <typename Body>
void ParallelForChunks(std::size_t n, std::size_t chunk, int threads, Body&& body) {
  if (n == 0) return;
  chunk = std::max<std::size_t>(chunk, 1);
  const std::size_t num_chunks = (n + chunk - 1) / chunk;
  const int t = std::min<int>(ResolveThreadCount(threads), int(num_chunks));
  if (t <= 1) {
    for (std::size_t c = 0; c < num_chunks; ++c) body(c, c * chunk, std::min(n, (c + 1) * chunk));
    return;
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (;;) {
      const std::size_t c = next.fetch_add(1);
      if (c >= num_chunks) return;
      try {
        body(c, c * chunk, std::min(n, (c + 1) * chunk));
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = num_chunks;
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(t - 1);
  for (int i = 0; i + 1 < t; ++i) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

// Calls body(i) for every i in [0, n). Body must only write state owned by i.
template <typename Body>
void ParallelFor(std::size_t n, int threads, Body&& body, std::size_t chunk = 64) {
  ParallelForChunks(n, chunk, threads, [&](std::size_t, std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) body(i);
  });
}

}  // namespace binpick
