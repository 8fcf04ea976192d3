cmake_minimum_required(VERSION 3.25)
project(navmark VERSION 0.1.0 LANGUAGES CXX)

# One build for server, onboard client, tools, tests and benchmarks; with NAVMARK_ONBOARD_ONLY
# only the aircraft side (docs/architecture.md).
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(NAVMARK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(NAVMARK_BUILD_TESTS "Build the test suite" ON)
option(NAVMARK_BUILD_BENCHMARKS "Build the benchmarks (not part of the test suite)" ON)
option(NAVMARK_WERROR "Treat warnings as errors" OFF)
option(NAVMARK_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; scripts/fuzz.sh)" OFF)
option(NAVMARK_ONBOARD_ONLY
  "Build only the aircraft side (common, features, flight, client, navmark-onboard and their \
tests) without looking for GDAL, PROJ or PostgreSQL" OFF)

# ccache, where it is installed, with paths taken relative to the checkout and the build folder
# left out of the hash: build/ and build-onboard/ share the aircraft side's objects, and a fresh
# clone elsewhere on the same machine rebuilds from the cache (docs/development.md: CI's stages).
option(NAVMARK_CCACHE "Compile through ccache when it is installed" ON)
if(NAVMARK_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(NAVMARK_CCACHE_PROGRAM ccache)
  if(NAVMARK_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR}
      CCACHE_NOHASHDIR=true ${NAVMARK_CCACHE_PROGRAM})
  endif()
endif()
# Line tables only (-g1: file, line and function, no variables) in place of full debug info:
# enough for sanitizer reports, backtraces and profiles, and about 30 % less compile time at
# -O2 (scripts/build.sh sets it for its release and sanitizer builds; a debugger wants Debug).
option(NAVMARK_LINE_TABLES_ONLY "Emit line tables (-g1) instead of full debug info (-g)" OFF)
if(NAVMARK_LINE_TABLES_ONLY)
  foreach(config RELWITHDEBINFO DEBUG)
    string(REGEX REPLACE "(^| )-g( |$)" "\\1-g1\\2" CMAKE_CXX_FLAGS_${config}
      "${CMAKE_CXX_FLAGS_${config}}")
  endforeach()
endif()

add_compile_options(-Wall -Wextra)
if(NAVMARK_WERROR)
  add_compile_options(-Werror)
endif()
if(NAVMARK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(NAVMARK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "NAVMARK_FUZZ needs clang (libFuzzer): configure with "
      "-DCMAKE_CXX_COMPILER=clang++-14, or run scripts/fuzz.sh")
  endif()
  # Everything instrumented for coverage and checked by ASan + UBSan; only the fuzz targets
  # link libFuzzer's main. Long campaigns of allocation-heavy targets may drop ASan
  # (NAVMARK_FUZZ_SANITIZERS=undefined): its allocator bookkeeping is most of their time.
  set(NAVMARK_FUZZ_SANITIZERS "address,undefined" CACHE STRING
    "Sanitizers of the fuzz build: address,undefined (default) or undefined")
  add_compile_options(-fsanitize=fuzzer-no-link,${NAVMARK_FUZZ_SANITIZERS} -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=${NAVMARK_FUZZ_SANITIZERS})
endif()

# navmark_optimize_when_sanitized(TARGET): -O1 for a library of per-pixel and least-squares
# loops (Eigen, Ceres' Jets) in the sanitizer build, whose -O0 made them 10-100x slower than in
# release (a calibration of the e2e test: 78 s). ASan and UBSan check as much at -O1 (ASan's own
# advice); the rest of that build stays at -O0, which compiles faster than it would run.
function(navmark_optimize_when_sanitized target)
  if(NAVMARK_SANITIZE)
    target_compile_options(${target} PRIVATE -O1)
  endif()
endfunction()

# The aircraft side's dependencies.
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc features2d imgcodecs calib3d videoio)
find_package(Ceres REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC REQUIRED CONFIG)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)
find_package(GeographicLib REQUIRED)
# The ground side's.
if(NOT NAVMARK_ONBOARD_ONLY)
  find_package(GDAL REQUIRED)
  find_package(PROJ REQUIRED CONFIG)
  find_package(PostgreSQL REQUIRED)
  find_package(OpenSSL REQUIRED)
endif()

add_subdirectory(proto)
add_subdirectory(common)
add_subdirectory(features)
add_subdirectory(flight)
add_subdirectory(client)
if(NOT NAVMARK_ONBOARD_ONLY)
  add_subdirectory(digest)
  add_subdirectory(geodata)
  add_subdirectory(calib)
  add_subdirectory(server)
  add_subdirectory(sim)
  add_subdirectory(eval)
  add_subdirectory(plan)
endif()
add_subdirectory(cli)

if(NAVMARK_FUZZ AND NOT NAVMARK_ONBOARD_ONLY)
  add_subdirectory(fuzz)
endif()
if(NAVMARK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(NAVMARK_BUILD_BENCHMARKS AND NOT NAVMARK_ONBOARD_ONLY)
  add_subdirectory(bench)
endif()
