// Outputs appear whole or not at all: write beside the target, then rename over it.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/result.h"

namespace lucent {

// The temporary name used for `target` while it is being written: same folder (so the rename
// is atomic), same extension (so format-by-extension writers still work), hidden.
std::filesystem::path partial_path(const std::filesystem::path& target);

// Calls write(tmp) and renames tmp onto target when it succeeded; removes tmp otherwise.
Status write_atomically(const std::filesystem::path& target,
                        const std::function<Status(const std::filesystem::path& tmp)>& write);

Status write_text_file(const std::filesystem::path& target, const std::string& text);

// Creates a folder and its parents; the message names the folder when it cannot.
Status ensure_directory(const std::filesystem::path& dir);

// Files that appear in an existing folder together or not at all: each is written under its own
// name into a hidden staging folder inside it (so that messages still name "ao.png"), and
// commit() moves them all into place once all are whole. The staging folder goes with the set.
class StagedFiles {
 public:
  static Result<StagedFiles> begin(const std::filesystem::path& dir);
  StagedFiles(StagedFiles&& o) noexcept;
  StagedFiles& operator=(StagedFiles&&) = delete;
  ~StagedFiles();
  std::filesystem::path add(const std::string& name);  // write the file `name` here
  Status commit();

 private:
  StagedFiles() = default;
  std::filesystem::path dir_, staging_;
  std::vector<std::string> names_;
};

// A folder that appears whole or not at all: its files are written into a hidden sibling, and
// commit() renames that onto the target. An existing target is refused unless `overwrite`, and
// then replaced only once the new one is complete. An uncommitted folder is removed.
class StagedFolder {
 public:
  static Result<StagedFolder> begin(const std::filesystem::path& target, bool overwrite);
  StagedFolder(StagedFolder&& o) noexcept;
  StagedFolder& operator=(StagedFolder&&) = delete;
  ~StagedFolder();
  const std::filesystem::path& dir() const { return staging_; }    // write here
  const std::filesystem::path& target() const { return target_; }
  Status commit();
  // `e` with the staging folder's name replaced by the target's: a message about a file being
  // written names the place it was going to.
  Error named(Error e) const;

 private:
  StagedFolder() = default;
  std::filesystem::path target_, staging_;
  bool overwrite_ = false, done_ = false;
};

}  // namespace lucent
