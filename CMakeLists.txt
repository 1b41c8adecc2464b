cmake_minimum_required(VERSION 3.22)
project(e2egs VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(E2EGS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(E2EGS_WERROR "Treat the project's own warnings as errors" OFF)
# GoogleTest, Eigen, fmt and nlohmann-json are parsed once per target instead of once per file:
# a clean build on 2 cores 573 -> ~500 s (host 279 -> 205 s and tests 552 -> 475 s of compile).
# Not for tools/: its files spend their time generating CLI11's inline code, which a precompiled
# header does not save (288 -> 310 s). OFF checks that every file still includes what it uses.
option(E2EGS_PRECOMPILED_HEADERS "Precompile the heavy third-party headers once per target" ON)

find_package(Vulkan REQUIRED)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenImageIO REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
# Debian's serial HDF5 (libhdf5-dev), for the TUM-VIE / DSEC event files. FindHDF5 test-compiles
# a C program against it, so C must be enabled for the search (the project itself is C++).
enable_language(C)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json REQUIRED)
find_package(tomlplusplus REQUIRED)

# Debian's OpenImageIO config names /usr/include/opencv4 even when OpenCV is not installed, which
# makes CMake reject the imported target; drop include paths that do not exist.
foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(dirs OpenImageIO::OpenImageIO ${prop})
  if(dirs)
    set(kept "")
    foreach(d IN LISTS dirs)
      if(EXISTS "${d}")
        list(APPEND kept "${d}")
      endif()
    endforeach()
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${prop} "${kept}")
  endif()
endforeach()

add_library(e2egs_warnings INTERFACE)
# Vulkan structs are initialised as `VkFoo info{VK_STRUCTURE_TYPE_FOO}`: the sType set, every other
# member zeroed on purpose, which -Wmissing-field-initializers would flag on every one.
target_compile_options(e2egs_warnings INTERFACE -Wall -Wextra -Wshadow -Wnon-virtual-dtor
                       -Wno-missing-field-initializers)
if(E2EGS_WERROR)
  target_compile_options(e2egs_warnings INTERFACE -Werror)
endif()

include(cmake/Shaders.cmake)

# e2egs_precompile(target header...): the third-party and standard headers a target's files share.
function(e2egs_precompile target)
  if(E2EGS_PRECOMPILED_HEADERS)
    target_precompile_headers(${target} PRIVATE ${ARGN})
  endif()
endfunction()

add_subdirectory(shaders)
add_subdirectory(engine)
add_subdirectory(host)
add_subdirectory(tools)

if(E2EGS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
