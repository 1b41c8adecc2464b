add_library(e2egs_host STATIC
  events/ecd_reader.cpp
  events/event_stream.cpp
  gpu/event_maps.cpp
  io/atomic_write.cpp
  io/image_io.cpp
  io/input_error.cpp
  io/mapped_file.cpp
)
target_include_directories(e2egs_host PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(e2egs_host
  PUBLIC e2egs_engine Eigen3::Eigen
  PRIVATE OpenImageIO::OpenImageIO e2egs_warnings)
