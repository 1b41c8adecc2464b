// Every embedded kernel that uses subgroup operations has a 1-D workgroup: drivers form subgroups
// along x, so a 2-D workgroup narrower than a subgroup runs partial ones (llvmpipe at 16 lanes ran
// each 8-wide row of the splatting VJP as a subgroup of 8 active lanes; shaders/common/compute.glsl).
// Read from the SPIR-V itself, so that a new kernel cannot break the rule unnoticed.

#include "engine/spirv_registry.hpp"

#include <gtest/gtest.h>

#include <array>
#include <map>
#include <optional>
#include <set>
#include <string>

namespace e2egs::engine {
namespace {

// SPIR-V opcodes, decorations and enumerants used below (SPIR-V 1.5 specification).
constexpr uint32_t kOpExecutionMode = 16, kOpCapability = 17, kOpConstant = 43, kOpConstantComposite = 44,
                   kOpSpecConstant = 50, kOpSpecConstantComposite = 51, kOpDecorate = 71, kOpExecutionModeId = 331;
constexpr uint32_t kDecorationSpecId = 1, kDecorationBuiltIn = 11, kBuiltInWorkgroupSize = 25;
constexpr uint32_t kModeLocalSize = 17, kModeLocalSizeId = 38;
constexpr uint32_t kCapabilityGroupNonUniformFirst = 61, kCapabilityGroupNonUniformLast = 68;

// One dimension of a workgroup: its default size and whether a specialisation constant can change it.
struct Dimension {
  uint32_t size = 0;
  bool specialisable = false;
  bool operator==(const Dimension&) const = default;
};

struct KernelLayout {
  bool uses_subgroups = false;
  std::array<Dimension, 3> workgroup{};
};

std::optional<KernelLayout> read_layout(std::span<const uint32_t> words) {
  if (words.size() < 5 || words[0] != 0x07230203u) return std::nullopt;
  KernelLayout layout;
  std::map<uint32_t, uint32_t> constants;  // id -> 32-bit value (spec or not)
  std::set<uint32_t> spec_ids;             // ids a SpecId decorates
  std::map<uint32_t, std::array<uint32_t, 3>> composites;
  std::optional<uint32_t> builtin_size;
  std::optional<std::array<uint32_t, 3>> literal_size, id_size;
  for (size_t at = 5; at < words.size();) {
    const uint32_t count = words[at] >> 16, opcode = words[at] & 0xFFFFu;
    if (count == 0 || at + count > words.size()) return std::nullopt;
    const uint32_t* op = &words[at];
    if (opcode == kOpCapability && count == 2)
      layout.uses_subgroups |= op[1] >= kCapabilityGroupNonUniformFirst && op[1] <= kCapabilityGroupNonUniformLast;
    if ((opcode == kOpConstant || opcode == kOpSpecConstant) && count == 4) constants[op[2]] = op[3];
    if (opcode == kOpDecorate && count == 4 && op[2] == kDecorationSpecId) spec_ids.insert(op[1]);
    if ((opcode == kOpConstantComposite || opcode == kOpSpecConstantComposite) && count == 6)
      composites[op[2]] = {op[3], op[4], op[5]};
    if (opcode == kOpDecorate && count >= 4 && op[2] == kDecorationBuiltIn && op[3] == kBuiltInWorkgroupSize)
      builtin_size = op[1];
    if (opcode == kOpExecutionMode && count == 6 && op[2] == kModeLocalSize) literal_size = {op[3], op[4], op[5]};
    if (opcode == kOpExecutionModeId && count == 6 && op[2] == kModeLocalSizeId) id_size = {op[3], op[4], op[5]};
    at += count;
  }
  // The WorkgroupSize built-in overrides the execution mode (SPIR-V 1.5, 3.21 BuiltIn).
  std::optional<std::array<uint32_t, 3>> ids = id_size;
  if (builtin_size) {
    const auto it = composites.find(*builtin_size);
    if (it == composites.end()) return std::nullopt;
    ids = it->second;
  }
  if (ids) {
    for (int d = 0; d < 3; ++d) {
      const auto value = constants.find((*ids)[d]);
      if (value == constants.end()) return std::nullopt;
      layout.workgroup[d] = {value->second, spec_ids.count((*ids)[d]) > 0};
    }
  } else if (literal_size) {
    for (int d = 0; d < 3; ++d) layout.workgroup[d] = {(*literal_size)[d], false};
  } else {
    return std::nullopt;
  }
  return layout;
}

TEST(KernelLayouts, EveryKernelWithSubgroupOperationsIsOneDimensional) {
  int with_subgroups = 0;
  for (const std::string_view name : spirv_names()) {
    const auto layout = read_layout(*find_spirv(name));
    ASSERT_TRUE(layout.has_value()) << name << ": no workgroup size found in its SPIR-V";
    if (!layout->uses_subgroups) continue;
    ++with_subgroups;
    EXPECT_EQ(layout->workgroup[1], (Dimension{1, false})) << name << " uses subgroups in a 2-D workgroup";
    EXPECT_EQ(layout->workgroup[2], (Dimension{1, false})) << name << " uses subgroups in a 3-D workgroup";
  }
  EXPECT_GE(with_subgroups, 10) << "the scans, sorts, reductions, loss and splatting VJP use subgroups";
}

// The reader itself, on kernels whose layouts are known: without these the test above could pass
// by reading nothing.
TEST(KernelLayouts, TheReaderSeesKnownLayouts) {
  const auto scan = read_layout(*find_spirv("primitives/scan_blocks"));
  ASSERT_TRUE(scan.has_value());
  EXPECT_TRUE(scan->uses_subgroups);
  EXPECT_EQ(scan->workgroup[0], (Dimension{256, false}));

  const auto backward = read_layout(*find_spirv("splat/rasterize_backward"));
  ASSERT_TRUE(backward.has_value());
  EXPECT_TRUE(backward->uses_subgroups);
  EXPECT_TRUE(backward->workgroup[0].specialisable);  // TILE x TILE / pixels, set by the host

  const auto forward = read_layout(*find_spirv("splat/rasterize"));  // a 2-D tile, no subgroup operations
  ASSERT_TRUE(forward.has_value());
  EXPECT_FALSE(forward->uses_subgroups);
  EXPECT_TRUE(forward->workgroup[0].specialisable);
  EXPECT_TRUE(forward->workgroup[1].specialisable);

  EXPECT_FALSE(read_layout(std::vector<uint32_t>{1, 2, 3}).has_value());
}

}  // namespace
}  // namespace e2egs::engine
