cmake_minimum_required(VERSION 3.20)
project(quadremesh VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra)
# CGAL's headers warn under -Wextra in ways we cannot fix; keep our own code warning-clean.
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
# Programs land in build/ itself (build/nsymfield, build/quadremesh).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Sanitizer build (tools/test.sh builds the input paths' tests this way in build-asan/): -O1 with
# line tables, whatever the build type, and every report fatal. GCC's -Wmaybe-uninitialized gives
# false positives on instrumented libstdc++ code, so it is off here.
option(QR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(QR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -O1 -g1
                      -Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenMesh REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Catch2 2 REQUIRED)
find_package(Threads REQUIRED)

# CHOLMOD through Eigen's CholmodSupport.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)
add_library(cholmod_support INTERFACE)
target_include_directories(cholmod_support SYSTEM INTERFACE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(cholmod_support INTERFACE ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY} Eigen3::Eigen)

# Debian's OpenSubdiv CMake package names static libraries it does not ship: link osdCPU directly.
find_library(OSDCPU_LIBRARY osdCPU REQUIRED)
find_path(OPENSUBDIV_INCLUDE_DIR opensubdiv/far/topologyRefiner.h REQUIRED)
add_library(opensubdiv_cpu INTERFACE)
target_include_directories(opensubdiv_cpu SYSTEM INTERFACE ${OPENSUBDIV_INCLUDE_DIR})
target_link_libraries(opensubdiv_cpu INTERFACE ${OSDCPU_LIBRARY})

enable_testing()
add_subdirectory(field)
add_subdirectory(param)
add_subdirectory(remesh)
add_subdirectory(tools)
add_subdirectory(tests)
# The libFuzzer targets driven by tools/fuzz/replay.cpp instead (seeds, then fixed-seed mutations
# for a bounded time), so that the sanitizer build fuzzes without clang.
if(QR_SANITIZE)
  foreach(target fuzz_load_mesh fuzz_constraints)
    add_executable(replay_${target} tools/fuzz/replay.cpp tools/fuzz/${target}.cpp)
    target_link_libraries(replay_${target} PRIVATE qr_field)
  endforeach()
endif()
