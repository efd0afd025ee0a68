// Shared by the import tests: a refusal names the file and the element, and exits 2.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "io/mesh_import.h"

namespace lucent::test {

inline void expect_import_refused(const std::filesystem::path& file, const std::string& fragment) {
  Result<ImportedMesh> r = import_mesh(file);
  ASSERT_FALSE(r.ok()) << file;
  EXPECT_EQ(r.error().exit_code(), 2);
  EXPECT_NE(r.error().message.find(file.string()), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find(fragment), std::string::npos) << r.error().message;
}

}  // namespace lucent::test
