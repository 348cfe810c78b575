# engine/vk knows Vulkan and nothing of hair; engine/hair knows hair and uses engine/vk.
add_library(strands_vk STATIC
  vk/check.cpp vk/context.cpp vk/resources.cpp vk/pipeline.cpp vk/timestamps.cpp
  vk/image_file.cpp vk/swapchain.cpp)
target_include_directories(strands_vk PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(strands_vk PUBLIC Vulkan::Vulkan glm::glm PkgConfig::STB)
target_compile_definitions(strands_vk PRIVATE STRANDS_SHADER_DIR="${STRANDS_SHADER_OUTPUT_DIR}")
add_dependencies(strands_vk strands_shaders)

add_library(strands_hair STATIC
  hair/scene.cpp hair/strands.cpp hair/reference.cpp hair/simulation.cpp hair/textures.cpp
  hair/renderer.cpp hair/strand_files.cpp hair/mesh.cpp hair/assets.cpp hair/plan.cpp hair/scene_file.cpp
  hair/pendulum_ode.cpp hair/xpbd_reference.cpp hair/metrics.cpp)
target_include_directories(strands_hair PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/shaders)
target_link_libraries(strands_hair PUBLIC strands_vk nlohmann_json::nlohmann_json Threads::Threads Boost::headers)
