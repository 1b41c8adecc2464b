#ifndef E2EGS_SHADERS_SPLAT_TILE_GLSL
#define E2EGS_SHADERS_SPLAT_TILE_GLSL
// The screen tile's edge (SPLAT_TILE_MIN to SPLAT_TILE_MAX pixels, a power of two), set by the
// host per pipeline so that binning, the forward and its VJP agree.

#include "splat/splat_shared.h"

layout(constant_id = SPLAT_TILE_CONSTANT_ID) const uint TILE = SPLAT_TILE_DEFAULT;
const uint TILE_PIXELS = TILE * TILE;

#endif
