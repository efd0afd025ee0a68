// SHA-256 (OpenSSL), for the hashes people see and check with `sha256sum`: the protocol hash
// stored with every session, the stimulus set's stage keys and its files in manifest.json.
// Change detection inside the program (hash tables, seeds) uses FNV-1a (core/hash.h).
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>

#include "core/result.h"

namespace lucent {

// Streaming SHA-256: add bytes in any pieces, hex() gives the 64 lowercase hex digits of all of
// them (and may be called more than once).
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256& other);  // the digest so far, to go on from separately
  Sha256& operator=(const Sha256& other);
  Sha256(Sha256&&) noexcept;
  Sha256& operator=(Sha256&&) noexcept;
  Sha256& add(const void* data, size_t n);
  Sha256& add(const std::string& s) { return add(s.data(), s.size()); }
  std::string hex() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

inline std::string sha256_hex(const std::string& text) { return Sha256().add(text).hex(); }

// The SHA-256 of a file's bytes, as `sha256sum FILE` prints it.
Result<std::string> sha256_file(const std::filesystem::path& p);

}  // namespace lucent
