# GoogleTest suite, run by ctest. GPU tests run on whatever device the loader offers (lavapipe in
# CI) with validation and synchronization validation on; any validation message fails them.
add_executable(strands_tests
  support.cpp reference_test.cpp gpu_test.cpp render_test.cpp cli_test.cpp loader_test.cpp scene_test.cpp
  reference_solvers_test.cpp plot_test.cpp stability_test.cpp)
target_link_libraries(strands_tests PRIVATE strands_app GTest::gtest_main)
target_compile_definitions(strands_tests PRIVATE
  STRANDS_EXECUTABLE="$<TARGET_FILE:strands>"
  STRANDS_REFERENCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/reference"
  STRANDS_SCENE_DIR="${CMAKE_SOURCE_DIR}/samples/strands/scenes"
  STRANDS_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}")
add_dependencies(strands_tests strands)

include(GoogleTest)
gtest_discover_tests(strands_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
add_subdirectory(fuzz)
