cmake_minimum_required(VERSION 3.18)
project(graspfind VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRASPFIND_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GRASPFIND_BUILD_PYTHON "Build the graspfind_cpp extension module" OFF)
option(GRASPFIND_BUILD_CLI "Build the graspfind_cli binary" ON)
option(GRASPFIND_BUILD_BENCHMARKS "Build the C++ benchmarks" OFF)
option(GRASPFIND_BUILD_FUZZERS "Build the libFuzzer targets (clang only)" OFF)
set(GRASPFIND_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)

# Warnings for our own targets only: Debian's headers are included as system headers.
function(graspfind_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wconversion -Werror)
endfunction()

if(GRASPFIND_SANITIZE)
  add_compile_options(-fsanitize=${GRASPFIND_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${GRASPFIND_SANITIZE})
endif()

add_subdirectory(cpp)

if(GRASPFIND_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
if(GRASPFIND_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
