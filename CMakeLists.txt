cmake_minimum_required(VERSION 3.20)
project(beamshaft VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BEAMSHAFT_NATIVE "Compile with -march=native (not portable)" OFF)
option(BEAMSHAFT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer, warnings as errors" OFF)
option(BEAMSHAFT_WERROR "Treat warnings as errors" OFF)
option(BEAMSHAFT_FUZZ "Build libFuzzer targets (needs clang)" OFF)
# The Python module (python/): built when nanobind is found for the venv's
# Python; BEAMSHAFT_PYTHON_ONLY (pip install ., pyproject.toml) leaves out the
# tests and benchmarks and requires the module.
option(BEAMSHAFT_PYTHON "Build the Python module beamshaft._core if nanobind is available" ON)
option(BEAMSHAFT_PYTHON_ONLY "Configure for the Python package only (no tests, benchmarks)" OFF)
if(BEAMSHAFT_PYTHON AND NOT DEFINED Python_EXECUTABLE AND EXISTS ${CMAKE_SOURCE_DIR}/.venv/bin/python)
  set(Python_EXECUTABLE ${CMAKE_SOURCE_DIR}/.venv/bin/python)
endif()

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)
if(BEAMSHAFT_NATIVE)
  add_compile_options(-march=native)
endif()
if(BEAMSHAFT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # GCC 12 reports a known false positive inside std::regex/std::function
  # (pulled in by Catch2) under ASan at -O2.
  add_compile_options(-Wno-maybe-uninitialized)
  set(BEAMSHAFT_WERROR ON)
endif()
if(BEAMSHAFT_FUZZ)
  # Coverage for libFuzzer in every library; the fuzz mains add -fsanitize=fuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(BEAMSHAFT_WERROR)
  add_compile_options(-Werror)
endif()

find_package(embree 3 REQUIRED)
find_package(OpenEXR 3 REQUIRED)
find_package(PNG REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(tinyobjloader REQUIRED)
# Catch2 2.x (Debian's catch2 package up to bookworm): the tests use the v2
# single header; a v3 install is refused here rather than failing to compile.
if(NOT BEAMSHAFT_PYTHON_ONLY)
  find_package(Catch2 2 REQUIRED)
endif()

# Code version: recorded in every output and in the reference cache keys.
execute_process(COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE BEAMSHAFT_GIT
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT BEAMSHAFT_GIT)
  set(BEAMSHAFT_GIT "unknown")
endif()
configure_file(core/version.h.in ${CMAKE_BINARY_DIR}/generated/beamshaft/version.h @ONLY)

add_subdirectory(core)
add_subdirectory(pathtracer)
add_subdirectory(photon_count)
add_subdirectory(narrowbeam)
add_subdirectory(compare)
# Not in the sanitizer or fuzzing builds: an instrumented module cannot be
# loaded by an uninstrumented interpreter (tests/python then skip it).
if(BEAMSHAFT_PYTHON_ONLY OR (BEAMSHAFT_PYTHON AND NOT BEAMSHAFT_SANITIZE AND NOT BEAMSHAFT_FUZZ))
  add_subdirectory(python)
endif()
if(NOT BEAMSHAFT_PYTHON_ONLY)
  add_subdirectory(bench)
  enable_testing()
  add_subdirectory(tests)
endif()
