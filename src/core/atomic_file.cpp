#include "core/atomic_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <system_error>

#include <unistd.h>

namespace lucent {

std::filesystem::path partial_path(const std::filesystem::path& target) {
  // Built with append: GCC 12 warns falsely (-Wrestrict) on `"." + std::string`.
  std::string name(".");
  name.append(target.stem().string()).append(".partial-").append(std::to_string(::getpid()));
  name.append(target.extension().string());
  return target.parent_path() / name;
}

Status write_atomically(const std::filesystem::path& target,
                        const std::function<Status(const std::filesystem::path& tmp)>& write) {
  const std::filesystem::path tmp = partial_path(target);
  std::error_code ec;
  Status s = write(tmp);
  if (!s) {
    std::filesystem::remove(tmp, ec);
    return s;
  }
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return Error::runtime(target.string() + ": cannot move the finished file into place (" + ec.message() + ")");
  }
  return {};
}

Status write_text_file(const std::filesystem::path& target, const std::string& text) {
  return write_atomically(target, [&](const std::filesystem::path& tmp) -> Status {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) return Error::runtime(target.string() + ": cannot create (" + std::strerror(errno) + ")");
    const size_t n = std::fwrite(text.data(), 1, text.size(), f);
    const int flush_err = std::fflush(f);
    const int sync_err = ::fsync(::fileno(f));
    const int close_err = std::fclose(f);
    if (n != text.size() || flush_err || sync_err || close_err)
      return Error::runtime(target.string() + ": write failed (" + std::strerror(errno) +
                            "; is the disk full?)");
    return {};
  });
}

Status ensure_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Error::runtime(dir.string() + ": cannot create folder (" + ec.message() + ")");
  return {};
}

}  // namespace lucent
