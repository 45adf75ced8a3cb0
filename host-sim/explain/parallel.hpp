// explain's one way to run independent work items on several threads: the Monte Carlo replicas of a band,
// a round's candidate fits, the two own-band fits of gm_rate vs rrw, the hold-out folds.
//
// parallel_for(count, threads, body) calls body(i) once for every i in [0, count), item i on worker
// i % workers (workers = min(threads, count), at least 1; worker 0 is the calling thread). Each body must
// write only its own result slot: then the results do not depend on the thread count, which is how explain's
// output stays the same for every --threads. The first exception thrown by any body is rethrown in the
// caller once every worker has finished. Cost: one std::thread per extra worker (~20 us each).
#pragma once

#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace driftwatch::explain {

inline void parallel_for(std::size_t count, unsigned threads, const std::function<void(std::size_t)>& body) {
  std::size_t workers = threads < 1U ? 1U : threads;
  if (workers > count) workers = count;
  if (workers <= 1U) {
    for (std::size_t i = 0; i < count; ++i) body(i);
    return;
  }
  std::exception_ptr error;
  std::mutex error_mutex;
  auto run = [&](std::size_t first) {
    try {
      for (std::size_t i = first; i < count; i += workers) body(i);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t w = 1; w < workers; ++w) pool.emplace_back(run, w);
  run(0);
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace driftwatch::explain
