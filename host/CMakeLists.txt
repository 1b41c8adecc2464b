# Every .cpp below host/ belongs to the library (one folder per part: events/, camera/, ...).
file(GLOB_RECURSE host_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_library(e2egs_host STATIC ${host_sources})
target_include_directories(e2egs_host PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(e2egs_host
  PUBLIC e2egs_engine Eigen3::Eigen nlohmann_json::nlohmann_json  # host/eval/ate_json.hpp
  PRIVATE OpenImageIO::OpenImageIO HDF5::HDF5 tomlplusplus::tomlplusplus
          e2egs_warnings)
# Where Debian's hdf5-filter-plugin-blosc-serial puts the Blosc plugin, searched without
# HDF5_PLUGIN_PATH (host/events/h5_support.cpp).
target_compile_definitions(e2egs_host PRIVATE
  E2EGS_HDF5_PLUGIN_DIR="/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/hdf5/serial/plugins")
e2egs_precompile(e2egs_host <Eigen/Core> <Eigen/Geometry> <fmt/format.h> <algorithm> <cmath> <cstdint>
                  <filesystem> <span> <stdexcept> <string> <vector>)
