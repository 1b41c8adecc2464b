#version 460
// VJP of the rasteriser; accumulation: compare-and-swap add into per-Gaussian accumulators (no float atomics needed).
#extension GL_GOOGLE_include_directive : require
#define SPLAT_ACCUMULATE_CAS
#include "splat/rasterize_backward.glsl"
