#include "core/parallel.h"

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace lucent {

int thread_count(int requested) {
  return requested > 0 ? requested : int(std::max(1u, std::thread::hardware_concurrency()));
}

void run_workers(int threads, const std::function<void()>& worker) {
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
}

void parallel_for(size_t n, int threads, const std::function<void(size_t)>& body) {
  std::atomic<size_t> next{0};
  run_workers(std::max(1, std::min(threads, int(std::min<size_t>(n, 1u << 16)))), [&] {
    for (size_t i; (i = next.fetch_add(1)) < n;) body(i);
  });
}

}  // namespace lucent
