# Every kernel under shaders/, compiled to SPIR-V and embedded (cmake/Shaders.cmake).
file(GLOB_RECURSE kernel_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.comp")
e2egs_add_shader_library(
  TARGET e2egs_shaders
  ROOT "${CMAKE_CURRENT_SOURCE_DIR}"
  SOURCES ${kernel_sources}
  INCLUDE_DIRS "${CMAKE_CURRENT_SOURCE_DIR}")
