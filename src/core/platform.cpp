// The POSIX (Linux) implementation of core/platform.h.
#include "core/platform.h"

#include <sys/resource.h>
#include <sys/statvfs.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <fstream>

namespace lucent::platform {

std::filesystem::path executable_path() {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : p;
}

long process_id() { return long(::getpid()); }

std::optional<double> free_disk_bytes(const std::filesystem::path& dir) {
  struct statvfs fs {};
  if (::statvfs(dir.c_str(), &fs) != 0) return std::nullopt;
  return double(fs.f_bavail) * double(fs.f_frsize);
}

bool sync_file(std::FILE* f) { return std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0; }

uint64_t available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key, unit;
  uint64_t kib = 0;
  while (in >> key >> kib >> unit)
    if (key == "MemAvailable:") return kib * 1024;
  return 0;
}

double process_cpu_seconds() {
  rusage ru{};
  ::getrusage(RUSAGE_SELF, &ru);
  auto secs = [](const timeval& t) { return double(t.tv_sec) + 1e-6 * double(t.tv_usec); };
  return secs(ru.ru_utime) + secs(ru.ru_stime);
}

void lower_thread_priority(int nice) {
  ::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), nice);
}

bool stderr_is_terminal() { return ::isatty(STDERR_FILENO) != 0; }

Child spawn(const std::vector<std::string>& argv_in) {
  std::vector<std::string> a = argv_in;
  std::vector<char*> argv;
  for (std::string& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return Child{long(pid)};
}

void request_pause(const Child& c) {
  if (c.running()) ::kill(pid_t(c.id), SIGUSR1);
}
void request_stop(const Child& c) {
  if (c.running()) ::kill(pid_t(c.id), SIGTERM);
}

std::optional<int> poll_exit(Child& c) {
  if (!c.running()) return std::nullopt;
  int st = 0;
  if (::waitpid(pid_t(c.id), &st, WNOHANG) != pid_t(c.id)) return std::nullopt;
  c.id = -1;
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

void on_pause_request(void (*handler)(int)) { std::signal(SIGUSR1, handler); }
void on_stop_request(void (*handler)(int)) { std::signal(SIGTERM, handler); }
void on_interrupt(void (*handler)(int)) {
  std::signal(SIGINT, handler);
  std::signal(SIGTERM, handler);
}

void kill_self() {
  std::raise(SIGKILL);
  ::_exit(137);
}

}  // namespace lucent::platform
