#version 460
// VJP of the rasteriser; accumulation: per-entry slots (deterministic, no atomics).
#extension GL_GOOGLE_include_directive : require
#define SPLAT_ACCUMULATE_SLOTS
#include "splat/rasterize_backward.glsl"
