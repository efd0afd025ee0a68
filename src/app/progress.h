// The command line's progress display, shared by the long-running commands.
#pragma once

#include "core/platform.h"


#include <chrono>
#include <cstdio>
#include <string>

namespace lucent::cli {

// A progress bar with ETA on a terminal; a line per phase otherwise (logs, CI).
struct ProgressBar {
  bool tty = platform::stderr_is_terminal();
  std::string last_phase;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now(), phase_start = start;
  void operator()(const char* phase, double f) {
    const auto now = std::chrono::steady_clock::now();
    if (last_phase != phase) {
      if (tty && !last_phase.empty()) std::fprintf(stderr, "\n");
      last_phase = phase;
      phase_start = now;
      if (!tty && last_phase != "done") std::fprintf(stderr, "  %s...\n", phase);
    }
    if (!tty || last_phase == "done") return;
    const double el = std::chrono::duration<double>(now - phase_start).count();
    const double eta = f > 1e-3 ? el * (1 - f) / f : 0;
    char bar[31];
    for (int i = 0; i < 30; ++i) bar[i] = i < int(f * 30) ? '#' : '.';
    bar[30] = 0;
    std::fprintf(stderr, "\r  %-7s [%s] %3d%%  ETA %5.1f s", phase, bar, int(f * 100), eta);
    std::fflush(stderr);
  }
};

// A stimulus-set build's sinks for a terminal: each stage line on stdout, each phase as a bar.
template <class Control>
Control console_build_control(ProgressBar& bar) {
  Control c;
  c.log = [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
  c.phase = [&bar](const char* phase, double f) { bar(phase, f); };
  return c;
}

}  // namespace lucent::cli
