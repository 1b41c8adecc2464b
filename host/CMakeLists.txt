# Every .cpp below host/ belongs to the library (one folder per part: events/, camera/, ...).
file(GLOB_RECURSE host_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_library(e2egs_host STATIC ${host_sources})
target_include_directories(e2egs_host PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(e2egs_host
  PUBLIC e2egs_engine Eigen3::Eigen
  PRIVATE OpenImageIO::OpenImageIO e2egs_warnings)
