#include "core/resources.h"

#include "core/platform.h"
#include "core/version.h"

namespace lucent {

std::filesystem::path installed_data_dir() {
  std::error_code ec;
  const std::filesystem::path exe = platform::executable_path();
  if (!exe.empty()) {
    const std::filesystem::path beside = exe.parent_path().parent_path() / "share" / "lucent";
    if (std::filesystem::is_directory(beside / "protocols", ec)) return beside;
  }
  const std::filesystem::path configured = kInstallDataDir;
  if (std::filesystem::is_directory(configured / "protocols", ec)) return configured;
  return {};
}

std::filesystem::path find_resource(const std::filesystem::path& relative) {
  std::error_code ec;
  if (relative.is_absolute() || std::filesystem::exists(relative, ec)) return relative;
  const std::filesystem::path dir = installed_data_dir();
  if (!dir.empty() && std::filesystem::exists(dir / relative, ec)) return dir / relative;
  return relative;
}

}  // namespace lucent
