find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(graspfind_tests
  test_gradient.cpp
  test_objects.cpp
  test_support_plane.cpp
  test_search.cpp
  test_walk.cpp
  test_spatial_hash.cpp
  test_score.cpp
  test_select.cpp
  test_pipeline.cpp
  test_conditioning.cpp
  test_clearance.cpp
  test_simd.cpp
  test_geometry.cpp
  test_normals.cpp
  test_curved.cpp
  test_poses.cpp
  test_units.cpp
  test_batch.cpp
)
target_link_libraries(graspfind_tests PRIVATE graspfind::core GTest::gtest GTest::gtest_main)
# cpp/src too: the walk is an internal unit of the search, tested on its own.
target_include_directories(graspfind_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/cpp/src)
graspfind_warnings(graspfind_tests)
gtest_discover_tests(graspfind_tests DISCOVERY_TIMEOUT 60)

# File input and output (cpp/io).
target_sources(graspfind_tests PRIVATE test_io.cpp)
target_link_libraries(graspfind_tests PRIVATE graspfind::io)
