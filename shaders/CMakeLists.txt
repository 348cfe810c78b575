# Compiles every `name.stage.glsl` into `${build}/shaders/name.stage.spv` at build time, with depfiles
# so that editing an included header rebuilds the shaders that include it.
set(STRANDS_SHADER_OUTPUT_DIR ${CMAKE_BINARY_DIR}/shaders CACHE INTERNAL "")
file(GLOB shader_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.*.glsl)
# Stage files are name.stage.glsl; other .glsl files (simulate_pbd.glsl, ...) are included pieces.

set(spirv_outputs)
# strands_shader(<source> <stem> [defines...]): one SPIR-V module `${stem}.spv`.
function(strands_shader source stem)
  set(output ${STRANDS_SHADER_OUTPUT_DIR}/${stem}.spv)
  add_custom_command(
    OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${STRANDS_SHADER_OUTPUT_DIR}
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.3 --quiet -I${CMAKE_CURRENT_SOURCE_DIR} ${ARGN}
            --depfile ${output}.d -o ${output} ${source}
    DEPENDS ${source}
    DEPFILE ${output}.d
    COMMENT "glslang ${stem}"
    VERBATIM)
  set(spirv_outputs ${spirv_outputs} ${output} PARENT_SCOPE)
endfunction()

foreach(source ${shader_sources})
  get_filename_component(name ${source} NAME)
  string(REGEX REPLACE "\\.glsl$" "" stem ${name})
  strands_shader(${source} ${stem})
endforeach()
# Variants: the same source with a feature compiled in.
strands_shader(${CMAKE_CURRENT_SOURCE_DIR}/simulate.comp.glsl simulate_colliders.comp -DCOLLIDERS=1)
strands_shader(${CMAKE_CURRENT_SOURCE_DIR}/strands_resolve.comp.glsl strands_resolve_single.comp -DSINGLE_SAMPLE=1)
strands_shader(${CMAKE_CURRENT_SOURCE_DIR}/strands_resolve.comp.glsl strands_resolve_headless.comp -DHEADLESS=1)
strands_shader(${CMAKE_CURRENT_SOURCE_DIR}/strands_raster.comp.glsl strands_raster_chunks.comp -DCHUNK_PASS=1)

add_custom_target(strands_shaders ALL DEPENDS ${spirv_outputs})
