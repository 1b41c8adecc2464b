#pragma once
// SPIR-V modules compiled at build time and embedded in the binary (see cmake/Shaders.cmake).
// Names are paths below shaders/ without the extension, e.g. "primitives/scan_blocks".

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

namespace e2egs::engine {

std::optional<std::span<const uint32_t>> find_spirv(std::string_view name);
std::vector<std::string_view> spirv_names();

}  // namespace e2egs::engine
