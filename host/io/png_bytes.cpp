#include "host/io/png_bytes.hpp"

#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace e2egs::host {

std::vector<uint8_t> encode_png(uint32_t width, uint32_t height, uint32_t channels, std::span<const float> pixels) {
  if (channels < 1 || channels > 4 || pixels.size() != size_t{width} * height * channels || width == 0 || height == 0)
    throw std::invalid_argument(fmt::format("encode_png: {} values for a {}x{}x{} image", pixels.size(), width, height,
                                            channels));
  std::vector<uint8_t> bytes8(pixels.size());
  for (size_t i = 0; i < pixels.size(); ++i) {
    const float v = std::isfinite(pixels[i]) ? std::clamp(pixels[i], 0.0f, 1.0f) : 0.0f;
    bytes8[i] = static_cast<uint8_t>(std::lround(v * 255.0f));
  }
  std::vector<unsigned char> encoded;
  OIIO::Filesystem::IOVecOutput proxy(encoded);
  // The name only selects the PNG writer: with a proxy nothing is written to disk.
  auto out = OIIO::ImageOutput::create("memory.png", &proxy);
  if (!out) throw std::runtime_error("encode_png: no PNG writer: " + OIIO::geterror());
  const OIIO::ImageSpec spec(static_cast<int>(width), static_cast<int>(height), static_cast<int>(channels),
                             OIIO::TypeDesc::UINT8);
  if (!out->open("memory.png", spec) || !out->write_image(OIIO::TypeDesc::UINT8, bytes8.data()) || !out->close())
    throw std::runtime_error("encode_png: " + out->geterror());
  return {encoded.begin(), encoded.end()};
}

std::vector<uint8_t> png_bytes_of_file(const std::filesystem::path& path) {
  static constexpr unsigned char kMagic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_in_file(path, "cannot open image");
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), kMagic, 8) == 0) return bytes;
  const Image image = read_image(path);
  if (image.size.channels > 4)
    throw_in_file(path, fmt::format("has {} channels; at most 4 can be shown", image.size.channels));
  return encode_png(image.size.width, image.size.height, image.size.channels, image.pixels);
}

}  // namespace e2egs::host
