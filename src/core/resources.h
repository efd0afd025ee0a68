// Where the shipped files are (protocols/, stimuli/): beside the working directory in a clone,
// else where `cmake --install` (or the .deb) put them, found from the program's own place
// (BIN/../share/lucent) or the configured data directory. Nothing else depends on the path.
#pragma once

#include <filesystem>

namespace lucent {

// `relative` as given when it exists (or is absolute); else the first installed copy of it;
// else `relative` unchanged (so the error names what was asked for).
std::filesystem::path find_resource(const std::filesystem::path& relative);

// The installed data directory that holds protocols/ and stimuli/, if there is one.
std::filesystem::path installed_data_dir();

}  // namespace lucent
