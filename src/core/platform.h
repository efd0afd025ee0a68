// Everything Lucent asks of the operating system beyond standard C++, in one small layer: a port
// (to the Windows PCs that drive printers, say) reimplements this file and nothing else.
// platform.cpp is the POSIX (Linux) implementation.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace lucent::platform {

// The running program's own file ("" when unknown).
std::filesystem::path executable_path();
// This process's ID (in temporary names).
long process_id();
// Bytes free to this user on the disk holding `dir`, when the system says.
std::optional<double> free_disk_bytes(const std::filesystem::path& dir);
// Flushes and syncs an open file to its disk; false when either failed.
bool sync_file(std::FILE* f);
// Memory available to a new allocation without swapping (bytes; 0 when unknown).
uint64_t available_memory_bytes();
// CPU seconds this process has used (user + system).
double process_cpu_seconds();
// Lowers the calling thread's priority (a Unix nice value; the threads it starts inherit it).
void lower_thread_priority(int nice);
// Standard error is a terminal (progress bars) rather than a log.
bool stderr_is_terminal();

// Another run of a program, in the background, and what can be asked of it.
struct Child {
  long id = -1;
  bool running() const { return id > 0; }
};
Child spawn(const std::vector<std::string>& argv);
// Pause/resume (SIGUSR1) and stop (SIGTERM) requests, as `lucent session --status` takes them.
void request_pause(const Child& c);
void request_stop(const Child& c);
// The child's exit status once it has exited (then `c` is reset), else nothing.
std::optional<int> poll_exit(Child& c);

// Handlers for the experimenter's remote controls and for an interrupt (Ctrl-C, a stop request);
// each takes a plain function (async-signal-safe work only: set an atomic).
void on_pause_request(void (*handler)(int));
void on_stop_request(void (*handler)(int));
void on_interrupt(void (*handler)(int));
// Ends the process at once, as a crash or a kill would (the fault-injection tests' tool).
[[noreturn]] void kill_self();

}  // namespace lucent::platform
