# Strands: GPU hair simulation (DFTL, compute) and rendering (geometry shader, Scheuermann).
cmake_minimum_required(VERSION 3.20)
project(strands LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(STRANDS_BUILD_TESTS "Build the GoogleTest suite" ON)

include(third_party/dependencies.cmake)

add_compile_options(-Wall -Wextra -Wno-missing-field-initializers)

add_subdirectory(shaders)
add_subdirectory(engine)
add_subdirectory(samples)

if(STRANDS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
