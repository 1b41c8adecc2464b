#include "engine/error.hpp"
#include "engine/primitives/subgroup_probe.hpp"
#include "tests/gpu_test.hpp"

#include <string>
#include <vector>

namespace e2egs::testing {
namespace {

using Record = shared::SubgroupProbeRecord;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// What a driver that fills subgroups of `lanes` active lanes reports, with gl_SubgroupSize
// `reported` (lanes == reported on a well-behaved device), for `workgroups` workgroups.
std::vector<Record> layout(uint32_t workgroup_size, uint32_t reported, uint32_t lanes, uint32_t workgroups = 1) {
  std::vector<Record> records;
  for (uint32_t g = 0; g < workgroups; ++g)
    for (uint32_t i = 0; i < workgroup_size; ++i) {
      const uint32_t subgroups = (workgroup_size + lanes - 1) / lanes;
      const uint32_t id = i / lanes;
      const uint32_t active = id + 1 == subgroups && workgroup_size % lanes ? workgroup_size % lanes : lanes;
      records.push_back({reported, subgroups, id, i % lanes, active, active});
    }
  return records;
}

TEST(SubgroupLayout, FullSubgroupsOfTheExpectedSizePass) {
  for (const uint32_t size : {4u, 8u, 16u, 32u, 64u}) {
    EXPECT_EQ(engine::subgroup_layout_error(layout(256, size, size, 2), 256, size), "") << size;
    EXPECT_EQ(engine::subgroup_layout_error(layout(64, size, size, 3), 64, size), "") << size;
  }
  // A workgroup that is not a multiple of the size ends in a partial subgroup.
  EXPECT_EQ(engine::subgroup_layout_error(layout(100, 32, 32), 100, 32), "");
}

TEST(SubgroupLayout, FewerActiveLanesThanTheReportedSizeFail) {
  // Intel without a required size: gl_SubgroupSize 32, SIMD8 or SIMD16 underneath.
  for (const uint32_t lanes : {8u, 16u}) {
    const std::string error = engine::subgroup_layout_error(layout(256, 32, lanes), 256, 32);
    EXPECT_TRUE(contains(error, "invocation 0 runs in a subgroup of " + std::to_string(lanes) +
                                    " active lanes (by ballot; " + std::to_string(lanes) +
                                    " by subgroupAdd) where gl_SubgroupSize is 32"))
        << error;
  }
}

TEST(SubgroupLayout, EachInconsistencyIsNamed) {
  auto error_with = [](auto&& edit) {
    std::vector<Record> records = layout(64, 16, 16, 2);
    edit(records);
    return engine::subgroup_layout_error(records, 64, 16);
  };
  EXPECT_EQ(error_with([](std::vector<Record>& r) { r[70].subgroup_size = 32; }),
            "invocation 6 sees gl_SubgroupSize 32 where 16 was expected");
  EXPECT_EQ(error_with([](std::vector<Record>& r) { r[3] = Record{~0u, ~0u, ~0u, ~0u, ~0u, ~0u}; }),
            "invocation 3 sees gl_SubgroupSize 4294967295 where 16 was expected");
  EXPECT_EQ(error_with([](std::vector<Record>& r) { r[5].added_lanes = 15; }),
            "invocation 5 runs in a subgroup of 16 active lanes (by ballot; 15 by subgroupAdd) where "
            "gl_SubgroupSize is 16");
  EXPECT_EQ(error_with([](std::vector<Record>& r) { r[9].num_subgroups = 8; }),
            "invocation 9 sees gl_NumSubgroups 8 where 4 subgroups of 16 lanes make the workgroup");
  EXPECT_EQ(error_with([](std::vector<Record>& r) { r[2].invocation_id = 16; }),
            "invocation 2 has gl_SubgroupID 0 and gl_SubgroupInvocationID 16, outside 4 x 16");
  EXPECT_EQ(error_with([](std::vector<Record>& r) { r[1].invocation_id = 0; }),
            "two invocations share gl_SubgroupID 0 and gl_SubgroupInvocationID 0");
  EXPECT_EQ(engine::subgroup_layout_error(layout(64, 16, 16), 256, 16),
            "64 records do not fill workgroups of 256 invocations");
  EXPECT_EQ(engine::subgroup_layout_error(layout(64, 16, 16), 64, 0), "no subgroup size to compare against");
}

TEST(SubgroupLayout, TheFailureNamesTheDeviceAndWhatItLacks) {
  engine::DeviceInfo info;
  info.index = 1;
  info.name = "Intel(R) Xe Graphics";
  info.subgroup_size = 32;
  const std::string error = engine::subgroup_layout_error(layout(256, 32, 16), 256, 32);
  EXPECT_EQ(engine::subgroup_layout_failure(info, 256, error),
            "device 1 (Intel(R) Xe Graphics) cannot run the engine's kernels: in a workgroup of 256 invocations, "
            "invocation 0 runs in a subgroup of 16 active lanes (by ballot; 16 by subgroupAdd) where gl_SubgroupSize "
            "is 32; the scans, sorts and gradient sums need subgroups of the reported 32 lanes (the device offers no "
            "VK_EXT_subgroup_size_control to require them)");
  info.subgroup_size_control = true;
  EXPECT_TRUE(contains(engine::subgroup_layout_failure(info, 256, error),
                       "of the reported 32 lanes, which the pipelines require of the driver"));
}

class SubgroupProbeTest : public GpuTest {};

TEST_F(SubgroupProbeTest, TheDeviceRunsFullSubgroupsOfItsReportedSize) {
  const engine::DeviceInfo& info = context().info();
  if (info.subgroup_size_control) {
    EXPECT_LE(info.min_subgroup_size, info.subgroup_size);
    EXPECT_LE(info.subgroup_size, info.max_subgroup_size);
    EXPECT_GE(info.subgroup_size * info.max_compute_workgroup_subgroups, 256u);
  }
  EXPECT_EQ(context().requires_subgroup_size(), info.subgroup_size_control);
  for (const uint32_t workgroup_size : {64u, 256u}) {
    const auto records = engine::probe_subgroups(pipelines(), workgroup_size, 3);
    ASSERT_EQ(records.size(), workgroup_size * 3u);
    EXPECT_EQ(engine::subgroup_layout_error(records, workgroup_size, info.subgroup_size), "") << workgroup_size;
    for (const Record& r : records) {
      EXPECT_EQ(r.subgroup_size, info.subgroup_size);
      EXPECT_EQ(r.ballot_lanes, info.subgroup_size);
    }
  }
  EXPECT_NO_THROW(engine::check_subgroup_layout(pipelines()));
}

}  // namespace
}  // namespace e2egs::testing
