# graspfind_io: file input and JSON for the CLI (and its tests); graspfind_cli: the binary.
find_package(nlohmann_json 3 REQUIRED)

add_library(graspfind_io STATIC io.cpp)
target_include_directories(graspfind_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(graspfind_io PUBLIC graspfind::core nlohmann_json::nlohmann_json ${OpenCV_LIBS})
graspfind_warnings(graspfind_io)

if(GRASPFIND_BUILD_CLI)
  find_package(CLI11 CONFIG REQUIRED)
  add_executable(graspfind_cli main.cpp)
  target_link_libraries(graspfind_cli PRIVATE graspfind_io CLI11::CLI11)
  graspfind_warnings(graspfind_cli)

  if(DEFINED SKBUILD_SCRIPTS_DIR)
    install(TARGETS graspfind_cli DESTINATION ${SKBUILD_SCRIPTS_DIR})
  else()
    install(TARGETS graspfind_cli)
  endif()
endif()
