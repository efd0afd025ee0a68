// The one way Lucent's libraries use the cores: a fixed set of worker threads for one piece of
// work (the caller's thread is one of them). Work is handed out by the caller's own counters, so
// results never depend on which thread did what.
#pragma once

#include <cstddef>
#include <functional>

namespace lucent {

// `requested` if positive, otherwise every core the machine reports (at least 1).
int thread_count(int requested = 0);

// Runs `worker` on `threads` threads at once and returns when all have returned. Each call of
// worker may keep scratch state of its own (packets, FFT plans).
void run_workers(int threads, const std::function<void()>& worker);

// body(i) for every i in [0, n), handed out one at a time to `threads` threads.
void parallel_for(size_t n, int threads, const std::function<void(size_t)>& body);

}  // namespace lucent
