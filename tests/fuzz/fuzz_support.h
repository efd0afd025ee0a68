// Shared by the fuzz targets: Lucent's readers take paths, libFuzzer hands bytes, so each input is
// written to a file of the format's extension in a folder of this process's own.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace lucent::fuzz {

inline std::filesystem::path input_file(const uint8_t* data, size_t size, const std::string& ext) {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d = std::filesystem::temp_directory_path() / ("lucent-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {  // the folder goes with the process (libFuzzer and the replay both exit())
      std::error_code ec;
      std::filesystem::remove_all(std::filesystem::temp_directory_path() / ("lucent-fuzz-" + std::to_string(::getpid())), ec);
    });
    return d;
  }();
  const std::filesystem::path p = dir / ("input" + ext);
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), std::streamsize(size));
  return p;
}

// One of `n` choices from the input's first byte (the rest is the file); false when it is empty.
inline bool pick(const uint8_t*& data, size_t& size, int n, int& choice) {
  if (size == 0) return false;
  choice = data[0] % n;
  ++data;
  --size;
  return true;
}

}  // namespace lucent::fuzz
