#include "host/io/image_io.hpp"

#include "host/io/atomic_write.hpp"
#include "host/io/input_error.hpp"

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>

namespace e2egs::host {

namespace {
std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}
}  // namespace

bool is_float_format(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  return ext == ".exr" || ext == ".tif" || ext == ".tiff" || ext == ".hdr" || ext == ".pfm";
}

ImageSize read_image_size(const std::filesystem::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) throw_in_file(path, "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  return {static_cast<uint32_t>(spec.width), static_cast<uint32_t>(spec.height), static_cast<uint32_t>(spec.nchannels)};
}

Image read_image(const std::filesystem::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) throw_in_file(path, "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  Image image;
  image.size = {static_cast<uint32_t>(spec.width), static_cast<uint32_t>(spec.height),
                static_cast<uint32_t>(spec.nchannels)};
  image.pixels.resize(size_t{image.size.width} * image.size.height * image.size.channels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data()))
    throw_in_file(path, "cannot decode image: " + in->geterror());
  return image;
}

void write_image(const std::filesystem::path& path, uint32_t width, uint32_t height, uint32_t channels,
                 std::span<const float> pixels) {
  if (pixels.size() != size_t{width} * height * channels)
    throw std::invalid_argument(fmt::format("write_image: {} values for a {}x{}x{} image", pixels.size(),
                                            width, height, channels));
  const bool float_format = is_float_format(path);
  write_atomically(path, [&](const std::filesystem::path& temporary) {
    auto out = OIIO::ImageOutput::create(temporary.string());
    if (!out) throw_in_file(path, "no image writer for this extension: " + OIIO::geterror());
    OIIO::ImageSpec spec(static_cast<int>(width), static_cast<int>(height), static_cast<int>(channels),
                         float_format ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
    if (!out->open(temporary.string(), spec)) throw_in_file(path, "cannot write image: " + out->geterror());
    std::vector<float> clamped;
    const float* data = pixels.data();
    if (!float_format) {
      clamped.assign(pixels.begin(), pixels.end());
      for (float& v : clamped) v = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
      data = clamped.data();
    }
    if (!out->write_image(OIIO::TypeDesc::FLOAT, data) || !out->close())
      throw_in_file(path, "cannot write image: " + out->geterror());
  });
}

float robust_signed_scale(std::span<const float> values) {
  std::vector<float> magnitudes;
  for (float v : values)
    if (std::isfinite(v) && v != 0.0f) magnitudes.push_back(std::fabs(v));
  if (magnitudes.empty()) return 1.0f;
  const size_t k = std::min(magnitudes.size() - 1, static_cast<size_t>(0.99 * static_cast<double>(magnitudes.size())));
  std::nth_element(magnitudes.begin(), magnitudes.begin() + static_cast<std::ptrdiff_t>(k), magnitudes.end());
  return magnitudes[k];
}

std::vector<float> diverging_rgb(std::span<const float> values, float scale) {
  std::vector<float> rgb(values.size() * 3);
  const float inv = scale > 0.0f ? 1.0f / scale : 1.0f;
  for (size_t i = 0; i < values.size(); ++i) {
    const float v = std::isfinite(values[i]) ? std::clamp(values[i] * inv, -1.0f, 1.0f) : 0.0f;
    const float a = std::fabs(v);
    // White fades to red (positive) or blue (negative).
    rgb[3 * i + 0] = v >= 0 ? 1.0f : 1.0f - a;
    rgb[3 * i + 1] = 1.0f - a;
    rgb[3 * i + 2] = v <= 0 ? 1.0f : 1.0f - a;
  }
  return rgb;
}

void write_signed_map(const std::filesystem::path& path, uint32_t width, uint32_t height,
                      std::span<const float> values) {
  if (is_float_format(path)) {
    write_image(path, width, height, 1, values);
    return;
  }
  const std::vector<float> rgb = diverging_rgb(values, robust_signed_scale(values));
  write_image(path, width, height, 3, rgb);
}

}  // namespace e2egs::host
