#pragma once
// PNG images in memory, for outputs that embed pictures (the HTML report) rather than write
// them beside themselves.

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

namespace e2egs::host {

// 8-bit PNG of float pixels (row-major, interleaved, 1-4 channels), values clamped to [0, 1].
// Throws std::invalid_argument for a pixel count that does not match the size.
std::vector<uint8_t> encode_png(uint32_t width, uint32_t height, uint32_t channels, std::span<const float> pixels);

// An image file as PNG bytes: a PNG file as it is, any other format OpenImageIO reads decoded and
// encoded (float images clamped to [0, 1]). Throws InputError naming an unreadable file.
std::vector<uint8_t> png_bytes_of_file(const std::filesystem::path& path);

}  // namespace e2egs::host
