# The `strands` executable. Everything but main() is a library the tests link too.
add_library(strands_app STATIC app.cpp cli.cpp commands.cpp view.cpp host.cpp stats.cpp study.cpp sweep.cpp plot.cpp font.cpp)
target_include_directories(strands_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(strands_app PUBLIC strands_hair glfw nlohmann_json::nlohmann_json)

add_executable(strands main.cpp)
target_link_libraries(strands PRIVATE strands_app)
