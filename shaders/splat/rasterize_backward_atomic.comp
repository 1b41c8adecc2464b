#version 460
// VJP of the rasteriser; accumulation: float atomic add into per-Gaussian accumulators.
#extension GL_GOOGLE_include_directive : require
#define SPLAT_ACCUMULATE_ATOMIC
#include "splat/rasterize_backward.glsl"
