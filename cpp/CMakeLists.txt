add_library(graspfind_core STATIC
  src/types.cpp
  src/gradient.cpp
  src/geometry.cpp
  src/conditioning.cpp
  src/support_plane.cpp
  src/color.cpp
  src/objects.cpp
  src/normals.cpp
  src/on_object.cpp
  src/search.cpp
  src/clearance.cpp
  src/walk.cpp
  src/spatial_hash.cpp
  src/score.cpp
  src/select.cpp
  src/pipeline.cpp
  src/batch.cpp
  src/units.cpp
  src/simd.cpp
)
# The AVX2 kernels beside their scalar references: compiled with -mavx2 where the processor
# family has it, and run only where avx2_enabled() (cpu.hpp, simd.hpp) says the machine does.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(GRASPFIND_AVX2_KERNELS
    src/kernels/gradient_avx2.cpp src/kernels/holes_avx2.cpp src/kernels/normals_avx2.cpp src/kernels/score_avx2.cpp
    src/kernels/smoothing_avx2.cpp src/kernels/walk_avx2.cpp)
  target_sources(graspfind_core PRIVATE ${GRASPFIND_AVX2_KERNELS})
  set_source_files_properties(${GRASPFIND_AVX2_KERNELS} PROPERTIES COMPILE_OPTIONS -mavx2)
endif()
# The frame conditioning's whole-image loops (hole marking, blending) vectorise only where the
# compiler may assume that a float comparison does not trap: the core never enables FP traps.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(src/conditioning.cpp src/pipeline.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
endif()
add_library(graspfind::core ALIAS graspfind_core)
target_include_directories(graspfind_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(graspfind_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(graspfind_core PUBLIC Eigen3::Eigen ${OpenCV_LIBS})
graspfind_warnings(graspfind_core)

# The core links nothing below: io, the CLI and the bindings depend on it, never the reverse.
add_subdirectory(io)
if(GRASPFIND_BUILD_CLI)
  add_subdirectory(cli)
endif()
if(GRASPFIND_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()
