#include "core/atomic_file.h"
#include "core/platform.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <system_error>


namespace lucent {

std::filesystem::path partial_path(const std::filesystem::path& target) {
  // Built with append: GCC 12 warns falsely (-Wrestrict) on `"." + std::string`.
  std::string name(".");
  name.append(target.stem().string()).append(".partial-").append(std::to_string(platform::process_id()));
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
    const int sync_err = platform::sync_file(f) ? 0 : -1;
    const int close_err = std::fclose(f);
    if (n != text.size() || flush_err || sync_err || close_err)
      return Error::runtime(target.string() + ": write failed (" + std::strerror(errno) +
                            "; is the disk full?)");
    return {};
  });
}

Result<StagedFiles> StagedFiles::begin(const std::filesystem::path& dir) {
  if (Status s = ensure_directory(dir); !s) return s.error();
  StagedFiles f;
  f.dir_ = dir;
  f.staging_ = dir / (".staging-" + std::to_string(platform::process_id()));
  std::error_code ec;
  std::filesystem::remove_all(f.staging_, ec);
  std::filesystem::create_directory(f.staging_, ec);
  if (ec) return Error::runtime(f.staging_.string() + ": cannot create folder (" + ec.message() + ")");
  return f;
}

StagedFiles::StagedFiles(StagedFiles&& o) noexcept
    : dir_(std::move(o.dir_)), staging_(std::move(o.staging_)), names_(std::move(o.names_)) {
  o.staging_.clear();
}

std::filesystem::path StagedFiles::add(const std::string& name) {
  names_.push_back(name);
  return staging_ / name;
}

Status StagedFiles::commit() {
  for (const std::string& name : names_) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(staging_ / name, ec)) return Error::runtime((dir_ / name).string() + ": was not written");
  }
  for (const std::string& name : names_) {
    std::error_code ec;
    std::filesystem::rename(staging_ / name, dir_ / name, ec);
    if (ec)
      return Error::runtime((dir_ / name).string() + ": cannot move the finished file into place (" + ec.message() + ")");
  }
  names_.clear();
  return {};
}

StagedFiles::~StagedFiles() {
  if (staging_.empty()) return;
  std::error_code ec;
  std::filesystem::remove_all(staging_, ec);
}

Status ensure_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Error::runtime(dir.string() + ": cannot create folder (" + ec.message() + ")");
  return {};
}

Result<StagedFolder> StagedFolder::begin(const std::filesystem::path& target, bool overwrite) {
  std::error_code ec;
  if (std::filesystem::exists(target, ec) && !overwrite)
    return Error::bad_input(target.string() + ": already exists; choose another output or allow replacing it").with_setting("overwrite");
  if (std::filesystem::exists(target, ec) && !std::filesystem::is_directory(target, ec))
    return Error::bad_input(target.string() + ": exists and is not a folder");
  const std::filesystem::path parent = target.parent_path().empty() ? "." : target.parent_path();
  if (Status s = ensure_directory(parent); !s) return s.error();
  StagedFolder f;
  f.target_ = target;
  f.overwrite_ = overwrite;
  std::string name(".");
  name.append(target.filename().string()).append(".partial-").append(std::to_string(platform::process_id()));
  f.staging_ = parent / name;
  std::filesystem::remove_all(f.staging_, ec);
  std::filesystem::create_directory(f.staging_, ec);
  if (ec) return Error::runtime(f.staging_.string() + ": cannot create folder (" + ec.message() + ")");
  return f;
}

StagedFolder::StagedFolder(StagedFolder&& o) noexcept
    : target_(std::move(o.target_)), staging_(std::move(o.staging_)), overwrite_(o.overwrite_), done_(o.done_) {
  o.done_ = true;
}

StagedFolder::~StagedFolder() {
  if (done_) return;
  std::error_code ec;
  std::filesystem::remove_all(staging_, ec);
}

Error StagedFolder::named(Error e) const {
  const std::string from = staging_.string(), to = target_.string();
  for (size_t at = e.message.find(from); at != std::string::npos; at = e.message.find(from, at + to.size()))
    e.message.replace(at, from.size(), to);
  return e;
}

Status StagedFolder::commit() {
  std::error_code ec;
  std::filesystem::path old;
  if (std::filesystem::exists(target_, ec)) {
    if (!overwrite_) return Error::bad_input(target_.string() + ": appeared while it was being written; not replaced");
    std::string name(".");
    name.append(target_.filename().string()).append(".old-").append(std::to_string(platform::process_id()));
    old = target_.parent_path() / name;
    std::filesystem::remove_all(old, ec);
    std::filesystem::rename(target_, old, ec);
    if (ec) return Error::runtime(target_.string() + ": cannot move the previous folder aside (" + ec.message() + ")");
  }
  std::filesystem::rename(staging_, target_, ec);
  if (ec) {
    std::error_code ec2;
    if (!old.empty()) std::filesystem::rename(old, target_, ec2);  // put the previous one back
    return Error::runtime(target_.string() + ": cannot move the finished folder into place (" + ec.message() + ")");
  }
  done_ = true;
  if (!old.empty()) std::filesystem::remove_all(old, ec);
  return {};
}

}  // namespace lucent
