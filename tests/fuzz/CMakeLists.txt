# libFuzzer targets for graspfind (issue 5), a standalone project so it needs no change to the
# top-level CMakeLists.txt:
#   CC=clang CXX=clang++ cmake -S tests/fuzz -B build/fuzz -G Ninja -DGRASPFIND_BUILD_FUZZERS=ON
#   cmake --build build/fuzz
# The core and graspfind_io are built as a subproject with coverage
# instrumentation (fuzzer-no-link) and ASan + UBSan; the targets link libFuzzer's main.
cmake_minimum_required(VERSION 3.18)
project(graspfind_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "tests/fuzz needs clang (libFuzzer): configure with CC=clang CXX=clang++")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# The subproject's options: no tests, no Python, no CLI binary. Its GRASPFIND_SANITIZE applies to
# the core's and io's directories.
set(GRASPFIND_BUILD_FUZZERS ON CACHE BOOL "Build the libFuzzer targets" FORCE)
set(GRASPFIND_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(GRASPFIND_BUILD_PYTHON OFF CACHE BOOL "" FORCE)
set(GRASPFIND_BUILD_CLI OFF CACHE BOOL "" FORCE)
set(GRASPFIND_BUILD_BENCHMARKS OFF CACHE BOOL "" FORCE)
set(GRASPFIND_SANITIZE "fuzzer-no-link,address,undefined" CACHE STRING "Sanitizers for the core" FORCE)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../.. graspfind)

function(graspfind_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
                                         -fno-omit-frame-pointer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${ARGN})
  graspfind_warnings(${name})
endfunction()

graspfind_fuzzer(fuzz_find_grasp graspfind::core)

# The .npy, JSON and image-header readers live in the graspfind_io library (cpp/io).
graspfind_fuzzer(fuzz_npy graspfind::io)
graspfind_fuzzer(fuzz_json graspfind::io)
graspfind_fuzzer(fuzz_image_header graspfind::io)
