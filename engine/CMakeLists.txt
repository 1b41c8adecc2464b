add_library(e2egs_engine STATIC
  buffer.cpp
  commands.cpp
  context.cpp
  error.cpp
  pipeline.cpp
  profiler.cpp
  primitives/radix_sort.cpp
  primitives/reduce.cpp
  primitives/scan.cpp
  primitives/subgroup_probe.cpp
)
target_include_directories(e2egs_engine PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(e2egs_engine PUBLIC Vulkan::Vulkan fmt::fmt e2egs_shaders PRIVATE e2egs_warnings)
