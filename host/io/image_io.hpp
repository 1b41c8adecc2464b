#pragma once
// Image files through OpenImageIO, format chosen by extension (.png, .exr, .tif, ...).

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

namespace e2egs::host {

struct ImageSize {
  uint32_t width = 0;
  uint32_t height = 0;
  uint32_t channels = 0;
};

struct Image {
  ImageSize size;
  std::vector<float> pixels;  // row-major, interleaved channels, as stored (8-bit formats: 0..1)
};

ImageSize read_image_size(const std::filesystem::path& path);
Image read_image(const std::filesystem::path& path);

// Writes float pixels atomically. 8-bit formats clamp to [0, 1]; float formats keep raw values.
void write_image(const std::filesystem::path& path, uint32_t width, uint32_t height, uint32_t channels,
                 std::span<const float> pixels);

// A signed map (an event map, an error map) for people to look at: blue for negative, white for
// zero, red for positive, scaled so that `scale` maps to full colour.
std::vector<float> diverging_rgb(std::span<const float> values, float scale);
// The scale diverging_rgb should use: the 99th percentile of |value| over non-zero pixels, so a
// few hot pixels do not wash the map out. 1 when every value is zero.
float robust_signed_scale(std::span<const float> values);

// An event map written for its extension: PNG (and other 8-bit formats) as a normalised diverging
// colour map, EXR/TIFF/HDR as the raw one-channel float values.
void write_signed_map(const std::filesystem::path& path, uint32_t width, uint32_t height,
                      std::span<const float> values);

bool is_float_format(const std::filesystem::path& path);

}  // namespace e2egs::host
