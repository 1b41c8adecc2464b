# Compiles GLSL compute shaders to SPIR-V at build time (with glslangValidator's --depfile so that
# edits to included headers trigger a rebuild) and embeds every module into a static library as
# uint32 arrays, looked up at run time by name: the program needs no files beside it.
#
#   e2egs_add_shader_library(TARGET name SOURCES a.comp b.comp ... INCLUDE_DIRS dir ...)
#
# A shader's name is its path below shaders/ without the extension, e.g. "primitives/scan_blocks".

set(E2EGS_SHADER_TARGET_ENV vulkan1.2 CACHE STRING
    "glslang --target-env; vulkan1.3 emits LocalSizeId, which needs maintenance4")

function(e2egs_add_shader_library)
  cmake_parse_arguments(ARG "" "TARGET;ROOT" "SOURCES;INCLUDE_DIRS" ${ARGN})
  set(include_flags "")
  foreach(dir IN LISTS ARG_INCLUDE_DIRS)
    list(APPEND include_flags "-I${dir}")
  endforeach()

  set(spv_files "")
  set(names "")
  foreach(src IN LISTS ARG_SOURCES)
    get_filename_component(abs "${src}" ABSOLUTE)
    file(RELATIVE_PATH rel "${ARG_ROOT}" "${abs}")
    string(REGEX REPLACE "\\.[^.]+$" "" name "${rel}")
    set(spv "${CMAKE_CURRENT_BINARY_DIR}/spirv/${name}.spv")
    set(dep "${CMAKE_CURRENT_BINARY_DIR}/spirv/${name}.d")
    get_filename_component(spv_dir "${spv}" DIRECTORY)
    if(CMAKE_GENERATOR MATCHES "Ninja")
      set(depfile_args DEPFILE "${dep}")
    else()
      set(depfile_args "")
    endif()
    add_custom_command(
      OUTPUT "${spv}"
      COMMAND ${CMAKE_COMMAND} -E make_directory "${spv_dir}"
      COMMAND ${GLSLANG_VALIDATOR} --quiet --target-env ${E2EGS_SHADER_TARGET_ENV}
              -g0 ${include_flags} --depfile "${dep}" -o "${spv}" "${abs}"
      MAIN_DEPENDENCY "${abs}"
      ${depfile_args}
      COMMENT "GLSL -> SPIR-V ${name}"
      VERBATIM)
    list(APPEND spv_files "${spv}")
    list(APPEND names "${name}")
  endforeach()

  set(registry_cpp "${CMAKE_CURRENT_BINARY_DIR}/spirv_registry.cpp")
  add_custom_command(
    OUTPUT "${registry_cpp}"
    COMMAND ${CMAKE_COMMAND} "-DOUTPUT=${registry_cpp}" "-DNAMES=${names}" "-DFILES=${spv_files}"
            -P "${PROJECT_SOURCE_DIR}/cmake/EmbedSpirv.cmake"
    DEPENDS ${spv_files} "${PROJECT_SOURCE_DIR}/cmake/EmbedSpirv.cmake"
    COMMENT "Embedding SPIR-V modules"
    VERBATIM)
  add_library(${ARG_TARGET} STATIC "${registry_cpp}")
  # C++ includes shared headers as "shaders/x/y_shared.h"; they include "common/shared.h" as GLSL does.
  target_include_directories(${ARG_TARGET} PUBLIC "${PROJECT_SOURCE_DIR}" ${ARG_INCLUDE_DIRS})
endfunction()
