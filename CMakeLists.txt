cmake_minimum_required(VERSION 3.25)
project(lucent VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(LUCENT_ENABLE_ASAN "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LUCENT_WERROR "Treat warnings in Lucent's own code as errors" ON)
option(LUCENT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(LUCENT_BUILD_BENCH "Build the Google Benchmark programs" ON)
# libFuzzer targets (tests/fuzz/, clang only): Lucent's code gets -fsanitize=fuzzer-no-link with
# ASan and UBSan; scripts/fuzz.sh TARGET SECONDS builds the `fuzz` preset and runs one.
option(LUCENT_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

# Flags live in INTERFACE targets so that only Lucent's own code gets them.
add_library(lucent_warnings INTERFACE)
target_compile_options(lucent_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual
  # GCC 12 reports "accessing 9223372036854775810 bytes" for `"x" + std::string` at -O2 (GCC bug
  # 105329): a false positive in libstdc++, not in Lucent.
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
  $<$<BOOL:${LUCENT_WERROR}>:-Werror>)

add_library(lucent_sanitizers INTERFACE)
if(LUCENT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "LUCENT_FUZZ needs clang (the fuzz preset sets it): libFuzzer is part of clang")
  endif()
  target_compile_options(lucent_sanitizers INTERFACE -fsanitize=fuzzer-no-link,address,undefined
    -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(lucent_sanitizers INTERFACE -fsanitize=address,undefined)
elseif(LUCENT_ENABLE_ASAN)
  target_compile_options(lucent_sanitizers INTERFACE -fsanitize=address,undefined
    -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(lucent_sanitizers INTERFACE -fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(glfw3 3.3 REQUIRED)
find_package(glm REQUIRED)
# OpenImageIO through pkg-config: Debian's CMake package for it names OpenCV's headers and
# OIIO's command-line tools, and refuses to configure without both.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
# lib3MF's pkg-config file asks for -lzip -lz, which only a static link needs (and libzip has no
# -dev package installed for it): the shared library and its header folder are all Lucent uses.
find_library(LIB3MF_LIBRARY 3MF REQUIRED)
find_path(LIB3MF_INCLUDE_DIR Model/COM/NMR_DLLInterfaces.h PATH_SUFFIXES lib3mf REQUIRED)
find_package(assimp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(embree 3 REQUIRED)
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)
find_path(STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)
find_library(STB_LIBRARY stb REQUIRED)

# The test data lives beside the project, never inside it; tests skip without it (CI requires it).
set(LUCENT_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
  "Folder with the shared test meshes and environment maps")

include(GNUInstallDirs)
set(LUCENT_INSTALL_DATADIR "${CMAKE_INSTALL_FULL_DATADIR}/lucent")

add_subdirectory(src)

# Install: the program, the shipped protocols and stimulus sets (found from any directory through
# core/resources.h), the documents; and a .deb of it (cpack -G DEB in the build folder).
install(DIRECTORY protocols/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lucent/protocols)
install(DIRECTORY stimuli/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lucent/stimuli PATTERN "build" EXCLUDE)
install(FILES README.md LICENSE CITATION.cff THIRD_PARTY_NOTICES.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_NAME "lucent")
set(CPACK_PACKAGE_VENDOR "Lucent")
set(CPACK_PACKAGE_CONTACT "Lucent developers <lucent@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Workbench for perceived translucency: stimuli, print textures, sessions")
set(CPACK_PACKAGE_DESCRIPTION "Renders stimuli with the contrast-reversing translucency shader and a volumetric path tracer, bakes print textures (AO, Eq. 2), exports textured meshes for full-colour 3D printers, and runs psychophysics sessions stored in SQLite.")
set(CPACK_DEBIAN_PACKAGE_SECTION "science")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# Run-time needs beyond the linked libraries: Mesa's EGL/GL for offscreen rendering; Blender's
# OpenColorIO configuration for --view-transform filmic.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libegl1, libgl1-mesa-dri")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "blender-data, xvfb")
set(CPACK_STRIP_FILES ON)
include(CPack)

if(LUCENT_FUZZ)
  add_subdirectory(tests/fuzz)  # the fuzz targets alone; the suite runs their inputs in other builds
elseif(LUCENT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LUCENT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
