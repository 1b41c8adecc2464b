#pragma once
// 3D Gaussians in the PLY layout of the reference gaussian-splatting code, which splat viewers
// read: one `vertex` element, float properties
//   x y z nx ny nz f_dc_0 f_dc_1 f_dc_2 opacity scale_0 scale_1 scale_2 rot_0 rot_1 rot_2 rot_3
// (SH degree 0, so no f_rest_*), stored pre-activation: opacity logit, log scales, quaternion
// (w, x, y, z) unnormalised; colour = 0.5 + 0.28209479177387814 f_dc. This engine renders
// grayscale, so its one f_dc goes to all three channels, and normals are 0.

#include "shaders/splat/splat_shared.h"

#include <filesystem>
#include <span>
#include <vector>

namespace e2egs::host {

// binary_little_endian 1.0, written atomically.
void write_gaussian_ply(const std::filesystem::path& path, std::span<const shared::GaussianParams> gaussians);

// Reads that layout and what other tools write around it: format ascii 1.0 or
// binary_little_endian 1.0; properties in any order, of any scalar PLY type; extra properties
// (normals, f_rest_*, ...) ignored; other elements before the vertices skipped (scalar
// properties only) and after them ignored. f_dc is the mean of f_dc_0..2 (computed in double, so
// a replicated value comes back bit-exact). Throws InputError naming the file and the header
// line, or the vertex and property: a missing magic, format or end_header; a big-endian file; an
// unknown type; a missing or repeated required property; a truncated vertex; a value that is
// not a finite number.
std::vector<shared::GaussianParams> read_gaussian_ply(const std::filesystem::path& path);

}  // namespace e2egs::host
