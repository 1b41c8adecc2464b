# The e2egs program: main.cpp plus one file per subcommand.
file(GLOB tool_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_executable(e2egs ${tool_sources})
target_compile_definitions(e2egs PRIVATE E2EGS_VERSION="${PROJECT_VERSION}")
target_link_libraries(e2egs PRIVATE e2egs_host CLI11::CLI11 OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json
                                    e2egs_warnings)
# The binary lands at the top of the build tree: build/e2egs.
set_target_properties(e2egs PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}")
