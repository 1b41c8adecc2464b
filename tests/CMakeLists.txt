find_package(GTest REQUIRED)
include(GoogleTest)

# Every .cpp below tests/ (suites mirror engine/, host/ and tools/).
file(GLOB_RECURSE test_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
list(FILTER test_sources EXCLUDE REGEX "/tests/bench/")
add_executable(e2egs_tests ${test_sources})
target_include_directories(e2egs_tests PRIVATE "${PROJECT_SOURCE_DIR}")
target_compile_definitions(e2egs_tests PRIVATE E2EGS_BINARY="$<TARGET_FILE:e2egs>"
                                           E2EGS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(e2egs_tests PRIVATE e2egs_host OpenImageIO::OpenImageIO HDF5::HDF5 nlohmann_json::nlohmann_json
                                          GTest::gtest GTest::gtest_main e2egs_warnings)
add_dependencies(e2egs_tests e2egs)
e2egs_precompile(e2egs_tests <gtest/gtest.h> <Eigen/Core> <Eigen/Geometry> <nlohmann/json.hpp> <fmt/format.h>
                 <algorithm> <cmath> <limits> <random> <stdexcept> <string> <vector>)

# Each test runs in its own process under the validation layer; compiled shaders are cached in
# the build tree so that reruns skip LLVM compilation on lavapipe.
# A single variable: gtest_discover_tests flattens PROPERTIES, so a second list entry would pair
# with the next property's name (TIMEOUT and COST were lost that way). The validation layer needs
# none: tests/gpu_test.cpp turns it on unless E2EGS_TEST_VALIDATION=0. TIMEOUT is CTest's default
# 1500 s, what was in force: the regression run takes up to ~400 s on a slow day's 2 shared cores.
set(test_environment "MESA_SHADER_CACHE_DIR=${PROJECT_BINARY_DIR}/mesa-shader-cache")
# CTest starts the costliest tests first (COST); without a previous run's timings a clean clone
# would start them in listing order, and the 5-minute regression run could come last on one core
# while the other sits idle. Three tiers: the regression run, the other end-to-end runs, the rest.
set(end_to_end_tests "CliRun.*:CliDepth.*:GpuTest.Training*")
foreach(tier IN ITEMS "3;CliRun.TinyRoomRegression"
                      "2;${end_to_end_tests}-CliRun.TinyRoomRegression"
                      "1;*-${end_to_end_tests}")
  list(GET tier 0 cost)
  list(GET tier 1 filter)
  gtest_discover_tests(e2egs_tests
    TEST_FILTER "${filter}"
    DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "${test_environment}" TIMEOUT 1500 COST ${cost})
endforeach()

# The GPU kernel suites again on lavapipe with 16 and 4 lanes a subgroup (LP_NATIVE_VECTOR_WIDTH
# 512 and 128; 8 on this 256-bit machine): the scans, sorts, sums and the splatting VJP must not
# depend on the subgroup size, and llvmpipe with 16 lanes forms subgroups as AVX-512 machines do
# (engine/primitives/subgroup_probe.hpp). One process each (~25 s); other drivers ignore the variable.
set(gpu_kernel_suites "AdamTest.*:DensificationStatsTest.*:DensifyTest.*:EdgeMapGpu*:EventLossGpu*:Replicas/*:Scenes/*")
string(APPEND gpu_kernel_suites ":SimulatorTest.*:Sizes/*:SizesAndKeyBits/*:SubgroupProbeTest.*:PoseAdam.*:GpuTest.*")
foreach(lanes IN ITEMS "16;512" "4;128")
  list(GET lanes 0 count)
  list(GET lanes 1 width)
  add_test(NAME GpuKernels.SubgroupsOf${count}Lanes
           COMMAND e2egs_tests "--gtest_filter=${gpu_kernel_suites}-GpuTest.Training*")
  set_tests_properties(GpuKernels.SubgroupsOf${count}Lanes PROPERTIES
                       ENVIRONMENT "${test_environment};LP_NATIVE_VECTOR_WIDTH=${width}" TIMEOUT 1500 COST 2)
endforeach()

# The CPU oracle timed on the workload of `e2egs bench splat` (the GPU/CPU ratio of the benchmark).
add_executable(e2egs_reference_bench bench/reference_bench.cpp reference/splat_reference.cpp reference/loss_reference.cpp)
target_include_directories(e2egs_reference_bench PRIVATE "${PROJECT_SOURCE_DIR}")
target_link_libraries(e2egs_reference_bench PRIVATE e2egs_host e2egs_warnings)
