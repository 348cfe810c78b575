# libFuzzer targets for the asset parsers: fuzz_tfx (parseTfx), fuzz_hair (parseHair) and fuzz_gltf
# (parseGltf, then sampleSurface on what loads). The main build uses g++, so these are compiled
# directly with clang++ and -fsanitize=fuzzer,address,undefined (UB aborts, so it counts as a
# crash). ctest runs each one briefly from the seed corpus in corpus/<format>/ (tiny valid files);
# the inputs it finds go to the build tree, never into the source tree, and a crash fails the test
# and leaves the input as <build>/tests/fuzz/<format>-crash-* (or -timeout-*, -oom-*).
#
# A longer developer run, from the repository root with the build in build/, keeping what it finds:
#   build/tests/fuzz/fuzz_tfx -max_total_time=600 build/tests/fuzz/found-tfx tests/fuzz/corpus/tfx
#   build/tests/fuzz/fuzz_hair -max_total_time=600 build/tests/fuzz/found-hair tests/fuzz/corpus/hair
#   build/tests/fuzz/fuzz_gltf -max_total_time=600 -dict=tests/fuzz/gltf.dict build/tests/fuzz/found-gltf tests/fuzz/corpus/gltf
# Add -jobs=N -workers=N for more cores; rerun a crash with build/tests/fuzz/fuzz_tfx <crash file>.
#
# Needs Debian's clang (clang++ 14) and its sanitizer and libFuzzer runtimes (libclang-rt-14-dev).

find_program(STRANDS_CLANGXX NAMES clang++ clang++-14)
if(NOT STRANDS_CLANGXX)
  message(STATUS "Fuzzers skipped: clang++ not found (on Debian: apt-get install clang libclang-rt-14-dev)")
  return()
endif()

set(fuzz_dir ${CMAKE_CURRENT_BINARY_DIR})
set(sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined)
set(compile_flags -std=c++20 -g -O1 -fno-omit-frame-pointer ${sanitizers})

# clang++ without the runtimes compiles but cannot link: find that out now, not at build time.
file(WRITE ${fuzz_dir}/probe.cpp
  "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }\n")
execute_process(
  COMMAND ${STRANDS_CLANGXX} -fsanitize=fuzzer ${sanitizers} ${fuzz_dir}/probe.cpp -o ${fuzz_dir}/probe
  RESULT_VARIABLE probe_result OUTPUT_QUIET ERROR_VARIABLE probe_error)
if(NOT probe_result EQUAL 0)
  message(STATUS "Fuzzers skipped: ${STRANDS_CLANGXX} cannot link -fsanitize=fuzzer,address,undefined "
                 "(on Debian: apt-get install libclang-rt-14-dev): ${probe_error}")
  return()
endif()
message(STATUS "Fuzzers: building fuzz_tfx, fuzz_hair, fuzz_gltf with ${STRANDS_CLANGXX}")

# The loaders' headers, plus the include directories of glm (tinygltf and nlohmann JSON are found
# through the same Debian /usr/include). The compiler's own directories are left out: naming
# /usr/include with -isystem breaks libstdc++'s #include_next.
set(include_flags -I${CMAKE_SOURCE_DIR}/engine -I${CMAKE_SOURCE_DIR}/shaders)
get_target_property(glm_includes glm::glm INTERFACE_INCLUDE_DIRECTORIES)
foreach(dir IN LISTS glm_includes)
  if(dir AND NOT dir IN_LIST CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES AND NOT dir STREQUAL "/usr/include")
    list(APPEND include_flags -isystem ${dir})
  endif()
endforeach()

# One instrumented object per source, shared by the fuzzers that need it.
function(strands_fuzz_object source object)
  add_custom_command(
    OUTPUT ${fuzz_dir}/${object}
    COMMAND ${STRANDS_CLANGXX} ${compile_flags} -fsanitize=fuzzer-no-link ${include_flags}
            -MD -MF ${fuzz_dir}/${object}.d -c ${source} -o ${fuzz_dir}/${object}
    DEPENDS ${source}
    DEPFILE ${fuzz_dir}/${object}.d
    COMMENT "Compiling ${object} for the fuzzers (clang++, ASan + UBSan)"
    VERBATIM)
endfunction()

strands_fuzz_object(${CMAKE_SOURCE_DIR}/engine/hair/strand_files.cpp strand_files.o)
strands_fuzz_object(${CMAKE_SOURCE_DIR}/engine/hair/mesh.cpp mesh.o)
foreach(format tfx hair gltf)
  strands_fuzz_object(${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${format}.cpp fuzz_${format}.o)
endforeach()

set(fuzzers)
foreach(format tfx hair gltf)
  set(objects ${fuzz_dir}/fuzz_${format}.o ${fuzz_dir}/strand_files.o)
  if(format STREQUAL "gltf")
    list(APPEND objects ${fuzz_dir}/mesh.o)
  endif()
  add_custom_command(
    OUTPUT ${fuzz_dir}/fuzz_${format}
    COMMAND ${STRANDS_CLANGXX} -fsanitize=fuzzer ${sanitizers} ${objects} -o ${fuzz_dir}/fuzz_${format}
    DEPENDS ${objects}
    COMMENT "Linking fuzz_${format}"
    VERBATIM)
  list(APPEND fuzzers ${fuzz_dir}/fuzz_${format})
endforeach()
add_custom_target(strands_fuzzers ALL DEPENDS ${fuzzers})

# The CI run: bounded by time and by runs, found inputs kept in the build tree (the first corpus
# directory is where libFuzzer writes), the committed seeds only read.
foreach(format tfx hair gltf)
  file(MAKE_DIRECTORY ${fuzz_dir}/found-${format})
  set(extra)
  if(format STREQUAL "gltf")
    set(extra -dict=${CMAKE_CURRENT_SOURCE_DIR}/gltf.dict)
  endif()
  add_test(NAME fuzz_${format}
    COMMAND ${fuzz_dir}/fuzz_${format} -max_total_time=15 -runs=200000 -timeout=10 -rss_limit_mb=2048
            -print_final_stats=1 -artifact_prefix=${fuzz_dir}/${format}- ${extra}
            ${fuzz_dir}/found-${format} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${format}
    WORKING_DIRECTORY ${fuzz_dir})
  set_tests_properties(fuzz_${format} PROPERTIES TIMEOUT 120 LABELS fuzz)
endforeach()
